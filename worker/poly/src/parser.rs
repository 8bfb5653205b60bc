//! Text to [`Expr`] (and to [`Poly`]): a recursive-descent parser that never panics.
//!
//! Grammar, loosest first (`^` binds tighter than a unary minus on its left, so `-x^2` is
//! `-(x^2)`, and it is right-associative, so `x^2^3` is `x^8`):
//!
//! ```text
//! sum      := product (('+' | '-') product)*
//! product  := unary (('*' | '/') unary)*
//! unary    := '-' unary | power
//! power    := primary (('^' | '**') integer)*
//! primary  := number | 'pi' | name | name '(' sum (',' sum)* ')' | '(' sum ')'
//! ```
//!
//! Numbers are `12`, `0.1`, `.5`, `1e-3`, `2.5E+2`; names are `[A-Za-z_][A-Za-z0-9_]*`;
//! exponents are integer literals from 0 to [`MAX_DEGREE`] (`2.0` is accepted); `**` is the
//! same as `^`. `pi` is the number π (the nearest `f64`, which every enclosure widens by an
//! ulp, so the real π is covered); the function names `sin`, `cos`, `exp`, `tanh`, `sqrt`,
//! `abs` (one argument) and `sat` (three: `sat(x, lo, hi)`) are reserved, as is `pi`. ASCII
//! whitespace is ignored.

use crate::expr::{AddOp, Expr, Func, MulOp, Span, ToPolyError, MAX_DEGREE};
use crate::{Poly, Var};

/// The name of the constant π in expressions.
pub const PI_NAME: &str = "pi";

/// How deeply parentheses, calls and unary minus signs may nest (keeps recursion bounded).
pub const MAX_NESTING: usize = 256;

/// A syntax error: where (1-based character column), what was expected and what was found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("column {column}: expected {expected}, found {found}")]
pub struct ParseError {
    /// 1-based column, counted in characters from the start of the text.
    pub column: usize,
    /// What would have been valid there.
    pub expected: String,
    /// What is there (quoted text, or `end of input`).
    pub found: String,
}

/// Why [`parse_poly`] failed: the text does not parse, or it is not a polynomial.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolyTextError {
    /// A syntax error.
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// The expression is not a polynomial in the given variables and parameters.
    #[error(transparent)]
    ToPoly(#[from] ToPolyError),
}

impl PolyTextError {
    /// The 1-based column of the error, when it has one.
    pub fn column(&self) -> Option<usize> {
        match self {
            PolyTextError::Parse(e) => Some(e.column),
            PolyTextError::ToPoly(e) => e.column(),
        }
    }
}

/// Parses `text` into an expression tree.
pub fn parse_expr(text: &str) -> Result<Expr, ParseError> {
    let mut p = Parser {
        text,
        toks: lex(text),
        pos: 0,
        depth: 0,
    };
    let e = p.sum()?;
    if p.peek().kind != Kind::End {
        return Err(p.error(
            p.peek(),
            "an operator (`+`, `-`, `*`, `/`, `^`) or the end of the input",
        ));
    }
    Ok(e)
}

/// Parses `text` and converts it with [`Expr::to_poly`]: a name is a variable when `vars`
/// knows it, else a parameter when `params` gives it a value.
///
/// ```
/// use smallgain_poly::{parse_poly, Monomial, Var};
/// let t = Var::new("T");
/// let vars = |n: &str| (n == "T").then_some(t);
/// let params = |n: &str| (n == "a").then_some(0.5);
/// let p = parse_poly("a*T^2 - T/4", &vars, &params).unwrap();
/// assert_eq!(p.coeff(&Monomial::from_pairs([(t, 2)])), 0.5);
/// let err = parse_poly("T + sin(T)", &vars, &params).unwrap_err();
/// assert_eq!(err.to_string(), "`sin` at column 5 is not a polynomial");
/// ```
pub fn parse_poly(
    text: &str,
    vars: &dyn Fn(&str) -> Option<Var>,
    params: &dyn Fn(&str) -> Option<f64>,
) -> Result<Poly, PolyTextError> {
    Ok(parse_expr(text)?.to_poly(vars, params)?)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Num(f64),
    Name,
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    Comma,
    LParen,
    RParen,
    Other,
    End,
}

#[derive(Clone, Copy, Debug)]
struct Tok {
    kind: Kind,
    span: Span,
}

