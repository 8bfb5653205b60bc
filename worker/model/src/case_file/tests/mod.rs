//! Tests of the case-file reader, by section of `docs/case-format.md`. Each asserts the exact
//! message and `FILE:LINE:COL` of a mistake spliced into a small valid case (`BASE`) or into
//! an example.

mod examples;
mod heterogeneity;
mod keys;
mod network;
mod regions;
mod robustness;
mod sets;
mod symbols;
mod synthesis;

use super::{load, parse, CaseError};
use crate::types::*;
use smallgain_poly::Distribution;
use std::path::Path;

const ROOM: &str = include_str!("../../../../../examples/room.toml");
const ROOM_HET: &str = include_str!("../../../../../examples/room-heterogeneous.toml");
const KURAMOTO: &str = include_str!("../../../../../examples/kuramoto.toml");
const INFEASIBLE: &str = include_str!("../../../../../examples/infeasible.toml");
const KURAMOTO_SPEC: &str = include_str!("../../../../../examples/kuramoto-spec.toml");
const ROOM_SPEC: &str = include_str!("../../../../../examples/room-spec.toml");

/// A small valid case; tests splice mistakes into it.
const BASE: &str = r#"name = "base"

[network]
count = 3
topology = "ring"

[subsystem]
states = ["x"]
inputs = ["u"]
internal_inputs = ["w1", "w2"]
parameters = { a = 0.5, b = 2.0 }
outputs = ["x"]
noise = { s = "normal" }

[subsystem.dynamics]
x = "a*x + u + 0.1*(w1 + w2) + s"

[subsystem.sets]
state = { x = [0, 10] }
input = { u = [-1, 1] }

[regions]
p0 = { box = { x = [4, 5] } }
p1 = { box = { x = [0, 1] }, quantifier = "any" }

[safety]
initial = "p0"
unsafe = ["p1"]
horizon = 5

[synthesis]
barrier_degree = 2
"#;

fn ok(text: &str) -> Case {
    match parse(text, "t.toml") {
        Ok(c) => c,
        Err(e) => panic!("unexpected error: {e}"),
    }
}

fn err(text: &str) -> CaseError {
    match parse(text, "t.toml") {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

/// `BASE` with the first occurrence of `from` replaced by `to`.
fn edit(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "BASE lacks {from:?}");
    BASE.replacen(from, to, 1)
}

/// The error of `text` is at `line` and `key`, and its message contains every needle.
fn check(text: &str, line: usize, key: &str, needles: &[&str]) -> CaseError {
    let e = err(text);
    let shown = e.to_string();
    assert_eq!(e.line(), Some(line), "{shown}");
    assert_eq!(e.key(), Some(key), "{shown}");
    for n in needles {
        assert!(shown.contains(n), "{shown:?} lacks {n:?}");
    }
    assert!(shown.starts_with(&format!("t.toml:{line}:")), "{shown}");
    if !key.is_empty() {
        assert!(shown.contains(&format!("key `{key}`: ")), "{shown}");
    }
    e
}

fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).expect("needle");
    text[..at].matches('\n').count() + 1
}
