//! Controller and certificate synthesis for one subsystem: the Lemma 6.1 SDP inside a search
//! over `κ̄` and the polynomial controller's coefficients, then the sum-to-max conversion,
//! the Theorem 3.3 bound, and independent verification.

use super::centring::{centring_of, user_poly, CentredAxis};
use super::certificate::{Certificate, SdpConstants, SolverEvidence, Verification};
use super::kappa_search::golden_section;
use super::kushner::{kushner_bound, KushnerBound};
use super::lemma61::{self, piece_set, ControllerForm, Lemma61Params};
use super::problem::{poly_range, CsbcProblem};
use super::sum_to_max::{best_conversion, nominal, MaxForm, SumForm};
use super::tighten::{tighten, Constants, Found, Tightened};
use super::verify;
use serde::{Deserialize, Serialize};
use smallgain_model::ControllerMethod;
use smallgain_poly::{Monomial, Poly};
use smallgain_sos::{Multipliers, Outcome, SolverOptions, SosProgram, Tolerances};
use std::convert::Infallible;
use std::time::Instant;

mod certify;
pub mod effort;
mod heuristic;
mod kappa;
mod ladder;
mod warm;
pub use effort::{Effort, FULL_EFFORT_MIN_MEMBERS, LADDER_MAX_VARIABLES};
pub use heuristic::heuristic_controller;
pub use ladder::{LADDER_GAIN, LADDER_MAX_DEGREE, LADDER_MAX_GRAM, LADDER_SLACK};
pub use warm::{WarmStart, WARM_SOLVES, WARM_STARTS};

use certify::certify_with_retries;

/// Settings of one synthesis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SynthesisSettings {
    /// Limits and tolerances of `method = cegis`.
    #[serde(default)]
    pub cegis: super::cegis::CegisSettings,
    /// How the controller is obtained.
    pub method: ControllerMethod,
    /// Degree of `B`.
    pub barrier_degree: u32,
    /// Degree of the controller.
    pub controller_degree: u32,
    /// Budget on the max-form gain `ρ/α`.
    pub gain_budget: f64,
    /// Margin on every SOS condition.
    pub margin: f64,
    /// sos4 multiplier degree (`None`: automatic).
    pub multiplier_degree: Option<u32>,
    /// Largest number of SDP solves the search may spend.
    pub max_solves: usize,
    /// Run the independent verification (always on in the CLI).
    pub verify: bool,
    /// SDP solver options.
    pub solver: SolverOptions,
    /// `method = search`: start from solved neighbours' controllers and `κ̄` (nearest first;
    /// the best of the first [`WARM_STARTS`], then a short local search, [`WARM_SOLVES`] SDPs
    /// in all) instead of the cold search. Empty: the cold search.
    #[serde(default)]
    pub warm_starts: Vec<WarmStart>,
    /// The per-subsystem bound the class needs (the coordinator sets it from the network's
    /// size): while the SOS form's bound is above it, the barrier degree climbs above
    /// `barrier_degree` ([`LADDER_MAX_DEGREE`] at most; the degree ladder). `None`: the
    /// configured degree only.
    #[serde(default)]
    pub ladder_target: Option<f64>,
    /// How much the job may spend beyond the configured certificate (the coordinator sets it
    /// from the class's size, [`Effort::for_class`]): whether the degree ladder climbs and
    /// whether the default portfolio runs the exponential barrier.
    #[serde(default)]
    pub effort: Effort,
}

impl Default for SynthesisSettings {
    fn default() -> Self {
        SynthesisSettings {
            method: ControllerMethod::Search,
            barrier_degree: 2,
            controller_degree: 1,
            gain_budget: 0.99,
            margin: 1e-6,
            multiplier_degree: None,
            max_solves: 40,
            verify: true,
            solver: SolverOptions::default(),
            cegis: super::cegis::CegisSettings::default(),
            warm_starts: Vec::new(),
            ladder_target: None,
            effort: Effort::Full,
        }
    }
}

/// What synthesis established.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum SynthesisOutcome {
    /// A certificate that passed independent verification.
    Verified {
        /// The certificate.
        certificate: Box<Certificate>,
    },
    /// The solver produced a certificate that did not survive verification: never used for a
    /// bound (the bound is 1).
    Unverified {
        /// The failed certificate.
        certificate: Box<Certificate>,
        /// Why it failed (condition and witness).
        reason: String,
    },
    /// No certificate (infeasible SOS program, controller outside U, …): trivial bound 1.
    NoCertificate {
        /// Why.
        reason: String,
    },
}

