//! The parts of `report.md` (and of `run`'s stdout) about the per-class bound breakdown and
//! the plots: `## Bound breakdown` (form, degrees, `η/β`, `T·c/β`, tail term per class, from
//! the report's `classes[*].breakdown`) and `## Plots` (every plot file found next to the
//! report, with what it shows).

use super::schema::SafetyReport;
use std::fmt::Write as _;
use std::path::Path;

/// Classes listed on stdout before the rest are summarised.
const STDOUT_CLASSES: usize = 5;

/// `run`'s brief per-class lines.
pub fn stdout_lines(r: &SafetyReport) -> Vec<String> {
    let mut out = Vec::new();
    for (k, c) in r.classes.iter().enumerate().take(STDOUT_CLASSES) {
        if let Some(b) = &c.breakdown {
            out.push(format!(
                "  class {k}:      {} member(s); {}",
                c.members,
                b.line()
            ));
        }
    }
    if r.classes.len() > STDOUT_CLASSES {
        out.push(format!(
            "  …             {} more class(es) in report.md",
            r.classes.len() - STDOUT_CLASSES
        ));
    }
    out
}

/// `## Bound breakdown`: one row per class.
pub fn breakdown_section(s: &mut String, r: &SafetyReport) {
    if r.classes.iter().all(|c| c.breakdown.is_none()) {
        return;
    }
    s.push_str(
        "## Bound breakdown\n\nPer class: the form that won, its degrees, and where the subsystem \
         bound ϰ comes from — Theorem 3.3's initial-set term η/β, the drift term T·c/β (with \
         its higher-order terms: ϰ − η/β), and for the tube form the Gaussian tail \
         draws × P(|s| > r).\n\n| class | members | form | degree of B | degree of u | bound ϰ | η/β | T·c/β and higher | tail term |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let deg = |d: Option<u32>| d.map(|d| d.to_string()).unwrap_or_else(|| "–".into());
    for (k, c) in r.classes.iter().enumerate() {
        let Some(b) = &c.breakdown else { continue };
        let _ = writeln!(
            s,
            "| {k} | {} | {} | {} | {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} |",
            c.members,
            b.form,
            deg(b.barrier_degree),
            deg(b.controller_degree),
            b.bound,
            b.eta_over_beta,
            b.drift_term,
            b.tail_term
        );
    }
    s.push('\n');
}

/// The plot files `run --plots` and `simulate` write, with what each shows.
const PLOTS: [(&str, &str); 6] = [
    ("certificate", "The certificate of the representative's class: B(x) on a log scale with X0 and the unsafe regions shaded and the levels η (B ≤ η on X0) and β (B ≥ β on Xu) drawn — a heat map over the first two states for more than one state; for the tube form its invariant box beside X, X0 and Xu"),
    ("network", "One closed-loop run of the network: the drawn subsystems (`run --plot-subsystems N`, spread over the network) for every state coordinate, regions shaded (cf. the paper's Figs. 4 and 6)"),
    ("trajectories", "The representative subsystem over 10 noise realisations, regions shaded"),
    ("bound", "The proved upper bound on P(violation) against the horizon (Theorem 3.3 recomputed for every T), log scale, with the Monte Carlo frequency and its 95 % Clopper–Pearson interval"),
    ("scaling", "The proved bound on P(violation) against the network size N (same classes in the same proportions: the union bound N·ϰ̄), log scales, with the sizes where P(satisfy) falls to 0.99, 0.9 and 0"),
    ("throughput", "Jobs completed per worker over the run"),
];

/// `## Plots`: the plot files found in `plots_dir`, and the notes on skipped ones.
pub fn plots_section(s: &mut String, plots_dir: &Path, notes: &[String]) {
    s.push_str("## Plots\n\n");
    let mut any = false;
    for (f, what) in PLOTS.iter() {
        if plots_dir.join(format!("{f}.png")).exists() {
            any = true;
            let _ = writeln!(s, "{what} ([SVG]({f}.svg)):\n\n![{f}]({f}.png)\n");
        }
    }
    if !any {
        s.push_str("No plots (run `smallgain run --plots` or `smallgain simulate`).\n\n");
    }
    for n in notes {
        let _ = writeln!(s, "- {n}");
    }
}
