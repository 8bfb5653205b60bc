//! One subsystem's synthesis as a self-contained, portable job: what a worker process (or the
//! in-process executor) receives, and what keys the result cache.
//!
//! A job holds a *canonical single-subsystem case*: the subsystem template with subsystem `i`'s
//! parameter values fixed, no heterogeneity, a one-node network, the regions and the safety task
//! — plus the synthesis settings. Two subsystems with the same problem give byte-identical jobs
//! (up to `subsystem`, which is informational and not hashed).

use super::problem::{CsbcProblem, ProblemError};
use super::synthesis::{synthesize, SynthesisOutcome, SynthesisReport, SynthesisSettings};
use serde::{Deserialize, Serialize};
use smallgain_model::{Case, ControllerMethod, Heterogeneity, Network, Topology, Unconnected};
use smallgain_poly::{Poly, Var};

/// A synthesis job for one subsystem (or one class of identical subsystems).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubsystemJob {
    /// The subsystem this job was built for (the class representative); not part of the key.
    pub subsystem: usize,
    /// The canonical one-subsystem case (parameters fixed).
    pub case: Case,
    /// Synthesis settings, including the gain budget.
    pub settings: SynthesisSettings,
}

/// Errors of a job that are the input's fault (not an answer like "no certificate").
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JobError {
    /// A deserialised job's expressions do not parse.
    #[error("subsystem {subsystem}: job does not decode: {source}")]
    Decode {
        /// Subsystem index.
        subsystem: usize,
        /// Which expression does not parse back.
        source: smallgain_model::RestoreError,
    },
    /// The problem could not be formed.
    #[error("subsystem {subsystem}: {source}")]
    Problem {
        /// Subsystem index.
        subsystem: usize,
        /// Why.
        source: ProblemError,
    },
    /// The case is outside what `method = cegis` handles (multiplicative noise, unbounded
    /// sets, …).
    #[error("subsystem {subsystem}: method cegis: {source}")]
    Cegis {
        /// Subsystem index.
        subsystem: usize,
        /// Why.
        source: super::cegis::CegisError,
    },
    /// The case's controller is not a polynomial in the states.
    #[error("subsystem {subsystem}: controller: {reason}")]
    Controller {
        /// Subsystem index.
        subsystem: usize,
        /// Why.
        reason: String,
    },
}