impl SynthesisOutcome {
    /// The verified certificate, if any.
    pub fn certificate(&self) -> Option<&Certificate> {
        match self {
            SynthesisOutcome::Verified { certificate } => Some(certificate),
            _ => None,
        }
    }

    /// The bound this outcome supports (1 unless verified).
    pub fn bound(&self) -> f64 {
        self.certificate().map_or(1.0, |c| c.bound.value)
    }
}

/// The report of one synthesis.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SynthesisReport {
    /// Subsystem index.
    pub subsystem: usize,
    /// The outcome.
    pub outcome: SynthesisOutcome,
    /// SDP solves spent.
    pub solves: usize,
    /// Wall-clock seconds of synthesis (search + final solve).
    pub synthesis_seconds: f64,
    /// Wall-clock seconds of verification.
    pub verification_seconds: f64,
}

/// One evaluated point of the search.
#[derive(Clone)]
struct Candidate {
    score: f64,

    kappa_bar: f64,
    controller: Vec<Poly>,
    eta: f64,
    alpha: f64,
    sum: SumForm,
    /// A max form within the gain budget if one exists (not the best one: the certificate's is
    /// chosen after tightening, [`certify`]).
    max: MaxForm,
    bound: KushnerBound,
    barrier: Poly,
    evidence: SolverEvidence,
    /// The `κ̄` its barrier prefers on the sampled `c̄(κ̄)` curve ([`kappa::sampled_score`];
    /// `None`: the curve could not be sampled).
    preferred_kappa: Option<f64>,
    /// That curve's samples of the decrease domain ([`kappa::Scored::curve`]; empty: none).
    curve: Vec<(f64, f64)>,
}

struct Search<'a> {
    p: &'a CsbcProblem,
    st: &'a SynthesisSettings,
    /// Margin on the SOS conditions (raised when a certificate misses verification by less
    /// than the solver's accuracy).
    margin: f64,
    solves: usize,
    last_failure: String,
    /// The barrier family of the programs (`None`: a free SOS barrier).
    seed: Option<lemma61::PowerSeed>,
}

/// Network-composition proxy for choosing the max form: Theorem 3.3 with `κ̂ = max(κ, ρ/α)`
/// (a network of copies with ϱ = identity); `+∞` when the gain budget is violated.
pub(crate) fn composition_score(
    p: &CsbcProblem,
    eta: f64,
    alpha: f64,
    m: &MaxForm,
    budget: f64,
) -> f64 {
    let gain = gain_of(m.rho, alpha);
    if gain > budget {
        return f64::INFINITY;
    }
    kushner_bound(eta, 1.0, m.c, m.kappa.max(gain), Some(p.horizon)).value
}

/// The max form used for composition: chosen within the gain budget if possible, else the
/// best ignoring the budget (the composition will then report the cycle condition failing),
/// else the nominal π = ½, δ̄ = 1.
pub(crate) fn max_form_for(
    p: &CsbcProblem,
    budget: f64,
    eta: f64,
    alpha: f64,
    sum: SumForm,
) -> Option<MaxForm> {
    best_conversion(sum, &|m| composition_score(p, eta, alpha, m, budget))
        .or_else(|| best_conversion(sum, &|m| composition_score(p, eta, alpha, m, f64::INFINITY)))
        .or_else(|| nominal(sum))
}

/// The max form a search candidate carries: the nominal direct conversion (`π = ½`, `δ̄ = 1`,
/// a point of [`best_conversion`]'s grid) when it is within the gain budget, else
/// [`max_form_for`]. Whether the result is within the budget is the same as for
/// [`max_form_for`] (which finds a point within the budget whenever its grid has one); the
/// best max form is chosen only for the certificate ([`certify`]), not for each of the
/// search's SDPs (that choice is some ten thousand Theorem 3.3 evaluations).
fn search_max_form(
    p: &CsbcProblem,
    budget: f64,
    eta: f64,
    alpha: f64,
    sum: SumForm,
) -> Option<MaxForm> {
    match nominal(sum) {
        Some(m) if gain_of(m.rho, alpha) <= budget => Some(m),
        _ => max_form_for(p, budget, eta, alpha, sum),
    }
}