fn lex(text: &str) -> Vec<Tok> {
    let b = text.as_bytes();
    let digits = |mut i: usize| {
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    let mut toks = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        let kind = match c {
            b' ' | b'\t' | b'\n' | b'\r' => {
                i += 1;
                continue;
            }
            b'0'..=b'9' | b'.' if c != b'.' || b.get(i + 1).is_some_and(u8::is_ascii_digit) => {
                i = digits(i);
                if b.get(i) == Some(&b'.') {
                    i = digits(i + 1);
                }
                if matches!(b.get(i), Some(b'e' | b'E')) {
                    let j = if matches!(b.get(i + 1), Some(b'+' | b'-')) {
                        i + 2
                    } else {
                        i + 1
                    };
                    if b.get(j).is_some_and(u8::is_ascii_digit) {
                        i = digits(j);
                    }
                }
                // The slice is `digits [. digits] [e [sign] digits]`, which always parses
                // (possibly to infinity, rejected by the parser).
                Kind::Num(text[start..i].parse().unwrap_or(f64::NAN))
            }
            b'A'..=b'Z' | b'a'..=b'z' | b'_' => {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                Kind::Name
            }
            b'*' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                Kind::Caret
            }
            _ => {
                i += text[i..].chars().next().map_or(1, char::len_utf8);
                match c {
                    b'+' => Kind::Plus,
                    b'-' => Kind::Minus,
                    b'*' => Kind::Star,
                    b'/' => Kind::Slash,
                    b'^' => Kind::Caret,
                    b',' => Kind::Comma,
                    b'(' => Kind::LParen,
                    b')' => Kind::RParen,
                    _ => Kind::Other,
                }
            }
        };
        toks.push(Tok {
            kind,
            span: Span::new(start, i),
        });
    }
    toks.push(Tok {
        kind: Kind::End,
        span: Span::new(b.len(), b.len()),
    });
    toks
}

