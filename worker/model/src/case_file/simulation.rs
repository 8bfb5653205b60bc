//! The optional `[simulation]` section: the true closed-loop model `smallgain simulate` runs
//! in place of the certified one (e.g. the oscillators' exact coupling where the certificate
//! bounds it by an uncertain parameter). It never enters a certificate or a job.
//!
//! ```toml
//! [simulation]
//! internal_inputs = ["S", "C"]                # S = Σ_j sin(θ_j), C = Σ_j cos(θ_j) over in-neighbours
//! outputs = ["sin(theta)", "cos(theta)"]      # what each neighbour contributes
//! dynamics = { theta = "theta + tau*Omega + tau*K*(cos(theta)*S - sin(theta)*C) + tau*u + 0.01*s" }
//! ```
//!
//! Each simulation internal input `k` is the **sum** over the in-neighbours (the network's
//! topology) of their `outputs[k]`. Without `internal_inputs`, the template's internal inputs
//! and outputs are bound as in the certified model.

use super::subsystem::{dynamics, outputs};
use super::symbols::{Role, Symbols};
use super::toml::{Src, Tbl};
use super::R;
use crate::types::{SimulationModel, SubsystemTemplate};

/// The `[simulation]` table (parsed after `[subsystem]`; declares its internal inputs).
pub(super) fn simulation(
    src: &Src,
    t: &Tbl,
    syms: &mut Symbols,
    sub: &SubsystemTemplate,
) -> R<SimulationModel> {
    t.deny_unknown(src, &["internal_inputs", "outputs", "dynamics"])?;
    let mut internal_inputs = Vec::new();
    if let Some(v) = t.get("internal_inputs") {
        for e in v.array(src, "an array of internal input names such as [\"S\"]")? {
            let name = e.str(src, "the name of an internal input as a string")?;
            syms.declare(src, &e, e.at, name, Role::InternalInput)?;
            internal_inputs.push(name.to_string());
        }
    }
    let (outs, outputs_text) = outputs(src, t, syms, &sub.parameters)?;
    if outs.len() != internal_inputs.len() {
        let at = t.get("outputs").map_or(t.at, |v| v.at);
        return Err(src.err(
            at,
            &format!("{}.outputs", t.key),
            format!(
                "{} output(s) for {} internal input(s); expected one output per simulation \
                 internal input (each is the sum of that output over the in-neighbours)",
                outs.len(),
                internal_inputs.len()
            ),
        ));
    }
    let (dyn_exprs, dynamics_text) = dynamics(src, t, syms, sub)?;
    Ok(SimulationModel {
        internal_inputs,
        outputs: outs,
        outputs_text,
        dynamics: dyn_exprs,
        dynamics_text,
    })
}
