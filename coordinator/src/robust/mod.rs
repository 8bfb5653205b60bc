//! Robust classes for `run`: heterogeneous subsystems clustered into parameter boxes, one
//! certificate per box, valid for every parameter value in it
//! ([`smallgain_barrier::robust`]; docs/soundness.md, §8).
//!
//! The clustering is a k-d split of each in-degree group's parameter hull. Every round solves
//! a few sampled members' own exact jobs through the pipeline (the estimate of the members'
//! individual bounds: a box of `n` members is estimated at `n` times its sample's mean bound),
//! then the boxes not yet solved, in this process on `threads` threads: a tube with the box
//! parameters as interval axes, starting from each sampled member's tube or controller
//! ([`smallgain_barrier::robust::solve_box`]). The run stops when the
//! boxes' total `Σ n·b_box` is within `factor` of the estimated exact total `Σ n·mean(sample)`
//! (so the proved network bound is within about that factor of the exact classes'), or when
//! the box budget is spent; otherwise the boxes whose own total exceeds `factor` times their
//! estimate by the most (within a factor 100 of the largest excess) are split at the median
//! member along their relatively widest parameter. Only the
//! boxes' certificates enter the bound; the samples are estimates and nothing else.
//!
//! The clustering gives up, and `run` solves exact classes instead (with a note saying why),
//! when boxes cannot win back what they cost: the estimated exact total is ≥ 1 (checked before
//! the round's boxes are solved: the exact classes' bound is trivial too), or what cannot be
//! split — single members, and lines of boxes that did not pay for [`MAX_STRIKES`] splits (a
//! box pays when its certificate is non-trivial and at most half its parent's bound) — already
//! keeps the total above the target, or no box can be split, or the box budget is spent.

pub mod verify;

use crate::case_input::BadInput;
use crate::executor::{JobFailure, JobResult};
use crate::pipeline::{Collected, Pipeline, Solved};
pub use crate::report::schema::robust::{ClassMode, RobustSettings, RobustSummary};
use crate::runtime::stats::WorkerStats;
use smallgain_barrier::robust::{
    box_job, robust_parameters, solve_box, NotRobust, ParameterBox, TubeHint,
};
use smallgain_barrier::{CertificateMethod, SubsystemJob, SynthesisReport, SynthesisSettings};
use smallgain_compose::Class;
use smallgain_model::{fnv1a, Case};
use std::collections::{BTreeMap, HashMap};

/// What [`group`] hands back to `run`: the classes, their jobs and results.
pub struct Grouped {
    /// The classes (boxes), in order of their first member.
    pub classes: Vec<Class>,
    /// Each class's job (its box's job).
    pub jobs: Vec<SubsystemJob>,
    /// Each class's parameter box.
    pub boxes: Vec<ParameterBox>,
    /// The class results.
    pub collected: Collected,
    /// The pool's statistics after the last round.
    pub workers: Option<Vec<WorkerStats>>,
    /// The report's `robust` section.
    pub summary: RobustSummary,
}

/// The key of a box class: FNV-1a 64 (hex) of its in-degree and box bits.
pub fn box_key(in_degree: usize, b: &ParameterBox) -> String {
    let mut canon = format!("in-degree={in_degree};box;");
    for (n, lo, hi) in &b.bounds {
        canon.push_str(&format!(
            "{n}=[{:016x},{:016x}];",
            lo.to_bits(),
            hi.to_bits()
        ));
    }
    format!("{:016x}", fnv1a(canon.as_bytes()))
}

/// Whether robust classes apply to `case` (`Ok`: the varying parameters), with the note for
/// the report when they were asked for and do not.
pub fn applicable(case: &Case) -> Result<Vec<String>, NotRobust> {
    if case.spec.is_some() {
        return Err(NotRobust::Unsupported(
            "a [spec] case (robust classes are for safety cases)".into(),
        ));
    }
    robust_parameters(case)
}

