//! Monolithic network input: one system over `N` nodes,
//!
//! ```text
//!   x_i⁺ = Σ_j A_ij y_j + g(x_i, u_i, noise_i),        y_j = the coupled state of node j,
//! ```
//!
//! given by a coupling matrix `A` (dense file) or its non-zero entries (weighted edges), like
//! the paper's room matrix. [`partition`] cuts it into one subsystem per node: the cut edges
//! `j → i` (`A_ij ≠ 0`, `j ≠ i`) become node `i`'s internal inputs `w_1 … w_k` (in-neighbours in
//! ascending order), their weights and the diagonal `A_ii` become per-node parameters
//! `A_1 … A_k`, `A_self`, and the template's dynamics of the coupled state become
//! `A_self·x + A_1·w_1 + … + A_k·w_k + (g)`. Nodes with fewer in-neighbours than `k` get weight
//! 0 on the missing inputs. Nodes with equal weights form one class.

use super::types::{Case, Topology, Unconnected};
use crate::generated;
use smallgain_poly::parse_expr;

/// The coupling matrix as its non-zero entries.
#[derive(Clone, Debug, PartialEq)]
pub struct Coupling {
    /// Number of nodes.
    pub n: usize,
    /// `A_ii`.
    pub diagonal: Vec<f64>,
    /// `(j, i, A_ij)` for `j ≠ i`, `A_ij ≠ 0`: node `i` receives node `j`'s coupled state.
    pub edges: Vec<(usize, usize, f64)>,
    /// The state that is coupled (receives the sum and is sent to neighbours).
    pub state: String,
}

/// A parsed coupling: the diagonal `A_ii` and the off-diagonal non-zeros `(j, i, A_ij)`.
pub type Entries = (Vec<f64>, Vec<(usize, usize, f64)>);

/// A problem in a coupling file: 1-based line and column, and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct CouplingFileError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// What is wrong, and what was expected.
    pub message: String,
}

pub(crate) fn fields(line: &str) -> impl Iterator<Item = (usize, &str)> {
    let code = line.split('#').next().unwrap_or("");
    let mut out = Vec::new();
    let mut start = None;
    for (k, ch) in code.char_indices() {
        let sep = ch.is_whitespace() || ch == ',' || ch == ';';
        match (sep, start) {
            (false, None) => start = Some(k),
            (true, Some(s)) => {
                out.push((s, &code[s..k]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, &code[s..]));
    }
    out.into_iter()
}

pub(crate) fn number(text: &str, line: usize, col: usize) -> Result<f64, CouplingFileError> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v.abs() <= crate::limits::MAX_MAGNITUDE => Ok(v),
        Ok(v) if v.is_finite() => Err(CouplingFileError {
            line,
            column: col + 1,
            message: format!(
                "a number of magnitude above {:e}, the range of a case's numbers",
                crate::limits::MAX_MAGNITUDE
            ),
        }),
        _ => Err(CouplingFileError {
            line,
            column: col + 1,
            // The file may be anything a case names: its content is never echoed.
            message: format!(
                "not a finite number ({} character(s))",
                text.chars().count()
            ),
        }),
    }
}

/// Parses a dense `n × n` matrix: one row per line, entries separated by spaces, commas or
/// semicolons; `#` starts a comment; blank lines are skipped.
pub fn parse_matrix(text: &str, n: usize) -> Result<Entries, CouplingFileError> {
    let mut diagonal = Vec::with_capacity(n);
    let mut edges = Vec::new();
    let mut row = 0usize;
    let mut last_line = 0;
    for (ln, line) in text.lines().enumerate() {
        let f: Vec<(usize, &str)> = fields(line).collect();
        last_line = ln + 1;
        if f.is_empty() {
            continue;
        }
        if row == n {
            return Err(CouplingFileError {
                line: ln + 1,
                column: f[0].0 + 1,
                message: format!(
                    "more than {n} rows; expected an {n} x {n} matrix (`network.count` is {n})"
                ),
            });
        }
        if f.len() != n {
            return Err(CouplingFileError {
                line: ln + 1,
                column: 1,
                message: format!("row {} has {} entries; expected {n}", row + 1, f.len()),
            });
        }
        for (col, (at, t)) in f.iter().enumerate() {
            let v = number(t, ln + 1, *at)?;
            if col == row {
                diagonal.push(v);
            } else if v != 0.0 {
                edges.push((col, row, v));
            }
        }
        row += 1;
    }
    if row != n {
        return Err(CouplingFileError {
            line: last_line.max(1),
            column: 1,
            message: format!("{row} rows; expected {n} (`network.count` is {n})"),
        });
    }
    Ok((diagonal, edges))
}

