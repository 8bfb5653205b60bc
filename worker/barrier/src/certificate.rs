//! What synthesis hands back for one subsystem: the certificate in user units, the controller,
//! all constants (sum form as proved, max form as composed), the bound, and how it was checked.

use super::centring::CentredAxis;
use super::kushner::KushnerBound;
use super::sum_to_max::{MaxForm, SumForm};
use serde::{Deserialize, Serialize};
use smallgain_poly::Poly;

/// Result of checking one condition independently of the solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionCheck {
    /// Condition name (`sos1`, `sos4[0]`, `input u ≥ lo`, …).
    pub name: String,
    /// Smallest sampled value of `lhs − rhs` (dense grid + local refinement); NaN where the
    /// condition was not sampled (a worker leaves it to the receiver), −∞ where the check failed
    /// before sampling. JSON has no NaN or infinity: both are written as `null` and read back
    /// as NaN ([`nullable_f64`]); the value is reported, never proved.
    #[serde(deserialize_with = "nullable_f64")]
    pub sampled_min: f64,
    /// Rigorous lower bound of `lhs − rhs` from interval branch and bound, when proved.
    pub proved_lower_bound: Option<f64>,
    /// Whether the condition is proved (`lhs − rhs ≥ 0` everywhere on its set).
    pub proved: bool,
    /// A point that violates it, if one was found.
    pub witness: Option<Vec<(String, f64)>>,
    /// Boxes explored by branch and bound.
    pub boxes: usize,
}

/// An `f64` that a human-readable format (JSON) may hold as `null` (what serde_json writes for
/// NaN and the infinities): `null` reads back as NaN. Binary formats carry the `f64` itself.
fn nullable_f64<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    if d.is_human_readable() {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    } else {
        f64::deserialize(d)
    }
}

/// The sampled minimum as a message shows it.
fn sampled_text(v: f64) -> String {
    if v.is_nan() {
        "not sampled".into()
    } else {
        format!("{v:.3e}")
    }
}

/// The verification of a whole certificate.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Verification {
    /// One entry per condition.
    pub conditions: Vec<ConditionCheck>,
    /// Whether every condition is proved.
    pub verified: bool,
    /// Seconds spent.
    pub seconds: f64,
}

impl Verification {
    /// The first condition that is not proved, described with its sampled minimum and, if
    /// found, the witness point (introduced by `witness_label`, e.g. "violated at").
    pub fn first_failure(&self, witness_label: &str) -> Option<String> {
        self.conditions.iter().find(|c| !c.proved).map(|c| {
            format!(
                "{} not proved (sampled minimum {}{})",
                c.name,
                sampled_text(c.sampled_min),
                c.witness
                    .as_ref()
                    .map(|w| {
                        let at: Vec<String> = w.iter().map(|(x, v)| format!("{x} = {v}")).collect();
                        format!(", {witness_label} {}", at.join(", "))
                    })
                    .unwrap_or_default()
            )
        })
    }
}

/// Summary of the SDP post-check (the solver-side evidence; not the proof).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverEvidence {
    /// Solver status of the final solve.
    pub status: String,
    /// Smallest relative Gram eigenvalue over all SOS constraints.
    pub min_gram_eigenvalue: f64,
    /// Largest relative coefficient residual after PSD projection.
    pub max_projected_residual: f64,
}

impl SolverEvidence {
    /// The evidence of a form without a solver: `status`, no Gram matrix, no residual.
    pub fn none(status: &str) -> SolverEvidence {
        SolverEvidence {
            status: status.into(),
            min_gram_eigenvalue: 0.0,
            max_projected_residual: 0.0,
        }
    }
}

/// How a certificate was found (and so how `smallgain verify` re-checks it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CertificateMethod {
    /// The Lemma 6.1 SOS program; verified on the polynomial dynamics.
    #[default]
    Sos,
    /// Counter-example guided synthesis; verified on the expression dynamics (`sin`, …).
    Cegis,
    /// The tube form ([`crate::forms::tube`]): an invariant box and the Gaussian tail; the
    /// barrier fields are placeholders, the proof is in [`Certificate::tube`].
    Tube,
    /// The exponential barrier ([`crate::forms::exp`]): `B = exp(q)` with `q` the
    /// barrier text, `β = 1`, the decrease proved with the closed-form Gaussian MGF.
    Exp,
    /// The grid form ([`crate::forms::grid`]): a time-varying table `B_k(cell)`, the worst-case
    /// dynamic programme proved cell by cell; the barrier fields are placeholders, the proof is
    /// in [`Certificate::grid`].
    Grid,
}

