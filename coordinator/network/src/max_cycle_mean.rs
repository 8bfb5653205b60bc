//! The small-gain cycle condition (4.1) for linear gains, as a maximum-cycle-mean problem.
//!
//! For `κ_ij(s) = g_ij·s`, `κ_{i1 i2}∘…∘κ_{ir i1} < I_d` for every cycle (self loops `κ_ii`
//! included, as cycles of length 1) iff every cycle product `g_{i1 i2}·…·g_{ir i1} < 1`, iff the
//! maximum over cycles of the geometric mean `(g_{i1 i2}·…·g_{ir i1})^{1/r}` is `< 1`, iff the
//! maximum cycle mean of the log-weights `ln g_ij` is `< 0`. (Closed walks need not be
//! considered separately: a closed walk's mean is a weighted average of its simple cycles'.)
//!
//! # Algorithm
//! Edges of weight `0` are dropped (no cycle through them has positive gain), the rest become
//! arcs `i → j` with weight `ln κ_ij` (`+∞` allowed). Then:
//! 1. strongly connected components by an iterative Tarjan (no recursion), `O(n + m)`;
//! 2. an arc of weight `+∞` inside a component closes a cycle of infinite gain: the answer is
//!    `+∞`, with that arc and a shortest path back (BFS) as the critical cycle;
//! 3. otherwise each component with a cycle is solved by Howard's policy iteration
//!    (Cochet-Terrasson, Cohen, Gaubert, McGettrick, Quadrat 1998), which returns the mean `λ`,
//!    a critical cycle (the optimal policy's cycle) and a max-plus eigenvector `x` with
//!    `λ + x_i ≥ ln κ_ij + x_j` on every arc — a certificate, checked, that no cycle beats `λ`.
//!    Each iteration is `O(n + m)`. The first-order improvement is applied to the whole
//!    component at once (every node whose cycle mean is below the best is re-pointed along a
//!    reverse-BFS tree into the best cycle's basin), so in practice the count does not grow
//!    with the diameter: about 15–20 iterations for a heterogeneous 10 000-node ring or
//!    100×100 grid, a few milliseconds. Comparisons use a tolerance
//!    `ε = 16·(n+1)·max(1, max |ln κ|)·2⁻⁵²` above the rounding noise of the potentials; the
//!    certificate then bounds every cycle's mean by the reported one times `e^{2ε}`, and the
//!    reported value is the reported cycle's own geometric mean. Should Howard exceed
//!    `n + 100` iterations (no polynomial bound is known) or its certificate fail through
//!    rounding, the component falls back to Karp's algorithm in a memory-conscious form:
//!    `O(n·m)` time, `O(n^{3/2})` memory (rows of the DP table are kept only every `√n` levels
//!    and recomputed to recover the maximising walk, which contains a critical cycle).
//!
//! Memory is `O(n + m)` (Howard) or `O(n^{3/2} + m)` (fallback); time `O(n + m)` per Howard
//! iteration, `O(n·m)` worst case overall.

use super::{GainGraph, NetworkError};
use serde::{Deserialize, Serialize};

/// The maximum cycle (geometric) mean of a gain graph and a cycle attaining it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaxCycleMean {
    /// `max over cycles (κ_{i1 i2}·…·κ_{ir i1})^{1/r}` (e.g. `0.998`); `+∞` if an infinite
    /// gain lies on a cycle. The cycle condition (4.1) holds iff `value < 1`.
    pub value: f64,
    /// A simple critical cycle `[i1, …, ir]` (distinct nodes): `(i1, i2), …, (ir, i1)` are
    /// edges `(receiver, sender)` of the graph (`[i]` for a self loop) and its geometric mean
    /// is `value`.
    pub critical_cycle: Vec<usize>,
}

/// The maximum cycle mean of `graph`, or `None` if no cycle has positive gain (the graph
/// restricted to nonzero gains is acyclic: the cycle condition holds trivially).
///
/// # Errors
/// Those of [`GainGraph::validate`].
pub fn max_cycle_mean(graph: &GainGraph) -> Result<Option<MaxCycleMean>, NetworkError> {
    Ok(Analysis::new(graph, Solver::Auto)?.max_cycle_mean())
}

