//! The data behind a safety report's plots (`crate::report::plots` draws them): the
//! representative subsystem over the recorded noise realisations, one closed-loop run of the
//! network with up to [`PlotOptions::subsystems`] subsystems recorded for every state
//! coordinate (the paper's Figs. 4 and 6), the certificate of the representative's class
//! (`B(x)` with `X0`, `Xu`, `η`, `β`, or a tube's box), the proved `P(violation)` against the
//! horizon with the Monte Carlo interval, and against the network size.

use crate::export::{ClassCertificate, Export, Form};
use crate::report::load::{representative, Loaded};
use crate::report::plots::{self, barrier, network, scaling, Band, BandKind};
use crate::report::simulation::SimulationSummary;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use smallgain_compose::bound_by_horizon;
use smallgain_model::Case;
use smallgain_simulate::{ClosedLoop, InitialSampler, Outcome};
use std::path::{Path, PathBuf};

/// Subsystems in the network trajectory plot unless told otherwise.
pub const DEFAULT_SUBSYSTEMS: usize = 20;

/// What the plots show.
#[derive(Clone, Copy, Debug)]
pub struct PlotOptions {
    /// Subsystems drawn in the network trajectory plot (spread evenly over the network).
    pub subsystems: usize,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            subsystems: DEFAULT_SUBSYSTEMS,
        }
    }
}

/// Writes every plot next to the report; returns the files and notes on skipped plots.
pub fn write_plots(
    dir: &Path,
    l: &Loaded,
    out: &Outcome,
    summary: Option<&SimulationSummary>,
    opts: &PlotOptions,
) -> anyhow::Result<(Vec<PathBuf>, Vec<String>)> {
    let mut files = Vec::new();
    let mut notes = Vec::new();
    files.extend(representative_plot(dir, l, out)?);
    match network_plot(dir, l, opts) {
        Ok(f) => files.extend(f),
        Err(e) => notes.push(format!("network trajectories: not plotted: {e:#}")),
    }
    match certificate_plot(dir, l) {
        Ok(Some(f)) => files.extend(f),
        Ok(None) => notes.push(
            "certificate: not plotted — the representative's class has no verified certificate"
                .into(),
        ),
        Err(e) => notes.push(format!("certificate: not plotted: {e:#}")),
    }
    files.extend(bound_plot(&dir.join("bound"), l, summary)?);
    match scaling_plot(l) {
        Some(s) => files.extend(plots::scaling::scaling(&dir.join("scaling"), &s)?),
        None => notes.push(
            "bound against network size: not plotted — the network bound is not a union bound \
             over subsystems with a positive per-subsystem bound"
                .into(),
        ),
    }
    match crate::evidence::workers(l) {
        Some(w) if !w.is_empty() => files.extend(plots::throughput(
            &dir.join("throughput"),
            &plots::Throughput::of_workers(w),
        )?),
        _ => notes.push(
            "per-worker throughput: not plotted — the report has no `workers` section (the run \
             was in-process)"
                .to_string(),
        ),
    }
    Ok((files, notes))
}

/// The representative subsystem's first state over the recorded noise realisations.
fn representative_plot(dir: &Path, l: &Loaded, out: &Outcome) -> anyhow::Result<Vec<PathBuf>> {
    let case = &l.case;
    let state = case.subsystem.states[0].clone();
    let values: Vec<Vec<f64>> = out
        .trajectories
        .iter()
        .map(|t| t.iter().map(|x| x[0]).collect())
        .collect();
    let (lo, hi) = y_range(case, &state, &values);
    Ok(plots::trajectories(
        &dir.join("trajectories"),
        &plots::Trajectories {
            title: format!(
                "subsystem {} of {}, {} noise realisations",
                representative(l),
                case.network.count,
                values.len()
            ),
            bands: bands(case, &state),
            state,
            values,
            y_range: (lo, hi),
        },
    )?)
}

/// `n` subsystem indices spread evenly over `0..count`.
pub fn spread(count: usize, n: usize) -> Vec<usize> {
    let n = n.min(count);
    let mut v: Vec<usize> = (0..n).map(|j| j * count / n.max(1)).collect();
    v.dedup();
    v
}