/// Parses sparse entries `i j A_ij` (row, column, value; 0-based; one per line; `#` comments):
/// `A_ii` sets the diagonal (default 0), `A_ij` with `j ≠ i` is the edge `j → i`.
pub fn parse_entries(text: &str, n: usize) -> Result<Entries, CouplingFileError> {
    let mut diagonal = vec![0.0; n];
    let mut edges = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (ln, line) in text.lines().enumerate() {
        let f: Vec<(usize, &str)> = fields(line).collect();
        if f.is_empty() {
            continue;
        }
        if f.len() != 3 {
            return Err(CouplingFileError {
                line: ln + 1,
                column: 1,
                message: format!("{} fields; expected `row column value`", f.len()),
            });
        }
        let index = |k: usize| -> Result<usize, CouplingFileError> {
            let (at, t) = f[k];
            match t.parse::<usize>() {
                Ok(v) if v < n => Ok(v),
                _ => Err(CouplingFileError {
                    line: ln + 1,
                    column: at + 1,
                    message: format!("expected a node index from 0 to {}", n.saturating_sub(1)),
                }),
            }
        };
        let (i, j) = (index(0)?, index(1)?);
        let v = number(f[2].1, ln + 1, f[2].0)?;
        if !seen.insert((i, j)) {
            return Err(CouplingFileError {
                line: ln + 1,
                column: 1,
                message: format!("entry ({i}, {j}) given twice"),
            });
        }
        if i == j {
            diagonal[i] = v;
        } else if v != 0.0 {
            edges.push((j, i, v));
        }
    }
    Ok((diagonal, edges))
}

/// Names the partition generates (they must not clash with the case's own symbols).
fn generated_names(k: usize) -> Vec<String> {
    let mut v = vec!["A_self".to_string()];
    for m in 1..=k {
        v.push(format!("A_{m}"));
        v.push(format!("w_{m}"));
    }
    v
}

/// Why a monolithic system cannot be cut into subsystems.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PartitionError {
    /// The coupling names a variable that is not a state.
    #[error("`{state}` is not a state; the coupled state must be one of {states:?}")]
    NotAState {
        /// The coupling's `state`.
        state: String,
        /// The declared states.
        states: Vec<String>,
    },
    /// A user symbol clashes with a name the coupling generates.
    #[error(
        "`{0}` is generated by the coupling (weights A_self, A_1.., inputs w_1..); rename your symbol"
    )]
    NameClash(String),
    /// The generated coupled dynamics do not parse (the local part is malformed).
    #[error("coupled dynamics `{text}`: {source}")]
    Dynamics {
        /// The generated text.
        text: String,
        /// Why it does not parse.
        source: smallgain_poly::ParseError,
    },
    /// The coupled state is not a valid output expression.
    #[error("{0}")]
    Output(smallgain_poly::ParseError),
}

