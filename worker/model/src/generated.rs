//! Symbols the reader generates into a case: a monolithic system's coupling coefficients
//! ([`crate::monolithic`]) and edge weights ([`crate::edge_list`]), as per-subsystem parameters.

use crate::types::{Case, Draw, SubsystemTemplate};

/// Whether the case already uses `name` (a state, input, internal input, parameter, noise or
/// uncertain symbol), so a generated symbol of that name would clash.
pub(crate) fn name_taken(t: &SubsystemTemplate, name: &str) -> bool {
    t.states.iter().any(|s| s == name)
        || t.inputs.iter().any(|s| s == name)
        || t.internal_inputs.iter().any(|s| s == name)
        || t.parameters.contains_key(name)
        || t.noise.iter().any(|s| s.0 == name)
        || t.uncertain.iter().any(|s| s.0 == name)
}

/// Adds the parameter `name` with subsystem `i`'s value `values[i]`: the first value is the
/// nominal (`default` for no subsystem), and a list draw is added when the values differ.
pub(crate) fn per_subsystem_parameter(
    case: &mut Case,
    name: String,
    values: Vec<f64>,
    default: f64,
) {
    case.subsystem
        .parameters
        .insert(name.clone(), values.first().copied().unwrap_or(default));
    if values.iter().any(|v| v.to_bits() != values[0].to_bits()) {
        case.heterogeneity.draws.insert(name, Draw::List(values));
    }
}
