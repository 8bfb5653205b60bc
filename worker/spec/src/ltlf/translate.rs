//! LTLf → DFA by formula progression (Bacchus–Kabanza style) and minimisation.
//!
//! The formula is put in negation normal form over the "temporal atoms" (literals, `X`, `N`,
//! `U`, `R`). A DFA state is a pair `(obligation, ends_here)`: the obligation on the rest of
//! the trace as a positive Boolean combination of temporal atoms in DNF (clauses as sets,
//! absorbed — finitely many), and whether the trace read so far satisfies the formula if it
//! ends now. Reading letter `σ`:
//! - `prog(p) = [σ = p]`, `prog(X a) = prog(N a) = a`,
//!   `prog(a U b) = prog(b) ∨ (prog(a) ∧ a U b)`, `prog(a R b) = prog(b) ∧ (prog(a) ∨ a R b)`;
//! - `last(p) = [σ = p]`, `last(X a) = false`, `last(N a) = true`,
//!   `last(a U b) = last(a R b) = last(b)` (the value at the final position).
//!
//! The initial state is `(φ, false)`: LTLf traces are non-empty.

use super::parser::Formula;
use crate::dfa::{Dfa, Letter};
use std::collections::{BTreeMap, BTreeSet, HashMap, VecDeque};

type Id = usize;
type Dnf = BTreeSet<BTreeSet<Id>>;

#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Node {
    True,
    False,
    Lit(Letter, bool),
    Next(Id),
    WeakNext(Id),
    Until(Id, Id),
    Release(Id, Id),
    And(Vec<Id>),
    Or(Vec<Id>),
}

/// An atom of the formula is not a letter of the alphabet.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TranslateError {
    /// The atom names no region.
    #[error("`{name}` is no region; the labels are {labels}")]
    UnknownLabel {
        /// The atom.
        name: String,
        /// Its byte offset in the formula.
        offset: usize,
        /// The alphabet, listed.
        labels: String,
    },
    /// The progression exceeded the state limit.
    #[error("the formula's automaton has more than {0} states before minimisation")]
    TooLarge(usize),
    /// The progression exceeded its work budget ([`TRANSLATION_WORK`]).
    #[error(
        "translating the formula needs more than {limit} steps (stopped at {work}): its \
         automaton is too large; expected a smaller formula (fewer nested `X`, `U`, `F` under \
         `F`/`G`)"
    )]
    TooMuchWork {
        /// The work spent when it stopped.
        work: u64,
        /// [`TRANSLATION_WORK`].
        limit: u64,
    },
}

struct Arena {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
}

