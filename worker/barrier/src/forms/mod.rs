//! Certificate forms beyond the paper's polynomial barrier, and the portfolio that picks among
//! them. Each form certifies one subsystem against internal inputs anywhere in `W` and bounds
//! the probability that the subsystem (stopped at the network's first violation) reaches its
//! unsafe set within the horizon, so the network's union bound (docs/soundness.md) takes any of
//! them.
//!
//! - `sos`: the paper's Lemma 6.1 polynomial barrier ([`crate::synthesis`]).
//! - `tube`: an interval-proved invariant box plus the Gaussian tail over the noise draws
//!   ([`tube`]).
//! - `exp`: the exponential barrier `B = exp(q)` with the closed-form Gaussian moment
//!   generating function ([`exp`], searched by [`exp::search`]).
//!
//! The portfolio tries the forms cheapest first (`tube`, `exp`, then `sos`) and keeps the
//! smallest verified bound.

pub mod cegis;
pub mod certified;
pub mod exp;
pub mod grid;
pub mod sos;
pub mod tube;

use crate::certificate::{Certificate, CertificateMethod};
use crate::kushner::{KushnerBound, KushnerCase};
use crate::problem::CsbcProblem;
use crate::sum_to_max::{MaxForm, SumForm};
use crate::synthesis::{subsystem_bound, Effort, SynthesisOutcome, SynthesisReport};
use serde::{Deserialize, Serialize};
use smallgain_poly::Poly;
use std::fmt;
use std::str::FromStr;
use std::time::Instant;
use tube::{synthesize_tube, tube_bound, TubeProof, TubeSettings};

/// One certificate form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Form {
    /// An invariant box proved by interval arithmetic, plus the Gaussian tail.
    Tube,
    /// The exponential barrier `exp(q)` with the closed-form Gaussian MGF.
    Exp,
    /// The paper's polynomial SOS barrier (Lemma 6.1).
    Sos,
    /// The time-varying grid barrier: the worst-case dynamic programme, proved (1–3 states).
    Grid,
}

impl Form {
    /// Every form, cheapest first (the order the portfolio tries them).
    pub const ALL: [Form; 4] = [Form::Tube, Form::Exp, Form::Sos, Form::Grid];

    /// The form's name as `--forms` and `[synthesis] forms` spell it.
    pub fn name(self) -> &'static str {
        match self {
            Form::Tube => "tube",
            Form::Exp => "exp",
            Form::Sos => "sos",
            Form::Grid => "grid",
        }
    }
}

