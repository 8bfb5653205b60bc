//! The `[network]` section: the number of subsystems, the topology (ring, complete, star,
//! 2-D grid or an explicit edge list), or a monolithic coupling matrix read from a file or
//! given inline.

use super::toml::{truncated, Node, Src, Tbl, Val};
use super::{CaseError, R};
use crate::limits::{self, Limits};
use crate::monolithic::{self, Coupling};
use crate::types::{Network, Topology};
use std::path::Path;
use toml_edit::Value;

pub(super) fn network(src: &Src, t: &Tbl, limits: &Limits) -> R<(Network, Option<Coupling>)> {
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
        return Ok((network, Some(c)));
    }
    let topology = match t.get("topology") {
        None => Topology::Ring,
        Some(v) => topology(src, &v, count)?,
    };
    memory_fits(src, at, count, edge_count(&topology, count), limits)?;
    Ok((Network { count, topology }, None))
}

/// The number of directed edges of a topology over `n` subsystems (saturating).
fn edge_count(t: &Topology, n: usize) -> u64 {
    let n = n as u64;
    match t {
        Topology::Ring => n.saturating_mul(2),
        Topology::Complete => n.saturating_mul(n.saturating_sub(1)),
        Topology::Star => n.saturating_sub(1).saturating_mul(2),
        Topology::Grid2d { .. } => n.saturating_mul(4),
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
    let name = v.str(src, "a file name")?;
    let path = Path::new(src.file)
        .parent()
        .unwrap_or(Path::new(""))
        .join(name);
    let text = src
        .read_named(name, &path)
        .map_err(|e| v.msg(src, format!("cannot read {}: {e}", path.display())))?;
    parse(&text, count).map_err(|e| CaseError::Invalid {
        file: path.display().to_string(),
        line: e.line,
        column: e.column,
        key: String::new(),
        message: e.message,
        also: Vec::new(),
    })
}

fn topology(src: &Src, v: &Val, count: usize) -> R<Topology> {
    let expected = "`ring`, `complete`, `star`, `{ grid2d = [rows, cols] }` or \
                    `{ edges = [[from, to], ...] }`";
    if let Node::Value(Value::String(s)) = v.node {
        return match s.value().as_str() {
            "ring" => Ok(Topology::Ring),
            "complete" => Ok(Topology::Complete),
            "star" => Ok(Topology::Star),
            other => Err(v.msg(
                src,
                format!("unknown topology {}; expected {expected}", truncated(other)),
            )),
        };
    }
    let t = v.table(src, &format!("a topology: {expected}"))?;
    let inner = t.one_of(src, &["grid2d", "edges"], "a topology table")?;
    if inner.name == "grid2d" {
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
        return Ok(Topology::Grid2d { rows, cols });
    }
    let edges_v = inner.array(src, "an array of `[from, to]` pairs")?;
    let mut edges = Vec::with_capacity(edges_v.len());
    for e in &edges_v {
        let pair = e.array(src, "an edge `[from, to]` of two subsystem indices")?;
        if pair.len() != 2 {
            return Err(e.bad(src, "an edge `[from, to]` of two subsystem indices"));
        }
        let max = i64::try_from(count).unwrap_or(i64::MAX) - 1;
        let idx = format!("a subsystem index from 0 to {max} (`network.count` is {count})");
        let from = pair[0].int_in(src, 0, max, &idx)? as usize;
        let to = pair[1].int_in(src, 0, max, &idx)? as usize;
        if from == to {
            return Err(e.msg(
                src,
                format!("edge [{from}, {to}] connects a subsystem to itself"),
            ));
        }
        if edges.contains(&(from, to)) {
            return Err(e.msg(src, format!("duplicate edge [{from}, {to}]")));
        }
        edges.push((from, to));
    }
    Ok(Topology::Edges(edges))
}