/// A box in the making.
struct Node {
    in_degree: usize,
    members: Vec<usize>,
    bx: ParameterBox,
    result: Option<JobResult>,
    /// The parent box's bound (`None` for a group's first box).
    parent_bound: Option<f64>,
    /// Splits in this box's line that did not pay (see [`Node::judge`]), the parent's count
    /// until this box is solved.
    strikes: u32,
}

impl Node {
    fn bound(&self) -> f64 {
        match &self.result {
            Some(Ok(r)) => r.outcome.bound(),
            _ => 1.0,
        }
    }

    /// Counts a strike once the box is solved: its certificate is trivial (bound ≥ 1: the tube
    /// does not close over the box) or did not at least halve its parent's bound. A box that
    /// paid resets the count; a line of [`MAX_STRIKES`] strikes is not split further.
    fn judge(&mut self) {
        let b = self.bound();
        let paid = b < 1.0 && self.parent_bound.is_none_or(|p| b <= 0.5 * p);
        self.strikes = if paid { 0 } else { self.strikes + 1 };
    }

    /// The `k` members sampled for the estimate: evenly spaced in index order (the draws are
    /// independent of the index, so this is a sample of the parameters).
    fn sample(&self, k: usize) -> Vec<usize> {
        let n = self.members.len();
        let k = k.min(n).max(1);
        let mut s: Vec<usize> = (0..k).map(|j| self.members[j * n / k]).collect();
        s.dedup();
        s
    }
}

/// The parameter point of every subsystem (`names` order), and the in-degree groups.
fn points(case: &Case, names: &[String]) -> Result<(Vec<Vec<f64>>, Vec<usize>), BadInput> {
    let nbrs = smallgain_model::in_neighbours(&case.network)
        .map_err(|e| BadInput::new(format!("network: {e}")))?;
    let pts = (0..case.network.count)
        .map(|i| point_of(&case.parameters_for(i), names))
        .collect();
    Ok((pts, nbrs.iter().map(Vec::len).collect()))
}

fn point_of(params: &BTreeMap<String, f64>, names: &[String]) -> Vec<f64> {
    names
        .iter()
        .map(|n| params.get(n).copied().unwrap_or(f64::NAN))
        .collect()
}

/// Splits `node` at the median member along its widest axis relative to `scale` (the
/// group's hull widths); `None` if it has one member or one parameter point.
fn split(node: &Node, pts: &[Vec<f64>], names: &[String], scale: &[f64]) -> Option<[Node; 2]> {
    let axis = (0..names.len())
        .filter(|&a| node.bx.bounds[a].2 > node.bx.bounds[a].1)
        .max_by(|&a, &b| {
            let w = |a: usize| (node.bx.bounds[a].2 - node.bx.bounds[a].1) / scale[a];
            w(a).total_cmp(&w(b))
        })?;
    let mut m = node.members.clone();
    m.sort_by(|&i, &j| pts[i][axis].total_cmp(&pts[j][axis]).then(i.cmp(&j)));
    let mid = m.len() / 2;
    let (mut l, mut r) = (m[..mid].to_vec(), m[mid..].to_vec());
    if l.is_empty() || r.is_empty() {
        return None;
    }
    l.sort_unstable();
    r.sort_unstable();
    let child = |members: Vec<usize>| Node {
        in_degree: node.in_degree,
        bx: ParameterBox::hull(names, members.iter().map(|&i| pts[i].clone())),
        members,
        result: None,
        parent_bound: Some(node.bound()),
        strikes: node.strikes,
    };
    Some([child(l), child(r)])
}

/// A sampled member's exact bound and its tube (if its certificate is a tube).
struct Sampled {
    bound: f64,
    hint: Option<TubeHint>,
}

