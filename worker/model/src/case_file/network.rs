//! The `[network]` section: the number of subsystems, the topology (ring, path, chain,
//! complete, star, 2-D grid with or without wrap-around, or an explicit edge list, inline or
//! from a file, with optional weights), or a monolithic coupling matrix read from a file or
//! given inline.

use super::toml::{truncated, Node, Src, Tbl, Val};
use super::{CaseError, R};
use crate::edge_list::{self, WeightedEdges};
use crate::limits::{self, Limits};
use crate::monolithic::{self, Coupling};
use crate::types::{Network, Topology};
use std::path::Path;
use toml_edit::Value;

/// A parsed `[network]`.
pub(super) struct Parsed {
    /// Count and topology.
    pub network: Network,
    /// A monolithic coupling, if given.
    pub coupling: Option<Coupling>,
    /// Edge weights other than all 1: per subsystem, per in-neighbour (in the topology's
    /// order), and where the topology was given (for errors applying them).
    pub weights: Option<(Vec<Vec<f64>>, usize)>,
}

pub(super) fn network(src: &Src, t: &Tbl, limits: &Limits) -> R<Parsed> {
    t.deny_unknown(src, &["count", "topology", "coupling"])?;
    let count_v = t.get("count");
    let count = match &count_v {
        None => 1,
        Some(v) => v.int_in(src, 1, i64::MAX, "a positive integer number of subsystems")? as usize,
    };
    // Before anything of size `count` is allocated (the coupling's diagonal, say).
    let at = count_v.as_ref().map_or(t.at, |v| v.at);
    memory_fits(src, at, count, 0, limits)?;
    if let Some(cv) = t.get("coupling") {
        if let Some(tv) = t.get("topology") {
            return Err(tv.msg(
                src,
                "a monolithic network (`coupling`) derives its topology from the matrix; remove `topology`",
            ));
        }
        let c = coupling(src, &cv, count)?;
        memory_fits(src, at, count, c.edges.len() as u64, limits)?;
        let network = Network {
            count,
            topology: Topology::Edges(c.edges.iter().map(|e| (e.0, e.1)).collect()),
        };
        return Ok(Parsed {
            network,
            coupling: Some(c),
            weights: None,
        });
    }
    let (topology, weights) = match t.get("topology") {
        None => (Topology::Ring, None),
        Some(v) => {
            let (topology, weighted) = topology(src, &v, count)?;
            let weights = weighted
                .filter(|w| w.iter().any(|e| e.2 != 1.0))
                .map(|w| (per_receiver(&w, count), v.at));
            (topology, weights)
        }
    };
    memory_fits(src, at, count, edge_count(&topology, count), limits)?;
    Ok(Parsed {
        network: Network { count, topology },
        coupling: None,
        weights,
    })
}

/// Per receiver, the weights of its in-neighbours in edge-list order (the order of
/// [`crate::topology::in_neighbours`] for explicit edges).
fn per_receiver(edges: &WeightedEdges, count: usize) -> Vec<Vec<f64>> {
    let mut out = vec![Vec::new(); count];
    for &(_, to, a) in edges {
        out[to].push(a);
    }
    out
}

/// The number of directed edges of a topology over `n` subsystems (saturating).
fn edge_count(t: &Topology, n: usize) -> u64 {
    let n = n as u64;
    match t {
        Topology::Ring => n.saturating_mul(2),
        Topology::Complete => n.saturating_mul(n.saturating_sub(1)),
        Topology::Star => n.saturating_sub(1).saturating_mul(2),
        Topology::Grid2d { .. } | Topology::Torus { .. } => n.saturating_mul(4),
        Topology::Path => n.saturating_sub(1).saturating_mul(2),
        Topology::Chain => n.saturating_sub(1),
        Topology::Edges(e) => e.len() as u64,
    }
}

/// Refuses a network whose estimated memory is above the limit (at `network.count`).
fn memory_fits(src: &Src, at: usize, count: usize, edges: u64, limits: &Limits) -> R<()> {
    let need = limits::network_bytes(count as u64, edges);
    if need <= limits.max_memory {
        return Ok(());
    }
    Err(src.err(
        at,
        "network.count",
        format!(
            "a network of {count} subsystems{} needs an estimated {} ({} B per subsystem, {} \
             B per edge), above the limit of {}; expected a smaller network, or raise the \
             limit with the environment variable {}=<bytes>[K|M|G|T]",
            if edges > 0 {
                format!(" and {edges} edges")
            } else {
                String::new()
            },
            limits::human_bytes(need),
            limits::BYTES_PER_SUBSYSTEM,
            limits::BYTES_PER_EDGE,
            limits::human_bytes(limits.max_memory),
            limits::MAX_MEMORY_VAR
        ),
    ))
}

