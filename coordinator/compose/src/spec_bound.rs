//! From a `[spec]` to certified numbers: the decomposition of `A^c` into partition sets, one
//! CSBC task per partition set (Lemma 5.4 with `X_0 = L⁻¹(σ(q, q'))` and `X_u` the union of its
//! targets), each element's network-level bound at its own horizon `T_h`, and Theorem 5.6 /
//! Corollary 5.8 per initial label (by dynamic programming, cross-checked by enumeration when
//! the runs are few enough).
//!
//! Labels are first-match in file order plus `else`; every condition is imposed on the
//! *declared* region (which contains `L⁻¹(p)`), and `else` stands for the whole state set, so
//! the bounds stay sound.

use super::{network_bound, Class};
use serde::{Deserialize, Serialize};
use smallgain_barrier::forms::certificate_bound;
use smallgain_barrier::{CsbcProblem, SynthesisOutcome, SynthesisReport};
use smallgain_model::{Case, Quantifier, Region, Safety, SetSpec, SpecTask};
use smallgain_spec::{
    accepting_runs, complement, elements_of_run, partition_sets, reachable_elements,
    runs_from_label, satisfaction_lower_bound, sum_product, sum_product_enumerated,
    trivial_if_none, Dfa, Element, ElementKappa, PartitionSet, Run, SwitchingAutomaton, ELSE,
};
use std::collections::BTreeMap;

/// Runs are enumerated (for the report and the cross-check) up to this many.
pub const ENUMERATION_LIMIT: usize = 20_000;

/// The decomposition of a specification.
#[derive(Clone, Debug)]
pub struct SpecPlan {
    /// `A^c`.
    pub complement: Dfa,
    /// `M`.
    pub m: usize,
    /// The initial letters whose bounds are reported.
    pub labels: Vec<usize>,
    /// `∪_p R^p_M` over those letters, if at most [`ENUMERATION_LIMIT`] runs.
    pub runs: Option<Vec<Run>>,
    /// The elements of those runs.
    pub elements: Vec<Element>,
    /// Their partition sets.
    pub partitions: Vec<PartitionSet>,
    /// `A^c_s`.
    pub switching: SwitchingAutomaton,
}

/// Decomposes `spec` (Section 5 and 6.1).
pub fn plan(spec: &SpecTask) -> SpecPlan {
    let c = complement(&spec.dfa);
    let m = spec.horizon as usize;
    let labels: Vec<usize> = spec.initial.iter().filter_map(|p| c.letter(p)).collect();
    let elements = reachable_elements(&c, m, &labels);
    let partitions = partition_sets(&c, &elements);
    let runs = accepting_runs(&c, m, ENUMERATION_LIMIT).ok().map(|all| {
        let mut rs: Vec<Run> = labels
            .iter()
            .flat_map(|&p| runs_from_label(&c, &all, p))
            .collect();
        rs.sort();
        rs.dedup();
        rs
    });
    let switching = SwitchingAutomaton::new(&c);
    SpecPlan {
        complement: c,
        m,
        labels,
        runs,
        elements,
        partitions,
        switching,
    }
}

fn letters_to_names(c: &Dfa, ls: &[usize]) -> Vec<String> {
    ls.iter().map(|&l| c.alphabet[l].clone()).collect()
}

/// Why a partition set's task cannot be posed (Remark 5.7: its elements then get bound 1).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// Several initial labels whose regions do not combine into one.
    #[error(
        "initial labels {0:?} mix quantifiers or carry inequalities: their union is not one region"
    )]
    MixedInitial(Vec<String>),
    /// An `any` initial region in a network of more than one subsystem.
    #[error(
        "initial region `{0}` has quantifier `any`: per-subsystem bounds need product (`all`) \
         initial sets"
    )]
    AnyInitial(String),
}

/// Theorem 5.6's two evaluations disagree (an internal error: they compute the same sum, or
/// the dynamic programme an upper bound of it).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("Theorem 5.6 for `{label}`: dynamic programme {dp} and enumeration {enumerated} disagree")]
pub struct BoundMismatch {
    /// The initial label.
    pub label: String,
    /// The dynamic programme's value.
    pub dp: f64,
    /// The enumeration's value.
    pub enumerated: f64,
}