/// SHA-256 (lowercase hex) of canonical job bytes: [`SubsystemJob::content_key`] of the job
/// they encode.
pub fn key_of(canonical: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(canonical)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

impl SubsystemJob {
    /// The job of subsystem `i` of `case`. Internal inputs that no neighbour of `i` feeds (a
    /// grid's boundary) become parameters with the template's `unconnected` value, or stay
    /// free in `W` for `unconnected = "free"`.
    pub fn from_case(case: &Case, i: usize, settings: &SynthesisSettings) -> SubsystemJob {
        let mut one = case.clone();
        one.subsystem.parameters = case.parameters_for(i);
        let t = &mut one.subsystem;
        let per = t.outputs_text.len().max(1);
        let fed = smallgain_model::in_degree(&case.network, i).saturating_mul(per);
        if let Some(Unconnected::Value(v)) = t.unconnected {
            if fed < t.internal_inputs.len() {
                for w in t.internal_inputs.split_off(fed) {
                    t.parameters.insert(w, v);
                }
            }
        }
        one.heterogeneity = Heterogeneity::default();
        one.require = None;
        // How long a run may search is not part of the problem: never in a job or its key.
        one.synthesis.budget = None;
        // The simulation model is not what is certified: it never enters a job or its key.
        one.simulation = None;
        one.network = Network {
            count: 1,
            topology: Topology::Ring,
        };
        SubsystemJob {
            subsystem: i,
            case: one,
            settings: settings.clone(),
        }
    }

    /// The canonical encoding of the job: the JSON of the case and the settings (floats
    /// printed shortest-round-trip, maps in key order; `subsystem` left out). Two jobs with
    /// equal canonical bytes pose the same problem; this is the key material the cache stores.
    pub fn canonical_bytes(&self) -> Vec<u8> {
        serde_json::to_vec(&(&self.case, &self.settings))
            .unwrap_or_else(|e| format!("unserialisable job: {e}").into_bytes())
    }

    /// Content key: SHA-256 (lowercase hex, 64 digits) of [`Self::canonical_bytes`]. Jobs and
    /// results carry it, the worker echoes the key of the job it solved, and the cache files
    /// are named by it.
    pub fn content_key(&self) -> String {
        key_of(&self.canonical_bytes())
    }

    /// A relative size of the job (for largest-first scheduling): the number of monomials of
    /// the barrier's degree in the states and internal inputs, the dimension that drives the
    /// SOS programs' Gram blocks. Only the order matters.
    pub fn size_hint(&self) -> u64 {
        let n =
            (self.case.subsystem.states.len() + self.case.subsystem.internal_inputs.len()) as u64;
        let d = self.settings.barrier_degree as u64;
        // C(n + d, d), exact in u64 for every size a case file can hold.
        (1..=d).fold(1u64, |acc, k| acc.saturating_mul(n + k) / k)
    }

    /// Re-parses the case's expression trees; a job that was deserialised must call this
    /// (serialisation keeps only the source text). Idempotent.
    pub fn restore(&mut self) -> Result<(), JobError> {
        self.case
            .restore_expressions()
            .map_err(|source| JobError::Decode {
                subsystem: self.subsystem,
                source,
            })
    }

    /// The case's controller (for `fixed` and as the search start), as polynomials.
    pub fn start_controller(&self) -> Result<Option<Vec<Poly>>, JobError> {
        let Some(exprs) = &self.case.synthesis.controller else {
            return Ok(None);
        };
        let params = &self.case.subsystem.parameters;
        exprs
            .iter()
            .map(|e| {
                e.to_poly(
                    &|n| Some(Var::new(n)).filter(|_| !params.contains_key(n)),
                    &|n| params.get(n).copied(),
                )
                .map_err(|err| JobError::Controller {
                    subsystem: self.subsystem,
                    reason: err.to_string(),
                })
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    /// The concrete problem (with `method = cegis` the dynamics may be non-polynomial).
    pub fn problem(&self) -> Result<CsbcProblem, ProblemError> {
        let mut p = if self.settings.method == ControllerMethod::Cegis {
            CsbcProblem::from_case_expr(&self.case, 0)?
        } else {
            CsbcProblem::from_case(&self.case, 0)?
        };
        p.index = self.subsystem;
        Ok(p)
    }

    /// Runs the job: builds the problem, runs the portfolio of certificate forms the case
    /// selects ([`crate::forms`]), verifies. A problem that admits no
    /// certificate (e.g. overlapping initial and unsafe sets) is an answer, not an error.
    pub fn solve(&self) -> Result<SynthesisReport, JobError> {
        let problem = match self.problem() {
            Ok(p) => p,
            Err(ProblemError::Infeasible(reason)) => {
                return Ok(SynthesisReport {
                    subsystem: self.subsystem,
                    outcome: SynthesisOutcome::NoCertificate { reason },
                    solves: 0,
                    synthesis_seconds: 0.0,
                    verification_seconds: 0.0,
                })
            }
            Err(source) => {
                return Err(JobError::Problem {
                    subsystem: self.subsystem,
                    source,
                })
            }
        };
        let start = self.start_controller()?;
        let forms = super::forms::for_job(
            &self.case.synthesis.forms,
            self.settings.effort,
            problem.verification_variables(),
        );
        // CEGIS has no degree ladder: one run, whatever the effort.
        let effort = match self.settings.method {
            ControllerMethod::Cegis => super::synthesis::Effort::Configured,
            _ => self.settings.effort,
        };
        let grid = super::forms::grid::GridSettings::with_cells(
            self.case.synthesis.grid_cells,
            problem.states.len(),
        );
        super::forms::solve_portfolio(&problem, &forms, start, effort, &grid, |start, effort| {
            if self.settings.method == ControllerMethod::Cegis {
                return super::cegis::synthesize(&problem, &self.settings, start).map_err(
                    |source| JobError::Cegis {
                        subsystem: self.subsystem,
                        source,
                    },
                );
            }
            let settings = SynthesisSettings {
                effort,
                ..self.settings.clone()
            };
            Ok(synthesize(&problem, &settings, start))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_model::case_file;

    #[test]
    fn identical_subsystems_have_identical_keys_and_round_trip() {
        let text = include_str!("../../../examples/room-heterogeneous.toml");
        let case = case_file::parse(text, "room-heterogeneous.toml").expect("parses");
        let st = SynthesisSettings::default();
        let a = SubsystemJob::from_case(&case, 0, &st);
        let b = SubsystemJob::from_case(&case, 1, &st);
        assert_ne!(a.content_key(), b.content_key(), "different parameters");
        let mut a2 = SubsystemJob::from_case(&case, 0, &st);
        a2.subsystem = 5;
        assert_eq!(a.content_key(), a2.content_key(), "index is not hashed");
        let json = serde_json::to_string(&a).expect("serialises");
        let mut back: SubsystemJob = serde_json::from_str(&json).expect("deserialises");
        back.restore().expect("re-parses");
        assert_eq!(back, a);
        assert_eq!(back.content_key(), a.content_key());
        assert_eq!(a.content_key().len(), 64);
        assert_eq!(a.content_key(), key_of(&a.canonical_bytes()));
    }

    #[test]
    fn the_key_is_sha256_of_the_canonical_bytes() {
        // FIPS 180-2 test vector.
        assert_eq!(
            key_of(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn unfed_internal_inputs_become_the_unconnected_value() {
        let text = include_str!("../../../examples/room-grid.toml");
        let case = case_file::parse(text, "room-grid.toml").expect("parses");
        let st = SynthesisSettings::default();
        // Node 0 is a corner (down, right), node 1 an edge room, node 31 inside.
        let corner = SubsystemJob::from_case(&case, 0, &st);
        assert_eq!(corner.case.subsystem.internal_inputs, ["w1", "w2"]);
        assert_eq!(corner.case.subsystem.parameters.get("w3"), Some(&20.0));
        assert_eq!(corner.case.subsystem.parameters.get("w4"), Some(&20.0));
        let p = corner.problem().expect("problem");
        assert_eq!(p.internal.len(), 2);
        assert_eq!(p.w_box.bounds.len(), 2);
        let edge = SubsystemJob::from_case(&case, 1, &st);
        assert_eq!(edge.case.subsystem.internal_inputs, ["w1", "w2", "w3"]);
        let inner = SubsystemJob::from_case(&case, 31, &st);
        assert_eq!(inner.case.subsystem.internal_inputs.len(), 4);
        assert!(!inner.case.subsystem.parameters.contains_key("w4"));
    }
}