/// Arcs `tail → head` with log weight, grouped by tail (compressed rows).
#[derive(Debug)]
pub(crate) struct Arcs {
    /// Arcs of node `v`: `start[v]..start[v + 1]`.
    pub(crate) start: Vec<usize>,
    /// Head of each arc.
    pub(crate) head: Vec<usize>,
    /// `ln κ` of each arc, `> −∞`, possibly `+∞`.
    pub(crate) logw: Vec<f64>,
}

impl Arcs {
    /// The nonzero gains of a validated graph (self gains included).
    fn new(g: &GainGraph) -> Arcs {
        let mut list: Vec<(usize, usize, f64)> = Vec::with_capacity(g.n + g.edges.len());
        for (i, &k) in g.self_gain.iter().enumerate() {
            if k > 0.0 {
                list.push((i, i, k.ln()));
            }
        }
        for &(i, j, k) in &g.edges {
            if k > 0.0 {
                list.push((i, j, k.ln()));
            }
        }
        let mut start = vec![0usize; g.n + 1];
        for a in &list {
            start[a.0 + 1] += 1;
        }
        for v in 0..g.n {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut head = vec![0usize; list.len()];
        let mut logw = vec![0.0f64; list.len()];
        for (t, h, w) in list {
            head[fill[t]] = h;
            logw[fill[t]] = w;
            fill[t] += 1;
        }
        Arcs { start, head, logw }
    }

    /// The arc indices leaving `v`.
    pub(crate) fn out(&self, v: usize) -> std::ops::Range<usize> {
        self.start[v]..self.start[v + 1]
    }
}

/// Which per-component solver to use (tests force Karp).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Solver {
    /// Howard, falling back to Karp.
    Auto,
    /// Karp only.
    #[cfg_attr(not(test), allow(dead_code))]
    Karp,
}

/// Everything the cycle condition and the scaling need: components and their solutions.
#[derive(Debug)]
pub(crate) struct Analysis {
    /// The nonzero arcs.
    pub(crate) arcs: Arcs,
    /// Component index of every node.
    pub(crate) comp_of: Vec<usize>,
    /// Components in Tarjan's emission order: every arc between components goes from a later
    /// component to an earlier one (sinks first).
    pub(crate) comps: Vec<Vec<usize>>,
    /// Per node, a potential `x` with `λ_C + x_i ≥ ln κ_ij + x_j` for arcs inside its
    /// component `C` of mean `λ_C` (0 on acyclic components). Unset (0) if `best` is infinite.
    pub(crate) potential: Vec<f64>,
    /// The best component's log mean and critical cycle.
    pub(crate) best: Option<(f64, Vec<usize>)>,
    /// How many components fell back from Howard to Karp.
    pub(crate) fallbacks: usize,
}

impl Analysis {
    /// Validates and analyses `g`.
    pub(crate) fn new(g: &GainGraph, solver: Solver) -> Result<Analysis, NetworkError> {
        g.validate()?;
        let arcs = Arcs::new(g);
        let (comp_of, comps) = tarjan(&arcs, g.n);
        let mut an = Analysis {
            potential: vec![0.0; g.n],
            arcs,
            comp_of,
            comps,
            best: None,
            fallbacks: 0,
        };
        if let Some(cycle) = an.infinite_cycle() {
            an.best = Some((f64::INFINITY, cycle));
            return Ok(an);
        }
        let mut loc = vec![usize::MAX; g.n];
        for c in 0..an.comps.len() {
            let nodes = &an.comps[c];
            for (k, &v) in nodes.iter().enumerate() {
                loc[v] = k;
            }
            let local = Local::new(&an.arcs, nodes, &loc);
            if local.head.is_empty() {
                continue; // a single node without self loop: no cycle
            }
            let solved = match solver {
                Solver::Auto => match howard(&local, nodes.len() + 100) {
                    Some(s) => s,
                    None => {
                        an.fallbacks += 1;
                        karp(&local)
                    }
                },
                Solver::Karp => karp(&local),
            };
            for (k, &v) in nodes.iter().enumerate() {
                an.potential[v] = solved.potential[k];
            }
            let mean = local.cycle_log_mean(&solved.cycle);
            if an.best.as_ref().is_none_or(|b| mean > b.0) {
                an.best = Some((mean, solved.cycle.iter().map(|&k| nodes[k]).collect()));
            }
        }
        Ok(an)
    }