/// `coupling = { matrix = "A.txt" | entries = "A.txt" | entries = [[i, j, a], ...], state = "x" }`.
fn coupling(src: &Src, v: &Val, count: usize) -> R<Coupling> {
    let t = v.table(
        src,
        "a coupling table such as { matrix = \"A.txt\", state = \"T\" }",
    )?;
    t.deny_unknown(src, &["matrix", "entries", "state"])?;
    let state_v = t.req(src, "state", "the coupled state, e.g. state = \"T\"")?;
    let state = state_v
        .str(src, "the name of the coupled state")?
        .to_string();
    let (m, e) = (t.get("matrix"), t.get("entries"));
    let (diagonal, edges) = match (m, e) {
        (Some(m), None) => read_coupling_file(src, &m, count, monolithic::parse_matrix)?,
        (None, Some(e)) if matches!(e.node, Node::Value(Value::String(_))) => {
            read_coupling_file(src, &e, count, monolithic::parse_entries)?
        }
        (None, Some(e)) => {
            let mut text = String::new();
            for item in e.array(src, "an array of `[row, column, value]` entries or a file name")? {
                let triple = item.array(src, "an entry `[row, column, value]`")?;
                if triple.len() != 3 {
                    return Err(item.bad(src, "an entry `[row, column, value]`"));
                }
                let max = i64::try_from(count).unwrap_or(i64::MAX) - 1;
                let idx = format!("a node index from 0 to {max} (`network.count` is {count})");
                let i = triple[0].int_in(src, 0, max, &idx)?;
                let j = triple[1].int_in(src, 0, max, &idx)?;
                let a = triple[2].num(src)?;
                text.push_str(&format!("{i} {j} {a:e}\n"));
            }
            monolithic::parse_entries(&text, count).map_err(|err| e.msg(src, err.message))?
        }
        (Some(_), Some(second)) => {
            return Err(second.msg(src, "give either `matrix` or `entries`, not both"))
        }
        (None, None) => {
            return Err(v.msg(
                src,
                "expected `matrix = \"file\"` (dense) or `entries = \"file\"` / `entries = [[row, column, value], ...]`",
            ))
        }
    };
    Ok(Coupling {
        n: count,
        diagonal,
        edges,
        state,
    })
}

type CouplingParser = fn(&str, usize) -> Result<monolithic::Entries, monolithic::CouplingFileError>;

/// Reads a coupling file named at `v` (relative to the case file's folder).
fn read_coupling_file(
    src: &Src,
    v: &Val,
    count: usize,
    parse: CouplingParser,
) -> R<monolithic::Entries> {
    read_case_file(src, v, |text| parse(text, count))
}

/// Reads the file named at `v` (relative to the case file's folder, hashed into the case's
/// files) and parses it; a parse error is located in that file.
fn read_case_file<T>(
    src: &Src,
    v: &Val,
    parse: impl FnOnce(&str) -> Result<T, monolithic::CouplingFileError>,
) -> R<T> {
    let name = v.str(src, "a file name")?;
    let path = Path::new(src.file)
        .parent()
        .unwrap_or(Path::new(""))
        .join(name);
    let text = src
        .read_named(name, &path)
        .map_err(|e| v.msg(src, format!("cannot read {}: {e}", path.display())))?;
    parse(&text).map_err(|e| CaseError::Invalid {
        file: path.display().to_string(),
        line: e.line,
        column: e.column,
        key: String::new(),
        message: e.message,
        also: Vec::new(),
    })
}

