//! An edge-list file (`[network] topology = { edges = "file" }`) and its optional weights.
//!
//! One edge per line, `from to` or `from to weight`, fields separated by spaces, commas or
//! semicolons, `#` comments, blank lines skipped. What networkx's `write_edgelist` writes
//! reads as well: `0 1 {}` and `0 1 {'weight': 0.5}` (only the key `weight`).
//!
//! A weight `a` on `j → i` scales what `i` receives from `j`: [`apply_weights`] makes the
//! weight of `i`'s `g`-th in-neighbour a per-subsystem parameter `edge_weight_{g+1}` and
//! replaces every internal input of that neighbour's group `w` by `edge_weight_{g+1}·w` in the
//! dynamics. `W` stays the range of the neighbour's output itself (what the certificate and
//! the compatibility of the network are stated over); subsystems with different weights are
//! different classes, as for any heterogeneous parameter.

use crate::generated;
use crate::monolithic::{fields, number, CouplingFileError};
use crate::types::Case;
use smallgain_poly::{Expr, MulOp, Span};

/// The edges of a file, `(from, to, weight)` in file order (weight 1 where none is given).
pub type WeightedEdges = Vec<(usize, usize, f64)>;

fn err(line: usize, column: usize, message: impl Into<String>) -> CouplingFileError {
    CouplingFileError {
        line,
        column,
        message: message.into(),
    }
}

/// The weight of networkx's data column: `{}` (none, 1) or `{'weight': a}`.
fn networkx_weight(data: &str, line: usize, col: usize) -> Result<f64, CouplingFileError> {
    let inner = data
        .trim()
        .strip_prefix('{')
        .and_then(|d| d.strip_suffix('}'))
        .ok_or_else(|| {
            err(
                line,
                col + 1,
                "expected a weight or networkx's `{'weight': a}`",
            )
        })?
        .trim();
    if inner.is_empty() {
        return Ok(1.0);
    }
    let value = inner
        .strip_prefix("'weight'")
        .or_else(|| inner.strip_prefix("\"weight\""))
        .and_then(|r| r.trim_start().strip_prefix(':'))
        .ok_or_else(|| {
            err(
                line,
                col + 1,
                "expected `{'weight': a}` (networkx's edge data; only the key `weight` is read)",
            )
        })?;
    number(value.trim(), line, col + data.find(':').unwrap_or(0) + 1)
}

/// Directed, weighted edges as a case gives them, inline or from a file: an undirected edge
/// adds both directions; a self-loop and an edge given twice are refused.
#[derive(Debug, Default)]
pub struct EdgeSet {
    edges: WeightedEdges,
    seen: std::collections::HashSet<(usize, usize)>,
}

impl EdgeSet {
    /// Adds `from → to` with `weight` (and `to → from` when `undirected`).
    ///
    /// # Errors
    /// The message for a self-loop or for an edge already added.
    pub fn add(
        &mut self,
        from: usize,
        to: usize,
        weight: f64,
        undirected: bool,
    ) -> Result<(), String> {
        if from == to {
            return Err(format!("edge {from} → {to} connects a subsystem to itself"));
        }
        let both = [(from, to), (to, from)];
        for &(a, b) in &both[..if undirected { 2 } else { 1 }] {
            if !self.seen.insert((a, b)) {
                return Err(format!("edge {a} → {b} given twice"));
            }
            self.edges.push((a, b, weight));
        }
        Ok(())
    }

    /// The edges in the order they were added.
    #[must_use]
    pub fn into_edges(self) -> WeightedEdges {
        self.edges
    }
}

/// Parses an edge list over `n` subsystems. With `undirected`, each line adds both
/// directions (what networkx writes for a `Graph`).
///
/// # Errors
/// A located [`CouplingFileError`]: a field count other than 2 or 3, an index outside
/// `0..n`, a self-loop, a repeated edge or a weight that is not a finite number.
pub fn parse_edge_list(
    text: &str,
    n: usize,
    undirected: bool,
) -> Result<WeightedEdges, CouplingFileError> {
    let mut edges = EdgeSet::default();
    for (ln, line) in text.lines().enumerate() {
        let line_no = ln + 1;
        // networkx's data column holds separators itself: split it off first.
        let (head, data) = match line.split('#').next().unwrap_or("").find('{') {
            Some(b) => (&line[..b], Some((b, &line[b..]))),
            None => (line, None),
        };
        let f: Vec<(usize, &str)> = fields(head).collect();
        if f.is_empty() && data.is_none() {
            continue;
        }
        if f.len() != 2 && !(f.len() == 3 && data.is_none()) {
            return Err(err(
                line_no,
                1,
                format!(
                    "{} field(s); expected `from to` or `from to weight`",
                    f.len()
                ),
            ));
        }
        let index = |k: usize| -> Result<usize, CouplingFileError> {
            let (at, t) = f[k];
            match t.parse::<usize>() {
                Ok(v) if v < n => Ok(v),
                _ => Err(err(
                    line_no,
                    at + 1,
                    format!(
                        "expected a subsystem index from 0 to {} (`network.count` is {n})",
                        n.saturating_sub(1)
                    ),
                )),
            }
        };
        let (from, to) = (index(0)?, index(1)?);
        let weight = match (f.get(2), data) {
            (Some(&(at, t)), _) => number(t, line_no, at)?,
            (None, Some((at, d))) => networkx_weight(d, line_no, at)?,
            (None, None) => 1.0,
        };
        edges
            .add(from, to, weight, undirected)
            .map_err(|m| err(line_no, 1, m))?;
    }
    Ok(edges.into_edges())
}

