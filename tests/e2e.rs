//! The end-to-end tests: one test binary (linking one is most of a test build's time), one
//! module per area. Each runs the real `smallgain` binary, real worker processes and, for
//! `nats`, a real nats-server. Select an area by its module path, e.g.
//! `cargo test --release -p smallgain --test e2e trust::` (slow areas: `nats::`,
//! `fuzz_report::`, `verify_mutation::`, `soundness::`).
#![allow(unused_crate_dependencies)] // a test target uses only some of the package's dependencies

mod common;
mod report_schema;

mod architecture;
mod cegis;
mod check;
mod csbc;
mod docs;
mod effort;
mod exp_form;
mod expressions;
mod flags;
mod fuzz_report;
mod grid_form;
mod honesty;
mod limits;
mod messages;
mod nats;
mod plots_export;
mod printed;
mod robust;
mod run;
mod runtime;
mod shm;
mod simulate;
mod simulate_events;
mod soundness;
mod spec;
mod stdout;
mod suite;
mod topologies;
mod trust;
mod verify_forgeries;
mod verify_mutation;
