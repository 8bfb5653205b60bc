//! The network's probability bound from its classes' certificates.

use super::Class;
use crate::barrier::{kushner_bound, KushnerBound, SynthesisOutcome, SynthesisReport};
use crate::model::{Case, Quantifier};
use crate::network::{small_gain, GainGraph, NetworkError, SubsystemGains};
use serde::{Deserialize, Serialize};

/// The paper's Theorem 4.2 composition (max-type small gain), reported but **not proved**.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PaperComposition {
    /// Maximum cycle geometric mean of the gain graph (`None`: no cycle).
    pub max_cycle_mean: Option<f64>,
    /// The critical cycle.
    pub critical_cycle: Vec<usize>,
    /// `max_ij ϱ_i⁻¹ κ_ij ϱ_j` achieved by the scaling (the composed κ).
    pub kappa: f64,
    /// Composed `η = max_i ϱ_i⁻¹(η_i)`.
    pub eta: f64,
    /// Composed `β` (`min_i` for `any`, `max_i` for `all`).
    pub beta: f64,
    /// Composed `c = max_i ϱ_i⁻¹(c_i)`.
    pub c: f64,
    /// Theorem 3.3 with these constants.
    pub bound: KushnerBound,
    /// Why this is not a proof.
    pub caveat: String,
}

/// The bound for the network.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NetworkBound {
    /// Proved upper bound on the probability of violating the safety task.
    pub upper_bound: f64,
    /// Proved lower bound on the probability of satisfying it (`1 − upper_bound`).
    pub lower_bound: f64,
    /// How the proved bound was combined.
    pub method: String,
    /// The paper's composition, or why it could not be formed.
    pub paper_theorem_4_2: Result<PaperComposition, String>,
}

/// Combines the classes' synthesis reports into the network bound.
pub fn network_bound(case: &Case, classes: &[Class], reports: &[SynthesisReport]) -> NetworkBound {
    let n = case.network.count;
    let quantifier = case
        .safety
        .unsafe_regions
        .iter()
        .filter_map(|r| case.regions.iter().find(|x| &x.name == r))
        .any(|r| r.quantifier == Quantifier::Any);
    let (upper, method) = if quantifier {
        let s: f64 = classes
            .iter()
            .zip(reports)
            .map(|(c, r)| c.members.len() as f64 * r.outcome.bound())
            .sum();
        (
            s.min(1.0),
            format!(
                "union bound over the {n} subsystems (unsafe = some subsystem unsafe; each \
                 certified with its neighbours in their safe sets until the first violation)"
            ),
        )
    } else {
        let m = reports
            .iter()
            .map(|r| r.outcome.bound())
            .fold(1.0, f64::min);
        (
            m,
            "best single subsystem (unsafe = every subsystem unsafe at once)".to_string(),
        )
    };
    NetworkBound {
        upper_bound: upper,
        lower_bound: 1.0 - upper,
        method,
        paper_theorem_4_2: paper_composition(case, classes, reports, quantifier),
    }
}

fn paper_composition(
    case: &Case,
    classes: &[Class],
    reports: &[SynthesisReport],
    any: bool,
) -> Result<PaperComposition, String> {
    let n = case.network.count;
    let mut per: Vec<Option<usize>> = vec![None; n];
    for (k, c) in classes.iter().enumerate() {
        for &i in &c.members {
            per[i] = Some(k);
        }
    }
    let mut gains = Vec::with_capacity(n);
    for (i, k) in per.iter().enumerate() {
        let cert = k
            .and_then(|k| match &reports[k].outcome {
                SynthesisOutcome::Verified { certificate } => Some(certificate),
                _ => None,
            })
            .ok_or_else(|| format!("subsystem {i} has no verified certificate"))?;
        gains.push(SubsystemGains {
            kappa: cert.max_form.kappa,
            rho: cert.max_form.rho,
            alpha: cert.alpha,
        });
    }
    let graph = GainGraph::from_network(&case.network, &gains).map_err(|e| e.to_string())?;
    let sg = small_gain(&graph).map_err(|e| match e {
        NetworkError::CycleConditionFails {
            geometric_mean,
            critical_cycle,
        } => format!(
            "small-gain condition fails: cycle {:?} has geometric-mean gain {geometric_mean}",
            &critical_cycle[..critical_cycle.len().min(20)]
        ),
        other => other.to_string(),
    })?;
    let r = &sg.scaling.r;
    let cert_of = |i: usize| match per[i].map(|k| &reports[k].outcome) {
        Some(SynthesisOutcome::Verified { certificate }) => Some(certificate),
        _ => None,
    };
    let (mut eta, mut c, mut beta_min, mut beta_max) = (0.0f64, 0.0f64, f64::INFINITY, 0.0f64);
    for (i, &ri) in r.iter().enumerate() {
        let Some(cert) = cert_of(i) else { continue };
        eta = eta.max(cert.eta / ri);
        c = c.max(cert.max_form.c / ri);
        beta_min = beta_min.min(cert.beta / ri);
        beta_max = beta_max.max(cert.beta / ri);
    }
    let beta = if any { beta_min } else { beta_max };
    let kappa = sg.scaling.scaled_max;
    let bound = kushner_bound(eta, beta, c, kappa, Some(case.safety.horizon));
    Ok(PaperComposition {
        max_cycle_mean: sg.max_cycle_mean.as_ref().map(|m| m.value),
        critical_cycle: sg
            .max_cycle_mean
            .as_ref()
            .map(|m| m.critical_cycle.iter().take(20).copied().collect())
            .unwrap_or_default(),
        kappa,
        eta,
        beta,
        c,
        bound,
        caveat: "not proved: Theorem 4.2's proof uses E[max_i B_i] <= max_i E[B_i], false for \
                 independent noise (max is convex, not concave)"
            .to_string(),
    })
}
