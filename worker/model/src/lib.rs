//! The user's model: a subsystem template with its sets, the regions (atomic propositions),
//! the safety task and synthesis options, as read from a case file (see `docs/case-format.md`).
//! Parsing lives in [`case_file`]; everything here is plain validated data.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

pub mod case_file;
pub mod edge_list;
pub mod files;
mod generated;
mod hash;
pub mod labels;
pub mod limits;
pub mod monolithic;
pub mod topology;
mod types;

pub use hash::{fnv1a, sha256_hex};
pub use topology::{edges, in_degree, in_degrees, in_neighbours, TopologyError};
pub use types::*;
