//! Expression trees for dynamics text: numbers, symbols, `+ − × ÷`, integer powers and the
//! functions `sin`, `cos`, `exp`, `tanh`, `sqrt`, `abs` and `sat(x, lo, hi)`; evaluation at
//! points and over intervals, and conversion to [`Poly`].

use crate::enclosure;
pub use crate::func::Func;
use crate::{Poly, Var};
use inari::Interval;
use std::collections::BTreeSet;
use std::fmt;

/// Largest exponent the parser accepts and largest total degree [`Expr::to_poly`] builds.
pub const MAX_DEGREE: u32 = 1024;
/// The most terms a product or power may expand to in [`Expr::to_poly`] (an estimate made
/// before expanding: the product of the factors' term counts, at most the number of
/// monomials of that degree in those variables).
pub const MAX_TERMS: u64 = 1_000_000;

/// An upper bound of the terms of a polynomial of `degree` in `vars` variables,
/// `C(vars + degree, vars)`, saturating.
fn monomials_up_to(vars: usize, degree: u64) -> u64 {
    let k = vars as u64;
    let mut r: u128 = 1;
    for i in 0..k {
        r = r * u128::from(degree + i + 1) / u128::from(i + 1);
        if r > u128::from(u64::MAX) {
            return u64::MAX;
        }
    }
    r as u64
}

/// Refuses a product or power whose expansion would have more than [`MAX_TERMS`] terms:
/// `naive` is the product of the factors' term counts, `vars` the variables involved.
fn terms_fit(naive: u64, vars: usize, degree: u64, column: usize) -> Result<(), ToPolyError> {
    let terms = naive.min(monomials_up_to(vars, degree));
    if terms > MAX_TERMS {
        return Err(ToPolyError::TooManyTerms { column, terms });
    }
    Ok(())
}

/// A byte range `start..end` of the source text. Parsed text is ASCII (anything else is a
/// parse error), so byte offsets are character offsets too. Trees built in code use `0..0`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// The range `start..end`.
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }

    /// The 1-based column where the span starts.
    pub fn column(self) -> usize {
        self.start + 1
    }
}

/// `+` or `−` in a [`Expr::Sum`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AddOp {
    /// `+`.
    Add,
    /// `−`.
    Sub,
}

/// `×` or `÷` in a [`Expr::Product`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MulOp {
    /// `*`.
    Mul,
    /// `/`.
    Div,
}

/// An expression tree. Chains of `+ −` and of `* /` are flat lists evaluated left to right
/// (so a long sum is not a deep tree); nodes that can fail later keep the [`Span`] of the
/// name or operator an error is reported at.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A number literal (the parser only makes non-negative ones).
    Num(f64),
    /// A variable or parameter, by name.
    Sym {
        /// The name.
        name: String,
        /// Where it is.
        span: Span,
    },
    /// `−e`.
    Neg(Box<Expr>),
    /// `first ± t₁ ± t₂ …`.
    Sum {
        /// The first term.
        first: Box<Expr>,
        /// The other terms with their signs.
        rest: Vec<(AddOp, Expr)>,
    },
    /// `first ×÷ f₁ ×÷ f₂ …`; each factor keeps the span of its operator.
    Product {
        /// The first factor.
        first: Box<Expr>,
        /// The other factors, with their operators and where the operators are.
        rest: Vec<(MulOp, Expr, Span)>,
    },
    /// `base ^ exp` with a literal exponent.
    Pow {
        /// The base.
        base: Box<Expr>,
        /// The exponent.
        exp: u32,
        /// Where the `^` is.
        span: Span,
    },
    /// `func(args…)`.
    Call {
        /// The function.
        func: Func,
        /// The arguments ([`Func::arity`] of them).
        args: Vec<Expr>,
        /// Where the function name is.
        span: Span,
    },
}