impl Sampled {
    fn of(r: Option<JobResult>) -> Sampled {
        let Some(Ok(rep)) = r else {
            return Sampled {
                bound: 1.0,
                hint: None,
            };
        };
        let hint = rep.outcome.certificate().map(|c| TubeHint {
            tube: c
                .tube
                .as_ref()
                .filter(|_| c.method == CertificateMethod::Tube)
                .map(|t| (t.tube.clone(), t.radius)),
            controller: c.controller.clone(),
        });
        Sampled {
            bound: rep.outcome.bound(),
            hint,
        }
    }
}

/// The hints for `node`'s box: the certificates of its sampled members.
fn hints_for<'a>(node: &Node, estimate: &'a HashMap<usize, Sampled>) -> Vec<&'a TubeHint> {
    node.members
        .iter()
        .filter_map(|i| estimate.get(i)?.hint.as_ref())
        .collect()
}

/// Solves the unsolved boxes on `threads` threads (in this process: trusted, and `verify`
/// re-proves them).
fn solve_boxes(
    case: &Case,
    nodes: &mut [Node],
    estimate: &HashMap<usize, Sampled>,
    settings: &SynthesisSettings,
    threads: usize,
) {
    let todo: Vec<(usize, SubsystemJob, Vec<&TubeHint>)> = nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.result.is_none())
        .map(|(k, n)| {
            (
                k,
                box_job(case, n.members[0], &n.bx, settings),
                hints_for(n, estimate),
            )
        })
        .collect();
    let threads = threads.clamp(1, todo.len().max(1));
    let solved: Vec<(usize, SynthesisReport)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let todo = &todo;
                s.spawn(move || {
                    todo.iter()
                        .skip(t)
                        .step_by(threads)
                        .map(|(k, job, hints)| (*k, solve_box(job, hints)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    });
    for (k, r) in solved {
        nodes[k].result = Some(Ok(r));
        nodes[k].judge();
    }
}

/// The case the sampled members are solved in: the case's forms without the exponential
/// barrier and the grid. A sample serves two things — its controller starts the box's tube
/// proof, and its bound is the estimate the k-d split stops on (within a factor of the box's).
/// A box is proved by the tube form only, so an estimate from the exp or grid form (often
/// 10⁻³⁰ and below) cannot be approached by any split: the clustering would run to its box
/// budget, solving more samples each round.
fn sample_case(case: &Case) -> Case {
    let mut c = case.clone();
    use smallgain_barrier::forms::{names, selected, without, Form};
    let kept = names(&without(
        &without(&selected(&c.synthesis.forms).unwrap_or_default(), Form::Exp),
        Form::Grid,
    ));
    if !kept.is_empty() {
        c.synthesis.forms = kept;
    }
    c
}

/// A line of boxes whose certificates did not pay for this many splits in a row is not split
/// further ([`Node::judge`]).
pub const MAX_STRIKES: u32 = 2;

/// What [`group`] hands back: the boxes, or — when they cannot win what they cost — the
/// summary of the attempt, whose note says why exact classes are used instead.
pub enum Grouping {
    /// The boxes' classes, solved.
    Boxes(Box<Grouped>),
    /// Exact classes instead (`mode: exact`, the note saying why).
    Exact(RobustSummary),
}

/// How the k-d clustering ended.
enum Ending {
    /// The boxes' total is within the factor of the estimated exact total.
    Met,
    /// Interrupted: the boxes as they are, unsolved ones counted as interrupted.
    Interrupted,
    /// The sampled members' own bounds already sum to ≥ 1: the exact classes' network bound
    /// is trivial (estimated), so no box can prove more; nothing is gained by splitting.
    Trivial,
    /// The boxes that can still be split cannot bring the total within the factor: the rest
    /// (single members, lines that did not pay for [`MAX_STRIKES`] splits) is above it alone.
    Futile,
    /// The box budget is spent.
    Budget,
}

/// The k-d clustering in progress.
struct Kd<'a> {
    case: &'a Case,
    names: &'a [String],
    settings: &'a SynthesisSettings,
    rs: &'a RobustSettings,
    pts: Vec<Vec<f64>>,
    scale: Vec<f64>,
    samples_case: Case,
    nodes: Vec<Node>,
    estimate: HashMap<usize, Sampled>,
    rounds: usize,
    sent: usize,
    from_cache: usize,
    workers: Option<Vec<WorkerStats>>,
    box_total: f64,
    est_total: f64,
    box_seconds: f64,
    boxes_solved: usize,
}