/// The name of the weight parameter of in-neighbour group `g` (0-based).
pub fn weight_name(g: usize) -> String {
    format!("edge_weight_{}", g + 1)
}

/// Why weights cannot be applied to a case.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightError {
    /// A weight parameter's name is taken by the case.
    #[error("`{0}` is generated for the edge weights; rename your symbol")]
    NameClash(String),
    /// Weights without internal inputs to scale.
    #[error(
        "the edges have weights but the subsystem has no `internal_inputs` (and `outputs`) \
         that they could scale"
    )]
    NothingToScale,
    /// A `[simulation]` model that sums its own inputs over the neighbours.
    #[error(
        "edge weights with a `[simulation]` model of its own `internal_inputs` are not \
         supported (its inputs are plain sums over the neighbours); drop the weights or the \
         simulation's `internal_inputs`"
    )]
    SimulationSums,
}

/// Applies the weights (see the module docs). `weights[i][g]` is the weight of subsystem
/// `i`'s `g`-th in-neighbour. Weights that are all 1 change nothing.
///
/// # Errors
/// [`WeightError`].
pub fn apply_weights(case: &mut Case, weights: &[Vec<f64>]) -> Result<(), WeightError> {
    if weights.iter().flatten().all(|&a| a == 1.0) {
        return Ok(());
    }
    let t = &mut case.subsystem;
    let m = t.outputs.len();
    if m == 0 || t.internal_inputs.is_empty() {
        return Err(WeightError::NothingToScale);
    }
    let groups = t.internal_inputs.len().div_ceil(m);
    if let Some(clash) = (0..groups)
        .map(weight_name)
        .find(|s| generated::name_taken(t, s))
    {
        return Err(WeightError::NameClash(clash));
    }
    if case
        .simulation
        .as_ref()
        .is_some_and(|s| !s.internal_inputs.is_empty())
    {
        return Err(WeightError::SimulationSums);
    }
    let scaled: Vec<(String, String)> = t
        .internal_inputs
        .iter()
        .enumerate()
        .map(|(k, w)| (w.clone(), weight_name(k / m)))
        .collect();
    let by = |name: &str| {
        let (w, a) = scaled.iter().find(|(w, _)| w == name)?;
        Some(Expr::Product {
            first: Box::new(Expr::Sym {
                name: a.clone(),
                span: Span::default(),
            }),
            rest: vec![(
                MulOp::Mul,
                Expr::Sym {
                    name: w.clone(),
                    span: Span::default(),
                },
                Span::default(),
            )],
        })
    };
    for (f, text) in t.dynamics.iter_mut().zip(&mut t.dynamics_text) {
        *f = f.substitute_syms(&by);
        *text = f.to_string();
    }
    if let Some(s) = &mut case.simulation {
        for (f, text) in s.dynamics.iter_mut().zip(&mut s.dynamics_text) {
            *f = f.substitute_syms(&by);
            *text = f.to_string();
        }
    }
    for g in 0..groups {
        let values: Vec<f64> = weights
            .iter()
            .map(|l| l.get(g).copied().unwrap_or(1.0))
            .collect();
        generated::per_subsystem_parameter(case, weight_name(g), values, 1.0);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_weighted_and_networkx_lines() {
        let text = "# a chain\n0 1\n1,2, 0.5\n2 3 {'weight': 0.25}\n3 0 {}\n\n";
        assert_eq!(
            parse_edge_list(text, 4, false).unwrap(),
            vec![(0, 1, 1.0), (1, 2, 0.5), (2, 3, 0.25), (3, 0, 1.0)]
        );
        assert_eq!(
            parse_edge_list("0 1 2\n", 2, true).unwrap(),
            vec![(0, 1, 2.0), (1, 0, 2.0)]
        );
    }

    #[test]
    fn bad_lines_are_located() {
        let e = parse_edge_list("0 1\n0 7\n", 3, false).unwrap_err();
        assert_eq!((e.line, e.column), (2, 3));
        assert!(e.message.contains("from 0 to 2"), "{}", e.message);
        let e = parse_edge_list("0 1 2 3\n", 3, false).unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.message.contains("4 field(s)"), "{}", e.message);
        let e = parse_edge_list("1 1\n", 3, false).unwrap_err();
        assert!(e.message.contains("itself"), "{}", e.message);
        let e = parse_edge_list("0 1\n1 0\n", 3, true).unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("twice"), "{}", e.message);
        let e = parse_edge_list("0 1 {'cost': 2}\n", 3, false).unwrap_err();
        assert!(e.message.contains("weight"), "{}", e.message);
        let e = parse_edge_list("0 1 nan\n", 3, false).unwrap_err();
        assert_eq!((e.line, e.column), (1, 5));
    }
}
