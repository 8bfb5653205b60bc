//! Warm starts for `method = search` across the classes of a heterogeneous network: a few
//! *leader* classes (greedy cover of the parameter space: a class whose parameters are farther
//! than [`RADIUS`] in relative max-distance from every leader so far becomes one, at most one
//! leader per [`PER_LEADER`] classes) get the full controller search; every other class then
//! starts from the controllers and `κ̄` of its nearest leaders (`smallgain_barrier::WarmStart`,
//! [`smallgain_barrier::WARM_SOLVES`] SDPs). The start is
//! part of the job's settings, so a job stays a pure function of its content (cache key,
//! re-proof); which leader a class gets depends only on the case.

use smallgain_barrier::{CertificateMethod, SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_barrier::{SynthesisSettings, WarmStart, WARM_STARTS};
use smallgain_compose::Class;
use smallgain_model::{Case, ControllerMethod};
use smallgain_poly::Var;

/// Relative max-distance of parameters within which a leader's controller is a start.
pub const RADIUS: f64 = 0.1;
/// Classes per leader at least (more leaders would not pay for their full searches).
pub const PER_LEADER: usize = 10;

/// Which classes lead, and each class's nearest leader.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Leader classes (indices into the classes), in class order.
    pub leaders: Vec<usize>,
    /// `nearest[k]`: the positions in `leaders` of class `k`'s nearest leaders (at most
    /// [`WARM_STARTS`], nearest first).
    pub nearest: Vec<Vec<usize>>,
}

/// `max_k |a_k − b_k| / max(|a_k|, |b_k|)` (0 for equal parameters).
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let s = x.abs().max(y.abs());
            if s == 0.0 {
                0.0
            } else {
                (x - y).abs() / s
            }
        })
        .fold(0.0, f64::max)
}

/// The plan for `classes` (`None`: not a search run, or too few classes to share).
pub fn plan(case: &Case, classes: &[Class], settings: &SynthesisSettings) -> Option<Plan> {
    if settings.method != ControllerMethod::Search || classes.len() < 2 * PER_LEADER {
        return None;
    }
    let params: Vec<Vec<f64>> = classes
        .iter()
        .map(|c| {
            case.parameters_for(c.representative)
                .into_values()
                .collect()
        })
        .collect();
    let cap = (classes.len() / PER_LEADER).max(1);
    let mut leaders: Vec<usize> = Vec::new();
    for (k, p) in params.iter().enumerate() {
        if leaders.len() < cap && leaders.iter().all(|&l| distance(p, &params[l]) > RADIUS) {
            leaders.push(k);
        }
    }
    let nearest = params
        .iter()
        .map(|p| {
            let mut order: Vec<(f64, usize)> = leaders
                .iter()
                .enumerate()
                .map(|(i, &l)| (distance(p, &params[l]), i))
                .collect();
            order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            order.into_iter().take(WARM_STARTS).map(|o| o.1).collect()
        })
        .collect();
    Some(Plan { leaders, nearest })
}

/// `κ̄` of a warm start from a certificate without an SOS program's (a tube's or an
/// exponential barrier's): the `κ̄` at which the controller search compares controllers.
pub const KAPPA_WITHOUT_SDP: f64 = 0.999;

/// The warm start a leader's result offers (`None`: no verified certificate, its controller
/// is not in the search's basis, or it is not a searched one). The portfolio keeps only its
/// best form's certificate: when a tube or an exponential barrier beats the SOS form with the
/// controller the SOS search found, that controller is the start, at [`KAPPA_WITHOUT_SDP`]
/// (without it every other class ran the full cold search). One with the case's own
/// controller (the tube before the SOS search, or in place of it) offers none: a short
/// search from the case's controller is not the cold search it would replace.
fn start_of(case: &Case, job: &SubsystemJob, r: &SynthesisReport) -> Option<WarmStart> {
    let SynthesisOutcome::Verified { certificate } = &r.outcome else {
        return None;
    };
    let settings = &job.settings;
    if certificate.method != CertificateMethod::Sos
        && job.start_controller().ok().flatten().as_ref() == Some(&certificate.controller)
    {
        return None;
    }
    let states: Vec<Var> = case.subsystem.states.iter().map(|s| Var::new(s)).collect();
    let kappa = match (&certificate.sdp, certificate.method) {
        (Some(s), _) => s.sum_form.kappa_bar,
        (None, CertificateMethod::Sos | CertificateMethod::Cegis) => certificate.sum_form.kappa_bar,
        (None, _) => KAPPA_WITHOUT_SDP,
    };
    WarmStart::of(
        &certificate.controller,
        &states,
        settings.controller_degree,
        kappa,
    )
}