impl<'a> Kd<'a> {
    fn new(
        case: &'a Case,
        names: &'a [String],
        settings: &'a SynthesisSettings,
        rs: &'a RobustSettings,
    ) -> Result<Kd<'a>, BadInput> {
        let (pts, degree) = points(case, names)?;
        let mut by_degree: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for (i, d) in degree.iter().enumerate() {
            by_degree.entry(*d).or_default().push(i);
        }
        let all = ParameterBox::hull(names, pts.iter().cloned());
        let scale: Vec<f64> = all
            .bounds
            .iter()
            .map(|(_, lo, hi)| (hi - lo).max(f64::MIN_POSITIVE))
            .collect();
        let nodes: Vec<Node> = by_degree
            .into_iter()
            .map(|(d, members)| Node {
                in_degree: d,
                bx: ParameterBox::hull(names, members.iter().map(|&i| pts[i].clone())),
                members,
                result: None,
                parent_bound: None,
                strikes: 0,
            })
            .collect();
        Ok(Kd {
            case,
            names,
            settings,
            rs,
            pts,
            scale,
            samples_case: sample_case(case),
            nodes,
            estimate: HashMap::new(),
            rounds: 0,
            sent: 0,
            from_cache: 0,
            workers: None,
            box_total: 0.0,
            est_total: 0.0,
            box_seconds: 0.0,
            boxes_solved: 0,
        })
    }

    /// The estimated exact total of `n`'s members: `n` times its sample's mean bound.
    fn est(&self, n: &Node) -> f64 {
        let s = n.sample(self.rs.samples);
        let sum: f64 = s.iter().map(|i| self.estimate[i].bound).sum();
        n.members.len() as f64 * sum / s.len() as f64
    }

    /// Solves the round's new samples through the pipeline; `false` if interrupted.
    fn sample(&mut self, pipeline: &mut Pipeline) -> bool {
        let samples = new_samples(&self.nodes, &self.estimate, self.rs);
        let unsolved = self.nodes.iter().filter(|n| n.result.is_none()).count();
        eprintln!(
            "robust classes, round {}: {} sampled member(s), then up to {unsolved} box(es)",
            self.rounds,
            samples.len(),
        );
        let jobs: Vec<SubsystemJob> = samples
            .iter()
            // A sample stands for one room: solved at the configured degree (no ladder), in
            // the forms a box can match (`sample_case`).
            .map(|&i| {
                let st = crate::case_input::class_settings(self.settings, 1);
                SubsystemJob::from_case(&self.samples_case, i, &st)
            })
            .collect();
        let solved = pipeline.solve(&jobs, &mut |_, _, _, _| {});
        self.sent += solved.sent;
        self.from_cache += solved.from_cache;
        self.workers = solved.workers;
        let mut results = solved.results.into_iter();
        let mut interrupted = false;
        for &i in &samples {
            let r = results.next();
            interrupted |= matches!(r, Some(Err(JobFailure::Interrupted)) | None);
            self.estimate.insert(i, Sampled::of(r));
        }
        !interrupted
    }

    /// One round: samples, then (unless the estimate already says nothing can be won) the
    /// unsolved boxes, then the stopping rule and the splits. `Some` when the clustering ends.
    fn round(&mut self, pipeline: &mut Pipeline, threads: usize) -> Option<Ending> {
        self.rounds += 1;
        if !self.sample(pipeline) {
            return Some(Ending::Interrupted);
        }
        self.est_total = self.nodes.iter().map(|n| self.est(n)).sum();
        if self.est_total >= 1.0 {
            eprintln!(
                "robust classes: estimated exact total {:.3e} >= 1: no box can win it back",
                self.est_total
            );
            return Some(Ending::Trivial);
        }
        let t0 = std::time::Instant::now();
        self.boxes_solved += self.nodes.iter().filter(|n| n.result.is_none()).count();
        solve_boxes(
            self.case,
            &mut self.nodes,
            &self.estimate,
            self.settings,
            threads,
        );
        self.box_seconds += t0.elapsed().as_secs_f64();
        self.box_total = self
            .nodes
            .iter()
            .map(|n| n.members.len() as f64 * n.bound())
            .sum();
        eprintln!(
            "robust classes: {} box(es), box total {:.3e}, estimated exact total {:.3e}",
            self.nodes.len(),
            self.box_total,
            self.est_total
        );
        if self.box_total <= self.rs.factor * self.est_total {
            return Some(Ending::Met);
        }
        if self.nodes.len() >= self.rs.max_boxes {
            return Some(Ending::Budget);
        }
        self.split_round()
    }

    /// Whether `n` may be split: several members, and a line that still pays.
    fn splittable(n: &Node) -> bool {
        n.members.len() > 1 && n.strikes < MAX_STRIKES
    }

    /// Splits the boxes whose own total exceeds the factor times their estimate by the most;
    /// `Some(Futile)` if none can be split, or if what cannot be split already keeps the total
    /// above the target (a box is taken to reach at best its members' estimated total).
    fn split_round(&mut self) -> Option<Ending> {
        let fixed: f64 = self
            .nodes
            .iter()
            .map(|n| match Self::splittable(n) {
                true => self.est(n),
                false => n.members.len() as f64 * n.bound(),
            })
            .sum();
        if fixed > self.rs.factor * self.est_total {
            return Some(Ending::Futile);
        }
        let mut over: Vec<(f64, usize)> = self
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| Self::splittable(n))
            .map(|(k, n)| {
                (
                    n.members.len() as f64 * n.bound() - self.rs.factor * self.est(n),
                    k,
                )
            })
            .filter(|(excess, _)| *excess > 0.0)
            .collect();
        over.sort_by(|a, b| b.0.total_cmp(&a.0));
        // The bounds are exponential in the parameters (a Gaussian tail): split only the
        // boxes that matter, those within a factor 100 of the largest excess.
        let top = over.first().map_or(0.0, |o| o.0);
        over.retain(|o| o.0 >= 0.01 * top);
        over.truncate(self.rs.max_boxes - self.nodes.len());
        let mut doomed: Vec<usize> = Vec::new();
        let mut children: Vec<Node> = Vec::new();
        for (_, k) in over {
            if let Some([l, r]) = split(&self.nodes[k], &self.pts, self.names, &self.scale) {
                doomed.push(k);
                children.push(l);
                children.push(r);
            }
        }
        if doomed.is_empty() {
            return Some(Ending::Futile);
        }
        doomed.sort_unstable();
        for k in doomed.into_iter().rev() {
            self.nodes.swap_remove(k);
        }
        self.nodes.extend(children);
        None
    }

    /// The report's `robust` section for how the clustering ended.
    fn summary(&self, ending: &Ending) -> RobustSummary {
        let (b, e, f) = (self.box_total, self.est_total, self.rs.factor);
        let note = match ending {
            Ending::Met | Ending::Interrupted => None,
            Ending::Trivial => Some(format!(
                "the sampled members' own bounds already sum to about {e:.3e} >= 1 (from {} \
                 sampled member(s)): the exact classes' bound is trivial too and no box \
                 certificate can prove more, so the boxes were not split further",
                self.estimate.len()
            )),
            Ending::Futile => Some(format!(
                "the {} box(es) total {b:.3e}, above {f} x the estimated exact total {e:.3e}, \
                 and the boxes left to split cannot close the gap (the others are single \
                 members or did not pay for {MAX_STRIKES} splits)",
                self.nodes.len()
            )),
            Ending::Budget => Some(format!(
                "the box budget of {} is spent with the boxes' total {b:.3e} above {f} x the \
                 estimated exact total {e:.3e}",
                self.rs.max_boxes
            )),
        };
        RobustSummary {
            mode: match note {
                None => ClassMode::Robust,
                Some(_) => ClassMode::Exact,
            },
            note: note.map(|n| format!("robust classes not used: {n}; exact classes instead")),
            parameters: self.names.to_vec(),
            settings: self.rs.clone(),
            rounds: self.rounds,
            sampled: self.estimate.len(),
            box_total: b,
            estimated_exact_total: e,
            box_seconds: self.box_seconds,
            boxes_solved: self.boxes_solved,
        }
    }
}