/// Why [`Expr::eval`] or [`Expr::eval_interval`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// A symbol without a value.
    #[error("unknown symbol `{name}` at column {column}")]
    UnknownSymbol {
        /// The symbol.
        name: String,
        /// 1-based column.
        column: usize,
    },
    /// Point evaluation divided by exactly zero.
    #[error("division by zero at column {column}")]
    DivisionByZero {
        /// 1-based column of the `/`.
        column: usize,
    },
    /// Interval evaluation was given an empty interval.
    #[error("symbol `{name}` at column {column} was given an empty interval")]
    EmptyInterval {
        /// The symbol.
        name: String,
        /// 1-based column.
        column: usize,
    },
    /// Interval evaluation met a NaN or infinite number literal (only trees built in code have one).
    #[error("the number {value} is not finite")]
    NonFiniteNumber {
        /// The number.
        value: f64,
    },
}

impl EvalError {
    /// The 1-based column the error is at, when it has one.
    pub fn column(&self) -> Option<usize> {
        match self {
            EvalError::UnknownSymbol { column, .. }
            | EvalError::DivisionByZero { column }
            | EvalError::EmptyInterval { column, .. } => Some(*column),
            EvalError::NonFiniteNumber { .. } => None,
        }
    }
}

/// Why [`Expr::to_poly`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToPolyError {
    /// A call of a function other than a polynomial (`sin`, `tanh`, `abs`, …) on a variable.
    #[error("`{func}` at column {column} is not a polynomial")]
    NotPolynomial {
        /// The function.
        func: Func,
        /// 1-based column of its name.
        column: usize,
    },
    /// A symbol that is neither a variable nor a parameter.
    #[error("unknown symbol `{name}` at column {column} (neither a variable nor a parameter)")]
    UnknownSymbol {
        /// The symbol.
        name: String,
        /// 1-based column.
        column: usize,
    },
    /// A parameter whose value is NaN or infinite.
    #[error("parameter `{name}` at column {column} has the non-finite value {value}")]
    NonFiniteParameter {
        /// The parameter.
        name: String,
        /// 1-based column.
        column: usize,
        /// Its value.
        value: f64,
    },
    /// A division by something that depends on a variable.
    #[error("division at column {column} by a non-constant expression is not polynomial")]
    DivisionByNonConstant {
        /// 1-based column of the `/`.
        column: usize,
    },
    /// A division by an expression that is the constant zero.
    #[error("division by zero at column {column}")]
    DivisionByZero {
        /// 1-based column of the `/`.
        column: usize,
    },
    /// A product or power of degree above [`MAX_DEGREE`].
    #[error(
        "the product or power at column {column} has degree {degree}, above the limit {MAX_DEGREE}"
    )]
    DegreeTooHigh {
        /// 1-based column of the `*` or `^`.
        column: usize,
        /// The degree it would have.
        degree: u64,
    },
    /// The result has a NaN or infinite coefficient (overflow, or a non-finite number).
    #[error("the polynomial has a non-finite coefficient (overflow or a non-finite number)")]
    NonFinite,
    /// A product or power that expands to more than [`MAX_TERMS`] terms.
    #[error(
        "the product or power at column {column} expands to up to {terms} terms, above the \
         limit of {MAX_TERMS}; expected a smaller expression"
    )]
    TooManyTerms {
        /// 1-based column of the `*` or `^`.
        column: usize,
        /// The estimated number of terms.
        terms: u64,
    },
}

impl ToPolyError {
    /// The 1-based column the error is at, when it has one.
    pub fn column(&self) -> Option<usize> {
        match self {
            ToPolyError::NotPolynomial { column, .. }
            | ToPolyError::UnknownSymbol { column, .. }
            | ToPolyError::NonFiniteParameter { column, .. }
            | ToPolyError::DivisionByNonConstant { column }
            | ToPolyError::DivisionByZero { column }
            | ToPolyError::DegreeTooHigh { column, .. }
            | ToPolyError::TooManyTerms { column, .. } => Some(*column),
            ToPolyError::NonFinite => None,
        }
    }
}

/// Enclosure of the real number a literal stands for: integers up to 2^53 are exact, any
/// other value is widened by one ulp each way, which contains the decimal the literal was
/// rounded from.
fn literal_enclosure(v: f64) -> Result<Interval, EvalError> {
    if !v.is_finite() {
        return Err(EvalError::NonFiniteNumber { value: v });
    }
    if v.fract() == 0.0 && v.abs() <= 9_007_199_254_740_992.0 {
        return Ok(enclosure::point(v));
    }
    Interval::try_from((next_down(v), next_up(v)))
        .map_err(|_| EvalError::NonFiniteNumber { value: v })
}

