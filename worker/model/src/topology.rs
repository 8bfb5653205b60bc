//! Who feeds whom: the in-neighbours of every subsystem under a [`Topology`].
//!
//! Subsystem `i`'s internal inputs are bound, in order, to the outputs of its in-neighbours:
//! the `k`-th internal input of `i` is `w_{i,j} = y_{j,i}` with `j = in_neighbours(net)[i][k]`.

use crate::{Network, Topology};

/// A network graph that does not describe `count` subsystems.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TopologyError {
    /// An edge names a subsystem that does not exist.
    #[error("edge {from} → {to} names a subsystem outside 0..{count}")]
    NodeOutOfRange {
        /// Sending subsystem.
        from: usize,
        /// Receiving subsystem.
        to: usize,
        /// Number of subsystems.
        count: usize,
    },
    /// A periodic grid with fewer than 3 rows or columns (a node would be its own neighbour
    /// or receive twice from one node).
    #[error("a periodic {rows}×{cols} grid needs at least 3 rows and 3 columns")]
    TorusTooSmall {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// A subsystem is connected to itself (its own dynamics are not an interconnection).
    #[error("subsystem {node} is connected to itself")]
    SelfLoop {
        /// The subsystem.
        node: usize,
    },
    /// A grid whose size does not match the subsystem count.
    #[error("a {rows}×{cols} grid does not have {count} subsystems")]
    GridMismatch {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Number of subsystems.
        count: usize,
    },
}

/// For each subsystem `i`, the ordered list of subsystems whose outputs feed `i`'s internal
/// inputs (one entry per internal input).
///
/// * [`Topology::Ring`]: `[i−1, i+1] (mod N)`. For `N = 1` the list is empty; for `N = 2`
///   both neighbours are the other node and the list keeps both entries, `[j, j]`, so every
///   subsystem of a ring has two internal inputs whenever `N ≥ 2`.
/// * [`Topology::Complete`]: every `j ≠ i`, ascending.
/// * [`Topology::Grid2d`]: node `i = r·cols + c` (row-major), 4-neighbour in the order up
///   `(r−1, c)`, down `(r+1, c)`, left `(r, c−1)`, right `(r, c+1)`, without wrap-around
///   (boundary nodes have fewer). Requires `rows·cols = count`.
/// * [`Topology::Torus`]: as the grid, with the neighbours taken modulo `rows` and `cols`
///   (every node has four). Requires `rows·cols = count` and `rows, cols ≥ 3`.
/// * [`Topology::Path`]: `[i−1, i+1]` without wrap-around (the ends have one entry).
/// * [`Topology::Chain`]: `[i−1]`; node 0 has none.
/// * [`Topology::Star`]: node 0 (the hub) receives from every leaf `1, …, N−1` ascending;
///   each leaf receives from the hub only. For `N = 1` the hub has no inputs.
/// * [`Topology::Edges`]: each `(from, to)` adds `from` to `to`'s list, in list order.
///   Repeated pairs are kept (they are separate internal inputs).
///
/// # Errors
/// [`TopologyError::GridMismatch`] if `rows·cols ≠ count` (or overflows);
/// [`TopologyError::NodeOutOfRange`] for an explicit edge naming a node `≥ count`;
/// [`TopologyError::SelfLoop`] for an explicit edge `(i, i)`.
pub fn in_neighbours(net: &Network) -> Result<Vec<Vec<usize>>, TopologyError> {
    let n = net.count;
    Ok(match &net.topology {
        Topology::Ring => (0..n)
            .map(|i| match n {
                1 => vec![],
                _ => vec![(i + n - 1) % n, (i + 1) % n],
            })
            .collect(),
        Topology::Complete => (0..n)
            .map(|i| (0..n).filter(|&j| j != i).collect())
            .collect(),
        Topology::Grid2d { rows, cols } => {
            let (rows, cols) = (*rows, *cols);
            if rows.checked_mul(cols) != Some(n) {
                return Err(TopologyError::GridMismatch {
                    rows,
                    cols,
                    count: n,
                });
            }
            (0..n)
                .map(|i| {
                    let (r, c) = (i / cols, i % cols);
                    let mut v = Vec::with_capacity(4);
                    if r > 0 {
                        v.push(i - cols);
                    }
                    if r + 1 < rows {
                        v.push(i + cols);
                    }
                    if c > 0 {
                        v.push(i - 1);
                    }
                    if c + 1 < cols {
                        v.push(i + 1);
                    }
                    v
                })
                .collect()
        }
        Topology::Torus { rows, cols } => {
            let (rows, cols) = (*rows, *cols);
            torus_fits(rows, cols, n)?;
            (0..n)
                .map(|i| {
                    let (r, c) = (i / cols, i % cols);
                    vec![
                        ((r + rows - 1) % rows) * cols + c,
                        ((r + 1) % rows) * cols + c,
                        r * cols + (c + cols - 1) % cols,
                        r * cols + (c + 1) % cols,
                    ]
                })
                .collect()
        }
        Topology::Path => (0..n)
            .map(|i| {
                let mut v = Vec::with_capacity(2);
                if i > 0 {
                    v.push(i - 1);
                }
                if i + 1 < n {
                    v.push(i + 1);
                }
                v
            })
            .collect(),
        Topology::Chain => (0..n)
            .map(|i| if i == 0 { vec![] } else { vec![i - 1] })
            .collect(),
        Topology::Star => (0..n)
            .map(|i| if i == 0 { (1..n).collect() } else { vec![0] })
            .collect(),
        Topology::Edges(list) => {
            let mut out = vec![Vec::new(); n];
            for &(from, to) in list {
                if from >= n || to >= n {
                    return Err(TopologyError::NodeOutOfRange { from, to, count: n });
                }
                if from == to {
                    return Err(TopologyError::SelfLoop { node: from });
                }
                out[to].push(from);
            }
            out
        }
    })
}