/// The robust classes of `case` through `pipeline` (the parameters `names` vary), or exact
/// classes when the boxes cannot win what they cost ([`Grouping::Exact`]: the caller solves
/// them).
pub fn group(
    case: &Case,
    names: &[String],
    settings: &SynthesisSettings,
    rs: &RobustSettings,
    pipeline: &mut Pipeline,
    threads: usize,
) -> Result<Grouping, BadInput> {
    let mut kd = Kd::new(case, names, settings, rs)?;
    let ending = loop {
        if let Some(end) = kd.round(pipeline, threads) {
            break end;
        }
    };
    let summary = kd.summary(&ending);
    if summary.mode == ClassMode::Exact {
        return Ok(Grouping::Exact(summary));
    }
    let mut nodes = kd.nodes;
    nodes.sort_by_key(|n| n.members[0]);
    let counts = (kd.sent, kd.from_cache, kd.workers);
    finish(case, nodes, settings, summary, counts).map(|g| Grouping::Boxes(Box::new(g)))
}

/// The round's sample members not yet estimated.
fn new_samples(
    nodes: &[Node],
    estimate: &HashMap<usize, Sampled>,
    rs: &RobustSettings,
) -> Vec<usize> {
    let mut out = Vec::new();
    for n in nodes {
        for i in n.sample(rs.samples) {
            if !estimate.contains_key(&i) && !out.contains(&i) {
                out.push(i);
            }
        }
    }
    out
}