/// The next float above a finite `v` (`f64::next_up` needs Rust 1.86).
fn next_up(v: f64) -> f64 {
    if v == 0.0 {
        f64::from_bits(1)
    } else if v > 0.0 {
        f64::from_bits(v.to_bits() + 1)
    } else {
        f64::from_bits(v.to_bits() - 1)
    }
}

/// The next float below a finite `v`.
fn next_down(v: f64) -> f64 {
    -next_up(-v)
}

impl Expr {
    /// The number `v`.
    pub fn num(v: f64) -> Expr {
        Expr::Num(v)
    }

    /// The symbol `name` (span `0..0`).
    pub fn sym(name: &str) -> Expr {
        Expr::Sym {
            name: name.to_string(),
            span: Span::default(),
        }
    }

    fn sum_with(self, op: AddOp, rhs: Expr) -> Expr {
        match self {
            Expr::Sum { first, mut rest } => {
                rest.push((op, rhs));
                Expr::Sum { first, rest }
            }
            lhs => Expr::Sum {
                first: Box::new(lhs),
                rest: vec![(op, rhs)],
            },
        }
    }

    fn product_with(self, op: MulOp, rhs: Expr) -> Expr {
        match self {
            Expr::Product { first, mut rest } => {
                rest.push((op, rhs, Span::default()));
                Expr::Product { first, rest }
            }
            lhs => Expr::Product {
                first: Box::new(lhs),
                rest: vec![(op, rhs, Span::default())],
            },
        }
    }

    /// `base ^ exp`.
    pub fn pow(base: Expr, exp: u32) -> Expr {
        Expr::Pow {
            base: Box::new(base),
            exp,
            span: Span::default(),
        }
    }

    /// `func(arg)` for a function of one argument.
    pub fn call(func: Func, arg: Expr) -> Expr {
        Expr::call_n(func, vec![arg])
    }

    /// `func(args…)`.
    pub fn call_n(func: Func, args: Vec<Expr>) -> Expr {
        Expr::Call {
            func,
            args,
            span: Span::default(),
        }
    }