/// Gives every non-leader job the start of its nearest leader (`leader_reports[i]`: the
/// result of leader `plan.leaders[i]`, if it was solved); a leader without a usable result
/// gives none.
pub fn apply(
    case: &Case,
    plan: &Plan,
    jobs: &mut [SubsystemJob],
    leader_reports: &[Option<&SynthesisReport>],
) {
    let starts: Vec<Option<WarmStart>> = leader_reports
        .iter()
        .zip(&plan.leaders)
        .map(|(r, &l)| r.and_then(|r| start_of(case, &jobs[l], r)))
        .collect();
    for (k, job) in jobs.iter_mut().enumerate() {
        if plan.leaders.binary_search(&k).is_ok() {
            continue;
        }
        job.settings.warm_starts = plan.nearest[k]
            .iter()
            .filter_map(|&i| starts.get(i).cloned().flatten())
            .collect();
    }
}

#[cfg(test)]
mod tests {
    use super::{distance, start_of, KAPPA_WITHOUT_SDP};
    use smallgain_barrier::{synthesize, CertificateMethod, SubsystemJob, SynthesisOutcome};
    use smallgain_barrier::{SynthesisSettings, WarmStart};
    use smallgain_model::{case_file, ControllerMethod};

    /// A leader's SOS certificate gives its controller at its SDP's κ̄; the same as a tube
    /// gives it at the search's κ̄ when it is not the case's controller, and nothing when it is.
    #[test]
    fn a_leader_won_by_another_form_gives_a_searched_controller_only() {
        let text = include_str!("../../examples/room-heterogeneous.toml");
        let case = case_file::parse(text, "room-heterogeneous.toml").expect("parses");
        let job = SubsystemJob::from_case(&case, 0, &SynthesisSettings::default());
        let fixed = SynthesisSettings {
            method: ControllerMethod::Fixed,
            ..Default::default()
        };
        let p = job.problem().expect("problem");
        let r = synthesize(&p, &fixed, job.start_controller().expect("controller"));
        let SynthesisOutcome::Verified { certificate } = &r.outcome else {
            panic!("room 0 not verified: {:?}", r.outcome);
        };
        let kappa = certificate.sdp.as_ref().expect("SDP").sum_form.kappa_bar;
        let sos = start_of(&case, &job, &r).expect("an SOS leader gives a start");
        assert_eq!(sos.kappa_bar, kappa);
        let as_tube = |controller: Vec<smallgain_poly::Poly>| {
            let mut t = r.clone();
            if let SynthesisOutcome::Verified { certificate } = &mut t.outcome {
                certificate.method = CertificateMethod::Tube;
                certificate.sdp = None;
                certificate.controller = controller;
            }
            t
        };
        let case_controller = certificate.controller.clone();
        assert!(start_of(&case, &job, &as_tube(case_controller.clone())).is_none());
        let searched: Vec<_> = case_controller.iter().map(|k| k.scale(0.9)).collect();
        let start = start_of(&case, &job, &as_tube(searched.clone())).expect("a start");
        let states = [smallgain_poly::Var::new("T")];
        let want = WarmStart::of(&searched, &states, 1, KAPPA_WITHOUT_SDP).expect("in the basis");
        assert_eq!(start, want);
    }

    #[test]
    fn relative_max_distance() {
        assert_eq!(distance(&[1.0, 2.0], &[1.0, 2.0]), 0.0);
        assert!((distance(&[1.0, 2.0], &[1.1, 2.0]) - 0.1 / 1.1).abs() < 1e-15);
        assert_eq!(distance(&[0.0], &[0.0]), 0.0);
    }
}