    /// The public answer.
    pub(crate) fn max_cycle_mean(&self) -> Option<MaxCycleMean> {
        self.best.as_ref().map(|(m, c)| MaxCycleMean {
            value: m.exp(),
            critical_cycle: c.clone(),
        })
    }

    /// A cycle through an infinite arc inside a component, if any.
    fn infinite_cycle(&self) -> Option<Vec<usize>> {
        let n = self.comp_of.len();
        for t in 0..n {
            for a in self.arcs.out(t) {
                let h = self.arcs.head[a];
                if self.arcs.logw[a] == f64::INFINITY && self.comp_of[h] == self.comp_of[t] {
                    let mut cycle = vec![t];
                    let path = self.path_within(h, t);
                    cycle.extend_from_slice(&path[..path.len().saturating_sub(1)]);
                    return Some(cycle);
                }
            }
        }
        None
    }

    /// A shortest path `from, …, to` inside `from`'s component (BFS); `[from]` if equal.
    fn path_within(&self, from: usize, to: usize) -> Vec<usize> {
        let n = self.comp_of.len();
        let c = self.comp_of[from];
        let mut parent = vec![usize::MAX; n];
        parent[from] = from;
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(v) = queue.pop_front() {
            if v == to {
                break;
            }
            for a in self.arcs.out(v) {
                let h = self.arcs.head[a];
                if parent[h] == usize::MAX && self.comp_of[h] == c {
                    parent[h] = v;
                    queue.push_back(h);
                }
            }
        }
        let mut path = vec![to];
        let mut v = to;
        // `to` is reachable (same component); the guard only bounds the loop.
        while v != from && parent[v] != usize::MAX && path.len() <= n {
            v = parent[v];
            path.push(v);
        }
        path.reverse();
        path
    }
}

/// Strongly connected components (iterative Tarjan): the component of every node and the
/// components in emission order (reverse topological: arcs between components point to
/// earlier ones).
fn tarjan(arcs: &Arcs, n: usize) -> (Vec<usize>, Vec<Vec<usize>>) {
    const UNSEEN: usize = usize::MAX;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0usize; n];
    let mut on_stack = vec![false; n];
    let mut stack: Vec<usize> = Vec::new();
    let mut comp_of = vec![0usize; n];
    let mut comps: Vec<Vec<usize>> = Vec::new();
    let mut counter = 0usize;
    // (node, next arc to look at)
    let mut call: Vec<(usize, usize)> = Vec::new();
    for s in 0..n {
        if index[s] != UNSEEN {
            continue;
        }
        index[s] = counter;
        low[s] = counter;
        counter += 1;
        stack.push(s);
        on_stack[s] = true;
        call.push((s, arcs.start[s]));
        while let Some(top) = call.last_mut() {
            let v = top.0;
            if top.1 < arcs.start[v + 1] {
                let w = arcs.head[top.1];
                top.1 += 1;
                if index[w] == UNSEEN {
                    index[w] = counter;
                    low[w] = counter;
                    counter += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    call.push((w, arcs.start[w]));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(u, _)) = call.last() {
                    low[u] = low[u].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut comp = Vec::new();
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        comp_of[w] = comps.len();
                        comp.push(w);
                        if w == v {
                            break;
                        }
                    }
                    comp.reverse();
                    comps.push(comp);
                }
            }
        }
    }
    (comp_of, comps)
}

/// One component's arcs in local numbering (finite weights: infinite arcs inside a component
/// were handled before).
#[derive(Debug)]
struct Local {
    start: Vec<usize>,
    head: Vec<usize>,
    w: Vec<f64>,
}