/// One closed-loop run of the whole network (seed `seed`), the `chosen` subsystems recorded:
/// `[j][k][state]`, `k = 0, …, T_d`.
pub fn network_run(l: &Loaded, chosen: &[usize], seed: u64) -> anyhow::Result<Vec<Vec<Vec<f64>>>> {
    let (ctl, _) = crate::evidence::controllers(l)?;
    let net = ClosedLoop::from_case(&l.case)?;
    let init = InitialSampler::from_case(&l.case, &net.parameter_names, net.parameters.clone())?;
    let d = net.dim();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = vec![0.0; d * net.count];
    init.sample(&mut rng, &mut x)?;
    let mut next = x.clone();
    let mut scratch = net.scratch();
    let mut rec = vec![Vec::new(); chosen.len()];
    let horizon = l.case.safety.horizon as usize;
    for k in 0..=horizon {
        for (r, &i) in rec.iter_mut().zip(chosen) {
            r.push(x[i * d..(i + 1) * d].to_vec());
        }
        if k < horizon {
            net.step(&x, 0, &ctl, &mut rng, &mut scratch, &mut next);
            std::mem::swap(&mut x, &mut next);
        }
    }
    Ok(rec)
}

/// The network trajectory plot: one panel per state coordinate.
fn network_plot(dir: &Path, l: &Loaded, opts: &PlotOptions) -> anyhow::Result<Vec<PathBuf>> {
    let case = &l.case;
    let chosen = spread(case.network.count, opts.subsystems.max(1));
    let values = network_run(l, &chosen, 1)?;
    let states = case.subsystem.states.clone();
    let mut bands_of = Vec::new();
    let mut ranges = Vec::new();
    for (s, state) in states.iter().enumerate() {
        let v: Vec<Vec<f64>> = values
            .iter()
            .map(|t| t.iter().map(|x| x[s]).collect())
            .collect();
        ranges.push(y_range(case, state, &v));
        bands_of.push(bands(case, state));
    }
    Ok(network::network(
        &dir.join("network"),
        &network::NetworkTrajectories {
            title: format!(
                "{} of {} subsystems, one closed-loop run (every state coordinate)",
                chosen.len(),
                case.network.count
            ),
            states,
            subsystems: chosen,
            values,
            bands: bands_of,
            y_ranges: ranges,
        },
    )?)
}

/// The certificate of the representative's class: `B` along the state (one state), a heat map
/// over the first two states (more), or the tube's box.
fn certificate_plot(dir: &Path, l: &Loaded) -> anyhow::Result<Option<Vec<PathBuf>>> {
    let e = Export::of(l)?;
    let k = crate::report::load::class_of(&l.classes, l.case.network.count)
        .get(representative(l))
        .copied()
        .unwrap_or(0);
    let Some(Ok(c)) = e.classes.get(k) else {
        return Ok(None);
    };
    let case = &l.case;
    let stem = dir.join("certificate");
    let title = format!(
        "class {k} certificate ({} form, {} member(s)){}",
        c.form.word(),
        c.members,
        if c.form == Form::Exp {
            ": B = exp(q), with η and β of B"
        } else {
            ""
        }
    );
    if c.form == Form::Tube {
        return Ok(Some(barrier::tube(&stem, &tube_boxes(case, c, title))?));
    }
    let states = &e.states;
    if let (Form::Grid, Some(g), 1) = (c.form, &c.grid, states.len()) {
        let (lo, hi) = y_range(case, &states[0], &[]);
        return Ok(Some(barrier::curve(
            &stem,
            &barrier::BarrierCurve {
                title: format!("{title}: B_0 per cell, a step function"),
                state: states[0].clone(),
                points: grid_steps(&g.cuts[0], &g.log10_b[0], (lo, hi)),
                eta: g.bound,
                beta: 1.0,
                bands: bands(case, &states[0]),
            },
        )?));
    }
    if states.len() == 1 {
        let (lo, hi) = y_range(case, &states[0], &[]);
        let points = (0..=400)
            .filter_map(|i| {
                let x = lo + (hi - lo) * i as f64 / 400.0;
                Some((x, plotted(c, states, &[x])?))
            })
            .collect();
        return Ok(Some(barrier::curve(
            &stem,
            &barrier::BarrierCurve {
                title,
                state: states[0].clone(),
                points,
                eta: c.eta_beta.0,
                beta: c.eta_beta.1,
                bands: bands(case, &states[0]),
            },
        )?));
    }
    Ok(Some(barrier::map(
        &stem,
        &heat_map(case, c, states, title),
    )?))
}