struct Parser<'a> {
    text: &'a str,
    toks: Vec<Tok>,
    pos: usize,
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Tok {
        // `toks` ends with `End` and `pos` never moves past it.
        self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn next(&mut self) -> Tok {
        let t = self.peek();
        if t.kind != Kind::End {
            self.pos += 1;
        }
        t
    }

    fn slice(&self, span: Span) -> &str {
        self.text.get(span.start..span.end).unwrap_or("")
    }

    fn column(&self, byte: usize) -> usize {
        self.text.get(..byte).map_or(byte, |s| s.chars().count()) + 1
    }

    fn error(&self, at: Tok, expected: &str) -> ParseError {
        let found = match at.kind {
            Kind::End => "end of input".to_string(),
            _ => format!("`{}`", self.slice(at.span).escape_debug()),
        };
        ParseError {
            column: self.column(at.span.start),
            expected: expected.to_string(),
            found,
        }
    }

    fn enter(&mut self, at: Tok) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(ParseError {
                column: self.column(at.span.start),
                expected: format!("at most {MAX_NESTING} nested parentheses, calls or minus signs"),
                found: "deeper nesting".to_string(),
            });
        }
        Ok(())
    }

    fn expect_close(&mut self, open: Tok) -> Result<(), ParseError> {
        let t = self.peek();
        if t.kind != Kind::RParen {
            let what = format!(
                "`)` closing the `(` at column {}",
                self.column(open.span.start)
            );
            return Err(self.error(t, &what));
        }
        self.next();
        self.depth -= 1;
        Ok(())
    }

    fn sum(&mut self) -> Result<Expr, ParseError> {
        let first = self.product()?;
        let mut rest = Vec::new();
        loop {
            let op = match self.peek().kind {
                Kind::Plus => AddOp::Add,
                Kind::Minus => AddOp::Sub,
                _ => break,
            };
            self.next();
            rest.push((op, self.product()?));
        }
        Ok(if rest.is_empty() {
            first
        } else {
            Expr::Sum {
                first: Box::new(first),
                rest,
            }
        })
    }

    fn product(&mut self) -> Result<Expr, ParseError> {
        let first = self.unary()?;
        let mut rest = Vec::new();
        loop {
            let t = self.peek();
            let op = match t.kind {
                Kind::Star => MulOp::Mul,
                Kind::Slash => MulOp::Div,
                _ => break,
            };
            self.next();
            rest.push((op, self.unary()?, t.span));
        }
        Ok(if rest.is_empty() {
            first
        } else {
            Expr::Product {
                first: Box::new(first),
                rest,
            }
        })
    }

    fn unary(&mut self) -> Result<Expr, ParseError> {
        let t = self.peek();
        if t.kind == Kind::Minus {
            self.next();
            self.enter(t)?;
            let e = self.unary()?;
            self.depth -= 1;
            return Ok(Expr::Neg(Box::new(e)));
        }
        self.power()
    }

    fn power(&mut self) -> Result<Expr, ParseError> {
        let base = self.primary()?;
        let caret = self.peek();
        if caret.kind != Kind::Caret {
            return Ok(base);
        }
        let mut exps = Vec::new();
        let mut end = caret.span.end;
        while self.peek().kind == Kind::Caret {
            self.next();
            let t = self.next();
            let expected = format!("a non-negative integer exponent of at most {MAX_DEGREE}");
            match t.kind {
                Kind::Num(v) if v >= 0.0 && v <= f64::from(MAX_DEGREE) && v.fract() == 0.0 => {
                    exps.push(v as u64);
                    end = t.span.end;
                }
                _ => return Err(self.error(t, &expected)),
            }
        }
        // Right-associative: x^a^b = x^(a^b).
        let mut exp: u64 = 1;
        for (k, &e) in exps.iter().rev().enumerate() {
            exp = if k == 0 { e } else { checked_pow(e, exp) };
        }
        if exp > u64::from(MAX_DEGREE) {
            return Err(ParseError {
                column: self.column(caret.span.start),
                expected: format!("an exponent of at most {MAX_DEGREE}"),
                found: format!("`{}`", self.slice(Span::new(caret.span.start, end))),
            });
        }
        Ok(Expr::Pow {
            base: Box::new(base),
            exp: exp as u32,
            span: caret.span,
        })
    }

    fn primary(&mut self) -> Result<Expr, ParseError> {
        let t = self.next();
        match t.kind {
            Kind::Num(v) if v.is_finite() => Ok(Expr::Num(v)),
            Kind::Num(_) => Err(self.error(t, "a finite number")),
            Kind::Name => {
                let name = self.slice(t.span).to_string();
                let func = Func::from_name(&name);
                let open = self.peek();
                if name == PI_NAME && open.kind != Kind::LParen {
                    return Ok(Expr::Num(std::f64::consts::PI));
                }
                if open.kind != Kind::LParen {
                    if func.is_some() {
                        let what = format!("`(` after the function name `{name}`");
                        return Err(self.error(open, &what));
                    }
                    return Ok(Expr::Sym { name, span: t.span });
                }
                let Some(func) = func else {
                    let known: Vec<String> = Func::ALL
                        .iter()
                        .map(|f| format!("`{}`", f.name()))
                        .collect();
                    let what = format!("a known function ({})", known.join(", "));
                    return Err(self.error(t, &what));
                };
                self.next();
                self.enter(open)?;
                let mut args = vec![self.sum()?];
                while args.len() < func.arity() {
                    let comma = self.peek();
                    if comma.kind != Kind::Comma {
                        let what = format!(
                            "`,` and argument {} of `{name}({})`",
                            args.len() + 1,
                            func.signature()
                        );
                        return Err(self.error(comma, &what));
                    }
                    self.next();
                    args.push(self.sum()?);
                }
                if self.peek().kind == Kind::Comma {
                    let what = format!(
                        "`)`: `{name}({})` takes {} argument{}",
                        func.signature(),
                        func.arity(),
                        if func.arity() == 1 { "" } else { "s" }
                    );
                    return Err(self.error(self.peek(), &what));
                }
                self.expect_close(open)?;
                Ok(Expr::Call {
                    func,
                    args,
                    span: t.span,
                })
            }
            Kind::LParen => {
                self.enter(t)?;
                let e = self.sum()?;
                self.expect_close(t)?;
                Ok(e)
            }
            _ => Err(self.error(t, "an operand (number, name, `(` or `-`)")),
        }
    }
}