/// `sup_W wᵀw/p`: the largest value the internal-input term of sos4 takes.
pub(crate) fn w_term_max(p: &CsbcProblem) -> f64 {
    let n = p.w_box.bounds.len().max(1) as f64;
    p.w_box
        .bounds
        .iter()
        .map(|(_, lo, hi)| lo.abs().max(hi.abs()).powi(2))
        .sum::<f64>()
        / n
}

/// The subsystem's own bound (Theorem 3.3 on the additive condition sos4 proves, with the
/// internal inputs ranging over `W`): `E[B⁺] ≤ κ̄B + (c̄ + ρ̄ sup_W ‖w‖²/p)`.
pub fn subsystem_bound(p: &CsbcProblem, eta: f64, s: &SumForm) -> KushnerBound {
    let c_eff = s.c_bar + s.rho_bar * w_term_max(p);
    kushner_bound(eta, 1.0, c_eff, s.kappa_bar, Some(p.horizon))
}

/// A certificate's max-form gain to a neighbour, `ρ/α` (`0` without coupling, `+∞` for
/// `α ≤ 0`): the `gain` field of [`crate::Certificate`].
pub fn gain_of(rho: f64, alpha: f64) -> f64 {
    if rho <= 0.0 {
        0.0
    } else if alpha <= 0.0 {
        f64::INFINITY
    } else {
        rho / alpha
    }
}