impl CertificateMethod {
    /// Whether the certificate has a polynomial (or `exp` of a polynomial) barrier `B(x)` in
    /// its barrier fields: not a tube, not a grid table.
    pub fn has_barrier(self) -> bool {
        !matches!(self, CertificateMethod::Tube | CertificateMethod::Grid)
    }
}

impl std::fmt::Display for CertificateMethod {
    /// The lowercase name (as in JSON).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            CertificateMethod::Sos => "sos",
            CertificateMethod::Cegis => "cegis",
            CertificateMethod::Tube => "tube",
            CertificateMethod::Exp => "exp",
            CertificateMethod::Grid => "grid",
        })
    }
}

/// What CEGIS did to find a certificate (paper, Section 6.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CegisEvidence {
    /// Learner/verifier rounds.
    pub iterations: usize,
    /// Sample points in the final learner LP.
    pub samples: usize,
    /// δ of the verifier: boxes are not split below `δ × (domain side)` on any axis.
    pub delta: f64,
    /// Margin the learner imposes at every sample.
    pub learner_margin: f64,
    /// Relative rounding allowance on the coefficients of `E[B(y + n)]` (see `cegis::noise`).
    pub rounding_allowance: f64,
    /// Boxes the final verification evaluated, over all conditions.
    pub boxes: usize,
}

/// The constants the SOS program returned, beside the proved ones the certificate carries: the
/// bound is computed from the proved constants only, so the program's margins and rounding
/// never enter it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SdpConstants {
    /// `η` of the program (with its margin).
    pub eta: f64,
    /// `β` of the program (1).
    pub beta: f64,
    /// `α` of the program.
    pub alpha: f64,
    /// The program's sum form (its `κ̄`, `ρ̄`, `c̄`).
    pub sum_form: SumForm,
    /// Theorem 3.3 from the program's constants (what the bound would be without tightening).
    pub bound: KushnerBound,
}

/// A control sub-barrier certificate (Definition 3.2) with its controller, in memory. On a
/// boundary (report, wire, cache) it is [`crate::forms::certified::Certified`]: the shared part
/// and its form's own fields only; its serde goes through that type.
#[derive(Clone, Debug)]
pub struct Certificate {
    /// Subsystem index.
    pub subsystem: usize,
    /// `B(x)` in user units, full precision.
    pub barrier: Poly,
    /// `B(x)` as text (full precision; parses back exactly). With a [`Certificate::centring`]
    /// this is the user-unit expansion of [`Certificate::barrier_centred_text`], rounded, for
    /// reading only; the certificate is the centred text.
    pub barrier_text: String,
    /// `x_k = c_k + h_k z_k` per state; empty: the barrier is given in user units
    /// ([`Certificate::barrier_text`]) only.
    pub centring: Vec<CentredAxis>,
    /// `B` in the centred coordinates `z` (each state's name stands for its `z_k`), exact
    /// decimals of the `f64` coefficients: what is proved and what `verify` re-proves.
    pub barrier_centred_text: String,
    /// `B(z)` (parsed from [`Certificate::barrier_centred_text`]).
    pub barrier_centred: Poly,
    /// `u_j(x)` in user units.
    pub controller: Vec<Poly>,
    /// The controller as text, one entry per input.
    pub controller_text: Vec<String>,
    /// `η` (sos2): proved (a rigorous upper bound of `B` on `X0`, for SOS certificates).
    pub eta: f64,
    /// `β` (sos3; fixed to 1 by scaling).
    pub beta: f64,
    /// `α` of `α(s) = α·s` (sos1).
    pub alpha: f64,
    /// The additive decrease condition proved by sos4.
    pub sum_form: SumForm,
    /// The max form of Definition 3.2 used for composition.
    pub max_form: MaxForm,
    /// Max-form gain to a neighbour, `ρ/α` (what the small-gain cycle condition sees).
    pub gain: f64,
    /// Theorem 3.3 bound for this subsystem with its internal inputs anywhere in `W`
    /// (from the sum form: `κ̂ = κ̄`, `c = c̄ + ρ̄ sup_W ‖w‖²/p`).
    pub bound: KushnerBound,
    /// Solver-side evidence.
    pub solver: SolverEvidence,
    /// Independent verification.
    pub verification: Verification,
    /// Its form.
    pub method: CertificateMethod,
    /// The SOS program's own constants (SOS certificates only). `eta`, `sum_form` and `bound`
    /// above are the proved ones.
    pub sdp: Option<SdpConstants>,
    /// CEGIS details, for `method = cegis` only.
    pub cegis: Option<CegisEvidence>,
    /// The tube, for `method = tube` only.
    pub tube: Option<crate::forms::tube::TubeProof>,
    /// The table, for `method = grid` only.
    pub grid: Option<crate::forms::grid::GridTable>,
    /// The event the bound covers at leaving `X` ([`crate::exit`]), from the verification.
    pub certified_event: crate::exit::CertifiedEvent,
}