/// A periodic grid's size: `rows·cols = count`, both at least 3.
fn torus_fits(rows: usize, cols: usize, count: usize) -> Result<(), TopologyError> {
    if rows.checked_mul(cols) != Some(count) {
        return Err(TopologyError::GridMismatch { rows, cols, count });
    }
    if rows < 3 || cols < 3 {
        return Err(TopologyError::TorusTooSmall { rows, cols });
    }
    Ok(())
}

/// The number of in-neighbours of subsystem `i` (the length of `in_neighbours(net)[i]`),
/// without building the whole list: `O(1)` for the regular topologies, `O(E)` for edges.
pub fn in_degree(net: &Network, i: usize) -> usize {
    let n = net.count;
    match &net.topology {
        Topology::Ring => usize::from(n >= 2) * 2,
        Topology::Complete => n.saturating_sub(1),
        Topology::Grid2d { rows, cols } => {
            let (r, c) = (i / cols.max(&1), i % cols.max(&1));
            usize::from(r > 0)
                + usize::from(r + 1 < *rows)
                + usize::from(c > 0)
                + usize::from(c + 1 < *cols)
        }
        Topology::Torus { .. } => 4,
        Topology::Path => usize::from(i > 0) + usize::from(i + 1 < n),
        Topology::Chain => usize::from(i > 0),
        Topology::Star if i == 0 => n.saturating_sub(1),
        Topology::Star => 1,
        Topology::Edges(list) => list.iter().filter(|e| e.1 == i).count(),
    }
}

