//! The warning `check` and `run` print when the nominal closed loop leaves the state set `X`
//! from the initial set ([`smallgain_simulate::nominal_exit`]): the certificate then bounds an
//! event in which leaving `X` matters (docs/soundness.md, §2), and the report states which.
//! Both commands simulate the same loop: a large ring of identical subsystems by a ring of 16
//! ([`simulated_case`]).

use smallgain_model::{Case, Topology};
use smallgain_poly::parse_expr;
use std::borrow::Cow;

/// Size of the ring a larger ring of identical subsystems is simulated by.
const RING: usize = 16;

/// The case whose nominal closed loop decides the exit warning: a ring of identical
/// subsystems (no parameter draws) started from one point stays rotation invariant, every
/// subsystem following the same trajectory whatever the ring's size, so a ring of [`RING`]
/// gives the same warning (same step, subsystem 0 first) as a million, without building the
/// million. Any other network is simulated whole.
fn simulated_case(case: &Case) -> Cow<'_, Case> {
    let ring = matches!(case.network.topology, Topology::Ring);
    if ring && case.network.count > RING && case.heterogeneity.draws.is_empty() {
        let mut small = case.clone();
        small.network.count = RING;
        Cow::Owned(small)
    } else {
        Cow::Borrowed(case)
    }
}

/// The warning, when the nominal closed loop under the case's controller leaves `X` within the
/// horizon (`None`: it stays, or there is no controller to simulate, or the network cannot be
/// simulated — `simulate` reports that itself).
pub fn nominal_exit_warning(case: &Case) -> Option<String> {
    warning_of(&simulated_case(case))
}

/// The warning from simulating `case` as it is.
fn warning_of(case: &Case) -> Option<String> {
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

#[cfg(test)]
mod tests {
    use super::{nominal_exit_warning, simulated_case, warning_of, RING};
    use smallgain_model::case_file;

    const ROOM: &str = include_str!("../../examples/room.toml");

    #[test]
    fn the_exit_warning_of_a_big_ring_comes_from_a_small_one_and_is_the_same() {
        // No heating: the rooms cool towards TE = -15 and leave X = [1, 50] after ~20 steps.
        let text = ROOM
            .replace("count = 1000", "count = 300")
            .replace("horizon = 10", "horizon = 40")
            .replace(
                "controller = { u = \"-0.012*T + 0.8\" }",
                "controller = { u = \"0\" }",
            );
        let case = case_file::parse(&text, "room.toml").expect("parses");
        assert_eq!(simulated_case(&case).network.count, RING);
        let full = warning_of(&case).expect("the loop leaves X");
        assert_eq!(nominal_exit_warning(&case).as_deref(), Some(full.as_str()));
        // Drawn parameters break the symmetry: the whole network is simulated.
        let het = case_file::parse(
            &text.replace(
                "[synthesis]",
                "[heterogeneity]\nseed = 1\neps = { scale_uniform = [0.9, 1.1] }\n\n[synthesis]",
            ),
            "room.toml",
        )
        .expect("parses");
        assert_eq!(simulated_case(&het).network.count, 300);
    }
}