/// The value drawn for the barrier at `x`: `B(x)`, for the exponential form `B = exp(q(x))`
/// (on the plots' logarithmic axis), its exponent capped at [`EXP_CAP`] so the value stays
/// finite: the axis ends at `100 β`, far below.
pub fn plotted(c: &ClassCertificate, states: &[String], x: &[f64]) -> Option<f64> {
    if c.form == Form::Exp {
        let q = crate::export::eval(c.barrier.as_ref()?, states, &c.coordinates(x))?;
        return Some(q.min(EXP_CAP).exp());
    }
    c.barrier_at(states, x)
}

/// A one-state grid table's step `B_0` as a curve: each cell's value `min(10^log10 B, 1)`
/// (at least 10⁻³⁰⁰, the plot's floor) at both its ends, and 1 outside the grid, over
/// `[lo, hi]`.
pub fn grid_steps(cuts: &[f64], log10_b: &[f64], (lo, hi): (f64, f64)) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * log10_b.len() + 4);
    let (first, last) = (cuts[0], cuts[cuts.len() - 1]);
    if lo < first {
        out.extend([(lo, 1.0), (first, 1.0)]);
    }
    for (w, &s) in cuts.windows(2).zip(log10_b) {
        let v = 10f64.powf(s.clamp(-300.0, 0.0));
        out.extend([(w[0], v), (w[1], v)]);
    }
    if hi > last {
        out.extend([(last, 1.0), (hi, 1.0)]);
    }
    out
}

/// The largest exponent [`plotted`] draws (`exp(700)` is finite).
pub const EXP_CAP: f64 = 700.0;

/// `B` on a grid over the first two states (the others at the centre of `X0`'s hull).
fn heat_map(
    case: &Case,
    c: &ClassCertificate,
    states: &[String],
    title: String,
) -> barrier::BarrierMap {
    const N: usize = 80;
    let rx = y_range(case, &states[0], &[]);
    let ry = y_range(case, &states[1], &[]);
    let mut x: Vec<f64> = states
        .iter()
        .map(|s| {
            let iv = interval_of(case, s, &case.safety.initial);
            match (
                iv.iter().map(|b| b.0).reduce(f64::min),
                iv.iter().map(|b| b.1).reduce(f64::max),
            ) {
                (Some(a), Some(b)) if a.is_finite() && b.is_finite() => 0.5 * (a + b),
                _ => 0.0,
            }
        })
        .collect();
    let mut grid = vec![vec![f64::NAN; N]; N];
    for (i, col) in grid.iter_mut().enumerate() {
        for (j, v) in col.iter_mut().enumerate() {
            x[0] = rx.0 + (rx.1 - rx.0) * (i as f64 + 0.5) / N as f64;
            x[1] = ry.0 + (ry.1 - ry.0) * (j as f64 + 0.5) / N as f64;
            *v = plotted(c, states, &x).unwrap_or(f64::NAN);
        }
    }
    let mut rects = Vec::new();
    let mut add = |name: &str, label: String, kind: BandKind| {
        for r in case.regions.iter().filter(|r| r.name == name) {
            for b in &r.set.boxes {
                let get = |s: &str, range: (f64, f64)| {
                    b.get(s)
                        .map(|iv| (iv.lo.max(range.0), iv.hi.min(range.1)))
                        .unwrap_or(range)
                };
                rects.push(barrier::Rect2 {
                    label: label.clone(),
                    kind,
                    x: get(&states[0], rx),
                    y: get(&states[1], ry),
                });
            }
        }
    };
    add(
        &case.safety.initial,
        format!("initial {}", case.safety.initial),
        BandKind::Initial,
    );
    for (u, name) in case.safety.unsafe_regions.iter().enumerate() {
        add(name, format!("unsafe {name}"), BandKind::Unsafe(u));
    }
    barrier::BarrierMap {
        title,
        states: (states[0].clone(), states[1].clone()),
        x: rx,
        y: ry,
        grid,
        eta: c.eta_beta.0,
        beta: c.eta_beta.1,
        rects,
    }
}