impl Arena {
    fn add(&mut self, n: Node) -> Id {
        if let Some(&i) = self.index.get(&n) {
            return i;
        }
        self.nodes.push(n.clone());
        self.index.insert(n, self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    fn nnf(&mut self, f: &Formula, neg: bool, alphabet: &[String]) -> Result<Id, TranslateError> {
        use Formula as F;
        let pair = |s: &mut Arena, a: &Formula, na: bool, b: &Formula, nb: bool| {
            Ok::<_, TranslateError>((s.nnf(a, na, alphabet)?, s.nnf(b, nb, alphabet)?))
        };
        Ok(match f {
            F::True => self.add(if neg { Node::False } else { Node::True }),
            F::False => self.add(if neg { Node::True } else { Node::False }),
            F::Atom(name, at) => {
                let l = alphabet.iter().position(|a| a == name).ok_or_else(|| {
                    TranslateError::UnknownLabel {
                        name: name.clone(),
                        offset: *at,
                        labels: alphabet
                            .iter()
                            .map(|a| format!("`{a}`"))
                            .collect::<Vec<_>>()
                            .join(", "),
                    }
                })?;
                self.add(Node::Lit(l, !neg))
            }
            F::Not(a) => self.nnf(a, !neg, alphabet)?,
            F::Next(a) => {
                let x = self.nnf(a, neg, alphabet)?;
                self.add(if neg {
                    Node::WeakNext(x)
                } else {
                    Node::Next(x)
                })
            }
            F::WeakNext(a) => {
                let x = self.nnf(a, neg, alphabet)?;
                self.add(if neg {
                    Node::Next(x)
                } else {
                    Node::WeakNext(x)
                })
            }
            F::Eventually(a) => {
                let x = self.nnf(a, neg, alphabet)?;
                if neg {
                    let f = self.add(Node::False);
                    self.add(Node::Release(f, x))
                } else {
                    let t = self.add(Node::True);
                    self.add(Node::Until(t, x))
                }
            }
            F::Always(a) => {
                let x = self.nnf(a, neg, alphabet)?;
                if neg {
                    let t = self.add(Node::True);
                    self.add(Node::Until(t, x))
                } else {
                    let f = self.add(Node::False);
                    self.add(Node::Release(f, x))
                }
            }
            F::Until(a, b) => {
                let (x, y) = pair(self, a, neg, b, neg)?;
                self.add(if neg {
                    Node::Release(x, y)
                } else {
                    Node::Until(x, y)
                })
            }
            F::Release(a, b) => {
                let (x, y) = pair(self, a, neg, b, neg)?;
                self.add(if neg {
                    Node::Until(x, y)
                } else {
                    Node::Release(x, y)
                })
            }
            F::WeakUntil(a, b) => {
                // a W b = b R (a | b);  !(a W b) = !b U (!a & !b).
                let (x, y) = pair(self, a, neg, b, neg)?;
                if neg {
                    let both = self.add(Node::And(sorted(vec![x, y])));
                    self.add(Node::Until(y, both))
                } else {
                    let either = self.add(Node::Or(sorted(vec![x, y])));
                    self.add(Node::Release(y, either))
                }
            }
            F::And(a, b) | F::Or(a, b) => {
                let (x, y) = pair(self, a, neg, b, neg)?;
                let is_and = matches!(f, F::And(..)) != neg;
                self.add(if is_and {
                    Node::And(sorted(vec![x, y]))
                } else {
                    Node::Or(sorted(vec![x, y]))
                })
            }
            F::Implies(a, b) => {
                // a -> b = !a | b;  !(a -> b) = a & !b.
                let (x, y) = pair(self, a, !neg, b, neg)?;
                self.add(if neg {
                    Node::And(sorted(vec![x, y]))
                } else {
                    Node::Or(sorted(vec![x, y]))
                })
            }
            F::Iff(a, b) => {
                // a <-> b = (a & b) | (!a & !b);  !(a <-> b) = (a & !b) | (!a & b).
                let (pa, pb) = pair(self, a, false, b, neg)?;
                let (na, nb) = pair(self, a, true, b, !neg)?;
                let l = self.add(Node::And(sorted(vec![pa, pb])));
                let r = self.add(Node::And(sorted(vec![na, nb])));
                self.add(Node::Or(sorted(vec![l, r])))
            }
        })
    }
}

fn sorted(mut v: Vec<Id>) -> Vec<Id> {
    v.sort_unstable();
    v.dedup();
    v
}

fn dnf_true() -> Dnf {
    BTreeSet::from([BTreeSet::new()])
}

/// Work units the translation may spend (clause pairs combined, clauses compared for
/// absorption, clause atoms stored per state), checked as it goes: a formula whose automaton
/// blows up (`F(p1 & X^40 p2)`: `2^40` obligations) is refused after `O(TRANSLATION_WORK)`
/// time and memory instead of exhausting the machine.
pub const TRANSLATION_WORK: u64 = 30_000_000;

/// The size of a DNF: its clauses' atoms plus one per clause (what copying or comparing it
/// costs).
fn atoms(d: &Dnf) -> usize {
    d.iter().map(|c| c.len() + 1).sum()
}

struct Translator<'a> {
    arena: &'a Arena,
    prog_memo: HashMap<(Id, Letter), Dnf>,
    /// Work spent so far (see [`TRANSLATION_WORK`]); once above it every operation returns
    /// the empty DNF and the caller stops.
    work: u64,
}

impl Translator<'_> {
    fn spend(&mut self, units: usize) -> bool {
        self.work = self.work.saturating_add(units as u64);
        self.work <= TRANSLATION_WORK
    }

    fn absorb(&mut self, d: Dnf) -> Dnf {
        if !self.spend(d.len().saturating_mul(atoms(&d))) {
            return Dnf::new();
        }
        let clauses: Vec<BTreeSet<Id>> = d.into_iter().collect();
        let mut out = Dnf::new();
        for (i, c) in clauses.iter().enumerate() {
            let dominated = clauses
                .iter()
                .enumerate()
                .any(|(j, o)| j != i && o.is_subset(c) && (o.len() < c.len() || j < i));
            if !dominated {
                out.insert(c.clone());
            }
        }
        out
    }

    fn and(&mut self, a: &Dnf, b: &Dnf) -> Dnf {
        let cost = a
            .len()
            .saturating_mul(atoms(b))
            .saturating_add(b.len().saturating_mul(atoms(a)));
        if !self.spend(cost) {
            return Dnf::new();
        }
        let mut out = Dnf::new();
        for x in a {
            for y in b {
                out.insert(x.union(y).copied().collect());
            }
        }
        self.absorb(out)
    }

