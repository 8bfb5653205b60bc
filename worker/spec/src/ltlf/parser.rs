//! The LTLf parser: text → [`Formula`], errors located by byte offset.

use crate::error::ParseError;

/// An LTLf formula. Atoms carry the byte offset of their name (for "no such region" errors).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Formula {
    /// `true`.
    True,
    /// `false`.
    False,
    /// A region label, with its offset in the text.
    Atom(String, usize),
    /// `!a`.
    Not(Box<Formula>),
    /// `X a` (strong next: there is a next position and `a` holds there).
    Next(Box<Formula>),
    /// `N a` (weak next: if there is a next position, `a` holds there).
    WeakNext(Box<Formula>),
    /// `F a`.
    Eventually(Box<Formula>),
    /// `G a`.
    Always(Box<Formula>),
    /// `a U b`.
    Until(Box<Formula>, Box<Formula>),
    /// `a R b`.
    Release(Box<Formula>, Box<Formula>),
    /// `a W b` (weak until: `a U b | G a`).
    WeakUntil(Box<Formula>, Box<Formula>),
    /// `a & b`.
    And(Box<Formula>, Box<Formula>),
    /// `a | b`.
    Or(Box<Formula>, Box<Formula>),
    /// `a -> b`.
    Implies(Box<Formula>, Box<Formula>),
    /// `a <-> b`.
    Iff(Box<Formula>, Box<Formula>),
}

impl Formula {
    /// The atoms with their offsets, in text order.
    pub fn atoms(&self) -> Vec<(&str, usize)> {
        let mut out = Vec::new();
        self.visit_atoms(&mut out);
        out
    }