impl Search<'_> {
    fn params(&self, kappa_bar: f64) -> Lemma61Params {
        // ρ̄ ≤ γ(1−κ̄)α/4 leaves room for the conversion (π = ½, δ̄ = 1 gives ρ/α ≤ γκ).
        // Objective: η + T_d·(c̄ + ρ̄ sup_W‖w‖²/p), the first-order form of Theorem 3.3.
        Lemma61Params {
            kappa_bar,
            gamma_sum: self.st.gain_budget * (1.0 - kappa_bar) / 4.0,
            c_weight: self.p.horizon as f64,
            rho_weight: self.p.horizon as f64 * w_term_max(self.p),
            barrier_degree: self.st.barrier_degree,
            multiplier_degree: self.st.multiplier_degree,
            margin: self.margin,
            seed: self.seed.clone(),
        }
    }

    /// One SDP for a given controller form and κ̄.
    fn evaluate(&mut self, form: &ControllerForm, kappa_bar: f64) -> Option<Candidate> {
        if let ControllerForm::Fixed(k) = form {
            if let Some(why) = input_violation(self.p, k) {
                self.last_failure = why;
                return None;
            }
        }
        self.solves += 1;
        crate::progress::report(crate::progress::Event::Sdp {
            solves: self.solves,
        });
        let lp = lemma61::build(self.p, form, &self.params(kappa_bar));
        let sol = match lp.prog.solve(&self.st.solver) {
            Ok(s) => s,
            Err(e) => {
                self.last_failure = e.to_string();
                return None;
            }
        };
        match sol.outcome(&Tolerances::default()) {
            Outcome::Verified => {}
            other => {
                self.last_failure = format!("SOS program (κ̄ = {kappa_bar}): {other:?}");
                return None;
            }
        }
        let eta = sol.value(&lp.eta).max(0.0);
        let alpha = sol.value(&lp.alpha).max(0.0);
        let (rho_bar, c_bar) = (
            sol.value(&lp.rho_bar).max(0.0),
            sol.value(&lp.c_bar).max(0.0),
        );
        // `ρ̄ ≤ γ(1 − κ̄)α/4`: with `α = 0` the solver's `ρ̄` is round-off, and kept it would
        // make the gain `ρ/α` infinite (and the report's JSON unreadable). It moves into `c̄`
        // (`ρ̄‖w‖²/p ≤ ρ̄ sup_W ‖w‖²/p`, so sos4 still holds): sos4 then does not depend on the
        // neighbours (gain 0). `c̄` is proved again after the solve (`crate::tighten`).
        let sum = if alpha > 0.0 {
            SumForm {
                kappa_bar,
                rho_bar,
                c_bar,
            }
        } else {
            SumForm {
                kappa_bar,
                rho_bar: 0.0,
                c_bar: c_bar + rho_bar * w_term_max(self.p),
            }
        };
        let p = self.p;
        let Some(max) = search_max_form(p, self.st.gain_budget, eta, alpha, sum) else {
            self.last_failure = format!("no max form for κ̄ = {kappa_bar}");
            return None;
        };
        let bound = subsystem_bound(p, eta, &sum);

        // In the centred coordinates of the states (`crate::centring`): what is printed.
        let barrier = sol.poly(&lp.b);
        let controller = match form {
            ControllerForm::Fixed(k) => k.clone(),
            ControllerForm::Relaxation { .. } => p
                .inputs
                .iter()
                .zip(&lp.lambda)
                .map(|(&u, l)| {
                    let (c, h) = lp.scaling.get(u).unwrap_or((0.0, 1.0));
                    &Poly::constant(c) + &lp.scaling.to_user(&sol.poly(l)).scale(h)
                })
                .collect(),
        };
        let evidence = SolverEvidence {
            status: format!("{:?}", sol.status),
            min_gram_eigenvalue: sol
                .check
                .sos
                .iter()
                .map(|c| c.min_eigenvalue)
                .fold(f64::INFINITY, f64::min),
            max_projected_residual: sol
                .check
                .sos
                .iter()
                .map(|c| c.projected_residual)
                .fold(0.0, f64::max),
        };
        let mut cand = Candidate {
            score: bound.value,
            kappa_bar,
            controller,
            eta,
            alpha,
            sum,
            max,
            bound,
            barrier,
            evidence,
            preferred_kappa: None,
            curve: Vec::new(),
        };
        // The SDP's constants are not what decides (see `kappa`): the barrier's sampled ones.
        // One that does not separate on the samples is no candidate.
        match kappa::sampled_score(p, &cand) {
            Some(s) if s.score.is_finite() => {
                cand.score = s.score;
                cand.preferred_kappa = Some(s.kappa_bar);
                cand.curve = s.curve;
            }
            Some(_) => {
                self.last_failure = format!(
                    "SOS program (κ̄ = {kappa_bar}): its barrier does not separate the initial \
                     and unsafe sets on samples"
                );
                return None;
            }
            None => {}
        }
        Some(cand)
    }

    /// The best candidate of the settings' controller method (`start`: the case's controller).
    fn by_method(&mut self, start: Option<Vec<Poly>>) -> Option<Candidate> {
        let st = self.st;
        match st.method {
            ControllerMethod::Relaxation => self.best_kappa(
                &ControllerForm::Relaxation {
                    degree: st.controller_degree,
                },
                None,
            ),
            ControllerMethod::Fixed => match start {
                Some(k) => self.best_kappa(&ControllerForm::Fixed(k), None),
                None => {
                    self.last_failure = "method `fixed` needs a controller".into();
                    None
                }
            },
            ControllerMethod::Cegis => {
                self.last_failure =
                    "method `cegis` is synthesised by barrier::cegis, not the SOS search".into();
                None
            }
            ControllerMethod::Search => {
                if let Some(c) = warm::warm_search(self, &st.warm_starts) {
                    return Some(c);
                }
                let mut starts = vec![heuristic_controller(self.p, st.controller_degree)];
                starts.extend(start);
                controller_search(self, starts)
            }
        }
    }

    /// Best κ̄ for a controller: `first` (already evaluated) or an SDP at [`KAPPA_START`];
    /// only when that SDP fails does the golden section of [`KAPPA_EVALS`] solves run. The
    /// barrier's own best κ̄ is chosen after the solve on its sampled `c̄(κ̄)` curve
    /// ([`kappa::sampled_score`]) and proved by tightening, so the SDP is not solved again at
    /// that κ̄: doing so (up to two more SDPs, while κ̄ moved by more than [`kappa::MOVE`])
    /// cost one SDP more per fixed room, and without it the per-room bounds of the
    /// heterogeneous rooms are 0.87–1.005× (median 1.000) those with it, fixed and search;
    /// no network bound of the examples moved (BENCHMARKS.md, session 8).
    fn best_kappa(&mut self, form: &ControllerForm, first: Option<Candidate>) -> Option<Candidate> {
        first
            .or_else(|| self.evaluate(form, KAPPA_START))
            .or_else(|| self.golden_kappa(form))
    }

    /// At most `refines` SDPs at the κ̄ the best barrier so far prefers (the warm-started
    /// search's one refinement).
    fn refine_kappa(
        &mut self,
        form: &ControllerForm,
        mut best: Candidate,
        refines: usize,
    ) -> Candidate {
        for _ in 0..refines {
            let Some(k) = best.preferred_kappa else {
                break;
            };
            if (kappa::level(k) - kappa::level(best.kappa_bar)).abs() < kappa::MOVE {
                break;
            }
            // A better bound is not taken at the price of leaving the gain budget.
            let within = |c: &Candidate| gain_of(c.max.rho, c.alpha) <= self.st.gain_budget;
            match self.evaluate(form, k) {
                Some(c) if c.score < best.score && (within(&c) || !within(&best)) => best = c,
                _ => break,
            }
        }
        best
    }

    /// Best κ̄ for a controller by [`golden_section`] ([`KAPPA_EVALS`] solves); the first
    /// strictly best point wins.
    fn golden_kappa(&mut self, form: &ControllerForm) -> Option<Candidate> {
        let mut best: Option<Candidate> = None;
        let score = |c: &Option<Candidate>| c.as_ref().map_or(f64::INFINITY, |c| c.score);
        let Ok(points) = golden_section::<_, Infallible>(
            KAPPA_EVALS,
            |kappa_bar| Ok(self.evaluate(form, kappa_bar)),
            score,
        );
        for point in points {
            if point.score < score(&best) {
                best = point.value;
            }
        }
        best
    }
}