    /// Value at a point, symbols looked up by name, in IEEE arithmetic (overflow gives
    /// infinities) except that dividing by exactly zero is an error.
    pub fn eval(&self, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<f64, EvalError> {
        Ok(match self {
            Expr::Num(v) => *v,
            Expr::Sym { name, span } => lookup(name).ok_or_else(|| EvalError::UnknownSymbol {
                name: name.clone(),
                column: span.column(),
            })?,
            Expr::Neg(e) => -e.eval(lookup)?,
            Expr::Sum { first, rest } => {
                let mut acc = first.eval(lookup)?;
                for (op, t) in rest {
                    let v = t.eval(lookup)?;
                    match op {
                        AddOp::Add => acc += v,
                        AddOp::Sub => acc -= v,
                    }
                }
                acc
            }
            Expr::Product { first, rest } => {
                let mut acc = first.eval(lookup)?;
                for (op, f, span) in rest {
                    let v = f.eval(lookup)?;
                    match op {
                        MulOp::Mul => acc *= v,
                        MulOp::Div if v == 0.0 => {
                            return Err(EvalError::DivisionByZero {
                                column: span.column(),
                            })
                        }
                        MulOp::Div => acc /= v,
                    }
                }
                acc
            }
            Expr::Pow { base, exp, .. } => enclosure::pow_f64(base.eval(lookup)?, *exp),
            Expr::Call { func, args, .. } => {
                let mut v = Vec::with_capacity(args.len());
                for a in args {
                    v.push(a.eval(lookup)?);
                }
                func.apply(&v)
            }
        })
    }

    /// Rigorous enclosure of the values over a box, symbols looked up by name: it contains
    /// the exact real value for every choice of symbol values in their intervals, taking each
    /// number literal as the decimal it was written as (see the widening in the source).
    ///
    /// Integer powers are tight (`x^2` over `[-1, 1]` is `[0, 1]`); products are not aware of
    /// repeated symbols (`x*x` over `[-1, 1]` is `[-1, 1]`). **Division by an interval that
    /// contains zero gives the whole real line** (sound, and lets a bisecting caller go on),
    /// never an error. An empty interval for a symbol is an error.
    pub fn eval_interval(
        &self,
        lookup: &dyn Fn(&str) -> Option<Interval>,
    ) -> Result<Interval, EvalError> {
        Ok(match self {
            Expr::Num(v) => literal_enclosure(*v)?,
            Expr::Sym { name, span } => {
                let x = lookup(name).ok_or_else(|| EvalError::UnknownSymbol {
                    name: name.clone(),
                    column: span.column(),
                })?;
                if x.is_empty() {
                    return Err(EvalError::EmptyInterval {
                        name: name.clone(),
                        column: span.column(),
                    });
                }
                x
            }
            Expr::Neg(e) => -e.eval_interval(lookup)?,
            Expr::Sum { first, rest } => {
                let mut acc = first.eval_interval(lookup)?;
                for (op, t) in rest {
                    let v = t.eval_interval(lookup)?;
                    acc = match op {
                        AddOp::Add => acc + v,
                        AddOp::Sub => acc - v,
                    };
                }
                acc
            }
            Expr::Product { first, rest } => {
                let mut acc = first.eval_interval(lookup)?;
                for (op, f, _) in rest {
                    let v = f.eval_interval(lookup)?;
                    acc = match op {
                        MulOp::Mul => acc * v,
                        MulOp::Div if v.contains(0.0) => Interval::ENTIRE,
                        MulOp::Div => acc / v,
                    };
                }
                acc
            }
            Expr::Pow { base, exp, .. } => enclosure::pow(base.eval_interval(lookup)?, *exp),
            Expr::Call { func, args, .. } => {
                let mut v = Vec::with_capacity(args.len());
                for a in args {
                    v.push(a.eval_interval(lookup)?);
                }
                func.apply_interval(&v)
            }
        })
    }

    /// The same tree with every symbol that `params` knows replaced by its value.
    pub fn substitute_params(&self, params: &dyn Fn(&str) -> Option<f64>) -> Expr {
        self.substitute_syms(&|name| params(name).map(Expr::Num))
    }

    /// The same tree with every symbol that `by` maps replaced by the tree it returns (the
    /// replacement is not substituted again).
    pub fn substitute_syms(&self, by: &dyn Fn(&str) -> Option<Expr>) -> Expr {
        match self {
            Expr::Num(v) => Expr::Num(*v),
            Expr::Sym { name, span } => by(name).unwrap_or_else(|| Expr::Sym {
                name: name.clone(),
                span: *span,
            }),
            Expr::Neg(e) => Expr::Neg(Box::new(e.substitute_syms(by))),
            Expr::Sum { first, rest } => Expr::Sum {
                first: Box::new(first.substitute_syms(by)),
                rest: rest
                    .iter()
                    .map(|(op, t)| (*op, t.substitute_syms(by)))
                    .collect(),
            },
            Expr::Product { first, rest } => Expr::Product {
                first: Box::new(first.substitute_syms(by)),
                rest: rest
                    .iter()
                    .map(|(op, f, s)| (*op, f.substitute_syms(by), *s))
                    .collect(),
            },
            Expr::Pow { base, exp, span } => Expr::Pow {
                base: Box::new(base.substitute_syms(by)),
                exp: *exp,
                span: *span,
            },
            Expr::Call { func, args, span } => Expr::Call {
                func: *func,
                args: args.iter().map(|a| a.substitute_syms(by)).collect(),
                span: *span,
            },
        }
    }

    /// The names of all symbols used.
    pub fn symbols(&self) -> BTreeSet<String> {
        let mut out = BTreeSet::new();
        self.collect_symbols(&mut out);
        out
    }

    fn collect_symbols(&self, out: &mut BTreeSet<String>) {
        match self {
            Expr::Num(_) => {}
            Expr::Sym { name, .. } => {
                out.insert(name.clone());
            }
            Expr::Neg(e) => e.collect_symbols(out),
            Expr::Sum { first, rest } => {
                first.collect_symbols(out);
                rest.iter().for_each(|(_, t)| t.collect_symbols(out));
            }
            Expr::Product { first, rest } => {
                first.collect_symbols(out);
                rest.iter().for_each(|(_, f, _)| f.collect_symbols(out));
            }
            Expr::Pow { base, .. } => base.collect_symbols(out),
            Expr::Call { args, .. } => args.iter().for_each(|a| a.collect_symbols(out)),
        }
    }

    /// The polynomial the expression denotes. Each symbol is a variable when `vars` knows it,
    /// else a parameter when `params` gives it a value, else an error. Division is allowed
    /// only by an expression whose polynomial is a non-zero constant; a function call is the
    /// constant it evaluates to when its arguments are constants, else an error naming the
    /// function and its column.
    pub fn to_poly(
        &self,
        vars: &dyn Fn(&str) -> Option<Var>,
        params: &dyn Fn(&str) -> Option<f64>,
    ) -> Result<Poly, ToPolyError> {
        let p = self.poly(vars, params)?;
        if p.terms().any(|(_, c)| !c.is_finite()) {
            return Err(ToPolyError::NonFinite);
        }
        Ok(p)
    }

    fn poly(
        &self,
        vars: &dyn Fn(&str) -> Option<Var>,
        params: &dyn Fn(&str) -> Option<f64>,
    ) -> Result<Poly, ToPolyError> {
        Ok(match self {
            Expr::Num(v) => Poly::constant(*v),
            Expr::Sym { name, span } => {
                if let Some(v) = vars(name) {
                    Poly::var(v)
                } else if let Some(value) = params(name) {
                    if !value.is_finite() {
                        return Err(ToPolyError::NonFiniteParameter {
                            name: name.clone(),
                            column: span.column(),
                            value,
                        });
                    }
                    Poly::constant(value)
                } else {
                    return Err(ToPolyError::UnknownSymbol {
                        name: name.clone(),
                        column: span.column(),
                    });
                }
            }
            Expr::Neg(e) => -e.poly(vars, params)?,
            Expr::Sum { first, rest } => {
                let mut acc = first.poly(vars, params)?;
                for (op, t) in rest {
                    let k = if *op == AddOp::Add { 1.0 } else { -1.0 };
                    acc.add_scaled(&t.poly(vars, params)?, k);
                }
                acc
            }
            Expr::Product { first, rest } => {
                let mut acc = first.poly(vars, params)?;
                for (op, f, span) in rest {
                    let q = f.poly(vars, params)?;
                    match op {
                        MulOp::Mul => {
                            let degree = u64::from(acc.degree()) + u64::from(q.degree());
                            if degree > u64::from(MAX_DEGREE) {
                                return Err(ToPolyError::DegreeTooHigh {
                                    column: span.column(),
                                    degree,
                                });
                            }
                            let vars = acc.vars().union(&q.vars()).count();
                            let naive = (acc.len() as u64).saturating_mul(q.len() as u64);
                            terms_fit(naive, vars, degree, span.column())?;
                            acc = &acc * &q;
                        }
                        MulOp::Div => {
                            if !q.vars().is_empty() {
                                return Err(ToPolyError::DivisionByNonConstant {
                                    column: span.column(),
                                });
                            }
                            let c = q.coeff(&crate::Monomial::one());
                            if c == 0.0 {
                                return Err(ToPolyError::DivisionByZero {
                                    column: span.column(),
                                });
                            }
                            acc = acc.scale(1.0 / c);
                        }
                    }
                }
                acc
            }
            Expr::Pow { base, exp, span } => {
                let b = base.poly(vars, params)?;
                let degree = u64::from(b.degree()) * u64::from(*exp);
                if degree > u64::from(MAX_DEGREE) {
                    return Err(ToPolyError::DegreeTooHigh {
                        column: span.column(),
                        degree,
                    });
                }
                let naive = (b.len() as u64).saturating_pow(*exp);
                terms_fit(naive, b.vars().len(), degree, span.column())?;
                b.pow(*exp)
            }
            Expr::Call { func, args, span } => {
                // A call of constants (`sqrt(2)`, `abs(a)` for a parameter `a`) is the constant
                // it evaluates to; a call of a variable is not a polynomial.
                let mut v = Vec::with_capacity(args.len());
                for a in args {
                    let p = a.poly(vars, params)?;
                    if !p.vars().is_empty() {
                        return Err(ToPolyError::NotPolynomial {
                            func: *func,
                            column: span.column(),
                        });
                    }
                    v.push(p.coeff(&crate::Monomial::one()));
                }
                Poly::constant(func.apply(&v))
            }
        })
    }

    /// Binding strength for printing: sums 1, products 2, negations (and negative numbers)
    /// 3, powers 4, atoms 5.
    fn precedence(&self) -> u8 {
        match self {
            Expr::Sum { .. } => 1,
            Expr::Product { .. } => 2,
            Expr::Neg(_) => 3,
            Expr::Num(v) if v.is_sign_negative() => 3,
            Expr::Pow { .. } => 4,
            Expr::Num(_) | Expr::Sym { .. } | Expr::Call { .. } => 5,
        }
    }

    /// Writes `self`, in parentheses when it binds more loosely than `min`, or when it is a
    /// negation and `neg_ok` is false (`a - (-b)` reads better than `a - -b`).
    fn write_child(&self, f: &mut fmt::Formatter<'_>, min: u8, neg_ok: bool) -> fmt::Result {
        let p = self.precedence();
        if p < min || (p == 3 && !neg_ok) {
            write!(f, "({self})")
        } else {
            write!(f, "{self}")
        }
    }
}

/// `−e`.
impl std::ops::Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        Expr::Neg(Box::new(self))
    }
}