/// Why a certificate's printed polynomials do not parse back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("certificate of subsystem {subsystem}: {what} `{text}` does not parse: {reason}")]
pub struct RestoreError {
    /// Subsystem index.
    pub subsystem: usize,
    /// `barrier` or `controller`.
    pub what: &'static str,
    /// The text (an excerpt of at most 120 characters).
    pub text: String,
    /// Parser message.
    pub reason: String,
}

impl Certificate {
    /// Rebuilds `barrier` and `controller` from their text after deserialisation (serde keeps
    /// only the text), over the subsystem's state names, so a certificate that crossed a process
    /// boundary is the same certificate as in-process (the text is full precision).
    pub fn restore(&mut self, states: &[String]) -> Result<(), RestoreError> {
        let vars: Vec<smallgain_poly::Var> =
            states.iter().map(|s| smallgain_poly::Var::new(s)).collect();
        let parse = |text: &str, what: &'static str| {
            smallgain_poly::parse_poly(
                text,
                &|n| vars.iter().copied().find(|v| v.name() == n),
                &|_| None,
            )
            .map_err(|e| RestoreError {
                subsystem: self.subsystem,
                what,
                // An excerpt: the message never quotes more than a line of the input.
                text: match text.char_indices().nth(120) {
                    Some((i, _)) => format!("{}… ({} bytes)", &text[..i], text.len()),
                    None => text.to_string(),
                },
                reason: e.to_string(),
            })
        };
        let barrier = parse(&self.barrier_text, "barrier")?;
        let controller = self
            .controller_text
            .iter()
            .map(|t| parse(t, "controller"))
            .collect::<Result<Vec<_>, _>>()?;
        if !self.centring.is_empty() {
            self.barrier_centred = parse(&self.barrier_centred_text, "centred barrier")?;
        }
        self.barrier = barrier;
        self.controller = controller;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::ConditionCheck;

    fn check(sampled_min: f64) -> ConditionCheck {
        ConditionCheck {
            name: "sos4".into(),
            sampled_min,
            proved_lower_bound: None,
            proved: false,
            witness: None,
            boxes: 0,
        }
    }

    #[test]
    fn an_unsampled_or_failed_condition_reads_back_from_json() {
        for v in [f64::NAN, f64::NEG_INFINITY] {
            let text = serde_json::to_string(&check(v)).expect("json");
            assert!(text.contains("\"sampled_min\":null"), "{text}");
            let back: ConditionCheck = serde_json::from_str(&text).expect("reads back");
            assert!(back.sampled_min.is_nan());
        }
        let back: ConditionCheck =
            serde_json::from_str(&serde_json::to_string(&check(-0.5)).expect("json"))
                .expect("back");
        assert_eq!(back.sampled_min, -0.5);
        let msg = super::Verification {
            conditions: vec![check(f64::NAN)],
            verified: false,
            seconds: 0.0,
        }
        .first_failure("at");
        assert_eq!(
            msg.as_deref(),
            Some("sos4 not proved (sampled minimum not sampled)")
        );
    }
}