/// Where a fixed controller leaves `U` on the decrease domain (interval enclosure), if it does.
fn input_violation(p: &CsbcProblem, k: &[Poly]) -> Option<String> {
    (0..k.len().min(p.inputs.len())).find_map(|j| input_violation_one(p, j, &k[j], 1e-12))
}

/// Where input `j`'s controller `k` leaves `[lo − tol, hi + tol]` on the decrease domain.
fn input_violation_one(p: &CsbcProblem, j: usize, k: &Poly, tol: f64) -> Option<String> {
    let (u, (_, lo, hi)) = (p.inputs[j], &p.u_box.bounds[j]);
    p.decrease_domain.iter().find_map(|piece| {
        let (a, b) = poly_range(k, piece);
        (a < *lo - tol || b > *hi + tol).then(|| {
            format!(
                "controller {u} = {k} ranges over [{a:.6}, {b:.6}] on the safe set, outside U = [{lo}, {hi}]"
            )
        })
    })
}

/// κ̄ at which controllers are compared during the search.
const KAPPA_START: f64 = 0.999;
/// SDP solves of the golden section on κ̄ (when the first SDP of [`Search::best_kappa`] fails).
const KAPPA_EVALS: usize = 7;

/// Synthesises (and verifies) a CSBC and controller for one subsystem.
pub fn synthesize(
    p: &CsbcProblem,
    st: &SynthesisSettings,
    start: Option<Vec<Poly>>,
) -> SynthesisReport {
    let t0 = Instant::now();
    if !p.is_polynomial() {
        return SynthesisReport {
            subsystem: p.index,
            outcome: SynthesisOutcome::NoCertificate {
                reason: "the dynamics are not polynomial: the SOS methods need polynomial \
                         dynamics (use method = \"cegis\")"
                    .into(),
            },
            solves: 0,
            synthesis_seconds: 0.0,
            verification_seconds: 0.0,
        };
    }
    let mut search = Search {
        p,
        st,
        margin: st.margin,
        solves: 0,
        last_failure: String::new(),
        seed: None,
    };
    let mut rungs = candidates(&mut search, start);
    let Some(best) = rungs.pop() else {
        let reason = if search.last_failure.is_empty() {
            "no feasible certificate found".to_string()
        } else {
            search.last_failure
        };
        return SynthesisReport {
            subsystem: p.index,
            outcome: SynthesisOutcome::NoCertificate { reason },
            solves: search.solves,
            synthesis_seconds: t0.elapsed().as_secs_f64(),
            verification_seconds: 0.0,
        };
    };
    // The highest rung is certified; if it fails verification, the next lower one.
    let mut report = certify_with_retries(&mut search, best, t0);
    while report.outcome.certificate().is_none() {
        let Some(lower) = rungs.pop() else { break };
        let failed = std::mem::replace(&mut report, certify_with_retries(&mut search, lower, t0));
        if report.outcome.certificate().is_none() {
            report = failed;
        }
    }
    report
}

/// Barrier degree at which the controller search runs when a higher degree is asked for.
const SEARCH_DEGREE: u32 = 4;