/// `a + b` (appended to `a` when `a` is already a sum: the same left-to-right order).
impl std::ops::Add for Expr {
    type Output = Expr;
    fn add(self, rhs: Expr) -> Expr {
        self.sum_with(AddOp::Add, rhs)
    }
}

/// `a − b`.
impl std::ops::Sub for Expr {
    type Output = Expr;
    fn sub(self, rhs: Expr) -> Expr {
        self.sum_with(AddOp::Sub, rhs)
    }
}

/// `a × b` (appended to `a` when `a` is already a product).
impl std::ops::Mul for Expr {
    type Output = Expr;
    fn mul(self, rhs: Expr) -> Expr {
        self.product_with(MulOp::Mul, rhs)
    }
}

/// `a ÷ b`.
impl std::ops::Div for Expr {
    type Output = Expr;
    fn div(self, rhs: Expr) -> Expr {
        self.product_with(MulOp::Div, rhs)
    }
}

impl fmt::Display for Expr {
    /// Text that [`crate::parse_expr`] reads back to a tree with the same value (numbers in
    /// full precision, only the needed parentheses). Symbol names must be identifiers and
    /// numbers finite for the text to parse.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expr::Num(v) => write!(f, "{v:?}"),
            Expr::Sym { name, .. } => f.write_str(name),
            Expr::Neg(e) => {
                f.write_str("-")?;
                e.write_child(f, 3, false)
            }
            Expr::Sum { first, rest } => {
                first.write_child(f, 1, true)?;
                for (op, t) in rest {
                    f.write_str(if *op == AddOp::Add { " + " } else { " - " })?;
                    t.write_child(f, 2, false)?;
                }
                Ok(())
            }
            Expr::Product { first, rest } => {
                first.write_child(f, 3, true)?;
                for (op, t, _) in rest {
                    f.write_str(if *op == MulOp::Mul { "*" } else { "/" })?;
                    t.write_child(f, 3, false)?;
                }
                Ok(())
            }
            Expr::Pow { base, exp, .. } => {
                base.write_child(f, 5, false)?;
                write!(f, "^{exp}")
            }
            Expr::Call { func, args, .. } => {
                write!(f, "{func}(")?;
                for (i, a) in args.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{a}")?;
                }
                f.write_str(")")
            }
        }
    }
}

#[cfg(test)]
mod tests;