/// A component's solution in local numbering.
#[derive(Debug)]
struct Solved {
    /// A simple critical cycle.
    cycle: Vec<usize>,
    /// `x` with `λ + x_i ≥ w_ij + x_j` (up to rounding) on every arc.
    potential: Vec<f64>,
}

impl Local {
    /// The arcs of `arcs` between `nodes` (`loc` maps a global node to its position in
    /// `nodes`, and must be set for them).
    fn new(arcs: &Arcs, nodes: &[usize], loc: &[usize]) -> Local {
        let mut start = Vec::with_capacity(nodes.len() + 1);
        let mut head = Vec::new();
        let mut w = Vec::new();
        start.push(0);
        for &v in nodes {
            for a in arcs.out(v) {
                let h = arcs.head[a];
                let l = loc[h];
                if l < nodes.len() && nodes[l] == h {
                    head.push(l);
                    w.push(arcs.logw[a]);
                }
            }
            start.push(head.len());
        }
        Local { start, head, w }
    }

    fn len(&self) -> usize {
        self.start.len() - 1
    }

    fn out(&self, v: usize) -> std::ops::Range<usize> {
        self.start[v]..self.start[v + 1]
    }

    /// Mean log weight of `cycle` (best parallel arc per step); `−∞` if not a cycle.
    fn cycle_log_mean(&self, cycle: &[usize]) -> f64 {
        let mut s = 0.0;
        for (k, &a) in cycle.iter().enumerate() {
            let b = cycle[(k + 1) % cycle.len()];
            let best = self
                .out(a)
                .filter(|&e| self.head[e] == b)
                .map(|e| self.w[e])
                .fold(f64::NEG_INFINITY, f64::max);
            s += best;
        }
        if cycle.is_empty() {
            f64::NEG_INFINITY
        } else {
            s / cycle.len() as f64
        }
    }

    /// One step of the walk DP: `next[v] = max_{u→v} cur[u] + w`, recording the maximising
    /// predecessor in `parent` if given.
    fn step(&self, cur: &[f64], next: &mut [f64], mut parent: Option<&mut [usize]>) {
        next.fill(f64::NEG_INFINITY);
        for (u, &cu) in cur.iter().enumerate() {
            if cu == f64::NEG_INFINITY {
                continue;
            }
            for a in self.out(u) {
                let v = self.head[a];
                let val = cu + self.w[a];
                if val > next[v] {
                    next[v] = val;
                    if let Some(p) = parent.as_deref_mut() {
                        p[v] = u;
                    }
                }
            }
        }
    }
}

/// The arcs of a [`Local`] grouped by head.
struct Reverse {
    /// In-arcs of `v`: `arc[start[v]..start[v + 1]]`.
    start: Vec<usize>,
    /// Arc indices (into the [`Local`]).
    arc: Vec<usize>,
    /// Tail of every arc (by arc index).
    tail: Vec<usize>,
}