    fn visit_atoms<'a>(&'a self, out: &mut Vec<(&'a str, usize)>) {
        use Formula::*;
        match self {
            True | False => {}
            Atom(a, at) => out.push((a, *at)),
            Not(a) | Next(a) | WeakNext(a) | Eventually(a) | Always(a) => a.visit_atoms(out),
            Until(a, b)
            | Release(a, b)
            | WeakUntil(a, b)
            | And(a, b)
            | Or(a, b)
            | Implies(a, b)
            | Iff(a, b) => {
                a.visit_atoms(out);
                b.visit_atoms(out);
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    Op(&'static str),
    LParen,
    RParen,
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
            continue;
        }
        if c == b'(' {
            out.push((Tok::LParen, i));
            i += 1;
            continue;
        }
        if c == b')' {
            out.push((Tok::RParen, i));
            i += 1;
            continue;
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((Tok::Ident(text[s..i].to_string()), s));
            continue;
        }
        let mut matched = None;
        for op in ["<=>", "<->", "->", "=>", "&&", "||", "&", "|", "!", "~"] {
            if text[i..].starts_with(op) {
                matched = Some(op);
                break;
            }
        }
        match matched {
            Some(op) => {
                let canon = match op {
                    "<=>" => "<->",
                    "=>" => "->",
                    "&&" => "&",
                    "||" => "|",
                    "~" => "!",
                    o => o,
                };
                out.push((Tok::Op(canon), i));
                i += op.len();
            }
            None => {
                let ch = text[i..].chars().next().unwrap_or('?');
                return Err(ParseError::at(
                    text,
                    i,
                    format!(
                        "unexpected character `{ch}`; expected a region name, `true`, `false`, \
                         an operator (! X N F G U R W & | -> <->) or a parenthesis"
                    ),
                ));
            }
        }
    }
    out.push((Tok::End, text.len()));
    Ok(out)
}

struct P<'a> {
    text: &'a str,
    toks: Vec<(Tok, usize)>,
    pos: usize,
}

const UNARY: [&str; 4] = ["X", "N", "F", "G"];
const BINARY: [&str; 3] = ["U", "R", "W"];

impl<'a> P<'a> {
    fn peek(&self) -> &(Tok, usize) {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn bump(&mut self) -> (Tok, usize) {
        let t = self.peek().clone();
        self.pos += 1;
        t
    }

    fn is_op(&self, op: &str) -> bool {
        matches!(&self.peek().0, Tok::Op(o) if *o == op)
    }

    fn is_word(&self, w: &[&str]) -> bool {
        matches!(&self.peek().0, Tok::Ident(s) if w.contains(&s.as_str()))
    }

    fn err(&self, at: usize, what: &str) -> ParseError {
        let found = match &self.peek().0 {
            Tok::End => "the end of the formula".to_string(),
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Op(o) => format!("`{o}`"),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
        };
        ParseError::at(self.text, at, format!("expected {what}, found {found}"))
    }

    fn iff(&mut self) -> Result<Formula, ParseError> {
        let mut a = self.implies()?;
        while self.is_op("<->") {
            self.bump();
            let b = self.implies()?;
            a = Formula::Iff(Box::new(a), Box::new(b));
        }
        Ok(a)
    }

    fn implies(&mut self) -> Result<Formula, ParseError> {
        let a = self.or()?;
        if self.is_op("->") {
            self.bump();
            let b = self.implies()?;
            return Ok(Formula::Implies(Box::new(a), Box::new(b)));
        }
        Ok(a)
    }

    fn or(&mut self) -> Result<Formula, ParseError> {
        let mut a = self.and()?;
        while self.is_op("|") {
            self.bump();
            let b = self.and()?;
            a = Formula::Or(Box::new(a), Box::new(b));
        }
        Ok(a)
    }

    fn and(&mut self) -> Result<Formula, ParseError> {
        let mut a = self.binary()?;
        while self.is_op("&") {
            self.bump();
            let b = self.binary()?;
            a = Formula::And(Box::new(a), Box::new(b));
        }
        Ok(a)
    }

    fn binary(&mut self) -> Result<Formula, ParseError> {
        let a = self.unary()?;
        if self.is_word(&BINARY) {
            let (t, _) = self.bump();
            let b = self.binary()?;
            let (a, b) = (Box::new(a), Box::new(b));
            return Ok(match t {
                Tok::Ident(s) if s == "U" => Formula::Until(a, b),
                Tok::Ident(s) if s == "R" => Formula::Release(a, b),
                _ => Formula::WeakUntil(a, b),
            });
        }
        Ok(a)
    }

    fn unary(&mut self) -> Result<Formula, ParseError> {
        let (tok, at) = self.peek().clone();
        match tok {
            Tok::Op("!") => {
                self.bump();
                Ok(Formula::Not(Box::new(self.unary()?)))
            }
            Tok::Ident(s) if UNARY.contains(&s.as_str()) => {
                self.bump();
                let a = Box::new(self.unary()?);
                Ok(match s.as_str() {
                    "X" => Formula::Next(a),
                    "N" => Formula::WeakNext(a),
                    "F" => Formula::Eventually(a),
                    _ => Formula::Always(a),
                })
            }
            Tok::Ident(s) if s == "true" || s == "1" => {
                self.bump();
                Ok(Formula::True)
            }
            Tok::Ident(s) if s == "false" || s == "0" => {
                self.bump();
                Ok(Formula::False)
            }
            Tok::Ident(s) if BINARY.contains(&s.as_str()) => Err(self.err(
                at,
                "an operand (a region name, `true`, `false`, a unary operator or `(`)",
            )),
            Tok::Ident(s) => {
                self.bump();
                Ok(Formula::Atom(s, at))
            }
            Tok::LParen => {
                self.bump();
                let f = self.iff()?;
                if !matches!(self.peek().0, Tok::RParen) {
                    let at2 = self.peek().1;
                    return Err(self.err(at2, &format!("`)` closing the `(` at column {}", at + 1)));
                }
                self.bump();
                Ok(f)
            }
            _ => Err(self.err(
                at,
                "an operand (a region name, `true`, `false`, a unary operator or `(`)",
            )),
        }
    }
}

/// The most tokens of an LTLf formula (this bounds its nesting, so parsing and translation
/// never recurse deeply).
pub const MAX_TOKENS: usize = 1000;

/// Parses an LTLf formula.
pub fn parse(text: &str) -> Result<Formula, ParseError> {
    let toks = lex(text)?;
    if let Some(&(_, at)) = toks.get(MAX_TOKENS) {
        return Err(ParseError::at(
            text,
            at,
            format!(
                "a formula of more than {MAX_TOKENS} tokens (names, operators, parentheses); \
                 expected a smaller formula"
            ),
        ));
    }
    let mut p = P { text, toks, pos: 0 };
    if matches!(p.peek().0, Tok::End) {
        return Err(ParseError::at(
            text,
            0,
            "empty formula; expected an LTLf formula",
        ));
    }
    let f = p.iff()?;
    if !matches!(p.peek().0, Tok::End) {
        let at = p.peek().1;
        return Err(p.err(
            at,
            "an operator (& | -> <-> U R W) or the end of the formula",
        ));
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precedence() {
        let f = parse("p1 & G !(p0 | p2) | p4 & G !(p3 | p5)").expect("parses");
        assert!(matches!(f, Formula::Or(..)), "{f:?}");
        let f = parse("a U b & c").expect("parses");
        assert!(matches!(f, Formula::And(..)), "{f:?}");
        let f = parse("a -> b -> c").expect("parses");
        match f {
            Formula::Implies(_, b) => assert!(matches!(*b, Formula::Implies(..))),
            other => panic!("{other:?}"),
        }
        assert_eq!(parse("X p0").expect("parses").atoms(), vec![("p0", 2)]);
    }

    #[test]
    fn errors_are_located() {
        let e = parse("p0 & (p1 | ").unwrap_err();
        assert_eq!(e.column, 12, "{e}");
        assert!(e.message.contains("expected an operand"), "{e}");
        let e = parse("p0 $ p1").unwrap_err();
        assert_eq!(e.column, 4, "{e}");
        let e = parse("(p0 | p1").unwrap_err();
        assert!(e.message.contains("`)`"), "{e}");
        let e = parse("p0 p1").unwrap_err();
        assert_eq!(e.column, 4, "{e}");
        assert!(parse("").is_err());
        assert!(parse("U p").is_err());
    }

    #[test]
    fn formulas_are_bounded_in_tokens() {
        let deep = format!("{}p0", "!".repeat(100_000));
        let e = parse(&deep).unwrap_err();
        assert!(e.message.contains("more than 1000 tokens"), "{e}");
        assert_eq!(e.column, 1001, "{e}");
        assert!(parse(&format!("{}p0", "!".repeat(998))).is_ok());
    }
}