/// The candidates of `method = search` or `fixed`, lowest barrier degree first: the search at
/// `min(configured degree, SEARCH_DEGREE)` (cheap: sos4's degree is twice `B`'s for dynamics
/// bilinear in `u` and `x`), then the degree ladder ([`ladder::climb`]) with the winning
/// controller. Other methods: their one candidate.
fn candidates(search: &mut Search, start: Option<Vec<Poly>>) -> Vec<Candidate> {
    let st = search.st;
    let laddered = matches!(
        st.method,
        ControllerMethod::Search | ControllerMethod::Fixed
    );
    if !laddered {
        return search.by_method(start).into_iter().collect();
    }
    let low_settings = SynthesisSettings {
        barrier_degree: st.barrier_degree.min(SEARCH_DEGREE),
        ..st.clone()
    };
    let mut low = Search {
        p: search.p,
        st: &low_settings,
        margin: search.margin,
        solves: 0,
        last_failure: String::new(),
        seed: None,
    };
    let found = low.by_method(start);
    search.solves += low.solves;
    let Some(found) = found else {
        search.last_failure = low.last_failure;
        return Vec::new();
    };
    ladder::climb(search, found, st.barrier_degree, st.ladder_target)
}

/// Halvings of the cold pattern search's steps after which it stops (a sweep without
/// improvement at an eighth of the first step's size, below the quarter step the
/// warm-started searches probe with around the result: a finer cold search spent the
/// settings' whole budget of SDPs, some forty, for a bound a few per cent lower).
const COLD_HALVINGS: u32 = 3;

/// Hooke–Jeeves pattern search over the controller's coefficients (user units) from the best
/// of the starting controllers, κ̄ held at [`KAPPA_START`], until [`COLD_HALVINGS`] sweeps
/// without improvement (or the settings' SDP budget), then κ̄ optimised for the winner.
fn controller_search(s: &mut Search, starts: Vec<Vec<Poly>>) -> Option<Candidate> {
    let p = s.p;
    let basis = Monomial::all_up_to(&p.states, 0, s.st.controller_degree);
    // θ[j][m]: coefficient of basis[m] in u_j.
    let coeffs = |k: &Vec<Poly>| -> Vec<Vec<f64>> {
        k.iter()
            .map(|k| basis.iter().map(|m| k.coeff(m)).collect())
            .collect()
    };
    let to_polys = |th: &Vec<Vec<f64>>| -> Vec<Poly> { warm::to_polys(&basis, th) };
    // Every start gets its own κ̄; the best one is where the pattern search begins.
    let mut best: Option<(Candidate, Vec<Vec<f64>>)> = None;
    for k in &starts {
        let th = coeffs(k);
        if let Some(c) = s.best_kappa(&ControllerForm::Fixed(to_polys(&th)), None) {
            if best.as_ref().is_none_or(|b| c.score < b.0.score) {
                best = Some((c, th));
            }
        }
    }
    let (mut best, mut theta) = best?;
    let start_best = best.clone();
    let kappa = best.kappa_bar;
    // Steps: a tenth of U's width per unit of the monomial's size on X.
    let mut steps: Vec<Vec<f64>> = p
        .u_box
        .bounds
        .iter()
        .map(|(_, lo, hi)| {
            basis
                .iter()
                .map(|m| {
                    let mp = Poly::term(m.clone(), 1.0);
                    let (a, b) = poly_range(&mp, &p.x_box);
                    0.1 * (hi - lo) / a.abs().max(b.abs()).max(1e-9)
                })
                .collect()
        })
        .collect();
    let budget = s.st.max_solves;
    let mut halvings = 0;
    while s.solves < budget && halvings < COLD_HALVINGS {
        let probe = warm::Probe {
            basis: &basis,
            steps: &steps,
            kappa,
            budget,
        };
        let improved = probe.sweep(s, &mut theta, &mut best);
        if !improved {
            halvings += 1;
            let mut tiny = true;
            for row in steps.iter_mut() {
                for st in row.iter_mut() {
                    *st *= 0.5;
                    tiny &= *st < 1e-6;
                }
            }
            if tiny {
                break;
            }
        }
    }
    // Optimise κ̄ for the final controller; never return worse than the best start.
    if let Some(c) = s.best_kappa(&ControllerForm::Fixed(to_polys(&theta)), Some(best.clone())) {
        if c.score < best.score {
            best = c;
        }
    }
    if start_best.score < best.score {
        best = start_best;
    }
    Some(best)
}
