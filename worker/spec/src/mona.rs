//! A DFA as MONA prints it (`mona -w` on an `m2l-str` program): the section
//!
//! ```text
//! DFA for formula with free variables: P0 P1
//! Initial state: 0
//! Accepting states: 3
//! Rejecting states: 2
//! Don't-care states: 0 1
//! Transitions:
//! State 0: XX -> state 1
//! State 1: X0 -> state 2
//! ...
//! ```
//!
//! MONA's M2L-Str automata start with a pre-initial state whose single transition (on any
//! symbol) leads to the state of the empty string; that transition is dropped here. Each
//! transition's bit string has one character (`0`, `1`, `X`) per free variable. The letter of
//! region `p` is "only `p`'s variable is 1", [`crate::ELSE`] is "all 0" (Remark 4.3). Free
//! variables are matched to region names exactly or up to ASCII case (`P0` ~ `p0`).
//! Don't-care states count as rejecting. The result is minimised (which drops the
//! pre-initial state; the state names `m<i>` keep MONA's numbers). Text before the `DFA for formula` line (MONA's
//! progress report) and after the transitions (its analysis) is ignored.

use crate::dfa::{Dfa, DfaError, ELSE, MAX_STATES, MAX_TRANSITIONS};
use crate::error::{token, ParseError};

