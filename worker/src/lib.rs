//! # smallgain-worker
//!
//! The worker process: it serves subsystem synthesis jobs ([`smallgain_barrier::SubsystemJob`])
//! over iceoryx2 shared memory and answers with the certificate. The coordinator's binary runs
//! it as the hidden `smallgain worker` subcommand ([`worker_main::run`]); what both sides share
//! lives here too: the iceoryx2 plumbing ([`ipc`]), the payload codecs ([`payload`]) and the
//! fault injection the tests use ([`fault`]). The maths is in `smallgain-barrier`; this crate
//! knows nothing of it beyond the job it ships.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

pub mod fault;
pub mod ipc;
pub mod payload;
pub mod worker_args;
pub mod worker_main;
