//! The cost policy of a job: how much a class's certificate is worth spending on beyond the
//! configured one. Set per job ([`super::SynthesisSettings::effort`]): by the coordinator's
//! passes in a safety run (effort follows the class's share of the network bound), from the
//! class's size ([`Effort::for_class`]) in spec runs and robust boxes; the worker decides from
//! it and the problem's size whether the SOS form climbs its degree ladder
//! ([`Effort::climbs_ladder`], [`super::ladder`]) and whether the default portfolio runs the
//! exponential barrier's search ([`Effort::runs_exp`], [`crate::forms::for_job`]).

use serde::{Deserialize, Serialize};

/// Classes with fewer members than this get [`Effort::Configured`]: the SOS form's degree
/// ladder costs SDP and proof time per class (a degree-10 rung ≈ 1–2 s) and the exponential
/// barrier's search up to seconds per class. Both pay off where a class's bound counts many
/// times in the union bound (the embedded room's one class of 1000), not for a network of
/// distinct rooms (one member each).
pub const FULL_EFFORT_MIN_MEMBERS: usize = 10;

/// The ladder climbs above the configured degree only where the decrease condition's
/// verification has at most this many variables (states, internal inputs, uncertain
/// parameters): its proof (branch and bound over the original variables) grows steeply with
/// degree × dimension — a grid room (1 state, 4 neighbours) at degree 8 took minutes.
pub const LADDER_MAX_VARIABLES: usize = 3;

/// The default portfolio runs the exponential barrier's search only where its decrease
/// condition has at most this many variables: the search proves candidates by branch and
/// bound over them, and on a grid room with 4 neighbours (5 variables) it spent 8–27 s per
/// class and proved none, while rooms with 3 neighbours (4 variables) take ≈ 1.4 s.
pub const EXP_MAX_VARIABLES: usize = 4;

/// How much a job may spend beyond the configured certificate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Effort {
    /// The configured barrier degree only, and the default portfolio without the exponential
    /// barrier (a form the case lists explicitly still runs).
    Configured,
    /// The degree ladder (where the problem is small enough and a target is set) and the
    /// exponential barrier in the default portfolio.
    #[default]
    Full,
}

impl Effort {
    /// The effort of a class of `members` identical subsystems.
    pub fn for_class(members: usize) -> Effort {
        if members < FULL_EFFORT_MIN_MEMBERS {
            Effort::Configured
        } else {
            Effort::Full
        }
    }

    /// Whether the SOS form climbs above the configured degree, for a decrease condition
    /// whose proof has `variables` variables.
    pub fn climbs_ladder(self, variables: usize) -> bool {
        self == Effort::Full && variables <= LADDER_MAX_VARIABLES
    }

    /// Whether the default portfolio (no forms listed) runs the exponential barrier, for a
    /// decrease condition whose proof has `variables` variables.
    pub fn runs_exp(self, variables: usize) -> bool {
        self == Effort::Full && variables <= EXP_MAX_VARIABLES
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_class_size_and_the_dimension_decide() {
        assert_eq!(Effort::for_class(1), Effort::Configured);
        assert_eq!(
            Effort::for_class(FULL_EFFORT_MIN_MEMBERS - 1),
            Effort::Configured
        );
        assert_eq!(Effort::for_class(FULL_EFFORT_MIN_MEMBERS), Effort::Full);
        assert!(Effort::Full.climbs_ladder(LADDER_MAX_VARIABLES));
        assert!(!Effort::Full.climbs_ladder(LADDER_MAX_VARIABLES + 1));
        assert!(!Effort::Configured.climbs_ladder(1));
        assert!(Effort::Full.runs_exp(EXP_MAX_VARIABLES) && !Effort::Configured.runs_exp(1));
        assert!(!Effort::Full.runs_exp(EXP_MAX_VARIABLES + 1));
    }
}