/// Why a MONA automaton could not be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MonaError {
    /// Malformed text.
    #[error("{0}")]
    Parse(#[from] ParseError),
    /// Not a usable DFA.
    #[error("{0}")]
    Dfa(#[from] DfaError),
}

fn numbers(text: &str, line_at: usize, rest: &str, what: &str) -> Result<Vec<usize>, ParseError> {
    rest.split_whitespace()
        .map(|t| {
            t.parse()
                .ok()
                .filter(|&n: &usize| n < MAX_STATES)
                .ok_or_else(|| {
                    let off = line_at + rest.as_ptr() as usize - rest.as_ptr() as usize;
                    ParseError::at(
                        text,
                        off,
                        format!("expected {what} as state numbers, found `{}`", token(t)),
                    )
                })
        })
        .collect()
}

/// The letter of each free variable (a region's name, case-insensitive as a fallback).
fn var_letters(
    text: &str,
    head_at: usize,
    head_line: &str,
    vars: &[&str],
    alphabet: &[String],
) -> Result<Vec<usize>, MonaError> {
    let mut var_letter = Vec::new();
    for v in vars {
        let l = alphabet
            .iter()
            .position(|a| a == v)
            .or_else(|| alphabet.iter().position(|a| a.eq_ignore_ascii_case(v)))
            .filter(|&l| alphabet[l] != ELSE);
        match l {
            Some(l) => var_letter.push(l),
            None => {
                let at = head_at + head_line.find(v).unwrap_or(0);
                return Err(ParseError::at(
                    text,
                    at,
                    format!(
                        "free variable `{}` is no region; the regions are {}",
                        token(v),
                        alphabet
                            .iter()
                            .filter(|a| *a != ELSE)
                            .map(|a| format!("`{a}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
                .into());
            }
        }
    }
    Ok(var_letter)
}

/// One `mona -w` transition `(from, bits, to, offset)`.
type Transition = (usize, String, usize, usize);

/// What the sections after the free-variable line hold: the initial state (if given), the
/// accepting states and the transitions.
type Sections = (Option<usize>, Vec<usize>, Vec<Transition>);

/// The sections after the free-variable line: the initial state, the accepting states and the
/// transitions (MONA's analysis after them is ignored).
fn sections(text: &str, lines: &[(usize, &str)], n_vars: usize) -> Result<Sections, MonaError> {
    let mut initial = None;
    let mut accepting: Vec<usize> = Vec::new();
    let mut transitions: Vec<Transition> = Vec::new();
    let mut in_transitions = false;
    for &(at, l) in lines {
        if let Some(r) = l.strip_prefix("Initial state:") {
            let v = numbers(text, at, r, "the initial state")?;
            if v.len() != 1 {
                return Err(ParseError::at(text, at, "expected exactly one initial state").into());
            }
            initial = Some(v[0]);
        } else if let Some(r) = l.strip_prefix("Accepting states:") {
            accepting = numbers(text, at, r, "accepting states")?;
        } else if l.starts_with("Rejecting states:")
            || l.starts_with("Don't-care states:")
            || l.starts_with("Automaton has")
        {
        } else if l.starts_with("Transitions:") {
            in_transitions = true;
        } else if in_transitions && l.starts_with("State ") {
            transitions.push(transition_line(text, at, l, n_vars)?);
        } else if in_transitions && !l.trim().is_empty() {
            break; // MONA's analysis follows.
        }
    }
    Ok((initial, accepting, transitions))
}

/// `State N: BITS -> state M`, with one bit (`0`, `1`, `X`) per free variable.
fn transition_line(text: &str, at: usize, l: &str, n_vars: usize) -> Result<Transition, MonaError> {
    let err = |msg: &str| ParseError::at(text, at, msg.to_string());
    let body = &l["State ".len()..];
    let (s, rest) = body
        .split_once(':')
        .ok_or_else(|| err("expected `State N: BITS -> state M`"))?;
    let (bits, dest) = rest
        .split_once("-> state")
        .ok_or_else(|| err("expected `State N: BITS -> state M`"))?;
    let s: usize = s
        .trim()
        .parse()
        .map_err(|_| err("expected a state number after `State`"))?;
    let d: usize = dest
        .trim()
        .parse()
        .map_err(|_| err("expected a state number after `-> state`"))?;
    if s.max(d) >= MAX_STATES {
        return Err(err(&format!(
            "state number {} is above the limit of {MAX_STATES} states of an automaton",
            s.max(d)
        ))
        .into());
    }
    let bits = bits.trim().to_string();
    if bits.len() != n_vars || !bits.bytes().all(|b| b"01X".contains(&b)) {
        return Err(ParseError::at(
            text,
            at,
            format!(
                "expected {} characters of 0, 1, X (one per free variable), found `{}`",
                n_vars,
                token(&bits)
            ),
        )
        .into());
    }
    Ok((s, bits, d, at))
}

/// The letters a MONA bit pattern (one `0`/`1`/`X` per free variable, `var_letter[v]` the
/// letter of variable `v`) matches: letter `l` makes exactly the variables of `l` true.
/// `O(vars + letters)`.
fn matching_letters(bits: &str, var_letter: &[usize], letters: usize) -> Vec<usize> {
    let mut one: Option<usize> = None;
    let mut excluded = vec![false; letters];
    for (b, &vl) in bits.bytes().zip(var_letter) {
        match b {
            b'1' => match one {
                Some(l) if l != vl => return Vec::new(),
                _ => one = Some(vl),
            },
            b'0' => {
                if let Some(x) = excluded.get_mut(vl) {
                    *x = true;
                }
            }
            _ => {}
        }
    }
    match one {
        Some(l) => [l].into_iter().filter(|&l| !excluded[l]).collect(),
        None => (0..letters).filter(|&l| !excluded[l]).collect(),
    }
}

/// Parses `mona -w` output into a DFA over `alphabet` (region names, then `else`).
pub fn parse(text: &str, alphabet: &[String]) -> Result<Dfa, MonaError> {
    let mut lines = Vec::new();
    let mut off = 0;
    for l in text.split_inclusive('\n') {
        lines.push((off, l.trim_end_matches(['\n', '\r'])));
        off += l.len();
    }
    let head = lines
        .iter()
        .position(|(_, l)| l.starts_with("DFA for formula with free variables:"))
        .ok_or_else(|| {
            ParseError::at(
                text,
                0,
                "no `DFA for formula with free variables:` line; expected the output of `mona -w`",
            )
        })?;
    let (head_at, head_line) = lines[head];
    let vars_text = &head_line["DFA for formula with free variables:".len()..];
    let vars: Vec<&str> = vars_text.split_whitespace().collect();
    let var_letter = var_letters(text, head_at, head_line, &vars, alphabet)?;
    let (initial, accepting, transitions) = sections(text, &lines[head + 1..], vars.len())?;
    let pre = initial.ok_or_else(|| ParseError::at(text, head_at, "missing `Initial state:`"))?;
    let n = transitions
        .iter()
        .flat_map(|t| [t.0, t.2])
        .chain(accepting.iter().copied())
        .chain([pre])
        .max()
        .unwrap_or(0)
        + 1;
    // The pre-initial transition.
    let from_pre: Vec<&(usize, String, usize, usize)> =
        transitions.iter().filter(|t| t.0 == pre).collect();
    let start = match from_pre.as_slice() {
        [t] if t.1.bytes().all(|b| b == b'X') => t.2,
        _ => {
            return Err(ParseError::at(
                text,
                from_pre.first().map_or(head_at, |t| t.3),
                format!(
                    "MONA's initial state {pre} must have one transition on any symbol (`{}`) \
                     to the empty-string state (M2L-Str); is this `mona -w` output of an \
                     `m2l-str` program?",
                    "X".repeat(vars.len())
                ),
            )
            .into())
        }
    };
    let mut out = Vec::new();
    let mut seen = std::collections::BTreeMap::new();
    for (s, bits, d, at) in &transitions {
        if *s == pre {
            continue;
        }
        for letter in matching_letters(bits, &var_letter, alphabet.len()) {
            {
                if out.len() >= MAX_TRANSITIONS {
                    return Err(ParseError::at(
                        text,
                        *at,
                        format!(
                            "more than {MAX_TRANSITIONS} transitions (state × letter), the \
                             limit of an automaton"
                        ),
                    )
                    .into());
                }
                if let Some(&old) = seen.get(&(*s, letter)) {
                    if old != *d {
                        return Err(ParseError::at(
                            text,
                            *at,
                            format!(
                                "non-deterministic transition: state {s} on `{}` goes to both {old} and {d}",
                                alphabet[letter]
                            ),
                        )
                        .into());
                    }
                }
                seen.insert((*s, letter), *d);
                out.push((*s, letter, *d));
            }
        }
    }
    let names = (0..n).map(|s| format!("m{s}")).collect();
    let accepting: std::collections::HashSet<usize> = accepting.into_iter().collect();
    let acc = (0..n).map(|s| accepting.contains(&s)).collect();
    let dfa = Dfa::from_transitions(names, alphabet.to_vec(), start, acc, &out)?;
    dfa.check_nonempty()?;
    // Drop the pre-initial and unreachable states; MONA's DFAs are minimal otherwise.
    Ok(dfa.minimize())
}

#[cfg(test)]
mod tests {
    use super::*;

    const OUT: &str = "MONA v1.4-18 for WS1S/WS2S\n\nDFA for formula with free variables: P0 P1 \nInitial state: 0\nAccepting states: 3 \nRejecting states: 2 \nDon't-care states: 0 1 \n\nAutomaton has 4 states and 5 BDD-nodes\nTransitions:\nState 0: XX -> state 1\nState 1: X0 -> state 2\nState 1: X1 -> state 3\nState 2: XX -> state 2\nState 3: 0X -> state 3\nState 3: 10 -> state 2\nState 3: 11 -> state 3\nA counter-example of least length (1) is:\n";

    fn al() -> Vec<String> {
        ["p0", "p1", "else"].iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn reads_mona_output() {
        // `0 in P1 & all1 t: t in P0 => t in P1`: first letter p1, then never p0.
        let d = parse(OUT, &al()).expect("parses");
        assert!(d.accepts(&[1]));
        assert!(d.accepts(&[1, 2, 1]));
        assert!(!d.accepts(&[1, 0]));
        assert!(!d.accepts(&[0]));
        assert!(!d.accepts(&[]));
    }

    #[test]
    fn errors() {
        let e = parse(&OUT.replace("P0 P1", "P0 Q1"), &al()).unwrap_err();
        assert!(e.to_string().starts_with("3:"), "{e}");
        assert!(e.to_string().contains("no region"), "{e}");
        let e = parse(&OUT.replace("State 1: X1", "State 1: X"), &al()).unwrap_err();
        assert!(e.to_string().contains("one per free variable"), "{e}");
        let e = parse(
            &OUT.replace(
                "State 3: 11 -> state 3",
                "State 3: 11 -> state 3\nState 3: X1 -> state 2",
            ),
            &al(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("non-deterministic"), "{e}");
        assert!(parse("hello", &al()).is_err());
    }

    #[test]
    fn state_numbers_are_bounded() {
        let e = parse(
            &OUT.replace("State 2: XX -> state 2", "State 2: XX -> state 99999999"),
            &al(),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("above the limit of 100000 states"),
            "{e}"
        );
        let e = parse(
            &OUT.replace("Accepting states: 3", "Accepting states: 99999999"),
            &al(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("accepting states"), "{e}");
    }
}
