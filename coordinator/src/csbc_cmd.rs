//! `smallgain check` and `smallgain csbc`.

use crate::cli::{EXIT_INPUT, EXIT_NO_CERTIFICATE, EXIT_OK, EXIT_UNVERIFIED};
use smallgain_barrier::{
    ProblemError, SubsystemJob, SynthesisOutcome, SynthesisReport, SynthesisSettings,
};
use smallgain_model::{case_file, Case, ControllerMethod};
use std::path::Path;
use std::process::ExitCode;

/// The embedded default case: the paper's room network.
pub const EMBEDDED_ROOM: &str = include_str!("../../examples/room.toml");
/// Its display name.
pub const EMBEDDED_NAME: &str = "<embedded examples/room.toml>";

/// Loads the case at `path`, or the embedded room example.
pub fn load(path: Option<&Path>) -> Result<Case, ExitCode> {
    let r = match path {
        Some(p) => case_file::load(p),
        None => case_file::parse(EMBEDDED_ROOM, EMBEDDED_NAME),
    };
    r.map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(EXIT_INPUT)
    })
}

fn shown(path: Option<&Path>) -> String {
    path.map(|p| p.display().to_string())
        .unwrap_or_else(|| EMBEDDED_NAME.to_string())
}

/// `smallgain check`.
pub fn check(path: Option<&Path>) -> anyhow::Result<ExitCode> {
    let case = match load(path) {
        Ok(c) => c,
        Err(code) => return Ok(code),
    };
    println!("{}: ok", shown(path));
    println!("  name:        {}", case.name);
    println!(
        "  subsystems:  {} ({})",
        case.network.count, case.network.topology
    );
    let t = &case.subsystem;
    println!(
        "  subsystem:   states {:?}, inputs {:?}, internal inputs {:?}, noise {:?}",
        t.states,
        t.inputs,
        t.internal_inputs,
        t.noise.iter().map(|n| &n.0).collect::<Vec<_>>()
    );
    for r in &case.regions {
        println!(
            "  region {:<6} {:?} {} box(es)",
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
    if cov.inequalities_ignored {
        println!("  labels:      (inequalities of regions or the state set are not taken into account above)");
    }
    match &case.spec {
        Some(sp) => {
            let plan = smallgain_compose::spec_bound::plan(sp);
            println!(
                "  spec:        {}: DFA of {} states, M = {}, from {:?}: {} reachability element(s) in {} partition set(s)",
                sp.source,
                sp.dfa.len(),
                sp.horizon,
                sp.initial,
                plan.elements.len(),
                plan.partitions.len()
            );
        }
        None => println!(
            "  safety:      from {} avoid {:?} for {} steps",
            case.safety.initial, case.safety.unsafe_regions, case.safety.horizon
        ),
    }
    // Building every subsystem's problem checks polynomiality (unless the method is CEGIS,
    // which takes sin/cos/exp dynamics) and the sets.
    let st = SynthesisSettings {
        method: case.synthesis.method,
        ..SynthesisSettings::default()
    };
    for i in 0..case.network.count.min(1000) {
        if let Err(e) = SubsystemJob::from_case(&case, i, &st).problem() {
            if let ProblemError::Infeasible(why) = &e {
                println!("  note:        subsystem {i}: {why}");
                break;
            }
            eprintln!("error: subsystem {i}: {e}");
            return Ok(ExitCode::from(EXIT_INPUT));
        }
    }
    Ok(ExitCode::from(EXIT_OK))
}

/// The case and its synthesis settings (with an optional `--method` override), or the exit
/// code of the input error already reported.
pub fn load_with_settings(
    path: Option<&Path>,
    method: Option<&str>,
) -> Result<(Case, SynthesisSettings), ExitCode> {
    let case = load(path)?;
    let settings = settings_for(&case, method).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(EXIT_INPUT)
    })?;
    Ok((case, settings))
}

/// Settings from the case file's synthesis section, with an optional method override.
pub fn settings_for(case: &Case, method: Option<&str>) -> Result<SynthesisSettings, String> {
    let s = &case.synthesis;
    let method = match method {
        None => s.method,
        Some("search" | "sos") => ControllerMethod::Search,
        Some("fixed") => ControllerMethod::Fixed,
        Some("relaxation") => ControllerMethod::Relaxation,
        Some("cegis") => ControllerMethod::Cegis,
        Some(other) => {
            return Err(format!(
                "--method: expected one of search (alias sos), fixed, relaxation, cegis; found `{other}`"
            ))
        }
    };
    Ok(SynthesisSettings {
        method,
        barrier_degree: s.barrier_degree,
        controller_degree: s.controller_degree,
        gain_budget: s.gain_budget,
        margin: s.margin,
        multiplier_degree: s.multiplier_degree,
        ..Default::default()
    })
}

