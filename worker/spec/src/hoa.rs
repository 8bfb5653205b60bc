//! A DFA in the HOA format as Spot writes it (`HOA: v1`, `Start:`, `AP:`, state-based
//! acceptance `{0}` marking the final states, explicit edge labels `[0&!1]` over the AP
//! indices).
//!
//! Edge labels are Boolean formulas over the atomic propositions; over our mutually exclusive
//! alphabet (Remark 4.3) the letter of region `p` is the valuation "only `p` true" and
//! [`crate::ELSE`] is "all false". A label is evaluated at each letter, so conjunctions,
//! disjunctions and negations resolve to sets of letters exactly as the paper's Remark says.

use crate::dfa::{Dfa, DfaError, MAX_STATES, MAX_TRANSITIONS};
use crate::error::{token, ParseError};
use std::collections::BTreeMap;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Header(String),
    Str(String),
    Int(usize),
    Ident(String),
    Sym(char),
    Body,
    End,
}

fn lex(text: &str) -> Result<Vec<(Tok, usize)>, ParseError> {
    let b = text.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if text[i..].starts_with("/*") {
            match text[i + 2..].find("*/") {
                Some(k) => i += k + 4,
                None => return Err(ParseError::at(text, i, "unterminated comment `/*`")),
            }
        } else if c == b'"' {
            let s = i;
            i += 1;
            let mut v = String::new();
            loop {
                match b.get(i) {
                    None => return Err(ParseError::at(text, s, "unterminated string")),
                    Some(b'"') => break,
                    Some(b'\\') => {
                        if let Some(ch) = text[i + 1..].chars().next() {
                            v.push(ch);
                            i += 1 + ch.len_utf8();
                        } else {
                            i += 1;
                        }
                    }
                    Some(_) => {
                        let ch = text[i..].chars().next().unwrap_or('?');
                        v.push(ch);
                        i += ch.len_utf8();
                    }
                }
            }
            i += 1;
            out.push((Tok::Str(v), s));
        } else if text[i..].starts_with("--BODY--") {
            out.push((Tok::Body, i));
            i += 8;
        } else if text[i..].starts_with("--END--") {
            out.push((Tok::End, i));
            i += 7;
        } else if c.is_ascii_digit() {
            let s = i;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
            let n = text[s..i]
                .parse()
                .ok()
                .filter(|&n: &usize| n <= MAX_STATES)
                .ok_or_else(|| {
                    ParseError::at(
                        text,
                        s,
                        format!(
                            "integer above the limit of {MAX_STATES} (states and atomic \
                             propositions of an automaton)"
                        ),
                    )
                })?;
            out.push((Tok::Int(n), s));
        } else if c.is_ascii_alphabetic() || c == b'_' || c == b'@' {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"_-@.".contains(&b[i])) {
                i += 1;
            }
            if b.get(i) == Some(&b':') {
                i += 1;
                out.push((Tok::Header(text[s..i - 1].to_string()), s));
            } else {
                out.push((Tok::Ident(text[s..i].to_string()), s));
            }
        } else if b"[]{}()!&|".contains(&c) {
            out.push((Tok::Sym(c as char), i));
            i += 1;
        } else {
            let ch = text[i..].chars().next().unwrap_or('?');
            return Err(ParseError::at(
                text,
                i,
                format!("unexpected character `{}`", token(&ch.to_string())),
            ));
        }
    }
    Ok(out)
}

#[derive(Clone, Debug)]
enum Label {
    True,
    False,
    Ap(usize),
    Not(Box<Label>),
    And(Box<Label>, Box<Label>),
    Or(Box<Label>, Box<Label>),
}

