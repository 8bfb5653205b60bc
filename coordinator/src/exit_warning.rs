//! The warning `check` and `run` print when the nominal closed loop leaves the state set `X`
//! from the initial set ([`smallgain_simulate::nominal_exit`]): the certificate then bounds an
//! event in which leaving `X` matters (docs/soundness.md, §2), and the report states which.

use smallgain_model::Case;
use smallgain_poly::parse_expr;

/// The warning, when the nominal closed loop under the case's controller leaves `X` within the
/// horizon (`None`: it stays, or there is no controller to simulate, or the network cannot be
/// simulated — `simulate` reports that itself).
pub fn nominal_exit_warning(case: &Case) -> Option<String> {
    let law = match &case.synthesis.controller_text {
        Some(t) => t
            .iter()
            .map(|s| parse_expr(s).ok())
            .collect::<Option<Vec<_>>>()?,
        None if case.subsystem.inputs.is_empty() => Vec::new(),
        None => return None,
    };
    let e = smallgain_simulate::nominal_exit(case, &law).ok()??;
    let start = e
        .start
        .iter()
        .map(|(n, v)| format!("{n} = {v}"))
        .collect::<Vec<_>>()
        .join(", ");
    let at = case
        .subsystem
        .states
        .iter()
        .zip(&e.state)
        .map(|(n, v)| format!("{n} = {v:.6}"))
        .collect::<Vec<_>>()
        .join(", ");
    Some(format!(
        "the nominal closed loop (no noise, uncertain parameters at their midpoints, the case's \
         controller) leaves the state set X: from {start} (every subsystem), subsystem {} is at \
         {at} after {} step(s). X is not invariant; the report states whether the bound covers \
         \"reach the unsafe set or leave X\" or \"reach the unsafe set before leaving X\"",
        e.subsystem, e.step
    ))
}