impl Reverse {
    fn new(g: &Local) -> Reverse {
        let k = g.len();
        let mut tail = vec![0usize; g.head.len()];
        let mut start = vec![0usize; k + 1];
        for v in 0..k {
            for a in g.out(v) {
                tail[a] = v;
                start[g.head[a] + 1] += 1;
            }
        }
        for v in 0..k {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut arc = vec![0usize; g.head.len()];
        for (a, &h) in g.head.iter().enumerate() {
            arc[fill[h]] = a;
            fill[h] += 1;
        }
        Reverse { start, arc, tail }
    }
}

/// Howard's policy iteration on a strongly connected component in which every node has an
/// out-arc. `None` if `max_iter` iterations do not suffice or the final certificate fails.
fn howard(g: &Local, max_iter: usize) -> Option<Solved> {
    let k = g.len();
    let scale = g.w.iter().fold(1.0f64, |m, w| m.max(w.abs()));
    // Above the rounding noise of potentials, which are sums of up to k terms of size ≤ 2·scale.
    let eps = 16.0 * (k as f64 + 1.0) * scale * f64::EPSILON;
    let mut pol = Vec::with_capacity(k);
    for v in 0..k {
        let mut best = None::<usize>;
        for a in g.out(v) {
            if best.is_none_or(|b| g.w[a] > g.w[b]) {
                best = Some(a);
            }
        }
        pol.push(best?);
    }
    let mut eta = vec![0.0f64; k];
    let mut x = vec![0.0f64; k];
    let mut state = vec![0u8; k];
    let mut pos = vec![0usize; k];
    let mut path: Vec<usize> = Vec::with_capacity(k);
    let rev = Reverse::new(g);
    let mut reached = vec![false; k];
    let mut queue: Vec<usize> = Vec::with_capacity(k);
    for _ in 0..max_iter {
        // Value determination: every node follows its policy into a cycle; `eta` is that
        // cycle's mean, `x` the bias (0 at the cycle's root).
        state.fill(0);
        for s in 0..k {
            if state[s] != 0 {
                continue;
            }
            path.clear();
            let mut v = s;
            while state[v] == 0 {
                state[v] = 1;
                pos[v] = path.len();
                path.push(v);
                v = g.head[pol[v]];
            }
            if state[v] == 1 {
                let p = pos[v];
                let len = (path.len() - p) as f64;
                let mean = path[p..].iter().map(|&u| g.w[pol[u]]).sum::<f64>() / len;
                eta[v] = mean;
                x[v] = 0.0;
                state[v] = 2;
                for &u in path[p + 1..].iter().rev() {
                    let a = pol[u];
                    eta[u] = mean;
                    x[u] = g.w[a] - mean + x[g.head[a]];
                    state[u] = 2;
                }
                path.truncate(p);
            }
            for &u in path.iter().rev() {
                let a = pol[u];
                let j = g.head[a];
                eta[u] = eta[j];
                x[u] = g.w[a] - eta[j] + x[j];
                state[u] = 2;
            }
        }
        // Policy improvement, first on the cycle means: every node whose mean is below the
        // best `top` (by more than eps) is re-pointed along a reverse-BFS tree into the nodes
        // that attain it — Howard's first-order step applied to all levels at once, so the
        // best cycle's basin covers the component in one iteration instead of one hop per
        // iteration.
        let top = eta.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if eta.iter().any(|&e| e < top - eps) {
            queue.clear();
            for v in 0..k {
                reached[v] = eta[v] >= top - eps;
                if reached[v] {
                    queue.push(v);
                }
            }
            let mut q = 0;
            while q < queue.len() {
                let v = queue[q];
                q += 1;
                for &a in &rev.arc[rev.start[v]..rev.start[v + 1]] {
                    let u = rev.tail[a];
                    if !reached[u] {
                        reached[u] = true;
                        pol[u] = a;
                        queue.push(u);
                    }
                }
            }
            continue;
        }
        let mut changed = false;
        for v in 0..k {
            let mut best = x[v] + eps;
            let mut cand = None;
            for a in g.out(v) {
                let j = g.head[a];
                if eta[j] >= eta[v] - eps {
                    let val = g.w[a] - eta[v] + x[j];
                    if val > best {
                        best = val;
                        cand = Some(a);
                    }
                }
            }
            if let Some(a) = cand {
                pol[v] = a;
                changed = true;
            }
        }
        if changed {
            continue;
        }
        // Converged. Certificate: λ + x_i ≥ w_ij + x_j on every arc, up to 2·eps.
        let (top, lambda) =
            eta.iter()
                .copied()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |b, (v, e)| if e > b.1 { (v, e) } else { b },
                );
        for v in 0..k {
            for a in g.out(v) {
                if g.w[a] + x[g.head[a]] - x[v] > lambda + 2.0 * eps {
                    return None;
                }
            }
        }
        let mut v = top;
        for _ in 0..k {
            v = g.head[pol[v]];
        }
        let mut cycle = vec![v];
        let mut u = g.head[pol[v]];
        while u != v && cycle.len() <= k {
            cycle.push(u);
            u = g.head[pol[u]];
        }
        return Some(Solved {
            cycle,
            potential: x,
        });
    }
    None
}

