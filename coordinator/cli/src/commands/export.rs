//! `smallgain export --to`: the clap value as the library's [`Target`].

use crate::cli::ExportTarget;
use smallgain::options::ExportTarget as Target;

impl From<ExportTarget> for Target {
    fn from(t: ExportTarget) -> Target {
        match t {
            ExportTarget::Json => Target::Json,
            ExportTarget::Matlab => Target::Matlab,
            ExportTarget::Julia => Target::Julia,
            ExportTarget::Sympy => Target::Sympy,
            ExportTarget::C => Target::C,
        }
    }
}
