//! A class's bound broken down by where it comes from (derived from its certificate, so
//! `smallgain verify` recomputes it): the form and degrees, Theorem 3.3's initial-set term
//! `η/β`, the rest of the barrier bound (`T·c/β` and its higher-order terms), and a tube
//! certificate's Gaussian tail term (`T_d·m·P(|s| > r)`).

use serde::{Deserialize, Serialize};
use smallgain_barrier::{CertificateMethod, SynthesisOutcome, SynthesisReport};
use smallgain_poly::{parse_poly, Var};

/// One class's bound, broken down.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Breakdown {
    /// `sos`, `cegis`, `tube`, `exp`, `grid`, or `none` (no verified certificate: bound 1).
    pub form: String,
    /// Total degree of `B` (polynomial forms; `null` for a tube or no certificate).
    pub barrier_degree: Option<u32>,
    /// Largest total degree of the controller's inputs (`null`: no certificate).
    pub controller_degree: Option<u32>,
    /// The class's subsystem bound `ϰ` (the certificate's, 1 without one).
    pub bound: f64,
    /// `η/β` (polynomial forms; 0 otherwise).
    pub eta_over_beta: f64,
    /// `ϰ − η/β`, at least 0: `T·c/β` with the higher-order terms of Theorem 3.3 (polynomial
    /// forms; 0 otherwise).
    pub drift_term: f64,
    /// The tube's `draws × P(|s| > r)` (0 for the other forms).
    pub tail_term: f64,
}

/// Total degree of a printed polynomial over `states` (`None` if it does not parse).
fn degree(text: &str, states: &[String]) -> Option<u32> {
    let vars: Vec<Var> = states.iter().map(|s| Var::new(s)).collect();
    parse_poly(
        text,
        &|n| vars.iter().copied().find(|v| v.name() == n),
        &|_| None,
    )
    .ok()
    .map(|p| p.degree())
}

impl Breakdown {
    /// The breakdown of a class's synthesis report (`states`: the subsystem's state names).
    pub fn of(r: &SynthesisReport, states: &[String]) -> Breakdown {
        let none = Breakdown {
            form: "none".into(),
            barrier_degree: None,
            controller_degree: None,
            bound: r.outcome.bound(),
            eta_over_beta: 0.0,
            drift_term: 0.0,
            tail_term: 0.0,
        };
        let SynthesisOutcome::Verified { certificate: c } = &r.outcome else {
            return none;
        };
        let controller_degree = c
            .controller_text
            .iter()
            .map(|t| degree(t, states))
            .try_fold(0u32, |a, d| d.map(|d| a.max(d)));
        if let Some(t) = &c.tube {
            return Breakdown {
                form: "tube".into(),
                controller_degree,
                bound: t.bound,
                tail_term: t.bound,
                ..none
            };
        }
        if c.method == CertificateMethod::Grid {
            return Breakdown {
                form: "grid".into(),
                controller_degree,
                bound: c.bound.value,
                ..none
            };
        }
        let text = if c.centring.is_empty() {
            &c.barrier_text
        } else {
            &c.barrier_centred_text
        };
        let ratio = if c.beta > 0.0 { c.eta / c.beta } else { 1.0 };
        Breakdown {
            form: match c.method {
                CertificateMethod::Cegis => "cegis",
                CertificateMethod::Tube => "tube",
                CertificateMethod::Exp => "exp",
                CertificateMethod::Sos => "sos",
                CertificateMethod::Grid => "grid",
            }
            .into(),
            barrier_degree: degree(text, states),
            controller_degree,
            bound: c.bound.value,
            eta_over_beta: ratio,
            drift_term: (c.bound.value - ratio).max(0.0),
            tail_term: 0.0,
        }
    }

    /// One line for stdout and report.md: `sos, degree 4: 1.8e-4 = η/β 4.5e-5 + T·c/β … 1.3e-4`.
    pub fn line(&self) -> String {
        let deg = |d: Option<u32>| d.map(|d| d.to_string()).unwrap_or_else(|| "–".into());
        match self.form.as_str() {
            "none" => format!("no verified certificate: bound {:.3e} (trivial)", self.bound),
            "tube" => format!(
                "tube form (controller degree {}): bound {:.3e} = Gaussian tail term",
                deg(self.controller_degree),
                self.bound
            ),
            "grid" => format!(
                "grid form (controller degree {}): bound {:.3e} = max of the table B_0 over X0 (worst-case dynamic programme)",
                deg(self.controller_degree),
                self.bound
            ),
            f => format!(
                "{f} form, barrier degree {}, controller degree {}: bound {:.3e} = η/β {:.3e} + T·c/β and higher terms {:.3e}",
                deg(self.barrier_degree),
                deg(self.controller_degree),
                self.bound,
                self.eta_over_beta,
                self.drift_term
            ),
        }
    }
}
