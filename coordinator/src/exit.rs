//! How a command ended, and the one place that turns it into the process's exit code.
//!
//! Every command returns `anyhow::Result<Outcome>`; `main` calls [`Outcome::code`] once (an
//! `Err` is an internal error, exit 1, unless it is `crate::case_input::BadInput`, exit 2).
//! The codes are the README's: 0 verified, 1 internal error (or jobs that failed), 2 bad
//! input, 3 no certificate, 4 a certificate failed verification (or a soundness alarm), 5 the
//! proved bound is below the required one (`run --require P`, `require = P`), 6 `verify`
//! cannot read the case file the report names (pass `--case FILE` or `--embedded-case`), 130
//! interrupted, 141 standard output closed by its reader ([`Outcome::STDOUT_CLOSED`], decided
//! in `main` for every command). (`verify` and `simulate` still build their exit codes with
//! the same numbers; the hidden worker process has its own.)

use smallgain_barrier::{SynthesisOutcome, SynthesisReport};

/// The result of a command that ran to an answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outcome {
    /// Everything printed was verified.
    Verified,
    /// Everything printed was verified, but the proved lower bound is below the one the user
    /// required (`run --require P` or the case's `require = P`).
    BelowRequired,
    /// No certificate was found (an answer: the bound is the trivial one).
    NoCertificate,
    /// A certificate failed verification, or simulation contradicts a certified bound.
    Unverified,
    /// The input was rejected (the message, with its location, was printed).
    BadInput,
    /// `verify`: the case file the report names cannot be read, and neither `--case` nor
    /// `--embedded-case` was given (the message names the files tried).
    CaseMissing,
    /// Some jobs failed after every attempt (the rest completed), or the run broke down.
    Failed,
    /// Stopped by Ctrl-C; a partial report was kept.
    Interrupted,
}

impl Outcome {
    /// The process exit code of this outcome.
    pub fn code(self) -> u8 {
        match self {
            Outcome::Verified => 0,
            Outcome::Failed => 1,
            Outcome::BadInput => 2,
            Outcome::NoCertificate => 3,
            Outcome::Unverified => 4,
            Outcome::BelowRequired => 5,
            Outcome::CaseMissing => 6,
            Outcome::Interrupted => 130,
        }
    }

    /// The outcome of a set of synthesis reports: `Unverified` if any certificate failed
    /// verification, else `NoCertificate` if any subsystem has none, else `Verified`.
    pub fn of_reports(reports: &[SynthesisReport]) -> Outcome {
        let one = |r: &SynthesisReport| match r.outcome {
            SynthesisOutcome::Verified { .. } => Outcome::Verified,
            SynthesisOutcome::NoCertificate { .. } => Outcome::NoCertificate,
            SynthesisOutcome::Unverified { .. } => Outcome::Unverified,
        };
        reports
            .iter()
            .map(one)
            .fold(Outcome::Verified, Outcome::worst)
    }

    /// The exit code of an internal error (`Err` from a command).
    pub const INTERNAL: u8 = 1;

    /// The exit code when standard output was closed by its reader before the command had
    /// written everything (`smallgain verify R | head -2`): the command stops at the first
    /// write that fails, quietly, and exits 141 = 128 + SIGPIPE, what a shell reports for a
    /// program killed by SIGPIPE (`yes | head` under `set -o pipefail`). Not 0: the command
    /// stopped before its end (a `verify` cut short has not checked everything), and its own
    /// outcome is unknown. Another write error on stdout (a full disk) is exit 1 with a message.
    pub const STDOUT_CLOSED: u8 = 141;

    /// The more severe of two outcomes (for commands that combine several answers): the
    /// declaration order, `Verified` < `BelowRequired` < `NoCertificate` < `Unverified` <
    /// `BadInput` < `CaseMissing` < `Failed` < `Interrupted` (a run without a certificate exits 3 even when a
    /// bound was required: the more specific answer).
    pub fn worst(self, other: Outcome) -> Outcome {
        self.max(other)
    }
}

#[cfg(test)]
mod tests {
    use super::Outcome;

    #[test]
    fn codes_are_the_documented_ones() {
        let all = [
            (Outcome::Verified, 0),
            (Outcome::Failed, 1),
            (Outcome::BadInput, 2),
            (Outcome::NoCertificate, 3),
            (Outcome::Unverified, 4),
            (Outcome::BelowRequired, 5),
            (Outcome::CaseMissing, 6),
            (Outcome::Interrupted, 130),
        ];
        for (o, c) in all {
            assert_eq!(o.code(), c);
        }
        assert_eq!(
            Outcome::NoCertificate.worst(Outcome::Unverified),
            Outcome::Unverified
        );
        assert_eq!(
            Outcome::BelowRequired.worst(Outcome::NoCertificate),
            Outcome::NoCertificate
        );
        assert_eq!(
            Outcome::Verified.worst(Outcome::BelowRequired),
            Outcome::BelowRequired
        );
        assert_eq!(
            Outcome::Verified.worst(Outcome::NoCertificate),
            Outcome::NoCertificate
        );
    }
}
