//! The crate's integration tests in one test binary, one module per area (linking is most of a test build).
#![allow(unused_crate_dependencies)] // a test target uses only some of the package's dependencies

mod cut_runs;
mod example_5_5;
mod mona_crosscheck;
mod properties;