/// Cuts the monolithic system into one subsystem per node (see the module docs). `case` has
/// been parsed with the node's local part `g` as the dynamics and no internal inputs.
pub fn partition(case: &mut Case, c: &Coupling) -> Result<(), PartitionError> {
    let n = c.n;
    let t = &mut case.subsystem;
    let Some(pos) = t.states.iter().position(|s| s == &c.state) else {
        return Err(PartitionError::NotAState {
            state: c.state.clone(),
            states: t.states.clone(),
        });
    };
    let mut ins: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for &(j, i, w) in &c.edges {
        ins[i].push((j, w));
    }
    for l in &mut ins {
        l.sort_by_key(|e| e.0);
    }
    let k = ins.iter().map(Vec::len).max().unwrap_or(0);
    if let Some(clash) = generated_names(k)
        .into_iter()
        .find(|s| generated::name_taken(t, s))
    {
        return Err(PartitionError::NameClash(clash));
    }
    let x = &c.state;
    let mut text = format!("A_self*{x}");
    for m in 1..=k {
        text.push_str(&format!(" + A_{m}*w_{m}"));
    }
    text.push_str(&format!(" + ({})", t.dynamics_text[pos]));
    t.dynamics[pos] = parse_expr(&text).map_err(|source| PartitionError::Dynamics {
        text: text.clone(),
        source,
    })?;
    t.dynamics_text[pos] = text;
    t.internal_inputs = (1..=k).map(|m| format!("w_{m}")).collect();
    t.outputs = vec![parse_expr(x).map_err(PartitionError::Output)?];
    t.outputs_text = vec![x.clone()];
    t.unconnected = Some(Unconnected::Value(0.0));
    let weight = |i: usize, m: usize| ins[i].get(m).map_or(0.0, |e| e.1);
    let mut lists: Vec<(String, Vec<f64>)> = vec![("A_self".into(), c.diagonal.clone())];
    for m in 0..k {
        lists.push((
            format!("A_{}", m + 1),
            (0..n).map(|i| weight(i, m)).collect(),
        ));
    }
    for (name, values) in lists {
        generated::per_subsystem_parameter(case, name, values, 0.0);
    }
    let mut edges: Vec<(usize, usize)> = Vec::with_capacity(c.edges.len());
    for (i, l) in ins.iter().enumerate() {
        edges.extend(l.iter().map(|e| (e.0, i)));
    }
    case.network.topology = Topology::Edges(edges);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_matrix_parses_with_positions() {
        let (d, e) = parse_matrix("# A\n0.9, 0.05 0\n0.05 0.9 0.05\n\n0 0.05 0.9\n", 3).unwrap();
        assert_eq!(d, vec![0.9, 0.9, 0.9]);
        assert_eq!(
            e,
            vec![(1, 0, 0.05), (0, 1, 0.05), (2, 1, 0.05), (1, 2, 0.05)]
        );
        let err = parse_matrix("1 2\n3 x\n", 2).unwrap_err();
        assert_eq!((err.line, err.column), (2, 3));
        assert_eq!(
            err.message, "not a finite number (1 character(s))",
            "no content echoed"
        );
        let err = parse_matrix("1 2\n3\n", 2).unwrap_err();
        assert_eq!(err.line, 2);
        assert!(err.message.contains("row 2 has 1 entries; expected 2"));
        let err = parse_matrix("1 2\n", 2).unwrap_err();
        assert!(err.message.contains("1 rows; expected 2"));
        let err = parse_matrix("1 0\n0 1\n1 1\n", 2).unwrap_err();
        assert_eq!(err.line, 3);
    }

    #[test]
    fn sparse_entries_parse_with_positions() {
        let (d, e) = parse_entries("0 0 0.9\n0 1 0.05\n1 0 0.05 # c\n", 2).unwrap();
        assert_eq!(d, vec![0.9, 0.0]);
        assert_eq!(e, vec![(1, 0, 0.05), (0, 1, 0.05)]);
        let err = parse_entries("0 5 1\n", 2).unwrap_err();
        assert_eq!((err.line, err.column), (1, 3));
        let err = parse_entries("0 1 1\n0 1 2\n", 2).unwrap_err();
        assert!(err.message.contains("given twice"));
        let err = parse_entries("0 1\n", 2).unwrap_err();
        assert!(err.message.contains("expected `row column value`"));
    }
}
