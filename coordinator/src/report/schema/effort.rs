//! How the run spent one class's synthesis effort (`classes[].effort`, docs/report-schema.md):
//! the passes it got (what each tried, what it proved), the pass whose result the class
//! uses, and why no further pass ran. It describes how the run went, not what it proved: not a
//! claim (`verify` reads it strictly and compares nothing in it); the class's certificate is
//! re-proved like any other.

use serde::{Deserialize, Serialize};
use smallgain_barrier::synthesis::Effort;

/// One class's effort.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassEffort {
    /// The class's share `members·ϰ / Σ_c members_c·ϰ_c` of the union bound's sum after the
    /// first pass (0 when the sum is 0).
    pub share: f64,
    /// The passes the class got, in order (the first pass always runs).
    pub passes: Vec<EffortPass>,
    /// The index in `passes` of the pass whose result the class uses (the smallest verified
    /// bound; ties: the earlier pass).
    pub won: usize,
    /// Why no further pass ran.
    pub stopped: StopReason,
}

/// One pass of one class: one job at one effort.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffortPass {
    /// The job's effort (`configured`: the case's barrier degree, no exponential barrier
    /// unless listed; `full`: the exponential barrier and the degree ladder where they apply).
    pub effort: Effort,
    /// The forms the job's portfolio runs, cheapest first.
    pub forms: Vec<String>,
    /// The configured barrier degree of the polynomial form.
    pub barrier_degree: u32,
    /// Whether the polynomial form's degree ladder may climb above it (up to
    /// `ladder_max_degree`).
    pub ladder: bool,
    /// The highest barrier degree the pass may try.
    pub ladder_max_degree: u32,
    /// What the pass proved: `verified`, `unverified`, `no_certificate`, `failed` or
    /// `interrupted`.
    pub outcome: String,
    /// The form of its certificate (`none` without a verified one).
    pub form: String,
    /// The barrier degree of its certificate (polynomial and exponential forms).
    pub certificate_degree: Option<u32>,
    /// The subsystem bound the pass proved (1 without a verified certificate).
    pub bound: f64,
    /// Seconds of synthesis and verification the job reported (0 for a cache hit).
    pub seconds: f64,
}

/// Why a class got no further pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Its contribution to the union bound's sum was below 1 % of the sum (or its bound
    /// negligible in itself): more effort cannot move the network bound.
    Negligible,
    /// The run's time budget was spent before its next pass could start.
    Budget,
    /// Every pass that would differ from the ones it had has run (or none differs: the forms
    /// are listed and the degree ladder does not apply).
    NothingLeftToTry,
    /// Its last pass improved its bound by less than 1 %.
    #[serde(rename = "improved_below_1_percent")]
    ImprovedBelow1Percent,
    /// A later pass's job failed or the run was interrupted; the earlier result stands.
    Interrupted,
}

impl StopReason {
    /// The reason as `report.md` and stdout word it.
    pub fn text(self) -> &'static str {
        match self {
            StopReason::Negligible => "negligible (below 1 % of the sum)",
            StopReason::Budget => "budget (spent before its next pass)",
            StopReason::NothingLeftToTry => "nothing left to try",
            StopReason::ImprovedBelow1Percent => "improved below 1 %",
            StopReason::Interrupted => "interrupted (the earlier pass's result stands)",
        }
    }
}

impl EffortPass {
    /// `full [tube, exp, sos; degree 4, ladder to 12]: exp form, bound 1.2e-9`.
    pub fn line(&self) -> String {
        let effort = match self.effort {
            Effort::Configured => "configured",
            Effort::Full => "full",
        };
        let degrees = if self.ladder {
            format!(
                "degree {}, ladder to {}",
                self.barrier_degree, self.ladder_max_degree
            )
        } else {
            format!("degree {}", self.barrier_degree)
        };
        let got = match (self.outcome.as_str(), self.certificate_degree) {
            ("verified", Some(d)) => format!("{} form (degree {d})", self.form),
            ("verified", None) => format!("{} form", self.form),
            (other, _) => other.replace('_', " "),
        };
        format!(
            "{effort} [{}; {degrees}]: {got}, bound {:.3e}",
            self.forms.join(", "),
            self.bound
        )
    }
}

impl ClassEffort {
    /// One line: the passes, the winner and why it stopped.
    pub fn line(&self) -> String {
        let passes: Vec<String> = self.passes.iter().map(EffortPass::line).collect();
        format!(
            "share {:.1} %; {}; won: pass {}; stopped: {}",
            self.share * 100.0,
            passes.join(" -> "),
            self.won + 1,
            self.stopped.text()
        )
    }
}
