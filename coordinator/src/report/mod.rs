//! `report.json` and what is made from it: the typed schema ([`schema`]), a report read back
//! with its case ([`load`]), the `simulation.json` types ([`simulation`]), and the files
//! written next to the report: `report.md` ([`md`]), `tables.tex` ([`latex`]), the plots
//! ([`plots`]; their section of `report.md` and the per-class bound breakdown: [`figures_md`]);
//! [`flags`] flags a trivial or weak bound with its reason. Nothing here runs a synthesis or a simulation: the commands above do
//! (`crate::evidence`, `crate::spec_simulate`, `crate::commands`). [`spec_report`] assembles a
//! spec run's report, [`spec_md`] its `report.md`.

pub mod barrier_text;
pub mod figures_md;
pub mod flags;
pub mod latex;
pub mod load;
pub mod md;
pub mod plots;
pub mod schema;
pub mod simulation;
pub mod spec_md;
pub mod spec_report;

/// Inline code in markdown (a backtick inside becomes `'`).
fn code(s: &str) -> String {
    format!("`{}`", s.replace('`', "'"))
}

/// A float as serde_json prints it in `report.json` (`1.0`, `6.7e-5`; `null` if not finite),
/// for text that quotes the report's numbers exactly.
pub fn json_number(x: f64) -> String {
    serde_json::Value::from(x).to_string()
}

/// A string as JSON (quoted and escaped), for messages that quote a stored value.
pub fn json_string(s: &str) -> String {
    serde_json::Value::from(s).to_string()
}

/// A proved upper bound on a probability for a line of text: scientific notation with four
/// significant digits, rounded up in decimal (`4.001e-97`; `0` for zero), so the printed
/// number is itself an upper bound however small it is.
pub fn upper_text(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    smallgain_spec::upward::scientific(x, 4, true)
}

/// A proved lower bound on a probability for a line of text, rounded down in decimal so the
/// printed number is itself a lower bound: `1 - 1.111e-16` near 1 (`1 − x` is exact there, and
/// printed rounded up), six decimals rounded down in between (and for 0), scientific notation
/// rounded down below 10⁻³.
pub fn lower_text(x: f64) -> String {
    if x >= 1.0 {
        format!("{x}")
    } else if x >= 0.999 {
        format!("1 - {}", upper_text(1.0 - x))
    } else if x >= 1e-3 || x == 0.0 {
        smallgain_spec::upward::fixed_down(x, 6)
    } else if x > 0.0 {
        smallgain_spec::upward::scientific(x, 4, false)
    } else {
        format!("{x}")
    }
}
