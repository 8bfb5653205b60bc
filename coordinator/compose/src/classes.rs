//! Classes of identical subsystems, keyed by a content hash of what makes a subsystem's
//! problem: the canonical description of the template (states, inputs, noise and its
//! distributions, uncertain parameters, the dynamics and outputs as parsed expressions, the
//! sets, the regions), its parameter values (full precision) and its number of in-neighbours.
//!
//! The template part is described and hashed once per case; subsystems are grouped by their
//! (in-degree, parameter bits) without building text, and the key text is hashed once per
//! class, so a network of a million identical rooms costs one hash.

use serde::{Deserialize, Serialize};
use smallgain_model::{fnv1a, in_degrees, Case};
use smallgain_network::NetworkError;
use std::collections::HashMap;
use std::fmt::Write as _;

/// Subsystems that share one certificate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Class {
    /// Content hash (FNV-1a 64 of the canonical description), hex.
    pub key: String,
    /// The subsystem whose problem is solved for the class.
    pub representative: usize,
    /// All members, ascending.
    pub members: Vec<usize>,
}

/// The canonical description of what every subsystem of `case` shares: the template with the
/// dynamics and outputs printed from their parsed trees (so spacing and redundant
/// parentheses do not matter), without the nominal parameter values (each class adds its
/// own values), and the regions.
pub fn template_description(case: &Case) -> String {
    let t = &case.subsystem;
    let mut s = String::new();
    // Writing to a String cannot fail.
    let _ = write!(
        s,
        "states={:?};inputs={:?};internal={:?};noise={:?};uncertain={:?};parameters={:?};",
        t.states,
        t.inputs,
        t.internal_inputs,
        t.noise,
        t.uncertain,
        t.parameters.keys().collect::<Vec<_>>(),
    );
    for (k, e) in t.dynamics.iter().enumerate() {
        let _ = write!(s, "f{k}={e};");
    }
    for (k, e) in t.outputs.iter().enumerate() {
        let _ = write!(s, "h{k}={e};");
    }
    let _ = write!(
        s,
        "X={:?};U={:?};W={:?};unconnected={:?};regions={:?};",
        t.state_set, t.input_set, t.internal_input_set, t.unconnected, case.regions
    );
    s
}

/// The key of the class of subsystems with `in_degree` in-neighbours and parameter values
/// `params` (in name order) of a case whose [`template_description`] is `template`.
pub fn class_key(template: &str, in_degree: usize, params: &[(&str, f64)]) -> String {
    let mut canon = String::with_capacity(template.len() + 32 * params.len() + 16);
    canon.push_str(template);
    let _ = write!(canon, "in-degree={in_degree};");
    for (k, v) in params {
        let _ = write!(canon, "{k}={:016x};", v.to_bits());
    }
    format!("{:016x}", fnv1a(canon.as_bytes()))
}

/// Groups the network's subsystems into classes, in order of first appearance.
///
/// O(N) without per-subsystem allocation where it can: a ring's in-degrees are not built as
/// neighbour lists, the parameters of a case without draws are the nominal ones for every
/// subsystem, and a subsystem like the previous one joins its class without a hash look-up.
pub fn classes(case: &Case) -> Result<Vec<Class>, NetworkError> {
    let degrees: Vec<usize> = in_degrees(&case.network)?;
    let template = template_description(case);
    let nominal: Vec<u64> = case
        .subsystem
        .parameters
        .values()
        .map(|v| v.to_bits())
        .collect();
    let drawn = !case.heterogeneity.draws.is_empty();
    let mut index: HashMap<(usize, Vec<u64>), usize> = HashMap::new();
    let mut out: Vec<Class> = Vec::new();
    let mut last: Option<(usize, Vec<u64>, usize)> = None;
    let mut bits = nominal.clone();
    for (i, &deg) in degrees.iter().enumerate() {
        let params = drawn.then(|| case.parameters_for(i));
        if let Some(p) = &params {
            bits.clear();
            bits.extend(p.values().map(|v| v.to_bits()));
        }
        if let Some((d, b, c)) = &last {
            if *d == deg && *b == bits {
                out[*c].members.push(i);
                continue;
            }
        }
        let c = match index.get(&(deg, bits.clone())) {
            Some(&c) => {
                out[c].members.push(i);
                c
            }
            None => {
                let values = params.unwrap_or_else(|| case.subsystem.parameters.clone());
                let named: Vec<(&str, f64)> =
                    values.iter().map(|(k, v)| (k.as_str(), *v)).collect();
                index.insert((deg, bits.clone()), out.len());
                out.push(Class {
                    key: class_key(&template, deg, &named),
                    representative: i,
                    members: vec![i],
                });
                out.len() - 1
            }
        };
        last = Some((deg, bits.clone(), c));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROOM: &str = include_str!("../../../examples/room.toml");

    fn case(text: &str) -> Case {
        smallgain_model::case_file::parse(text, "t.toml").expect("parses")
    }

    #[test]
    fn identical_rooms_share_a_class_and_the_dynamics_are_in_the_key() {
        let a = classes(&case(ROOM)).unwrap();
        assert_eq!(a.len(), 1);
        assert_eq!(a[0].members, (0..1000).collect::<Vec<_>>());
        // Spacing and redundant parentheses do not change the key.
        let same = ROOM.replace("eps*(w1 + w2)", "(eps) * ( w1 + w2 )");
        assert_eq!(classes(&case(&same)).unwrap()[0].key, a[0].key);
        // Other dynamics with the same parameters and in-degree: another key.
        let other = ROOM.replace("eps*(w1 + w2)", "2*eps*(w1 + w2)");
        assert_ne!(classes(&case(&other)).unwrap()[0].key, a[0].key);
        // So do other noise and other sets.
        let noise = ROOM.replace("0.1*s\"", "0.2*s\"");
        assert_ne!(classes(&case(&noise)).unwrap()[0].key, a[0].key);
        let set = ROOM.replace("state = { T = [1, 50] }", "state = { T = [1, 51] }");
        assert_ne!(classes(&case(&set)).unwrap()[0].key, a[0].key);
    }
}