/// The one-task case of partition set `k`: `[safety]` replaced by (initial = `σ(q, q')`,
/// unsafe = the targets, horizon = the set's largest `T_h`). Several initial labels become one
/// synthetic region (their boxes' union); `else` becomes the whole state set. `Err` when the
/// task cannot be posed (initial labels with different quantifiers or inequalities, or an
/// `any` initial region in a network): the set then has no certificate (bound 1).
pub fn task_case(case: &Case, plan: &SpecPlan, k: usize) -> Result<Case, TaskError> {
    let g = &plan.partitions[k];
    let c = &plan.complement;
    let mut out = case.clone();
    out.spec = None;
    let whole = |quantifier| Region {
        name: ELSE.to_string(),
        quantifier,
        set: SetSpec {
            boxes: case.subsystem.state_set.boxes.clone(),
            ineqs: case.subsystem.state_set.ineqs.clone(),
            ineq_text: case.subsystem.state_set.ineq_text.clone(),
        },
    };
    let find = |name: &str, as_target: bool| -> Region {
        if name == ELSE {
            whole(if as_target {
                Quantifier::Any
            } else {
                Quantifier::All
            })
        } else {
            case.regions
                .iter()
                .find(|r| r.name == name)
                .cloned()
                .unwrap_or_else(|| whole(Quantifier::All))
        }
    };
    let init_names = letters_to_names(c, &g.initial_letters);
    let inits: Vec<Region> = init_names.iter().map(|n| find(n, false)).collect();
    let initial = match inits.as_slice() {
        [one] => one.clone(),
        many => {
            let q = many[0].quantifier;
            if many
                .iter()
                .any(|r| r.quantifier != q || !r.set.ineq_text.is_empty())
            {
                return Err(TaskError::MixedInitial(init_names));
            }
            Region {
                name: format!("({})", init_names.join("|")),
                quantifier: q,
                set: SetSpec {
                    boxes: many.iter().flat_map(|r| r.set.boxes.clone()).collect(),
                    ..SetSpec::default()
                },
            }
        }
    };
    if initial.quantifier == Quantifier::Any && case.network.count > 1 {
        return Err(TaskError::AnyInitial(initial.name));
    }
    let targets: Vec<Region> = letters_to_names(c, &g.target_letters)
        .iter()
        .map(|n| find(n, true))
        .collect();
    let mut regions: Vec<Region> = Vec::new();
    let rename = |r: &Region, tag: &str| Region {
        name: format!("{tag}:{}", r.name),
        ..r.clone()
    };
    regions.push(rename(&initial, "from"));
    for t in &targets {
        regions.push(rename(t, "to"));
    }
    out.safety = Safety {
        initial: regions[0].name.clone(),
        unsafe_regions: regions[1..].iter().map(|r| r.name.clone()).collect(),
        horizon: g.max_horizon.max(1),
    };
    out.regions = regions;
    Ok(out)
}

/// The network-level bound of one element at its horizon.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ElementBound {
    /// The element.
    pub element: Element,
    /// Its partition set.
    pub partition: usize,
    /// `ϰ_{ϑ T_h}` (1 without a certificate, Remark 5.7).
    pub bound: f64,
    /// How it was combined over the subsystems (or why it is 1).
    pub method: String,
}

/// `ϰ_{ϑ T_h}` for every element: the partition set's class certificates re-evaluated by
/// Theorem 3.3 at horizon `T_h`, combined over the network like a safety task
/// ([`network_bound`]). `reports[k]` are partition set `k`'s class reports (`None`: the task
/// A partition set's task case and every class's problem for it (an error as text).
type TaskProblems = (Case, Vec<Result<CsbcProblem, String>>);

/// could not be posed).
pub fn element_bounds(
    case: &Case,
    plan: &SpecPlan,
    classes: &[Class],
    reports: &[Option<Vec<SynthesisReport>>],
) -> Vec<ElementBound> {
    let mut part_of = BTreeMap::new();
    for (k, g) in plan.partitions.iter().enumerate() {
        for &e in &g.elements {
            part_of.insert(e, k);
        }
    }
    // Per partition set, its task case and every class's problem, built once (an element
    // differs from its set's task only in the horizon): `O(elements + sets · classes)`
    // problem constructions, not one per element.
    let tasks: Vec<Option<TaskProblems>> = (0..plan.partitions.len())
        .map(|k| {
            reports.get(k)?.as_ref()?;
            let tc = task_case(case, plan, k).ok()?;
            let problems = classes
                .iter()
                .map(|cl| CsbcProblem::from_case(&tc, cl.representative).map_err(|e| e.to_string()))
                .collect();
            Some((tc, problems))
        })
        .collect();
    plan.elements
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let k = part_of.get(&i).copied().unwrap_or(usize::MAX);
            let trivial = |method: String| ElementBound {
                element: *e,
                partition: k,
                bound: trivial_if_none(None),
                method,
            };
            let Some(Some(reps)) = reports.get(k) else {
                return trivial("no certificate: the task could not be posed (Remark 5.7)".into());
            };
            let Some(Some((tc, problems))) = tasks.get(k) else {
                return trivial("no certificate (Remark 5.7)".into());
            };
            let mut tc = tc.clone();
            tc.safety.horizon = e.horizon.max(1);
            let at_horizon: Vec<SynthesisReport> = problems
                .iter()
                .zip(reps)
                .map(|(p, r)| {
                    let mut r = r.clone();
                    if let SynthesisOutcome::Verified { certificate } = &mut r.outcome {
                        match p {
                            Ok(p) => {
                                let mut p = p.clone();
                                p.horizon = tc.safety.horizon;
                                certificate.bound = certificate_bound(&p, certificate);
                            }
                            Err(e) => {
                                r.outcome = SynthesisOutcome::NoCertificate { reason: e.clone() }
                            }
                        }
                    }
                    r
                })
                .collect();
            let nb = network_bound(&tc, classes, &at_horizon);
            ElementBound {
                element: *e,
                partition: k,
                bound: nb.upper_bound,
                method: nb.method,
            }
        })
        .collect()
}