/// The tube's box beside X, X0 and Xu, per state.
fn tube_boxes(case: &Case, c: &ClassCertificate, title: String) -> barrier::TubeBoxes {
    let states = case.subsystem.states.clone();
    let hull = |name: Option<&str>, s: &str| -> (f64, f64) {
        let ivs = match name {
            Some(n) => interval_of(case, s, n),
            None => case
                .subsystem
                .state_set
                .boxes
                .iter()
                .filter_map(|b| b.get(s))
                .map(|i| (i.lo, i.hi))
                .collect(),
        };
        let lo = ivs.iter().map(|v| v.0).fold(f64::INFINITY, f64::min);
        let hi = ivs.iter().map(|v| v.1).fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let mut rows = vec![(
        "state set X".to_string(),
        None,
        states.iter().map(|s| hull(None, s)).collect::<Vec<_>>(),
    )];
    rows.push((
        format!("initial {}", case.safety.initial),
        Some(BandKind::Initial),
        states
            .iter()
            .map(|s| hull(Some(case.safety.initial.as_str()), s))
            .collect(),
    ));
    if let Some(t) = &c.tube {
        rows.push((
            "invariant box R (tube certificate)".to_string(),
            Some(BandKind::Invariant),
            states
                .iter()
                .map(|s| {
                    t.iter()
                        .find(|b| &b.0 == s)
                        .map(|b| (b.1, b.2))
                        .unwrap_or((f64::NAN, f64::NAN))
                })
                .collect(),
        ));
    }
    for (u, name) in case.safety.unsafe_regions.iter().enumerate() {
        for (k, b) in case
            .regions
            .iter()
            .filter(|r| &r.name == name)
            .flat_map(|r| r.set.boxes.iter())
            .enumerate()
        {
            rows.push((
                if k == 0 {
                    format!("unsafe {name}")
                } else {
                    format!("unsafe {name} (box {})", k + 1)
                },
                Some(BandKind::Unsafe(u)),
                states
                    .iter()
                    .map(|s| {
                        b.get(s)
                            .map(|i| (i.lo, i.hi))
                            .unwrap_or_else(|| hull(None, s))
                    })
                    .collect(),
            ));
        }
    }
    barrier::TubeBoxes {
        title,
        states,
        rows,
    }
}

/// The proved `P(violation)` against the horizon, with the Monte Carlo frequencies.
/// The proved P(violation) against the horizon, with the Monte Carlo of `summary`, written
/// as `stem.svg` and `stem.png` (`bound` for `run --plots` and `simulate`,
/// `bound-adversarial` for `simulate --adversarial`).
pub fn bound_plot(
    stem: &Path,
    l: &Loaded,
    summary: Option<&SimulationSummary>,
) -> anyhow::Result<Vec<PathBuf>> {
    let case = &l.case;
    let violation = bound_by_horizon(case, &l.classes, &l.reports)
        .into_iter()
        .map(|(t, b)| (t, b.upper_bound))
        .collect();
    let empirical = summary
        .map(|s| {
            s.by_horizon
                .iter()
                .filter_map(|p| {
                    let (lo, hi) = p.ci95?;
                    Some((p.horizon, 1.0 - p.empirical?, 1.0 - hi, 1.0 - lo))
                })
                .collect()
        })
        .unwrap_or_default();
    Ok(plots::bound_curve(
        stem,
        &plots::BoundCurve {
            title: format!("P(violation) vs horizon, {} subsystems", case.network.count),
            violation,
            empirical,
            runs: summary.map(|s| s.runs).unwrap_or(0),
        },
    )?)
}

/// The bound against the network size: the members-weighted mean class bound of a union bound.
pub fn scaling_plot(l: &Loaded) -> Option<scaling::Scaling> {
    let r = l.report.as_safety()?;
    let n: usize = r.classes.iter().map(|c| c.members).sum();
    if n == 0 || !r.bound.method.starts_with("union bound") {
        return None;
    }
    let total: f64 = r
        .classes
        .iter()
        .map(|c| c.members as f64 * c.report.outcome.bound())
        .sum();
    let per = total / n as f64;
    (per > 0.0 && per.is_finite()).then(|| scaling::Scaling {
        title: "certified bound against network size N".into(),
        per_subsystem: per,
        current: l.case.network.count,
    })
}

/// The intervals of region `name` on a state's axis.
fn interval_of(case: &Case, state: &str, name: &str) -> Vec<(f64, f64)> {
    case.regions
        .iter()
        .filter(|r| r.name == name)
        .flat_map(|r| r.set.boxes.iter().filter_map(|b| b.get(state)))
        .map(|i| (i.lo, i.hi))
        .collect()
}

/// The values of `state` at which region `name` holds whatever the subsystem's other states
/// are (within the state set's bounds): the `state` interval of each box of the region that
/// spans every other state's range, nothing for a region with inequalities. A per-state panel
/// can shade only these as unsafe: a union of boxes projected onto one axis would shade values
/// that are unsafe only for some values of the other states (issue #30 item 2). A value
/// unsafe only through several boxes together is not shaded (never more than is unsafe).
pub fn unsafe_whatever_the_others(case: &Case, state: &str, name: &str) -> Vec<(f64, f64)> {
    let hull = |s: &str| {
        let ivs: Vec<_> = case
            .subsystem
            .state_set
            .boxes
            .iter()
            .filter_map(|b| b.get(s))
            .collect();
        let lo = ivs.iter().map(|i| i.lo).fold(f64::INFINITY, f64::min);
        let hi = ivs.iter().map(|i| i.hi).fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let others: Vec<&String> = case
        .subsystem
        .states
        .iter()
        .filter(|s| *s != state)
        .collect();
    case.regions
        .iter()
        .filter(|r| r.name == name && r.set.ineqs.is_empty())
        .flat_map(|r| r.set.boxes.iter())
        .filter(|b| {
            others.iter().all(|o| match b.get(o) {
                None => true,
                Some(i) => {
                    let (lo, hi) = hull(o);
                    i.lo <= lo && i.hi >= hi
                }
            })
        })
        .filter_map(|b| b.get(state).map(|i| (i.lo, i.hi)))
        .collect()
}

/// The shaded bands of a state axis: the initial region, then the unsafe ones (each its own
/// colour), each only where it is unsafe whatever the other states are.
fn bands(case: &Case, state: &str) -> Vec<Band> {
    let mut bands = Vec::new();
    for (lo, hi) in interval_of(case, state, &case.safety.initial) {
        bands.push(Band {
            lo,
            hi,
            label: format!("initial {}", case.safety.initial),
            kind: BandKind::Initial,
        });
    }
    for (k, u) in case.safety.unsafe_regions.iter().enumerate() {
        for (lo, hi) in unsafe_whatever_the_others(case, state, u) {
            bands.push(Band {
                lo,
                hi,
                label: format!("unsafe {u}"),
                kind: BandKind::Unsafe(k),
            });
        }
    }
    bands
}

/// A state axis's plotted range: the state set, zoomed on the safe gap around the initial
/// region (up to the nearest unsafe boundaries) and the values, padded.
fn y_range(case: &Case, state: &str, values: &[Vec<f64>]) -> (f64, f64) {
    let xs: Vec<_> = case
        .subsystem
        .state_set
        .boxes
        .iter()
        .filter_map(|b| b.get(state))
        .collect();
    let mut lo = xs.iter().map(|i| i.lo).fold(f64::INFINITY, f64::min);
    let mut hi = xs.iter().map(|i| i.hi).fold(f64::NEG_INFINITY, f64::max);
    let vmin = values
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let vmax = values
        .iter()
        .flatten()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || !hi.is_finite() {
        lo = vmin;
        hi = vmax;
    }
    let init = interval_of(case, state, &case.safety.initial);
    if let (Some(ilo), Some(ihi)) = (
        init.iter().map(|b| b.0).reduce(f64::min),
        init.iter().map(|b| b.1).reduce(f64::max),
    ) {
        let unsafe_ivs: Vec<(f64, f64)> = case
            .safety
            .unsafe_regions
            .iter()
            .flat_map(|u| unsafe_whatever_the_others(case, state, u))
            .collect();
        let below = unsafe_ivs
            .iter()
            .filter(|u| u.1 <= ilo)
            .map(|u| u.1)
            .fold(ilo, |a, b| if a == ilo { b } else { a.max(b) });
        let above = unsafe_ivs
            .iter()
            .filter(|u| u.0 >= ihi)
            .map(|u| u.0)
            .fold(ihi, |a, b| if a == ihi { b } else { a.min(b) });
        let tmin = vmin.min(below);
        let tmax = vmax.max(above);
        let pad = 0.15 * (tmax - tmin).max(1e-9);
        lo = (tmin - pad).max(lo);
        hi = (tmax + pad).min(hi);
    }
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        hi = lo + 1.0;
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_one_state_grid_is_plotted_as_a_step_function() {
        let pts = super::grid_steps(&[1.0, 2.0, 4.0], &[-2.0, -1e300], (0.0, 5.0));
        assert_eq!(
            pts,
            vec![
                (0.0, 1.0),
                (1.0, 1.0),
                (1.0, 10f64.powf(-2.0)),
                (2.0, 10f64.powf(-2.0)),
                (2.0, 10f64.powf(-300.0)),
                (4.0, 10f64.powf(-300.0)),
                (4.0, 1.0),
                (5.0, 1.0)
            ]
        );
        // A grid covering the whole range adds no value 1 at the ends.
        assert_eq!(super::grid_steps(&[0.0, 5.0], &[0.0], (0.0, 5.0)).len(), 2);
    }

    #[test]
    fn spread_covers_the_network() {
        assert_eq!(super::spread(1000, 4), vec![0, 250, 500, 750]);
        assert_eq!(super::spread(3, 20), vec![0, 1, 2]);
    }

    #[test]
    fn an_exp_certificate_is_plotted_as_b_equals_exp_q() {
        use crate::export::{ClassCertificate, Form};
        let t = smallgain_poly::Var::new("T");
        let q =
            smallgain_poly::parse_poly("0.5*T^2 - 3*T + 1", &|n| (n == "T").then_some(t), &|_| {
                None
            })
            .expect("parses");
        let c = ClassCertificate {
            class: 0,
            members: 1,
            form: Form::Exp,
            centring: Vec::new(),
            barrier_text: Some(q.to_string()),
            barrier: Some(q),
            eta_beta: (0.25, 1.0),
            controller_text: Vec::new(),
            controller: Vec::new(),
            tube: None,
            grid: None,
        };
        let states = vec!["T".to_string()];
        for x in [-2.0, 0.0, 1.5, 3.0, 7.0] {
            let q = 0.5 * x * x - 3.0 * x + 1.0;
            let b = super::plotted(&c, &states, &[x]).expect("value");
            assert!((b - f64::exp(q)).abs() <= 1e-12 * b, "{x}: {b}");
            assert_eq!(c.barrier_at(&states, &[x]), Some(b));
        }
        // Far out, capped (finite) instead of overflowing.
        let far = super::plotted(&c, &states, &[1e3]).expect("value");
        assert_eq!(far, super::EXP_CAP.exp());
    }

    /// docs/case-format.md's union example: `far` is two boxes in x spanning all of v. The x
    /// panel is unsafe on both boxes; the v panel has no value unsafe whatever x is, so it is
    /// not shaded (the projection shaded all of v).
    #[test]
    fn a_union_of_boxes_is_shaded_only_where_unsafe_whatever_the_others_are() {
        let doc = include_str!("../../docs/case-format.md");
        let start = doc
            .find("name = \"two-state example\"")
            .expect("the example");
        let end = start + doc[start..].find("```").expect("its end");
        let case =
            smallgain_model::case_file::parse(&doc[start..end], "example.toml").expect("parses");
        assert_eq!(
            super::unsafe_whatever_the_others(&case, "x", "far"),
            vec![(-2.0, -1.5), (1.5, 2.0)]
        );
        assert!(super::unsafe_whatever_the_others(&case, "v", "far").is_empty());
        let v = super::bands(&case, "v");
        assert!(
            v.iter().all(|b| b.kind == super::BandKind::Initial),
            "{v:?}"
        );
    }
}