fn print_report(r: &SynthesisReport) {
    println!("subsystem {}:", r.subsystem);
    let cert = match &r.outcome {
        SynthesisOutcome::Verified { certificate } => {
            println!("  status:      VERIFIED certificate");
            certificate
        }
        SynthesisOutcome::Unverified {
            certificate,
            reason,
        } => {
            println!("  status:      UNVERIFIED — the solver's certificate failed: {reason}");
            println!("               it is not used for any bound (bound = 1)");
            certificate
        }
        SynthesisOutcome::NoCertificate { reason } => {
            println!("  status:      NO CERTIFICATE — {reason}");
            println!("  bound:       1 (trivial)");
            println!(
                "  time:        {:.1} ms, {} SDP solves",
                r.synthesis_seconds * 1e3,
                r.solves
            );
            return;
        }
    };
    println!("  B(x)        = {}", cert.barrier_text);
    for u in &cert.controller_text {
        println!("  u(x)        = {u}");
    }
    let s = cert.sum_form;
    let m = cert.max_form;
    println!(
        "  eta = {:.6e}  beta = {}  alpha = {:.6e}",
        cert.eta, cert.beta, cert.alpha
    );
    println!(
        "  sum form:   E[B(x+)] <= {:.6}·B + {:.6e}·|w|^2 + {:.6e}",
        s.kappa_bar, s.rho_bar, s.c_bar
    );
    println!(
        "  max form:   kappa = {:.6}, rho = {:.6e}, c = {:.6e}  ({:?}, pi = {:.4}, delta = {:.4e}{})",
        m.kappa,
        m.rho,
        m.c,
        m.conversion,
        m.pi,
        m.delta_bar,
        m.pi_bar.map(|p| format!(", pi_bar = {p:.3}")).unwrap_or_default()
    );
    println!("  gain rho/alpha = {:.6}", cert.gain);
    println!(
        "  bound (Thm 3.3, {:?}): P(reach unsafe) <= {:.6}",
        cert.bound.case, cert.bound.value
    );
    println!(
        "  solver:     {} (min Gram eig {:.2e}, projected residual {:.2e})",
        cert.solver.status, cert.solver.min_gram_eigenvalue, cert.solver.max_projected_residual
    );
    println!("  verification ({:.2} s):", cert.verification.seconds);
    for c in &cert.verification.conditions {
        println!(
            "    {:<14} {}  sampled min {:+.3e}  proved lower bound {}",
            c.name,
            if c.proved { "proved " } else { "FAILED " },
            c.sampled_min,
            c.proved_lower_bound
                .map(|v| format!("{v:+.3e}"))
                .unwrap_or_else(|| "-".into())
        );
    }
    println!(
        "  time:       synthesis {:.1} ms ({} SDP solves), verification {:.1} ms",
        r.synthesis_seconds * 1e3,
        r.solves,
        r.verification_seconds * 1e3
    );
}

/// `smallgain csbc`.
pub fn csbc(
    path: Option<&Path>,
    subsystem: usize,
    all: bool,
    method: Option<&str>,
    json: bool,
) -> anyhow::Result<ExitCode> {
    let (case, settings) = match load_with_settings(path, method) {
        Ok(cs) => cs,
        Err(code) => return Ok(code),
    };
    let indices: Vec<usize> = if all {
        (0..case.network.count).collect()
    } else {
        if subsystem >= case.network.count {
            eprintln!(
                "error: --subsystem {subsystem}: the network has {} subsystems (0..{})",
                case.network.count,
                case.network.count - 1
            );
            return Ok(ExitCode::from(EXIT_INPUT));
        }
        vec![subsystem]
    };
    let mut reports = Vec::new();
    for i in indices {
        let r = match SubsystemJob::from_case(&case, i, &settings).solve() {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {}: {e}", shown(path));
                return Ok(ExitCode::from(EXIT_INPUT));
            }
        };
        if !json {
            print_report(&r);
        } else if all {
            // Progress for long --all runs goes to stderr, so stdout stays pure JSON.
            let what = match &r.outcome {
                SynthesisOutcome::Verified { .. } => "verified",
                SynthesisOutcome::Unverified { .. } => "UNVERIFIED",
                SynthesisOutcome::NoCertificate { .. } => "no certificate",
            };
            eprintln!(
                "[{}/{}] subsystem {i}: {what}, bound {:.6}, {:.0} ms",
                reports.len() + 1,
                case.network.count,
                r.outcome.bound(),
                (r.synthesis_seconds + r.verification_seconds) * 1e3
            );
        }
        reports.push(r);
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    } else if reports.len() > 1 {
        let v = reports
            .iter()
            .filter(|r| matches!(r.outcome, SynthesisOutcome::Verified { .. }))
            .count();
        let worst = reports
            .iter()
            .map(|r| r.outcome.bound())
            .fold(0.0, f64::max);
        println!(
            "{v}/{} verified certificates; worst subsystem bound {worst:.6}",
            reports.len()
        );
    }
    Ok(exit_code(&reports))
}

/// The documented exit code for a set of synthesis reports: 4 if any certificate failed
/// verification, else 3 if any subsystem has no certificate, else 0.
pub fn exit_code(reports: &[SynthesisReport]) -> ExitCode {
    let any = |f: fn(&SynthesisOutcome) -> bool| reports.iter().any(|r| f(&r.outcome));
    let code = if any(|o| matches!(o, SynthesisOutcome::Unverified { .. })) {
        EXIT_UNVERIFIED
    } else if any(|o| matches!(o, SynthesisOutcome::NoCertificate { .. })) {
        EXIT_NO_CERTIFICATE
    } else {
        EXIT_OK
    };
    ExitCode::from(code)
}
