//! The network's probability bound from its classes' certificates.

use super::Class;
use serde::{Deserialize, Serialize};
use smallgain_barrier::{
    kushner_bound, CertifiedEvent, KushnerBound, SynthesisOutcome, SynthesisReport,
};
use smallgain_model::{Case, Quantifier};
use smallgain_network::{small_gain, GainGraph, NetworkError, SubsystemGains};
use smallgain_spec::upward::{decimal_above, decimal_below, mul_up, sub_down, sum_up};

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
    /// Condition (4.3): `β > η`.
    pub condition_4_3: bool,
    /// Theorem 3.3 with these constants.
    pub bound: KushnerBound,
    /// Corollary 3.4 (infinite horizon), when the composed `c = 0`.
    pub infinite_horizon: Option<KushnerBound>,
    /// Smallest and largest scaling `r_i` of `ϱ_i(s) = r_i s` (normalised: largest 1).
    pub varrho_range: (f64, f64),
    /// Every `r_i` (omitted above [`VARRHO_LISTED`] subsystems; `smallgain verify`
    /// recomputes it).
    pub varrho: Option<Vec<f64>>,
    /// Why this is not a proof.
    pub caveat: String,
}

/// Networks up to this size list every scaling `r_i` in the report.
pub const VARRHO_LISTED: usize = 100_000;

/// Why the paper's composition could not be formed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompositionFailure {
    /// Human-readable reason.
    pub reason: String,
    /// When the cycle condition fails: the maximum cycle geometric mean (≥ 1).
    pub max_cycle_mean: Option<f64>,
    /// When the cycle condition fails: a critical cycle (first ≤ 20 nodes).
    pub critical_cycle: Vec<usize>,
    /// The composition's bound: the trivial 1.
    pub bound: f64,
    /// The whole critical cycle (not serialised; the coordinator tightens its classes' gains).
    #[serde(skip)]
    pub full_cycle: Vec<usize>,
}

impl CompositionFailure {
    fn other(reason: String) -> CompositionFailure {
        CompositionFailure {
            reason,
            max_cycle_mean: None,
            critical_cycle: Vec::new(),
            bound: 1.0,
            full_cycle: Vec::new(),
        }
    }
}

/// The bound for the network.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NetworkBound {
    /// Proved upper bound on the probability of violating the safety task.
    pub upper_bound: f64,
    /// Proved lower bound on the probability of satisfying it (`1 − upper_bound`, rounded
    /// down).
    pub lower_bound: f64,
    /// How the proved bound was combined.
    pub method: String,
    /// The paper's composition, or why it could not be formed (in JSON `{"ok": …}` or
    /// `{"err": …}`).
    #[serde(with = "ok_err")]
    pub paper_theorem_4_2: Result<PaperComposition, CompositionFailure>,
    /// The event the bound covers at leaving `X`: "reach the unsafe set or leave X" when every
    /// class certifies it (and one unsafe subsystem is a violation), else "reach the unsafe set
    /// before leaving X" (docs/soundness.md, §2).
    #[serde(default)]
    pub certified_event: CertifiedEvent,
}

