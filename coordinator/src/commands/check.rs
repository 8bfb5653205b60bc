//! `smallgain check`: validate a case file and print what it describes (nothing is solved).

use crate::case_input::{load, shown, validate_problems};
use crate::exit::Outcome;
use crate::names;
use smallgain_barrier::SynthesisSettings;
use std::path::Path;

/// `smallgain check`.
pub fn check(path: Option<&Path>) -> anyhow::Result<Outcome> {
    let case = load(path)?;
    // Building every class's problem checks polynomiality (unless the method is CEGIS,
    // which takes sin/cos/exp dynamics) and the sets: before anything is printed, so that a
    // rejected case never reads "ok".
    let st = SynthesisSettings {
        method: case.synthesis.method,
        ..SynthesisSettings::default()
    };
    let note = validate_problems(&case, &st, path)?;
    println!("{}: ok", shown(path));
    println!("  name:        {}", case.name);
    println!(
        "  subsystems:  {} ({})",
        case.network.count, case.network.topology
    );
    let t = &case.subsystem;
    println!(
        "  subsystem:   states {}; inputs {}; internal inputs {}; noise {}",
        names::list(&t.states),
        names::list(&t.inputs),
        names::list(&t.internal_inputs),
        names::list(&t.noise.iter().map(|n| &n.0).collect::<Vec<_>>())
    );
    if let Some(p) = case.require {
        println!("  require:     P(satisfy) >= {p} (`run` exits 5 below it)");
    }
    for r in &case.regions {
        println!(
            "  region {:<6} {} {} box(es)",
            r.name,
            r.quantifier,
            r.set.boxes.len()
        );
    }
    let cov = smallgain_model::labels::label_coverage(&case);
    for (a, b, at) in &cov.overlaps {
        println!(
            "  labels:      `{a}` and `{b}` overlap at {} (first match: labelled `{a}`)",
            smallgain_model::labels::describe(at)
        );
    }
    for (a, b) in &cov.any_pairs {
        println!(
            "  labels:      `{a}` and `{b}` are both `any`: a network state with one subsystem in each is labelled `{a}`"
        );
    }
    if !cov.uncovered.is_empty() {
        println!(
            "  labels:      `else` (no region): {} box(es) of the state set, e.g. {}",
            cov.uncovered.len(),
            smallgain_model::labels::describe(&cov.uncovered[0])
        );
    }
    if cov.uncovered_abandoned {
        println!(
            "  labels:      `else` (no region): not computed, the regions cut the state set into more than {} boxes",
            smallgain_model::labels::MAX_PIECES
        );
    }
    if cov.inequalities_ignored {
        println!("  labels:      (inequalities of regions or the state set are not taken into account above)");
    }
    match &case.spec {
        Some(sp) => {
            let plan = smallgain_compose::spec_bound::plan(sp);
            println!(
                "  spec:        {}: DFA of {} states, M = {}, from {}: {} reachability element(s) in {} partition set(s)",
                sp.source,
                sp.dfa.len(),
                sp.horizon,
                names::list(&sp.initial),
                plan.elements.len(),
                plan.partitions.len()
            );
        }
        None => println!(
            "  safety:      from {} avoid {} for {} steps",
            case.safety.initial,
            names::list(&case.safety.unsafe_regions),
            case.safety.horizon
        ),
    }
    if let Some((i, why)) = note {
        println!("  note:        subsystem {i}: {why}");
    }
    if let Some(w) = crate::exit_warning::nominal_exit_warning(&case) {
        println!("  warning:     {w}");
    }
    Ok(Outcome::Verified)
}