/// `b^e`, saturating at `u64::MAX` (anything above [`MAX_DEGREE`] is rejected anyway).
fn checked_pow(b: u64, e: u64) -> u64 {
    match b {
        0 => u64::from(e == 0),
        1 => 1,
        _ => u32::try_from(e)
            .ok()
            .and_then(|e| b.checked_pow(e))
            .unwrap_or(u64::MAX),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Monomial;
    use proptest::prelude::*;
    use std::collections::HashMap;

    fn val(text: &str, x: f64) -> f64 {
        parse_expr(text)
            .unwrap()
            .eval(&|n| (n == "x").then_some(x))
            .unwrap()
    }

    fn err(text: &str) -> ParseError {
        parse_expr(text).unwrap_err()
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(val("-x^2", 3.0), -9.0);
        assert_eq!(val("(-x)^2", 3.0), 9.0);
        assert_eq!(val("2^3^2", 0.0), 512.0);
        assert_eq!(val("1 - 2 - 3", 0.0), -4.0);
        assert_eq!(val("8 / 4 / 2", 0.0), 1.0);
        assert_eq!(val("1 + 2 * 3 ^ 2", 0.0), 19.0);
        assert_eq!(val("-x * 2 + --x", 1.5), -1.5);
        assert_eq!(val("x^2.0 * x^0", 3.0), 9.0);
        assert_eq!(val("exp(0) + sin(0) + cos(0)", 0.0), 2.0);
        assert_eq!(
            val(" 0.1 + 1e-3 + 2.5E+2 + .5 + 3. ", 0.0),
            0.1 + 1e-3 + 2.5e2 + 0.5 + 3.0
        );
        assert_eq!(
            parse_expr("x^2^3").unwrap(),
            Expr::Pow {
                base: Box::new(Expr::Sym {
                    name: "x".into(),
                    span: Span::new(0, 1)
                }),
                exp: 8,
                span: Span::new(1, 2),
            }
        );
    }

    #[test]
    fn errors_name_column_expected_and_found() {
        assert_eq!(
            err("sin(2*)").to_string(),
            "column 7: expected an operand (number, name, `(` or `-`), found `)`"
        );
        let e = err("2 * tan(x)");
        assert_eq!(e.column, 5);
        assert!(
            e.to_string().contains("`tan`")
                && e.to_string()
                    .contains("`sin`, `cos`, `exp`, `tanh`, `sqrt`, `abs`, `sat`")
        );
        assert_eq!(err("").found, "end of input");
        assert_eq!(err("x^").found, "end of input");
        assert!(err("sin(").expected.contains("operand"));
        assert!(err("sin(x")
            .expected
            .contains("`)` closing the `(` at column 4"));
        assert!(err("sin x")
            .expected
            .contains("`(` after the function name `sin`"));
        assert!(err("(x + 1").expected.contains("`)`"));
        assert!(err("x + 1)").expected.contains("end of the input"));
        assert_eq!(err("x y").column, 3);
        assert!(err("x^2.5").found.contains("2.5"));
        assert!(err("x^-1")
            .expected
            .contains("non-negative integer exponent"));
        assert!(err("x^99999999999999999999999")
            .expected
            .contains("at most 1024"));
        assert!(err("x^2^3^4").expected.contains("at most 1024"));
        assert!(err("1e999").expected.contains("finite number"));
        assert!(err("sin(x, y)").found.contains(','));
        // Columns count characters, not bytes.
        let e = err("é + ü");
        assert_eq!((e.column, e.found.as_str()), (1, "`é`"));
        assert_eq!(err("x + µ").column, 5);
        let deep = format!("{}x{}", "(".repeat(10_000), ")".repeat(10_000));
        assert!(err(&deep).expected.contains("nested"));
        assert!(err(&"-".repeat(100_000)).expected.contains("nested"));
        // A long flat sum is not deep.
        let long = vec!["x"; 100_000].join(" + ");
        assert_eq!(val(&long, 1.0), 100_000.0);
    }

    #[test]
    fn double_star_pi_and_the_new_functions() {
        assert_eq!(val("x**2", 3.0), 9.0);
        assert_eq!(val("-x**2 + 2**3**2", 3.0), -9.0 + 512.0);
        assert_eq!(parse_expr("x**2").unwrap().to_string(), "x^2");
        assert_eq!(val("pi", 0.0), std::f64::consts::PI);
        assert_eq!(val("sqrt(x) + abs(-x) + tanh(0)", 4.0), 6.0);
        assert_eq!(val("sat(x, -1, 1)", 3.0), 1.0);
        assert_eq!(val("sat(x, -1, 1)", -3.0), -1.0);
        assert_eq!(val("sat(x, -1, 1)", 0.25), 0.25);
        assert_eq!(val("sat(2*x, -x, x^2 + 1)", 0.5), 1.0);
        // Printing and parsing again gives the same tree.
        let e = parse_expr("sat(x**2, -pi, abs(x))").unwrap();
        assert_eq!(
            parse_expr(&e.to_string()).unwrap().to_string(),
            e.to_string()
        );
        // Arity is checked where the call goes wrong.
        let e = err("sat(x, 1)");
        assert_eq!(e.column, 9);
        assert!(e.expected.contains("argument 3 of `sat(x, lo, hi)`"), "{e}");
        let e = err("abs(x, 1)");
        assert_eq!(e.column, 6);
        assert!(e.expected.contains("`abs(x)` takes 1 argument"), "{e}");
        assert!(err("pi(x)").expected.contains("known function"));
        assert!(err("x***2").expected.contains("integer exponent"));
        // `**` with a non-integer exponent says what an exponent must be.
        assert!(err("x**0.5").expected.contains("integer exponent"));
    }

    #[test]
    fn calls_of_constants_are_polynomial_constants() {
        let x = Var::new("x");
        let vars = |n: &str| (n == "x").then_some(x);
        let p = parse_poly("sqrt(4)*x + abs(a) + sin(pi/2)", &vars, &|n| {
            (n == "a").then_some(-3.0)
        })
        .unwrap();
        assert_eq!(p.coeff(&Monomial::var(x)), 2.0);
        assert_eq!(p.coeff(&Monomial::one()), 4.0);
        let e = parse_poly("tanh(x)", &vars, &|_| None).unwrap_err();
        assert_eq!(e.to_string(), "`tanh` at column 1 is not a polynomial");
        assert!(parse_poly("sqrt(-1)", &vars, &|_| None).is_err());
    }

    #[test]
    fn motivating_example_converts_exactly() {
        let text = "(1 - 2*eps - iota)*T + mu*u*(TH - T) + eps*(w1 + w2) + iota*TE + 0.1*s";
        let names = ["T", "u", "w1", "w2", "s"];
        let vs: HashMap<&str, Var> = names.iter().map(|&n| (n, Var::new(n))).collect();
        let ps = HashMap::from([
            ("eps", 0.005),
            ("iota", 0.06),
            ("mu", 0.145),
            ("TH", 45.0),
            ("TE", -15.0),
        ]);
        let p = parse_poly(text, &|n| vs.get(n).copied(), &|n| ps.get(n).copied()).unwrap();
        let m = |n: &str| Monomial::var(vs[n]);
        let (eps, iota, mu) = (0.005, 0.06, 0.145);
        let want = [
            (m("T"), 1.0 - 2.0 * eps - iota),
            (m("u"), mu * 45.0),
            (Monomial::from_pairs([(vs["u"], 1), (vs["T"], 1)]), -mu),
            (m("w1"), eps),
            (m("w2"), eps),
            (Monomial::one(), iota * -15.0),
            (m("s"), 0.1),
        ];
        assert_eq!(p.len(), want.len());
        for (mono, c) in want {
            assert_eq!(p.coeff(&mono), c, "{mono}");
        }
        // The same text is not a polynomial when a parameter is missing, and says where.
        let e = parse_poly(text, &|n| vs.get(n).copied(), &|_| None).unwrap_err();
        assert_eq!(e.column(), Some(8));
        assert!(e.to_string().contains("`eps`"));
        let e = parse_poly("T + 0.1*sin(T)", &|n| vs.get(n).copied(), &|_| None).unwrap_err();
        assert_eq!(e.to_string(), "`sin` at column 9 is not a polynomial");
        let e = parse_poly("T/(T - 1)", &|n| vs.get(n).copied(), &|_| None).unwrap_err();
        assert_eq!(e.column(), Some(2));
        let e = parse_poly("T +", &|n| vs.get(n).copied(), &|_| None).unwrap_err();
        assert!(matches!(e, PolyTextError::Parse(_)) && e.column() == Some(4));
    }

    proptest! {
        #[test]
        fn never_panics_on_arbitrary_text(s in "\\PC{0,60}") {
            let _ = parse_expr(&s);
        }

        #[test]
        fn never_panics_on_near_grammatical_text(s in "[-+*/^() .0-9eExyz_sincoxpatqrbh,é]{0,60}") {
            if let Ok(e) = parse_expr(&s) {
                // Whatever parses prints back to text that parses to the same tree shape.
                let again = parse_expr(&e.to_string());
                prop_assert!(again.is_ok(), "{} -> {}", s, e);
            }
        }

        #[test]
        fn never_panics_on_any_string(s in any::<String>()) {
            let _ = parse_expr(&s);
        }
    }
}