/// `Result` as `{"ok": …}` / `{"err": …}` (serde's default spells the Rust names `Ok`/`Err`).
mod ok_err {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize)]
    #[serde(rename_all = "lowercase")]
    enum Ref<'a, T, E> {
        Ok(&'a T),
        Err(&'a E),
    }

    #[derive(Deserialize)]
    #[serde(rename_all = "lowercase")]
    enum Owned<T, E> {
        Ok(T),
        Err(E),
    }

    pub fn serialize<S: Serializer, T: Serialize, E: Serialize>(
        r: &Result<T, E>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        match r {
            Ok(t) => Ref::<T, E>::Ok(t),
            Err(e) => Ref::Err(e),
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>, E: Deserialize<'de>>(
        d: D,
    ) -> Result<Result<T, E>, D::Error> {
        Ok(match Owned::<T, E>::deserialize(d)? {
            Owned::Ok(t) => Ok(t),
            Owned::Err(e) => Err(e),
        })
    }
}

/// Whether the network is unsafe when *some* subsystem is (an `any` unsafe region), not only
/// when every one is at once.
pub fn unsafe_when_any(case: &Case) -> bool {
    case.safety
        .unsafe_regions
        .iter()
        .filter_map(|r| case.regions.iter().find(|x| &x.name == r))
        .any(|r| r.quantifier == Quantifier::Any)
}

/// Combines the classes' synthesis reports into the network bound.
pub fn network_bound(case: &Case, classes: &[Class], reports: &[SynthesisReport]) -> NetworkBound {
    let n = case.network.count;
    let quantifier = unsafe_when_any(case);
    let (upper, method) = if quantifier {
        // Rounded upward term by term, so the printed bound is at or above the exact sum.
        let s = sum_up(
            classes
                .iter()
                .zip(reports)
                .map(|(c, r)| mul_up(c.members.len() as f64, r.outcome.bound())),
        );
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
    let events = reports.iter().map(|r| match &r.outcome {
        SynthesisOutcome::Verified { certificate } => certificate.certified_event,
        _ => CertifiedEvent::None,
    });
    // Stored so that the decimals the report prints are themselves on the proved side.
    let upper = decimal_above(upper);
    NetworkBound {
        upper_bound: upper,
        lower_bound: decimal_below(sub_down(1.0, upper)),
        method,
        paper_theorem_4_2: paper_composition(case, classes, reports, quantifier),
        certified_event: CertifiedEvent::network(events, quantifier),
    }
}

/// The network's gain graph (Assumption 1) from the classes' verified certificates, and each
/// subsystem's class index.
///
/// # Errors
/// A subsystem without a verified certificate, or a malformed network.
pub fn gain_graph(
    case: &Case,
    classes: &[Class],
    reports: &[SynthesisReport],
) -> Result<(GainGraph, Vec<Option<usize>>), CompositionFailure> {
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
            .ok_or_else(|| {
                CompositionFailure::other(format!("subsystem {i} has no verified certificate"))
            })?;
        gains.push(SubsystemGains {
            kappa: cert.max_form.kappa,
            rho: cert.max_form.rho,
            alpha: cert.alpha,
        });
    }
    let graph = GainGraph::from_network(&case.network, &gains)
        .map_err(|e| CompositionFailure::other(e.to_string()))?;
    Ok((graph, per))
}

fn paper_composition(
    case: &Case,
    classes: &[Class],
    reports: &[SynthesisReport],
    any: bool,
) -> Result<PaperComposition, CompositionFailure> {
    if reports.iter().any(|r| {
        r.outcome
            .certificate()
            .is_some_and(|c| !c.method.has_barrier())
    }) {
        return Err(CompositionFailure::other(
            "a class is certified by the tube or grid form, which has no barrier for Theorem \
             4.2 to compose"
                .into(),
        ));
    }
    let (graph, per) = gain_graph(case, classes, reports)?;
    let sg = small_gain(&graph).map_err(|e| match e {
        NetworkError::CycleConditionFails {
            geometric_mean,
            critical_cycle,
        } => CompositionFailure {
            reason: format!(
                "small-gain cycle condition (Assumption 1) fails: cycle {:?}{} has geometric-mean gain {geometric_mean} >= 1",
                &critical_cycle[..critical_cycle.len().min(20)],
                if critical_cycle.len() > 20 { " (first 20 nodes)" } else { "" }
            ),
            max_cycle_mean: Some(geometric_mean),
            critical_cycle: critical_cycle.iter().take(20).copied().collect(),
            bound: 1.0,
            full_cycle: critical_cycle,
        },
        other => CompositionFailure::other(other.to_string()),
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
    // Theorem 3.3 (eq. 3.7) for the composed constants, and Corollary 3.4 when c = 0.
    let bound = kushner_bound(eta, beta, c, kappa, Some(case.safety.horizon));
    let infinite_horizon = (c == 0.0).then(|| kushner_bound(eta, beta, c, kappa, None));
    let varrho_range = r.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
        (lo.min(x), hi.max(x))
    });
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
        condition_4_3: beta > eta,
        bound,
        infinite_horizon,
        varrho_range,
        varrho: (r.len() <= VARRHO_LISTED).then(|| r.clone()),
        caveat: "not proved: Theorem 4.2's proof uses E[max_i B_i] <= max_i E[B_i], false for \
                 independent noise (max is convex, not concave)"
            .to_string(),
    })
}