/// Every subsystem's in-degree (the lengths of [`in_neighbours`]) in `O(N + E)` time and
/// `O(N)` memory, without building the neighbour lists (a star's hub list alone is `8·N` bytes,
/// and a list per subsystem costs ~50 B each).
///
/// # Errors
/// As [`in_neighbours`].
pub fn in_degrees(net: &Network) -> Result<Vec<usize>, TopologyError> {
    let n = net.count;
    match &net.topology {
        Topology::Grid2d { rows, cols } if rows.checked_mul(*cols) != Some(n) => {
            Err(TopologyError::GridMismatch {
                rows: *rows,
                cols: *cols,
                count: n,
            })
        }
        Topology::Torus { rows, cols } => {
            torus_fits(*rows, *cols, n)?;
            Ok(vec![4; n])
        }
        Topology::Edges(list) => {
            let mut out = vec![0usize; n];
            for &(from, to) in list {
                if from >= n || to >= n {
                    return Err(TopologyError::NodeOutOfRange { from, to, count: n });
                }
                if from == to {
                    return Err(TopologyError::SelfLoop { node: from });
                }
                out[to] += 1;
            }
            Ok(out)
        }
        _ => Ok((0..n).map(|i| in_degree(net, i)).collect()),
    }
}

/// The distinct directed edges `(from, to)` of the network (`to` receives `from`'s output),
/// ordered by receiver `to` ascending, then by the position of `from` in `to`'s
/// [`in_neighbours`] list. Unlike [`in_neighbours`], a pair bound to several internal inputs
/// (a 2-node ring, repeated explicit edges) appears once.
///
/// # Errors
/// As [`in_neighbours`].
pub fn edges(net: &Network) -> Result<Vec<(usize, usize)>, TopologyError> {
    let nb = in_neighbours(net)?;
    let mut out = Vec::with_capacity(nb.iter().map(Vec::len).sum());
    // `stamp[from] == to + 1`: `from → to` already listed.
    let mut stamp = vec![0usize; nb.len()];
    for (to, list) in nb.iter().enumerate() {
        for &from in list {
            if stamp[from] != to + 1 {
                stamp[from] = to + 1;
                out.push((from, to));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn net(count: usize, topology: Topology) -> Network {
        Network { count, topology }
    }

    #[test]
    fn in_degree_matches_in_neighbours() {
        for (count, t) in [
            (1, Topology::Ring),
            (2, Topology::Ring),
            (7, Topology::Ring),
            (6, Topology::Complete),
            (12, Topology::Grid2d { rows: 3, cols: 4 }),
            (5, Topology::Grid2d { rows: 5, cols: 1 }),
            (5, Topology::Star),
            (1, Topology::Path),
            (2, Topology::Path),
            (6, Topology::Path),
            (1, Topology::Chain),
            (6, Topology::Chain),
            (12, Topology::Torus { rows: 3, cols: 4 }),
            (4, Topology::Edges(vec![(0, 1), (2, 1), (3, 0)])),
        ] {
            let nw = net(count, t);
            let nb = in_neighbours(&nw).unwrap();
            for (i, l) in nb.iter().enumerate() {
                assert_eq!(in_degree(&nw, i), l.len(), "{nw:?} node {i}");
            }
        }
    }

    #[test]
    fn ring() {
        assert_eq!(
            in_neighbours(&net(0, Topology::Ring)).unwrap(),
            Vec::<Vec<usize>>::new()
        );
        assert_eq!(
            in_neighbours(&net(1, Topology::Ring)).unwrap(),
            vec![Vec::<usize>::new()]
        );
        assert_eq!(
            in_neighbours(&net(2, Topology::Ring)).unwrap(),
            vec![vec![1, 1], vec![0, 0]]
        );
        assert_eq!(
            edges(&net(2, Topology::Ring)).unwrap(),
            vec![(1, 0), (0, 1)]
        );
        assert_eq!(
            in_neighbours(&net(4, Topology::Ring)).unwrap(),
            vec![vec![3, 1], vec![0, 2], vec![1, 3], vec![2, 0]]
        );
    }

    #[test]
    fn complete_and_star() {
        assert_eq!(
            in_neighbours(&net(3, Topology::Complete)).unwrap(),
            vec![vec![1, 2], vec![0, 2], vec![0, 1]]
        );
        assert_eq!(
            in_neighbours(&net(4, Topology::Star)).unwrap(),
            vec![vec![1, 2, 3], vec![0], vec![0], vec![0]]
        );
        assert_eq!(
            in_neighbours(&net(1, Topology::Star)).unwrap(),
            vec![Vec::<usize>::new()]
        );
        assert_eq!(
            edges(&net(3, Topology::Star)).unwrap(),
            vec![(1, 0), (2, 0), (0, 1), (0, 2)]
        );
    }

    #[test]
    fn grid() {
        // 0 1 2
        // 3 4 5
        let g = in_neighbours(&net(6, Topology::Grid2d { rows: 2, cols: 3 })).unwrap();
        assert_eq!(g[0], vec![3, 1]);
        assert_eq!(g[1], vec![4, 0, 2]);
        assert_eq!(g[4], vec![1, 3, 5]);
        assert_eq!(g[5], vec![2, 4]);
        assert_eq!(
            in_neighbours(&net(5, Topology::Grid2d { rows: 2, cols: 3 })),
            Err(TopologyError::GridMismatch {
                rows: 2,
                cols: 3,
                count: 5
            })
        );
        assert!(in_neighbours(&net(
            0,
            Topology::Grid2d {
                rows: usize::MAX,
                cols: 2
            }
        ))
        .is_err());
        assert_eq!(
            in_neighbours(&net(3, Topology::Grid2d { rows: 1, cols: 3 })).unwrap(),
            vec![vec![1], vec![0, 2], vec![1]]
        );
    }

    #[test]
    fn explicit_edges() {
        let t = Topology::Edges(vec![(0, 1), (2, 1), (0, 1), (1, 0)]);
        assert_eq!(
            in_neighbours(&net(3, t.clone())).unwrap(),
            vec![vec![1], vec![0, 2, 0], vec![]]
        );
        assert_eq!(edges(&net(3, t)).unwrap(), vec![(1, 0), (0, 1), (2, 1)]);
        assert_eq!(
            in_neighbours(&net(3, Topology::Edges(vec![(0, 3)]))),
            Err(TopologyError::NodeOutOfRange {
                from: 0,
                to: 3,
                count: 3
            })
        );
        assert_eq!(
            in_neighbours(&net(3, Topology::Edges(vec![(2, 2)]))),
            Err(TopologyError::SelfLoop { node: 2 })
        );
    }

    #[test]
    fn path_chain_and_torus() {
        assert_eq!(
            in_neighbours(&net(4, Topology::Path)).unwrap(),
            vec![vec![1], vec![0, 2], vec![1, 3], vec![2]]
        );
        assert_eq!(
            in_neighbours(&net(3, Topology::Chain)).unwrap(),
            vec![vec![], vec![0], vec![1]]
        );
        assert_eq!(
            edges(&net(3, Topology::Chain)).unwrap(),
            vec![(0, 1), (1, 2)]
        );
        // 0 1 2
        // 3 4 5
        // 6 7 8
        let t = in_neighbours(&net(9, Topology::Torus { rows: 3, cols: 3 })).unwrap();
        assert_eq!(t[0], vec![6, 3, 2, 1]);
        assert_eq!(t[4], vec![1, 7, 3, 5]);
        assert_eq!(t[8], vec![5, 2, 7, 6]);
        // Every node sends to exactly four (the torus is regular both ways).
        let mut out = [0; 9];
        for l in &t {
            for &j in l {
                out[j] += 1;
            }
        }
        assert_eq!(out, [4; 9]);
        assert_eq!(
            in_neighbours(&net(6, Topology::Torus { rows: 2, cols: 3 })),
            Err(TopologyError::TorusTooSmall { rows: 2, cols: 3 })
        );
        assert_eq!(
            in_degrees(&net(8, Topology::Torus { rows: 3, cols: 3 })),
            Err(TopologyError::GridMismatch {
                rows: 3,
                cols: 3,
                count: 8
            })
        );
    }
}