/// Theorem 5.6 and Corollary 5.8 for one initial label.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LabelBound {
    /// The initial label `p`.
    pub label: String,
    /// `|R^p_M|` (`None`: too many to enumerate).
    pub runs: Option<usize>,
    /// The sum-product by dynamic programming (exact, or an upper bound for very long runs).
    pub upper_bound_dp: f64,
    /// The sum-product by enumeration (`None`: too many runs).
    pub upper_bound_enumerated: Option<f64>,
    /// Corollary 5.8: `1 − min(1, upper)`, with `upper` the enumerated sum when there is one
    /// (exact), else the dynamic programme's.
    pub lower_bound: f64,
}

/// The elements' `ϰ` as a table: an element not in it lies on no run (1, Remark 5.7, is the
/// sound default anyway); the maximum over a range of horizons is taken over the entries, which
/// are every element occurring on a run.
struct KappaTable(BTreeMap<Element, f64>);

impl ElementKappa for KappaTable {
    fn at(&self, e: &Element) -> f64 {
        trivial_if_none(self.0.get(e).copied())
    }

    fn max_over(&self, q: usize, q1: usize, q2: usize, lo: u32, hi: u32) -> f64 {
        let key = |horizon| Element { q, q1, q2, horizon };
        self.0
            .range(key(lo)..=key(hi))
            .map(|(_, &b)| b)
            .fold(0.0, f64::max)
    }
}

/// Theorem 5.6 / Corollary 5.8 per initial label. `Err` if DP and enumeration disagree (a bug).
pub fn label_bounds(
    plan: &SpecPlan,
    bounds: &[ElementBound],
) -> Result<Vec<LabelBound>, BoundMismatch> {
    let c = &plan.complement;
    let kappa = KappaTable(bounds.iter().map(|b| (b.element, b.bound)).collect());
    let all = plan
        .runs
        .as_ref()
        .map(|_| accepting_runs(c, plan.m, ENUMERATION_LIMIT).ok())
        .unwrap_or(None);
    plan.labels
        .iter()
        .map(|&p| {
            let sp = sum_product(c, plan.m, p, &kappa);
            let dp = sp.value;
            let (runs, en) = match &all {
                Some(all) => {
                    let rp = runs_from_label(c, all, p);
                    let en = sum_product_enumerated(c, &rp, plan.m, &kappa);
                    let tol = 1e-9 * en.abs().max(1.0);
                    if (sp.exact && (en - dp).abs() > tol) || (!sp.exact && dp < en - tol) {
                        return Err(BoundMismatch {
                            label: c.alphabet[p].clone(),
                            dp,
                            enumerated: en,
                        });
                    }
                    (Some(rp.len()), Some(en))
                }
                None => (None, None),
            };
            Ok(LabelBound {
                label: c.alphabet[p].clone(),
                runs,
                // Stored so that their printed decimals are upper bounds too.
                upper_bound_dp: smallgain_spec::upward::decimal_above(dp),
                upper_bound_enumerated: en.map(smallgain_spec::upward::decimal_above),
                lower_bound: satisfaction_lower_bound(en.map_or(dp, |en| en.min(dp))),
            })
        })
        .collect()
}

/// The elements of one run (for the report).
pub fn run_elements(plan: &SpecPlan, run: &Run) -> Vec<Element> {
    elements_of_run(&plan.complement, run, plan.m)
}