    fn or(&mut self, a: &Dnf, b: &Dnf) -> Dnf {
        if !self.spend(atoms(a).saturating_add(atoms(b))) {
            return Dnf::new();
        }
        let u = a.union(b).cloned().collect();
        self.absorb(u)
    }

    fn dnf_of(&mut self, id: Id) -> Dnf {
        let arena = self.arena;
        match &arena.nodes[id] {
            Node::True => dnf_true(),
            Node::False => Dnf::new(),
            Node::And(v) => v.iter().fold(dnf_true(), |acc, &x| {
                let d = self.dnf_of(x);
                self.and(&acc, &d)
            }),
            Node::Or(v) => v.iter().fold(Dnf::new(), |acc, &x| {
                let d = self.dnf_of(x);
                self.or(&acc, &d)
            }),
            _ => BTreeSet::from([BTreeSet::from([id])]),
        }
    }

    /// Progression of any formula node through letter `a`.
    fn prog(&mut self, id: Id, a: Letter) -> Dnf {
        if let Some(d) = self.prog_memo.get(&(id, a)) {
            let d = d.clone();
            self.spend(atoms(&d));
            return d;
        }
        let d = match self.arena.nodes[id].clone() {
            Node::True => dnf_true(),
            Node::False => Dnf::new(),
            Node::Lit(p, pos) => {
                if (p == a) == pos {
                    dnf_true()
                } else {
                    Dnf::new()
                }
            }
            Node::Next(x) | Node::WeakNext(x) => self.dnf_of(x),
            Node::Until(x, y) => {
                let py = self.prog(y, a);
                let px = self.prog(x, a);
                let keep = self.and(&px, &BTreeSet::from([BTreeSet::from([id])]));
                self.or(&py, &keep)
            }
            Node::Release(x, y) => {
                let py = self.prog(y, a);
                let px = self.prog(x, a);
                let keep = self.or(&px, &BTreeSet::from([BTreeSet::from([id])]));
                self.and(&py, &keep)
            }
            Node::And(v) => v.iter().fold(dnf_true(), |acc, &x| {
                let d = self.prog(x, a);
                self.and(&acc, &d)
            }),
            Node::Or(v) => v.iter().fold(Dnf::new(), |acc, &x| {
                let d = self.prog(x, a);
                self.or(&acc, &d)
            }),
        };
        self.prog_memo.insert((id, a), d.clone());
        d
    }

    /// Whether the node holds at a final position labelled `a`.
    fn last(&self, id: Id, a: Letter) -> bool {
        match &self.arena.nodes[id] {
            Node::True => true,
            Node::False => false,
            Node::Lit(p, pos) => (*p == a) == *pos,
            Node::Next(_) => false,
            Node::WeakNext(_) => true,
            Node::Until(_, y) | Node::Release(_, y) => self.last(*y, a),
            Node::And(v) => v.iter().all(|&x| self.last(x, a)),
            Node::Or(v) => v.iter().any(|&x| self.last(x, a)),
        }
    }
}