fn topology(src: &Src, v: &Val, count: usize) -> R<(Topology, Option<WeightedEdges>)> {
    let expected = "`ring`, `path`, `chain`, `complete`, `star`, `{ grid2d = [rows, cols] }` \
                    (with `periodic = true` to wrap around), `{ edges = [[from, to], ...] }` or \
                    `{ edges = \"file\" }`";
    if let Node::Value(Value::String(s)) = v.node {
        return match s.value().as_str() {
            "ring" => Ok((Topology::Ring, None)),
            "path" => Ok((Topology::Path, None)),
            "chain" => Ok((Topology::Chain, None)),
            "complete" => Ok((Topology::Complete, None)),
            "star" => Ok((Topology::Star, None)),
            other => Err(v.msg(
                src,
                format!("unknown topology {}; expected {expected}", truncated(other)),
            )),
        };
    }
    let t = v.table(src, &format!("a topology: {expected}"))?;
    if t.get("grid2d").is_some() {
        t.deny_unknown(src, &["grid2d", "periodic"])?;
        return Ok((grid(src, &t, count)?, None));
    }
    if t.get("edges").is_some() {
        t.deny_unknown(src, &["edges", "undirected"])?;
        let undirected = flag(src, &t, "undirected")?;
        let edges_v = t.req(src, "edges", "the edges")?;
        let edges = if matches!(edges_v.node, Node::Value(Value::String(_))) {
            edges_file(src, &edges_v, count, undirected)?
        } else {
            inline_edges(src, &edges_v, count, undirected)?
        };
        let pairs = edges.iter().map(|e| (e.0, e.1)).collect();
        return Ok((Topology::Edges(pairs), Some(edges)));
    }
    Err(t
        .one_of(src, &["grid2d", "edges"], "a topology table")
        .err()
        .unwrap_or_else(|| v.bad(src, expected)))
}

/// `key = true | false` (absent: false).
fn flag(src: &Src, t: &Tbl, key: &str) -> R<bool> {
    match t.get(key) {
        None => Ok(false),
        Some(b) => match b.node {
            Node::Value(Value::Boolean(x)) => Ok(*x.value()),
            _ => Err(b.bad(src, "`true` or `false`")),
        },
    }
}

/// `{ grid2d = [rows, cols], periodic = bool }`.
fn grid(src: &Src, t: &Tbl, count: usize) -> R<Topology> {
    let inner = t.req(src, "grid2d", "`[rows, cols]`")?;
    let items = inner.array(src, "`[rows, cols]`")?;
    if items.len() != 2 {
        return Err(inner.bad(src, "`[rows, cols]` (two positive integers)"));
    }
    let rows = items[0].int_in(src, 1, i64::MAX, "a positive number of rows")? as usize;
    let cols = items[1].int_in(src, 1, i64::MAX, "a positive number of columns")? as usize;
    if rows.checked_mul(cols) != Some(count) {
        return Err(inner.msg(
            src,
            format!(
                "a {rows} x {cols} grid has {} nodes but `network.count` is {count}; \
                 expected rows * cols = count",
                rows as u128 * cols as u128
            ),
        ));
    }
    if !flag(src, t, "periodic")? {
        return Ok(Topology::Grid2d { rows, cols });
    }
    if rows < 3 || cols < 3 {
        return Err(inner.msg(
            src,
            format!(
                "a periodic {rows} x {cols} grid: expected at least 3 rows and 3 columns (with \
                 fewer, a node would be its own neighbour or receive twice from one node; a \
                 single periodic row is the topology `ring`)"
            ),
        ));
    }
    Ok(Topology::Torus { rows, cols })
}

/// `edges = [[from, to], [from, to, weight], ...]`.
fn inline_edges(src: &Src, edges_v: &Val, count: usize, undirected: bool) -> R<WeightedEdges> {
    let mut edges = edge_list::EdgeSet::default();
    let what = "an edge `[from, to]` or `[from, to, weight]` of two subsystem indices";
    for e in &edges_v.array(src, "an array of `[from, to]` pairs or a file name")? {
        let pair = e.array(src, what)?;
        if pair.len() != 2 && pair.len() != 3 {
            return Err(e.bad(src, what));
        }
        let max = i64::try_from(count).unwrap_or(i64::MAX) - 1;
        let idx = format!("a subsystem index from 0 to {max} (`network.count` is {count})");
        let from = pair[0].int_in(src, 0, max, &idx)? as usize;
        let to = pair[1].int_in(src, 0, max, &idx)? as usize;
        let weight = match pair.get(2) {
            Some(a) => a.num(src)?,
            None => 1.0,
        };
        edges
            .add(from, to, weight, undirected)
            .map_err(|m| e.msg(src, m))?;
    }
    Ok(edges.into_edges())
}

/// `edges = "file"`: an edge list relative to the case file's folder ([`edge_list`]).
fn edges_file(src: &Src, v: &Val, count: usize, undirected: bool) -> R<WeightedEdges> {
    read_case_file(src, v, |text| {
        edge_list::parse_edge_list(text, count, undirected)
    })
}