impl Label {
    /// The letters on which the label holds, as a bit set of `words` words: letter `l` makes
    /// exactly the APs `i` with `ap_letter[i] == l` true. `O(label size × words)`.
    fn letters(&self, ap_letter: &[usize], words: usize) -> Vec<u64> {
        match self {
            Label::True => vec![u64::MAX; words],
            Label::False => vec![0; words],
            Label::Ap(i) => {
                let mut v = vec![0; words];
                if let Some(&l) = ap_letter.get(*i) {
                    v[l / 64] |= 1 << (l % 64);
                }
                v
            }
            Label::Not(a) => a
                .letters(ap_letter, words)
                .into_iter()
                .map(|w| !w)
                .collect(),
            Label::And(a, b) => a
                .letters(ap_letter, words)
                .iter()
                .zip(b.letters(ap_letter, words))
                .map(|(x, y)| x & y)
                .collect(),
            Label::Or(a, b) => a
                .letters(ap_letter, words)
                .iter()
                .zip(b.letters(ap_letter, words))
                .map(|(x, y)| x | y)
                .collect(),
        }
    }
}

struct P<'a> {
    text: &'a str,
    toks: Vec<(Tok, usize)>,
    pos: usize,
    n_ap: usize,
    /// Nesting (`!`, `(`) and size (operators) of the label being read, capped at
    /// [`MAX_LABEL`] so that no label recurses deeply.
    depth: usize,
    size: usize,
}

/// The deepest nesting and the most `&`/`|` operators of one edge label.
const MAX_LABEL: usize = 1000;

impl P<'_> {
    fn peek(&self) -> Option<&(Tok, usize)> {
        self.toks.get(self.pos)
    }

    fn at(&self) -> usize {
        self.peek().map_or(self.text.len(), |t| t.1)
    }

    fn err(&self, msg: impl Into<String>) -> ParseError {
        ParseError::at(self.text, self.at(), msg)
    }

    fn next(&mut self) -> Option<(Tok, usize)> {
        let t = self.toks.get(self.pos).cloned();
        self.pos += 1;
        t
    }

    fn int(&mut self, what: &str) -> Result<usize, ParseError> {
        match self.peek() {
            Some((Tok::Int(n), _)) => {
                let n = *n;
                self.pos += 1;
                Ok(n)
            }
            _ => Err(self.err(format!("expected {what} (a non-negative integer)"))),
        }
    }

    fn sym(&mut self, c: char) -> Result<(), ParseError> {
        match self.peek() {
            Some((Tok::Sym(x), _)) if *x == c => {
                self.pos += 1;
                Ok(())
            }
            _ => Err(self.err(format!("expected `{c}`"))),
        }
    }

    fn is_sym(&self, c: char) -> bool {
        matches!(self.peek(), Some((Tok::Sym(x), _)) if *x == c)
    }

    /// One edge label (`label_or` with fresh nesting and size counters).
    fn label(&mut self) -> Result<Label, ParseError> {
        (self.depth, self.size) = (0, 0);
        self.label_or()
    }

    /// Counts one more operator, or with `deeper` one more nesting level, of the label.
    fn bump(&mut self, deeper: bool) -> Result<(), ParseError> {
        if deeper {
            self.depth += 1;
        } else {
            self.size += 1;
        }
        if self.depth > MAX_LABEL || self.size > MAX_LABEL {
            return Err(self.err(format!(
                "a label with more than {MAX_LABEL} nested `!`/`(` or `&`/`|` operators; \
                 expected a smaller label"
            )));
        }
        Ok(())
    }

    fn label_or(&mut self) -> Result<Label, ParseError> {
        let mut a = self.label_and()?;
        while self.is_sym('|') {
            self.bump(false)?;
            self.pos += 1;
            a = Label::Or(Box::new(a), Box::new(self.label_and()?));
        }
        Ok(a)
    }

    fn label_and(&mut self) -> Result<Label, ParseError> {
        let mut a = self.label_not()?;
        while self.is_sym('&') {
            self.bump(false)?;
            self.pos += 1;
            a = Label::And(Box::new(a), Box::new(self.label_not()?));
        }
        Ok(a)
    }

    fn label_not(&mut self) -> Result<Label, ParseError> {
        let at = self.at();
        match self.next() {
            Some((Tok::Sym('!'), _)) => {
                self.bump(true)?;
                Ok(Label::Not(Box::new(self.label_not()?)))
            }
            Some((Tok::Sym('('), _)) => {
                self.bump(true)?;
                let l = self.label_or()?;
                self.sym(')')?;
                Ok(l)
            }
            Some((Tok::Ident(s), _)) if s == "t" => Ok(Label::True),
            Some((Tok::Ident(s), _)) if s == "f" => Ok(Label::False),
            Some((Tok::Int(i), _)) if i < self.n_ap => Ok(Label::Ap(i)),
            Some((Tok::Int(i), _)) => Err(ParseError::at(
                self.text,
                at,
                format!(
                    "atomic proposition {i} out of range (`AP:` declares {})",
                    self.n_ap
                ),
            )),
            Some((Tok::Ident(s), _)) if s.starts_with('@') => Err(ParseError::at(
                self.text,
                at,
                format!(
                    "alias `{}` is not supported; expected labels over AP indices",
                    token(&s)
                ),
            )),
            _ => Err(ParseError::at(
                self.text,
                at,
                "expected a label: `t`, `f`, an AP index, `!`, or `(`",
            )),
        }
    }
}