impl fmt::Display for Form {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A form name that is not one of [`Form::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown certificate form `{0}`; expected one of: tube, exp, sos, grid")]
pub struct UnknownForm(pub String);

impl FromStr for Form {
    type Err = UnknownForm;
    fn from_str(s: &str) -> Result<Form, UnknownForm> {
        Form::ALL
            .into_iter()
            .find(|f| f.name() == s.trim())
            .ok_or_else(|| UnknownForm(s.trim().to_string()))
    }
}

/// Parses a comma-separated list (`"sos"`, `"tube,sos"`) into the forms in portfolio order,
/// without duplicates.
pub fn parse_forms(list: &str) -> Result<Vec<Form>, UnknownForm> {
    let mut out: Vec<Form> = list
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(Form::from_str)
        .collect::<Result<_, _>>()?;
    out.sort();
    out.dedup();
    if out.is_empty() {
        return Err(UnknownForm(list.to_string()));
    }
    Ok(out)
}

/// The forms a case selects (`[synthesis] forms`; empty: every form), in portfolio order.
pub fn selected(names: &[String]) -> Result<Vec<Form>, UnknownForm> {
    if names.is_empty() {
        return Ok(Form::ALL.to_vec());
    }
    parse_forms(&names.join(","))
}

/// `forms` without `drop`, in the same order.
pub fn without(forms: &[Form], drop: Form) -> Vec<Form> {
    forms.iter().copied().filter(|f| *f != drop).collect()
}

/// The names of `forms`, as `[synthesis] forms` lists them.
pub fn names(forms: &[Form]) -> Vec<String> {
    forms.iter().map(|f| f.name().to_string()).collect()
}

/// The forms a job runs: the ones its case lists, or — when it lists none — the default
/// portfolio for the job's effort: every form at [`Effort::Full`] (without the exponential
/// barrier unless [`Effort::runs_exp`] for a decrease proof over `variables` variables); the
/// tube and the polynomial barrier at [`Effort::Configured`] (the grid's table costs about as
/// much as a degree ladder, so it goes where the bound is: a class whose contribution
/// matters). A list that does not parse (the case file rejects unknown names) counts as none
/// listed.
pub fn for_job(names: &[String], effort: Effort, variables: usize) -> Vec<Form> {
    match selected(names) {
        Ok(forms) if !names.is_empty() => forms,
        _ if effort == Effort::Configured => without(&without(&Form::ALL, Form::Exp), Form::Grid),
        _ if effort.runs_exp(variables) => Form::ALL.to_vec(),
        _ => without(&Form::ALL, Form::Exp),
    }
}

/// A certificate's subsystem bound at the problem's horizon: the tube's tail bound for a tube,
/// the table's value at that horizon for a grid (its table proved on receipt:
/// [`grid::certificate::bound_at`]), Theorem 3.3 on the proved sum form otherwise.
pub fn certificate_bound(p: &CsbcProblem, c: &Certificate) -> KushnerBound {
    match (&c.method, &c.tube) {
        (CertificateMethod::Tube, Some(t)) => match tube_bound(p, t.radius) {
            Ok((_, _, value)) => KushnerBound {
                value,
                case: KushnerCase::Tube,
            },
            Err(_) => KushnerBound {
                value: 1.0,
                case: KushnerCase::Trivial,
            },
        },
        (CertificateMethod::Tube, None) => KushnerBound {
            value: 1.0,
            case: KushnerCase::Trivial,
        },
        (CertificateMethod::Grid, _) => match &c.grid {
            Some(g) => grid::certificate::bound_at(p, g, p.horizon),
            None => KushnerBound {
                value: 1.0,
                case: KushnerCase::Trivial,
            },
        },
        _ => subsystem_bound(p, c.eta, &c.sum_form),
    }
}

/// Checks that the names `found` (entry `k`'s name at the JSON path `{path}[k]{suffix}` of the
/// certificate) are exactly `expected`, in that order, each once: a certificate field that
/// names variables is matched by name, never paired by position with what it does not name.
pub fn same_names(
    path: &str,
    suffix: &str,
    found: &[&str],
    expected: &[String],
) -> Result<(), String> {
    let list = |v: &[&str]| {
        v.iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let want: Vec<&str> = expected.iter().map(String::as_str).collect();
    for (k, n) in found.iter().enumerate() {
        if found[..k].contains(n) {
            return Err(format!("{path}[{k}]{suffix}: `{n}` is listed twice"));
        }
        match want.get(k) {
            Some(w) if w == n => {}
            Some(w) if want.contains(n) => {
                return Err(format!(
                    "{path}[{k}]{suffix}: `{n}` where the subsystem's entry {k} is `{w}` (expected {} in this order)",
                    list(&want)
                ))
            }
            _ => {
                return Err(format!(
                    "{path}[{k}]{suffix}: `{n}` is not one of the subsystem's {}",
                    list(&want)
                ))
            }
        }
    }
    if found.len() < want.len() {
        return Err(format!(
            "{path}: {} entries, the subsystem has {} ({}; `{}` missing)",
            found.len(),
            want.len(),
            list(&want),
            want[found.len()]
        ));
    }
    Ok(())
}

/// Every field of a received or stored certificate that names (or is indexed by) the
/// subsystem's variables, checked against the problem ([`same_names`]; paths relative to the
/// certificate): one controller component per input, the centring's states, the tube's states.
/// `Err`: the first mismatch, with its JSON path.
pub fn check_names(p: &CsbcProblem, c: &Certificate) -> Result<(), String> {
    if c.controller_text.len() != p.inputs.len() {
        return Err(format!(
            "certificate.controller_text: {} component(s), the subsystem has {} input(s) ({})",
            c.controller_text.len(),
            p.inputs.len(),
            p.inputs
                .iter()
                .map(|u| format!("`{}`", u.name()))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let states: Vec<String> = p.states.iter().map(|v| v.name()).collect();
    if !c.centring.is_empty() {
        let found: Vec<&str> = c.centring.iter().map(|a| a.state.as_str()).collect();
        same_names("certificate.proof.centring", ".state", &found, &states)?;
    }
    if let Some(t) = &c.tube {
        let found: Vec<&str> = t.tube.iter().map(|e| e.0.as_str()).collect();
        same_names("certificate.proof.tube", "[0]", &found, &states)?;
    }
    if let Some(g) = &c.grid {
        let found: Vec<&str> = g.states.iter().map(String::as_str).collect();
        same_names("certificate.proof.states", "", &found, &states)?;
    }
    Ok(())
}

/// A proved tube in the certificate shape the report and `verify` read: method `tube`, the
/// barrier fields placeholders (`B = 0`, no gain), the proof in `tube`.
pub fn tube_certificate(p: &CsbcProblem, controller: Vec<Poly>, t: TubeProof) -> Certificate {
    let bound = KushnerBound {
        value: t.bound,
        case: KushnerCase::Tube,
    };
    Certificate {
        subsystem: p.index,
        barrier: Poly::zero(),
        barrier_text: "0".into(),
        centring: Vec::new(),
        barrier_centred_text: String::new(),
        barrier_centred: Poly::zero(),
        controller_text: t.controller_text.clone(),
        controller,
        eta: 0.0,
        beta: 1.0,
        alpha: 0.0,
        sum_form: SumForm {
            kappa_bar: 0.0,
            rho_bar: 0.0,
            c_bar: 0.0,
        },
        max_form: MaxForm::PLACEHOLDER,
        gain: 0.0,
        bound,
        solver: crate::certificate::SolverEvidence::none(tube::certificate::TUBE_SOLVER),
        verification: t.verification.clone(),
        method: CertificateMethod::Tube,
        cegis: None,
        sdp: None,
        certified_event: crate::exit::event_from(p, CertificateMethod::Tube, &t.verification),
        tube: Some(t),
        grid: None,
    }
}

/// A verified bound at or below this ends the portfolio early: no later form could matter
/// for any network a case file can describe.
pub const NEGLIGIBLE: f64 = 1e-30;

/// The portfolio: the tube (cheapest) with the case's controller, then `sos` (the paper's
/// method, run by `sos` with a start controller and an effort), then the tube with the
/// controller `sos` found, then the exponential barrier once (with `sos`'s controller, or the
/// case's when `sos` does not run or finds none), then (see below) `sos` at full effort; the
/// smallest verified bound wins. `forms`
/// restricts which run; a bound ≤ [`NEGLIGIBLE`] skips the forms after it.
///
/// With the tube in the portfolio, `sos` first runs at [`Effort::Configured`] (no degree
/// ladder): the tube or the exponential barrier with its controller is often negligible, and
/// the ladder's high-degree rungs (seconds) would be spent on a certificate that loses. Only
/// when neither is, and the job's `effort` is [`Effort::Full`], does `sos` run again at full
/// effort after them, started from the controller it found (and only where the ladder can climb, [`Effort::climbs_ladder`]).
///
/// Last, the grid form (where it applies: 1–3 states, polynomial dynamics, additive noise)
/// with the winning certificate's controller (the case's when none won), whatever the bound
/// so far: the grid's value is the worst-case dynamic programme's, often far below a
/// negligible tube's.
pub fn solve_portfolio<E>(
    p: &CsbcProblem,
    forms: &[Form],
    start: Option<Vec<Poly>>,
    effort: Effort,
    grid_settings: &grid::GridSettings,
    sos: impl FnMut(Option<Vec<Poly>>, Effort) -> Result<SynthesisReport, E>,
) -> Result<SynthesisReport, E> {
    let case_controller = start.clone().or_else(|| p.inputs.is_empty().then(Vec::new));
    let best = solve_others(p, forms, start, effort, sos)?;
    if !forms.contains(&Form::Grid) || !(1..=3).contains(&p.states.len()) {
        return Ok(best);
    }
    let controller = match best.outcome.certificate() {
        Some(c) => Some(c.controller.clone()),
        None => case_controller,
    };
    let Some(controller) = controller else {
        return Ok(best);
    };
    match try_grid(p, controller, grid_settings) {
        Ok(g)
            if best.outcome.certificate().is_none() || g.outcome.bound() < best.outcome.bound() =>
        {
            Ok(g)
        }
        Err(e)
            if best.outcome.certificate().is_none() && !forms.iter().any(|f| *f != Form::Grid) =>
        {
            Ok(SynthesisReport {
                outcome: SynthesisOutcome::NoCertificate { reason: e },
                ..best
            })
        }
        _ => Ok(best),
    }
}

/// The grid form with `controller` ([`grid::synthesize_proved`]).
fn try_grid(
    p: &CsbcProblem,
    controller: Vec<Poly>,
    st: &grid::GridSettings,
) -> Result<SynthesisReport, String> {
    let t0 = Instant::now();
    let (g, proof) = grid::synthesize_proved(p, &controller, st).map_err(|e| e.to_string())?;
    let secs = t0.elapsed().as_secs_f64();
    let ver = grid::certificate::verification(&proof, p.horizon, secs);
    Ok(SynthesisReport {
        subsystem: p.index,
        outcome: SynthesisOutcome::Verified {
            certificate: Box::new(grid::certificate::grid_certificate(p, controller, g, ver)),
        },
        solves: 0,
        synthesis_seconds: secs,
        verification_seconds: 0.0,
    })
}

/// The portfolio without the grid form (see [`solve_portfolio`]).
fn solve_others<E>(
    p: &CsbcProblem,
    forms: &[Form],
    start: Option<Vec<Poly>>,
    effort: Effort,
    mut sos: impl FnMut(Option<Vec<Poly>>, Effort) -> Result<SynthesisReport, E>,
) -> Result<SynthesisReport, E> {
    let tube_on = forms.contains(&Form::Tube);
    let exp_on = forms.contains(&Form::Exp);
    let try_exp = |controller: Vec<Poly>| -> Result<SynthesisReport, String> {
        let t0 = Instant::now();
        let c = exp::search::synthesize_exp(p, &controller, &exp::search::ExpSettings::default())
            .map_err(|e| e.to_string())?;
        Ok(SynthesisReport {
            subsystem: p.index,
            outcome: SynthesisOutcome::Verified {
                certificate: Box::new(c),
            },
            solves: 0,
            synthesis_seconds: t0.elapsed().as_secs_f64(),
            verification_seconds: 0.0,
        })
    };
    let try_tube = |controller: Vec<Poly>| -> Result<SynthesisReport, String> {
        let t0 = Instant::now();
        let t =
            synthesize_tube(p, &controller, &TubeSettings::default()).map_err(|e| e.to_string())?;
        let secs = t0.elapsed().as_secs_f64();
        Ok(SynthesisReport {
            subsystem: p.index,
            outcome: SynthesisOutcome::Verified {
                certificate: Box::new(tube_certificate(p, controller, t)),
            },
            solves: 0,
            synthesis_seconds: secs,
            verification_seconds: 0.0,
        })
    };
    let mut best: Option<SynthesisReport> = None;
    let mut why = String::from("no form selected");
    let keep = |r: SynthesisReport, best: &mut Option<SynthesisReport>| {
        let better = match best {
            None => true,
            Some(b) => {
                let (rv, bv) = (
                    r.outcome.certificate().is_some(),
                    b.outcome.certificate().is_some(),
                );
                (rv && !bv) || (rv == bv && r.outcome.bound() < b.outcome.bound())
            }
        };
        if better {
            *best = Some(r);
        }
    };
    if tube_on {
        let controller = start.clone().or_else(|| p.inputs.is_empty().then(Vec::new));
        match controller.map(try_tube) {
            Some(Ok(r)) => keep(r, &mut best),
            Some(Err(e)) => why = e,
            None => why = "tube form: no controller given to start from".into(),
        }
    }
    // Decided on the tube alone: the tube with `sos`'s controller is often far better than
    // either, so a good exponential barrier does not skip `sos`.
    let negligible = |best: &Option<SynthesisReport>| {
        best.as_ref()
            .is_some_and(|b| b.outcome.certificate().is_some() && b.outcome.bound() <= NEGLIGIBLE)
    };
    let case_controller = start.clone().or_else(|| p.inputs.is_empty().then(Vec::new));
    // The tube with a controller `sos` found (when the tube is in the portfolio).
    let tube_with = |c: &[Poly], best: &mut Option<SynthesisReport>| {
        if !tube_on {
            return;
        }
        if let Ok(t) = try_tube(c.to_vec()) {
            keep(t, best);
        }
    };
    let sos_on = forms.contains(&Form::Sos);
    // The exponential barrier's search (up to a few seconds) runs once per class: with the
    // controller `sos` found when `sos` runs and gives one, else with the case's controller;
    // and not at all once a form has proved a negligible bound.
    let mut exp_with =
        |controller: Option<Vec<Poly>>, best: &mut Option<SynthesisReport>| match controller
            .map(try_exp)
        {
            Some(Ok(r)) => keep(r, best),
            Some(Err(e)) if best.is_none() => why = e,
            Some(Err(_)) => {}
            None if best.is_none() => why = "exp form: no controller given to start from".into(),
            None => {}
        };
    if sos_on && !negligible(&best) {
        let climbs = effort.climbs_ladder(p.verification_variables());
        let first = if tube_on && climbs {
            Effort::Configured
        } else {
            effort
        };
        let r = sos(start.clone(), first)?;
        let found = r.outcome.certificate().map(|c| c.controller.clone());
        keep(r, &mut best);
        if let Some(c) = &found {
            tube_with(c, &mut best);
        }
        if exp_on && !negligible(&best) {
            exp_with(found.clone().or(case_controller), &mut best);
        }
        if first != effort && !negligible(&best) {
            let r = sos(found.clone().or(start), effort)?;
            let again = r.outcome.certificate().map(|c| c.controller.clone());
            keep(r, &mut best);
            if let Some(c) = again.filter(|c| Some(c) != found.as_ref()) {
                tube_with(&c, &mut best);
            }
        }
    } else if exp_on && !negligible(&best) {
        exp_with(case_controller, &mut best);
    }
    Ok(best.unwrap_or(SynthesisReport {
        subsystem: p.index,
        outcome: SynthesisOutcome::NoCertificate { reason: why },
        solves: 0,
        synthesis_seconds: 0.0,
        verification_seconds: 0.0,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_parse_in_portfolio_order() {
        assert_eq!(parse_forms("sos").unwrap(), vec![Form::Sos]);
        assert_eq!(
            parse_forms("sos, tube").unwrap(),
            vec![Form::Tube, Form::Sos]
        );
        assert_eq!(parse_forms("tube,tube").unwrap(), vec![Form::Tube]);
        assert_eq!(
            parse_forms("sos,exp,tube").unwrap(),
            vec![Form::Tube, Form::Exp, Form::Sos]
        );
        assert!(parse_forms("expo").is_err());
        assert!(parse_forms("").is_err());
    }

    #[test]
    fn a_case_file_accepts_every_form_by_name() {
        let names: Vec<&str> = Form::ALL.iter().map(|f| f.name()).collect();
        assert_eq!(names, smallgain_model::case_file::FORMS.to_vec());
    }

    #[test]
    fn the_default_portfolio_follows_the_effort_and_a_list_overrides_it() {
        let all = Form::ALL.to_vec();
        assert_eq!(for_job(&[], Effort::Full, 1), all);
        assert_eq!(
            for_job(&[], Effort::Configured, 1),
            vec![Form::Tube, Form::Sos]
        );
        assert_eq!(
            for_job(&[], Effort::Full, 10_000),
            vec![Form::Tube, Form::Sos, Form::Grid]
        );
        let exp = vec!["exp".to_string()];
        assert_eq!(for_job(&exp, Effort::Configured, 1), vec![Form::Exp]);
        assert_eq!(
            names(&without(&all, Form::Tube)),
            vec!["exp", "sos", "grid"]
        );
    }
}