/// The classes, jobs and collected results of the final boxes.
fn finish(
    case: &Case,
    nodes: Vec<Node>,
    settings: &SynthesisSettings,
    summary: RobustSummary,
    (sent, from_cache, workers): (usize, usize, Option<Vec<WorkerStats>>),
) -> Result<Grouped, BadInput> {
    let mut classes = Vec::with_capacity(nodes.len());
    let mut jobs = Vec::with_capacity(nodes.len());
    let mut boxes = Vec::with_capacity(nodes.len());
    let mut results = Vec::with_capacity(nodes.len());
    for n in nodes {
        classes.push(Class {
            key: box_key(n.in_degree, &n.bx),
            representative: n.members[0],
            members: n.members.clone(),
        });
        jobs.push(box_job(case, n.members[0], &n.bx, settings));
        boxes.push(n.bx);
        results.push(n.result.unwrap_or(Err(JobFailure::Interrupted)));
    }
    let solved = Solved {
        results,
        from_cache,
        sent,
        workers: workers.clone(),
    };
    let collected = solved.collect(&jobs, &|k| {
        format!(
            "box class {} (subsystem {})",
            classes[k].key, jobs[k].subsystem
        )
    })?;
    Ok(Grouped {
        classes,
        jobs,
        boxes,
        collected,
        workers,
        summary,
    })
}

/// The note and summary of a run that asked for robust classes and fell back to exact ones.
pub fn fallback(why: &NotRobust) -> RobustSummary {
    RobustSummary {
        mode: ClassMode::Exact,
        note: Some(format!(
            "robust classes not used: {why}; exact classes instead"
        )),
        parameters: Vec::new(),
        settings: RobustSettings::default(),
        rounds: 0,
        sampled: 0,
        box_total: 0.0,
        estimated_exact_total: 0.0,
        box_seconds: 0.0,
        boxes_solved: 0,
    }
}