/// Why a HOA automaton could not be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum HoaError {
    /// Malformed text.
    #[error("{0}")]
    Parse(#[from] ParseError),
    /// Not a DFA.
    #[error("{0}")]
    Dfa(#[from] DfaError),
}

/// What the header says: the start state, the declared state count, the APs with their
/// offsets, and whether every state accepts (`Acceptance: 0 t`).
struct Header {
    start: usize,
    n_states: Option<usize>,
    aps: Vec<(String, usize)>,
    all_accepting: bool,
}

/// The body: state names, accepting marks, and the edges `(from, label, to, offset)`.
struct Body {
    names: BTreeMap<usize, String>,
    accepting: BTreeMap<usize, bool>,
    edges: Vec<(usize, Label, usize, usize)>,
}

/// Parses a HOA automaton into a DFA over `alphabet` (region names then `else`); every AP must
/// name a region.
pub fn parse(text: &str, alphabet: &[String]) -> Result<Dfa, HoaError> {
    let toks = lex(text)?;
    let mut p = P {
        text,
        toks,
        pos: 0,
        n_ap: 0,
        depth: 0,
        size: 0,
    };
    match p.next() {
        Some((Tok::Header(h), _)) if h == "HOA" => {}
        _ => return Err(ParseError::at(text, 0, "expected `HOA: v1` first").into()),
    }
    match p.next() {
        Some((Tok::Ident(v), _)) if v.starts_with('v') => {}
        _ => return Err(p.err("expected the version `v1` after `HOA:`").into()),
    }
    let header = header(&mut p)?;
    p.n_ap = header.aps.len();
    let ap_letter = ap_letters(text, &header.aps, alphabet)?;
    let body = body(&mut p, header.all_accepting)?;
    build(text, alphabet, &header, &ap_letter, &body)
}

/// The header items up to `--BODY--`.
fn header(p: &mut P) -> Result<Header, HoaError> {
    let text = p.text;
    let mut start: Option<usize> = None;
    let mut n_states: Option<usize> = None;
    let mut aps: Vec<(String, usize)> = Vec::new();
    let mut all_accepting = false;
    // Header.
    loop {
        let at = p.at();
        match p.next() {
            Some((Tok::Body, _)) => break,
            Some((Tok::Header(h), _)) => match h.as_str() {
                "States" => n_states = Some(p.int("the number of states")?),
                "Start" => {
                    let s = p.int("the start state")?;
                    if start.is_some() || p.is_sym('&') {
                        return Err(ParseError::at(
                            text,
                            at,
                            "several start states: a DFA has exactly one",
                        )
                        .into());
                    }
                    start = Some(s);
                }
                "AP" => {
                    let n = p.int("the number of atomic propositions")?;
                    for _ in 0..n {
                        match p.next() {
                            Some((Tok::Str(s), o)) => aps.push((s, o)),
                            _ => {
                                return Err(ParseError::at(
                                    text,
                                    p.toks.get(p.pos - 1).map_or(text.len(), |t| t.1),
                                    format!("expected {n} quoted AP names after `AP: {n}`"),
                                )
                                .into())
                            }
                        }
                    }
                }
                "Acceptance" => {
                    let n = p.int("the number of acceptance sets")?;
                    let cond_at = p.at();
                    let mut cond = String::new();
                    while let Some((t, _)) = p.peek() {
                        match t {
                            Tok::Header(_) | Tok::Body => break,
                            Tok::Ident(s) => cond.push_str(s),
                            Tok::Int(i) => cond.push_str(&i.to_string()),
                            Tok::Sym(c) => cond.push(*c),
                            _ => {}
                        }
                        p.pos += 1;
                    }
                    match (n, cond.as_str()) {
                        (1, "Inf(0)") => {}
                        (0, "t") => all_accepting = true,
                        _ => {
                            return Err(ParseError::at(
                                text,
                                cond_at,
                                format!(
                                    "acceptance `{n} {}` is not a finite-word acceptance; \
                                     expected `1 Inf(0)` with state marks `{{0}}` on the final \
                                     states (as Spot writes DFAs) or `0 t`",
                                    token(&cond)
                                ),
                            )
                            .into())
                        }
                    }
                }
                _ => {
                    // Other headers (name, acc-name, properties, tool, …): skip their values.
                    while let Some((t, _)) = p.peek() {
                        if matches!(t, Tok::Header(_) | Tok::Body) {
                            break;
                        }
                        p.pos += 1;
                    }
                }
            },
            _ => {
                return Err(ParseError::at(
                    text,
                    at,
                    "expected a header item `name:` or `--BODY--`",
                )
                .into())
            }
        }
    }
    let start = start.ok_or_else(|| ParseError::at(text, 0, "missing `Start:`"))?;
    Ok(Header {
        start,
        n_states,
        aps,
        all_accepting,
    })
}

/// AP index → letter of `alphabet`; every AP must name a region.
fn ap_letters(
    text: &str,
    aps: &[(String, usize)],
    alphabet: &[String],
) -> Result<Vec<usize>, HoaError> {
    let mut ap_letter = Vec::new();
    for (name, at) in aps {
        match alphabet.iter().position(|a| a == name) {
            Some(l) if alphabet[l] != crate::dfa::ELSE => ap_letter.push(l),
            _ => {
                return Err(ParseError::at(
                    text,
                    *at,
                    format!(
                        "AP \"{}\" is no region; the regions are {}",
                        token(name),
                        alphabet
                            .iter()
                            .filter(|a| *a != crate::dfa::ELSE)
                            .map(|a| format!("`{a}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
                .into())
            }
        }
    }
    Ok(ap_letter)
}

/// The states and edges up to `--END--`.
fn body(p: &mut P, all_accepting: bool) -> Result<Body, HoaError> {
    let text = p.text;
    let mut names: BTreeMap<usize, String> = BTreeMap::new();
    let mut taken: std::collections::HashSet<String> = std::collections::HashSet::new();
    let mut accepting: BTreeMap<usize, bool> = BTreeMap::new();
    let mut edges: Vec<(usize, Label, usize, usize)> = Vec::new(); // (from, label, to, offset)
    let mut current: Option<usize> = None;
    loop {
        let at = p.at();
        match p.peek().cloned() {
            None => return Err(p.err("missing `--END--`").into()),
            Some((Tok::End, _)) => break,
            Some((Tok::Header(h), _)) if h == "State" => {
                p.pos += 1;
                if p.is_sym('[') {
                    return Err(p
                        .err("state labels are not supported; label the edges")
                        .into());
                }
                let s = p.int("a state number")?;
                if let Some((Tok::Str(n), name_at)) = p.peek().cloned() {
                    if n == crate::dfa::SINK || taken.contains(&n) {
                        let why = if n == crate::dfa::SINK {
                            "is reserved for the rejecting sink the tool adds"
                        } else {
                            "is used by another state"
                        };
                        return Err(ParseError::at(
                            text,
                            name_at,
                            format!("the state name `{}` {why}; rename the state", token(&n)),
                        )
                        .into());
                    }
                    p.pos += 1;
                    taken.insert(n.clone());
                    if let Some(old) = names.insert(s, n) {
                        taken.remove(&old);
                    }
                }
                let mut acc = all_accepting;
                if p.is_sym('{') {
                    p.pos += 1;
                    while let Some((Tok::Int(k), _)) = p.peek().cloned() {
                        p.pos += 1;
                        acc |= k == 0;
                    }
                    p.sym('}')?;
                }
                if accepting.insert(s, acc).is_some() {
                    return Err(
                        ParseError::at(text, at, format!("state {s} is declared twice")).into(),
                    );
                }
                current = Some(s);
            }
            Some((Tok::Sym('['), _)) => {
                let from = current.ok_or_else(|| p.err("an edge before any `State:`"))?;
                p.pos += 1;
                let label = p.label()?;
                p.sym(']')?;
                let to_at = p.at();
                let to = p.int("the edge's destination state")?;
                if p.is_sym('&') {
                    return Err(ParseError::at(
                        text,
                        to_at,
                        "universal branching (`&` between destinations): not a DFA",
                    )
                    .into());
                }
                if p.is_sym('{') {
                    return Err(p.err("transition-based acceptance marks are not supported; mark the final states").into());
                }
                edges.push((from, label, to, at));
            }
            Some((Tok::Int(_), _)) => {
                return Err(p
                    .err("implicit (unlabelled) edges are not supported; write `[label] state`")
                    .into())
            }
            _ => {
                return Err(p
                    .err("expected `State:`, an edge `[label] state`, or `--END--`")
                    .into())
            }
        }
    }
    Ok(Body {
        names,
        accepting,
        edges,
    })
}

/// The DFA of the parsed header and body: every edge label evaluated on every letter, checked
/// for determinism.
fn build(
    text: &str,
    alphabet: &[String],
    header: &Header,
    ap_letter: &[usize],
    body: &Body,
) -> Result<Dfa, HoaError> {
    let (start, n_states) = (header.start, header.n_states);
    let (names, accepting, edges) = (&body.names, &body.accepting, &body.edges);
    let words = alphabet.len().div_ceil(64);
    let max_state = edges
        .iter()
        .flat_map(|e| [e.0, e.2])
        .chain(accepting.keys().copied())
        .chain([start])
        .max()
        .unwrap_or(0);
    let n = n_states.unwrap_or(max_state + 1).max(max_state + 1);
    if let Some(declared) = n_states {
        if max_state >= declared {
            return Err(ParseError::at(
                text,
                0,
                format!("state {max_state} used but `States: {declared}`"),
            )
            .into());
        }
    }
    let mut transitions = Vec::new();
    let mut seen: BTreeMap<(usize, usize), (usize, usize)> = BTreeMap::new();
    for (from, label, to, at) in edges {
        let set = label.letters(ap_letter, words);
        for letter in 0..alphabet.len() {
            if set[letter / 64] >> (letter % 64) & 1 == 1 {
                if let Some(&(old, _)) = seen.get(&(*from, letter)) {
                    if old != *to {
                        return Err(ParseError::at(
                            text,
                            *at,
                            format!(
                                "non-deterministic transition: state {from} on `{}` goes to both {old} and {to}",
                                alphabet[letter]
                            ),
                        )
                        .into());
                    }
                }
                if transitions.len() >= MAX_TRANSITIONS {
                    return Err(ParseError::at(
                        text,
                        *at,
                        format!(
                            "more than {MAX_TRANSITIONS} transitions (state × letter), the limit \
                             of an automaton"
                        ),
                    )
                    .into());
                }
                seen.insert((*from, letter), (*to, *at));
                transitions.push((*from, letter, *to));
            }
        }
    }
    // Unnamed states are `q<number>`, renamed apart from the names the file gives.
    let given: std::collections::HashSet<&str> = names.values().map(String::as_str).collect();
    let state_names = (0..n)
        .map(|s| {
            names.get(&s).cloned().unwrap_or_else(|| {
                let mut q = format!("q{s}");
                while given.contains(q.as_str()) {
                    q.push('\'');
                }
                q
            })
        })
        .collect();
    let acc = (0..n)
        .map(|s| accepting.get(&s).copied().unwrap_or(false))
        .collect();
    let dfa = Dfa::from_transitions(state_names, alphabet.to_vec(), start, acc, &transitions)?;
    dfa.check_nonempty()?;
    Ok(dfa)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn al() -> Vec<String> {
        ["p0", "p1", "p2", "else"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    const ROOM: &str = r#"HOA: v1
name: "p0 & G!(p1 | p2)"
States: 3
Start: 0
AP: 3 "p0" "p1" "p2"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc deterministic
--BODY--
State: 0
[0&!1&!2] 1
[!0 | 1 | 2] 2
State: 1 {0}
[!1&!2] 1
[1 | 2] 2
State: 2
[t] 2
--END--
"#;

    #[test]
    fn reads_spot_style_dfa() {
        let d = parse(ROOM, &al()).expect("parses");
        assert_eq!(d.len(), 3);
        assert!(d.accepts(&[0, 0, 3]));
        assert!(!d.accepts(&[0, 1]));
        assert!(!d.accepts(&[3]));
    }

    #[test]
    fn errors() {
        let e = parse(&ROOM.replace("\"p2\"", "\"p9\""), &al()).unwrap_err();
        assert!(e.to_string().starts_with("5:"), "{e}");
        assert!(e.to_string().contains("no region"), "{e}");
        let e = parse(&ROOM.replace("[!1&!2] 1", "[!1&!2] 1\n[0] 2"), &al()).unwrap_err();
        assert!(e.to_string().contains("non-deterministic"), "{e}");
        let e = parse(&ROOM.replace("[t] 2", "[t 2"), &al()).unwrap_err();
        assert!(e.to_string().contains("expected `]`"), "{e}");
        let e = parse(&ROOM.replace("State: 1 {0}", "State: 1"), &al()).unwrap_err();
        assert!(e.to_string().contains("no accepting state"), "{e}");
        let e = parse(&ROOM.replace("--END--", ""), &al()).unwrap_err();
        assert!(e.to_string().contains("--END--"), "{e}");
    }

    #[test]
    fn hostile_input_is_refused_with_its_place() {
        let e = parse(&ROOM.replace("State: 2", "State: 2 \"⊥\""), &al()).unwrap_err();
        assert!(
            e.to_string().contains("reserved for the rejecting sink"),
            "{e}"
        );
        let e = parse(&ROOM.replace("State: 2", "State: 2 \"a\""), &al());
        assert!(e.is_ok(), "one name is fine");
        let twice = ROOM
            .replace("State: 1 {0}", "State: 1 \"a\" {0}")
            .replace("State: 2", "State: 2 \"a\"");
        let e = parse(&twice, &al()).unwrap_err();
        assert!(e.to_string().contains("used by another state"), "{e}");
        let e = parse(&ROOM.replace("States: 3", "States: 99999999999"), &al()).unwrap_err();
        assert!(e.to_string().contains("above the limit of 100000"), "{e}");
        let deep = format!("[{}0] 2", "!".repeat(5000));
        let e = parse(&ROOM.replace("[t] 2", &deep), &al()).unwrap_err();
        assert!(e.to_string().contains("more than 1000 nested"), "{e}");
        let wide = format!("[{}0] 2", "0|".repeat(5000));
        let e = parse(&ROOM.replace("[t] 2", &wide), &al()).unwrap_err();
        assert!(e.to_string().contains("operators"), "{e}");
        // Unnamed states are renamed apart from the given names.
        let d = parse(&ROOM.replace("State: 2", "State: 2 \"q0\""), &al()).expect("parses");
        assert_eq!(d.states[0], "q0'");
    }
}
