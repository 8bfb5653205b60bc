//! The subcommands `main` dispatches to, one file each. No command imports another: what
//! they share lives in `crate::case_input`, `crate::pipeline`, `crate::exit`, `crate::recheck`,
//! `crate::evidence` and the report modules.

pub mod agent;
pub mod bench;
pub mod check;
pub mod csbc;
pub mod export;
pub mod run;
pub mod simulate;
pub mod verify;
pub mod worker;
