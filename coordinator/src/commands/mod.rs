//! The subcommands `main` dispatches to, one file each. No command imports another: what
//! they share lives in `crate::case_input`, `crate::pipeline`, `crate::exit` and the report
//! modules. (`verify` and `simulate` are still `crate::verify_cmd` and `crate::simulate_cmd`.)

pub mod bench;
pub mod check;
pub mod csbc;
pub mod run;
pub mod worker;