/// Karp's algorithm on a strongly connected component with at least one arc, keeping DP rows
/// only every `⌈√k⌉` levels: `O(k·m)` time, `O(k^{3/2})` memory.
///
/// `D_l(v)` is the heaviest `l`-arc walk from node 0 to `v`; `λ = max_v min_{l<k}
/// (D_k(v) − D_l(v))/(k − l)`. Every cycle on a heaviest `k`-arc walk to a maximising `v` is
/// critical (removing it leaves a walk no heavier than the longest path, which `D_k(v)`
/// attains); the potential is `x = −π` with `π(v) = max_l (D_l(v) − l·λ)`.
fn karp(g: &Local) -> Solved {
    let k = g.len();
    let b = ((k as f64).sqrt().ceil() as usize).max(1);
    let row0 = {
        let mut r = vec![f64::NEG_INFINITY; k];
        r[0] = 0.0;
        r
    };
    let mut cur = row0.clone();
    let mut next = vec![f64::NEG_INFINITY; k];
    // Pass 1: D_k, and checkpoints at levels 0, b, 2b, … < k.
    let mut checkpoints = vec![row0.clone()];
    for level in 1..=k {
        g.step(&cur, &mut next, None);
        std::mem::swap(&mut cur, &mut next);
        if level % b == 0 && level < k {
            checkpoints.push(cur.clone());
        }
    }
    let dk = cur.clone();
    // Pass 2: λ and the maximising node.
    let mut ratio = vec![f64::INFINITY; k];
    cur.copy_from_slice(&row0);
    for level in 0..k {
        let span = (k - level) as f64;
        for v in 0..k {
            if dk[v] > f64::NEG_INFINITY && cur[v] > f64::NEG_INFINITY {
                ratio[v] = ratio[v].min((dk[v] - cur[v]) / span);
            }
        }
        g.step(&cur, &mut next, None);
        std::mem::swap(&mut cur, &mut next);
    }
    let (vstar, lambda) = (0..k)
        .filter(|&v| dk[v] > f64::NEG_INFINITY && ratio[v] < f64::INFINITY)
        .fold((0, f64::NEG_INFINITY), |best, v| {
            if ratio[v] > best.1 {
                (v, ratio[v])
            } else {
                best
            }
        });
    // The heaviest k-arc walk to v*, backwards, segment by segment from the checkpoints.
    let mut parents = vec![vec![0usize; k]; b];
    let mut walk = vec![vstar];
    let mut v = vstar;
    let mut level = k;
    while level > 0 {
        let seg = (level - 1) / b;
        let base = seg * b;
        cur.copy_from_slice(&checkpoints[seg]);
        for p in parents.iter_mut().take(level - base) {
            g.step(&cur, &mut next, Some(p));
            std::mem::swap(&mut cur, &mut next);
        }
        for p in parents[..level - base].iter().rev() {
            v = p[v];
            walk.push(v);
        }
        level = base;
    }
    // `walk` is W_k, W_{k−1}, …, W_0: the first repeat closes a simple cycle.
    let mut seen = vec![usize::MAX; k];
    let mut cycle = vec![vstar];
    for (t, &u) in walk.iter().enumerate() {
        if seen[u] != usize::MAX {
            cycle = walk[seen[u] + 1..=t].iter().rev().copied().collect();
            break;
        }
        seen[u] = t;
    }
    // Pass 3: the potential.
    let mut pi = vec![f64::NEG_INFINITY; k];
    cur.copy_from_slice(&row0);
    for level in 0..=k {
        for v in 0..k {
            if cur[v] > f64::NEG_INFINITY {
                pi[v] = pi[v].max(cur[v] - level as f64 * lambda);
            }
        }
        if level < k {
            g.step(&cur, &mut next, None);
            std::mem::swap(&mut cur, &mut next);
        }
    }
    Solved {
        cycle,
        potential: pi.into_iter().map(|p| -p).collect(),
    }
}

#[cfg(test)]
mod tests;