/// Translates `f` into a minimal DFA over `alphabet` (the region labels and `else`), states
/// named `q0, q1, …` in breadth-first order.
pub fn to_dfa(f: &Formula, alphabet: &[String]) -> Result<Dfa, TranslateError> {
    const LIMIT: usize = 200_000;
    let mut arena = Arena {
        nodes: Vec::new(),
        index: HashMap::new(),
    };
    let root = arena.nnf(f, false, alphabet)?;
    let mut tr = Translator {
        arena: &arena,
        prog_memo: HashMap::new(),
        work: 0,
    };
    let start = (tr.dnf_of(root), false);
    let mut index: BTreeMap<(Dnf, bool), usize> = BTreeMap::new();
    let mut states = vec![start.clone()];
    index.insert(start, 0);
    let mut transitions = Vec::new();
    let mut queue = VecDeque::from([0usize]);
    let too_large = |work: u64| TranslateError::TooMuchWork {
        work,
        limit: TRANSLATION_WORK,
    };
    while let Some(i) = queue.pop_front() {
        let obligation = states[i].0.clone();
        for a in 0..alphabet.len() {
            let mut next = Dnf::new();
            let mut ends = false;
            for clause in &obligation {
                let mut c = dnf_true();
                for &x in clause {
                    let d = tr.prog(x, a);
                    c = tr.and(&c, &d);
                }
                next = tr.or(&next, &c);
                ends |= clause.iter().all(|&x| tr.last(x, a));
            }
            if tr.work > TRANSLATION_WORK {
                return Err(too_large(tr.work));
            }
            let key = (next, ends);
            let j = match index.get(&key) {
                Some(&j) => j,
                None => {
                    let atoms: usize = key.0.iter().map(|c| c.len() + 1).sum();
                    if states.len() >= LIMIT
                        || (states.len() + 1).saturating_mul(alphabet.len())
                            > crate::dfa::MAX_TRANSITIONS
                    {
                        return Err(TranslateError::TooLarge(states.len()));
                    }
                    if !tr.spend(atoms.saturating_mul(2)) {
                        return Err(too_large(tr.work));
                    }
                    states.push(key.clone());
                    index.insert(key, states.len() - 1);
                    queue.push_back(states.len() - 1);
                    states.len() - 1
                }
            };
            transitions.push((i, a, j));
        }
    }
    let names = (0..states.len()).map(|i| format!("s{i}")).collect();
    let accepting = states.iter().map(|s| s.1).collect();
    let dfa = Dfa::from_transitions(names, alphabet.to_vec(), 0, accepting, &transitions)
        .map_err(|_| TranslateError::TooLarge(LIMIT))?;
    Ok(dfa.minimize().with_numbered_states())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltlf::parse;

    fn alpha(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    /// Direct LTLf semantics on a non-empty word (the brute-force twin of the translation).
    fn holds(f: &Formula, w: &[Letter], i: usize, al: &[String]) -> bool {
        use Formula as F;
        let n = w.len();
        match f {
            F::True => true,
            F::False => false,
            F::Atom(a, _) => al[w[i]] == *a,
            F::Not(a) => !holds(a, w, i, al),
            F::Next(a) => i + 1 < n && holds(a, w, i + 1, al),
            F::WeakNext(a) => i + 1 >= n || holds(a, w, i + 1, al),
            F::Eventually(a) => (i..n).any(|j| holds(a, w, j, al)),
            F::Always(a) => (i..n).all(|j| holds(a, w, j, al)),
            F::Until(a, b) => {
                (i..n).any(|j| holds(b, w, j, al) && (i..j).all(|k| holds(a, w, k, al)))
            }
            F::Release(a, b) => {
                (i..n).all(|j| holds(b, w, j, al) || (i..j).any(|k| holds(a, w, k, al)))
            }
            F::WeakUntil(a, b) => {
                (i..n).any(|j| holds(b, w, j, al) && (i..j).all(|k| holds(a, w, k, al)))
                    || (i..n).all(|j| holds(a, w, j, al))
            }
            F::And(a, b) => holds(a, w, i, al) && holds(b, w, i, al),
            F::Or(a, b) => holds(a, w, i, al) || holds(b, w, i, al),
            F::Implies(a, b) => !holds(a, w, i, al) || holds(b, w, i, al),
            F::Iff(a, b) => holds(a, w, i, al) == holds(b, w, i, al),
        }
    }

    #[test]
    fn translation_matches_the_semantics_on_all_short_words() {
        let al = alpha(&["a", "b", "c", "else"]);
        for text in [
            "a",
            "!a",
            "X a",
            "N a",
            "!X a",
            "F a",
            "G a",
            "a U b",
            "a R b",
            "a W b",
            "G (a -> X b)",
            "F G a",
            "G F a",
            "a & G !(b | c)",
            "(a U b) <-> (c R a)",
            "X X X a",
            "G (a -> F b) & F c",
            "!(a U (b & X c))",
            "true",
            "false",
            "N false",
        ] {
            let f = parse(text).expect("parses");
            let d = to_dfa(&f, &al).expect("translates");
            let mut words: Vec<Vec<Letter>> = vec![vec![]];
            for _len in 1..=6 {
                words = words
                    .iter()
                    .flat_map(|w| (0..al.len()).map(move |l| [w.clone(), vec![l]].concat()))
                    .collect();
                for w in &words {
                    assert_eq!(d.accepts(w), holds(&f, w, 0, &al), "{text} on {w:?}");
                }
            }
            assert!(!d.accepts(&[]), "{text}: empty trace");
        }
    }

    #[test]
    fn kuramoto_formula_has_the_papers_shape() {
        let al = alpha(&["p0", "p1", "p2", "p3", "p4", "p5", "else"]);
        let f = parse("p1 & G !(p0 | p2) | p4 & G !(p3 | p5)").expect("parses");
        let d = to_dfa(&f, &al).expect("translates");
        // q0, "G!(p0|p2)", "G!(p3|p5)", the rejecting sink.
        assert_eq!(d.len(), 4, "{d:?}");
        let e = to_dfa(&parse("p1 & G nope").expect("parses"), &al).unwrap_err();
        assert!(
            matches!(e, TranslateError::UnknownLabel { offset: 7, .. }),
            "{e:?}"
        );
    }
}
