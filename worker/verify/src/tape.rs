//! Straight-line programs ("tapes") over indexed variables with `+ − × ÷`, integer powers,
//! the functions of [`Func`] (`sin`, `cos`, `exp`, `tanh`, `sqrt`, `abs`, `sat`) and *interval*
//! constants, evaluated rigorously over boxes (natural
//! interval extension and first-order forward-mode interval derivatives) and in floats at
//! points. Built from [`Expr`] trees and [`Poly`]nomials, so a condition such as
//! `κ̄B(x) + c̄ − Q(g(x, w))` — a polynomial of a non-polynomial expression — is one tape.
//!
//! Interval constants let a caller enclose a coefficient it only knows up to rounding (for
//! example a coefficient formed in `f64`): the tape then covers every real value in it.

use inari::Interval;
use smallgain_poly::{AddOp, Expr, Func, Monomial, MulOp, Poly, Var};

/// A node of a tape under construction (an index into its instructions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Node(usize);

/// One instruction; operands are earlier nodes.
#[derive(Clone, Copy, Debug)]
enum Op {
    Const(Interval),
    Var(usize),
    Add(usize, usize),
    Sub(usize, usize),
    Mul(usize, usize),
    Div(usize, usize),
    Neg(usize),
    Pow(usize, u32),
    /// A function of up to three arguments (the first `func.arity()` are used).
    Call(Func, [usize; 3]),
}

/// Why a tape could not be built from an expression.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TapeError {
    /// A symbol the resolver does not know.
    #[error("unknown symbol `{0}`")]
    UnknownSymbol(String),
    /// A number that is NaN or infinite.
    #[error("the number {0} is not finite")]
    NonFinite(f64),
}

/// Builds a [`Tape`].
#[derive(Clone, Debug, Default)]
pub struct TapeBuilder {
    ops: Vec<Op>,
    dim: usize,
}

/// `[v, v]` for finite `v`.
fn point(v: f64) -> Interval {
    Interval::try_from((v, v)).unwrap_or(Interval::ENTIRE)
}

/// Enclosure of the real number a decimal literal stands for: integers are exact, any other
/// value is widened by one ulp each way (it contains the decimal the literal was rounded from).
fn literal(v: f64) -> Interval {
    if v.fract() == 0.0 && v.abs() <= 9_007_199_254_740_992.0 {
        return point(v);
    }
    let up = |x: f64| {
        if x == 0.0 {
            f64::from_bits(1)
        } else if x > 0.0 {
            f64::from_bits(x.to_bits() + 1)
        } else {
            f64::from_bits(x.to_bits() - 1)
        }
    };
    Interval::try_from((-up(-v), up(v))).unwrap_or(Interval::ENTIRE)
}

impl TapeBuilder {
    /// A builder for tapes over `dim` variables (indices `0..dim`).
    pub fn new(dim: usize) -> TapeBuilder {
        TapeBuilder {
            ops: Vec::new(),
            dim,
        }
    }

    fn push(&mut self, op: Op) -> Node {
        self.ops.push(op);
        Node(self.ops.len() - 1)
    }

    /// The interval constant `[lo, hi]` (every real in it is covered).
    pub fn interval(&mut self, lo: f64, hi: f64) -> Node {
        let iv = Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE);
        self.push(Op::Const(iv))
    }

    /// The exact constant `v` (its `f64` value taken as the real number).
    pub fn constant(&mut self, v: f64) -> Node {
        self.push(Op::Const(point(v)))
    }

    /// Variable `i` (must be `< dim`).
    pub fn var(&mut self, i: usize) -> Node {
        debug_assert!(i < self.dim);
        self.push(Op::Var(i))
    }

    /// `a + b`.
    pub fn add(&mut self, a: Node, b: Node) -> Node {
        self.push(Op::Add(a.0, b.0))
    }

    /// `a − b`.
    pub fn sub(&mut self, a: Node, b: Node) -> Node {
        self.push(Op::Sub(a.0, b.0))
    }

    /// `a · b`.
    pub fn mul(&mut self, a: Node, b: Node) -> Node {
        self.push(Op::Mul(a.0, b.0))
    }

    /// `a / b`.
    pub fn div(&mut self, a: Node, b: Node) -> Node {
        self.push(Op::Div(a.0, b.0))
    }

    /// `−a`.
    pub fn neg(&mut self, a: Node) -> Node {
        self.push(Op::Neg(a.0))
    }

    /// `a^n`.
    pub fn pow(&mut self, a: Node, n: u32) -> Node {
        match n {
            0 => self.constant(1.0),
            1 => a,
            _ => self.push(Op::Pow(a.0, n)),
        }
    }

    /// `f(a)` for a function of one argument.
    pub fn call(&mut self, f: Func, a: Node) -> Node {
        self.push(Op::Call(f, [a.0; 3]))
    }

    /// `f(args…)`: `args` has `f.arity()` nodes (at most three).
    pub fn call_n(&mut self, f: Func, args: &[Node]) -> Node {
        let mut ix = [0; 3];
        for (k, a) in args.iter().take(3).enumerate() {
            ix[k] = a.0;
        }
        for k in args.len().min(3)..3 {
            ix[k] = ix[0];
        }
        self.push(Op::Call(f, ix))
    }

    /// The sum of `nodes` (`0` when empty).
    pub fn sum(&mut self, nodes: &[Node]) -> Node {
        let mut it = nodes.iter();
        let Some(&first) = it.next() else {
            return self.constant(0.0);
        };
        it.fold(first, |acc, &n| self.add(acc, n))
    }

    /// An expression tree; `resolve` gives the node a symbol stands for (a variable, a
    /// parameter's constant, or a sub-expression such as a controller). Literals are enclosed
    /// as the decimals they were written as.
    pub fn expr(
        &mut self,
        e: &Expr,
        resolve: &mut dyn FnMut(&mut TapeBuilder, &str) -> Option<Node>,
    ) -> Result<Node, TapeError> {
        Ok(match e {
            Expr::Num(v) => {
                if !v.is_finite() {
                    return Err(TapeError::NonFinite(*v));
                }
                let iv = literal(*v);
                self.push(Op::Const(iv))
            }
            Expr::Sym { name, .. } => {
                resolve(self, name).ok_or_else(|| TapeError::UnknownSymbol(name.clone()))?
            }
            Expr::Neg(a) => {
                let a = self.expr(a, resolve)?;
                self.neg(a)
            }
            Expr::Sum { first, rest } => {
                let mut acc = self.expr(first, resolve)?;
                for (op, t) in rest {
                    let t = self.expr(t, resolve)?;
                    acc = match op {
                        AddOp::Add => self.add(acc, t),
                        AddOp::Sub => self.sub(acc, t),
                    };
                }
                acc
            }
            Expr::Product { first, rest } => {
                let mut acc = self.expr(first, resolve)?;
                for (op, f, _) in rest {
                    let f = self.expr(f, resolve)?;
                    acc = match op {
                        MulOp::Mul => self.mul(acc, f),
                        MulOp::Div => self.div(acc, f),
                    };
                }
                acc
            }
            Expr::Pow { base, exp, .. } => {
                let b = self.expr(base, resolve)?;
                self.pow(b, *exp)
            }
            Expr::Call { func, args, .. } => {
                let mut nodes = Vec::with_capacity(args.len());
                for a in args {
                    nodes.push(self.expr(a, resolve)?);
                }
                self.call_n(*func, &nodes)
            }
        })
    }

    /// A polynomial with exact coefficients; `var` gives the node of each of its variables.
    pub fn poly(&mut self, p: &Poly, var: &dyn Fn(Var) -> Option<Node>) -> Result<Node, TapeError> {
        self.poly_with(p, var, &|_, c| (c, c))
    }

    /// A polynomial whose coefficient `c` of monomial `m` stands for the interval
    /// `widen(m, c)`.
    pub fn poly_with(
        &mut self,
        p: &Poly,
        var: &dyn Fn(Var) -> Option<Node>,
        widen: &dyn Fn(&Monomial, f64) -> (f64, f64),
    ) -> Result<Node, TapeError> {
        let mut terms = Vec::new();
        for (m, &c) in p.terms() {
            if !c.is_finite() {
                return Err(TapeError::NonFinite(c));
            }
            let (lo, hi) = widen(m, c);
            let mut t = self.interval(lo, hi);
            for &(v, e) in m.pairs() {
                let x = var(v).ok_or_else(|| TapeError::UnknownSymbol(v.name()))?;
                let xe = self.pow(x, e);
                t = self.mul(t, xe);
            }
            terms.push(t);
        }
        Ok(self.sum(&terms))
    }

    /// The finished tape computing `root`.
    pub fn finish(self, root: Node) -> Tape {
        Tape {
            ops: self.ops,
            root: root.0,
            dim: self.dim,
        }
    }
}

/// A compiled expression over `dim` variables.
#[derive(Clone, Debug)]
pub struct Tape {
    ops: Vec<Op>,
    root: usize,
    dim: usize,
}

/// The argument enclosures of a call (`f.arity()` of them).
fn args_of(f: Func, a: [usize; 3], v: &[Interval]) -> Vec<Interval> {
    a[..f.arity().min(3)].iter().map(|&i| v[i]).collect()
}

/// `x^n` with the tight even-power rule (`[−1, 2]² = [0, 4]`).
fn ipow(x: Interval, n: u32) -> Interval {
    let base = if n.is_multiple_of(2) { x.abs() } else { x };
    let mut acc = point(1.0);
    let mut b = base;
    let mut k = n;
    while k > 0 {
        if k & 1 == 1 {
            acc *= b;
        }
        k >>= 1;
        if k > 0 {
            b = b * b;
        }
    }
    acc
}

impl Tape {
    /// Number of variables.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Rigorous enclosure of the value over the box `x` (one interval per variable).
    pub fn eval(&self, x: &[Interval]) -> Interval {
        let mut v: Vec<Interval> = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            let r = match *op {
                Op::Const(c) => c,
                Op::Var(i) => x[i],
                Op::Add(a, b) => v[a] + v[b],
                Op::Sub(a, b) => v[a] - v[b],
                Op::Mul(a, b) => v[a] * v[b],
                Op::Div(a, b) => v[a] / v[b],
                Op::Neg(a) => -v[a],
                Op::Pow(a, n) => ipow(v[a], n),
                Op::Call(f, a) => f.apply_interval(&args_of(f, a, &v)),
            };
            v.push(r);
        }
        v[self.root]
    }

    /// Rigorous enclosures of the value and of the gradient over the box `x` (forward mode:
    /// every derivative rule evaluated in interval arithmetic).
    pub fn eval_with_gradient(&self, x: &[Interval]) -> (Interval, Vec<Interval>) {
        let n = self.dim;
        let zero = point(0.0);
        let mut v: Vec<Interval> = Vec::with_capacity(self.ops.len());
        // Row `i` of `d` (entries `i·n .. (i+1)·n`) is the gradient of instruction `i`.
        let mut d: Vec<Interval> = vec![zero; self.ops.len() * n];
        for (i, op) in self.ops.iter().enumerate() {
            let (done, row) = d.split_at_mut(i * n);
            let row = &mut row[..n];
            let da = |a: usize| &done[a * n..(a + 1) * n];
            let r = match *op {
                Op::Const(c) => c,
                Op::Var(k) => {
                    row[k] = point(1.0);
                    x[k]
                }
                Op::Add(a, b) => {
                    for (k, g) in row.iter_mut().enumerate() {
                        *g = da(a)[k] + da(b)[k];
                    }
                    v[a] + v[b]
                }
                Op::Sub(a, b) => {
                    for (k, g) in row.iter_mut().enumerate() {
                        *g = da(a)[k] - da(b)[k];
                    }
                    v[a] - v[b]
                }
                Op::Mul(a, b) => {
                    for (k, g) in row.iter_mut().enumerate() {
                        *g = da(a)[k] * v[b] + v[a] * da(b)[k];
                    }
                    v[a] * v[b]
                }
                Op::Div(a, b) => {
                    let q = v[a] / v[b];
                    for (k, g) in row.iter_mut().enumerate() {
                        *g = (da(a)[k] - q * da(b)[k]) / v[b];
                    }
                    q
                }
                Op::Neg(a) => {
                    for (k, g) in row.iter_mut().enumerate() {
                        *g = -da(a)[k];
                    }
                    -v[a]
                }
                Op::Pow(a, e) => {
                    let slope = point(e as f64) * ipow(v[a], e - 1);
                    for (k, g) in row.iter_mut().enumerate() {
                        *g = slope * da(a)[k];
                    }
                    ipow(v[a], e)
                }
                Op::Call(f, a) => {
                    let args = args_of(f, a, &v);
                    let slopes = f.partials_interval(&args);
                    for (k, g) in row.iter_mut().enumerate() {
                        *g = zero;
                        for (j, slope) in slopes.iter().enumerate() {
                            *g += *slope * da(a[j])[k];
                        }
                    }
                    f.apply_interval(&args)
                }
            };
            v.push(r);
        }
        let g = d[self.root * n..(self.root + 1) * n].to_vec();
        (v[self.root], g)
    }

    /// Value at a point in float arithmetic (not rigorous; interval constants at their centre).
    pub fn eval_f64(&self, x: &[f64]) -> f64 {
        let mut v: Vec<f64> = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            let r = match *op {
                Op::Const(c) => c.mid(),
                Op::Var(i) => x[i],
                Op::Add(a, b) => v[a] + v[b],
                Op::Sub(a, b) => v[a] - v[b],
                Op::Mul(a, b) => v[a] * v[b],
                Op::Div(a, b) => v[a] / v[b],
                Op::Neg(a) => -v[a],
                Op::Pow(a, n) => v[a].powi(n as i32),
                Op::Call(f, a) => {
                    let args: Vec<f64> = a[..f.arity().min(3)].iter().map(|&i| v[i]).collect();
                    f.apply(&args)
                }
            };
            v.push(r);
        }
        v[self.root]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_poly::parse_expr;

    fn tape(text: &str, vars: &[&str]) -> Tape {
        let e = parse_expr(text).expect("parses");
        let mut b = TapeBuilder::new(vars.len());
        let names: Vec<String> = vars.iter().map(|s| s.to_string()).collect();
        let root = b
            .expr(&e, &mut |b, n| {
                names.iter().position(|v| v == n).map(|i| b.var(i))
            })
            .expect("builds");
        b.finish(root)
    }

    fn iv(lo: f64, hi: f64) -> Interval {
        Interval::try_from((lo, hi)).unwrap()
    }

    #[test]
    fn enclosures_contain_sampled_values_and_derivatives() {
        let t = tape("sin(x - y)*x^2 + exp(0.1*y)/(2 + cos(x))", &["x", "y"]);
        let bx = [iv(0.3, 0.9), iv(-1.0, 0.5)];
        let (v, g) = t.eval_with_gradient(&bx);
        let v0 = t.eval(&bx);
        assert!(v0.inf() <= v.sup() && v.inf() <= v0.sup());
        for i in 0..=20 {
            for j in 0..=20 {
                let x = 0.3 + 0.6 * i as f64 / 20.0;
                let y = -1.0 + 1.5 * j as f64 / 20.0;
                let f = t.eval_f64(&[x, y]);
                assert!(v.contains(f) && v0.contains(f), "{f} at {x}, {y}");
                let h = 1e-6;
                let dx = (t.eval_f64(&[x + h, y]) - t.eval_f64(&[x - h, y])) / (2.0 * h);
                let dy = (t.eval_f64(&[x, y + h]) - t.eval_f64(&[x, y - h])) / (2.0 * h);
                assert!(g[0].inf() - 1e-6 <= dx && dx <= g[0].sup() + 1e-6);
                assert!(g[1].inf() - 1e-6 <= dy && dy <= g[1].sup() + 1e-6);
            }
        }
    }

    #[test]
    fn new_functions_enclose_sampled_values_and_generalized_derivatives() {
        let t = tape(
            "tanh(x*y) + sqrt(x + 2) - abs(y - 0.1) + sat(3*x, -1, y) + pi*x**2",
            &["x", "y"],
        );
        let bx = [iv(-0.7, 0.9), iv(-0.4, 0.5)];
        let (v, g) = t.eval_with_gradient(&bx);
        let v0 = t.eval(&bx);
        for i in 0..=24 {
            for j in 0..=24 {
                let x = -0.7 + 1.6 * i as f64 / 24.0;
                let y = -0.4 + 0.9 * j as f64 / 24.0;
                let f = t.eval_f64(&[x, y]);
                assert!(v.contains(f) && v0.contains(f), "{f} at {x}, {y}");
                let h = 1e-7;
                let dx = (t.eval_f64(&[x + h, y]) - t.eval_f64(&[x, y])) / h;
                let dy = (t.eval_f64(&[x, y + h]) - t.eval_f64(&[x, y])) / h;
                assert!(
                    g[0].inf() - 1e-5 <= dx && dx <= g[0].sup() + 1e-5,
                    "{dx} {g:?}"
                );
                assert!(
                    g[1].inf() - 1e-5 <= dy && dy <= g[1].sup() + 1e-5,
                    "{dy} {g:?}"
                );
            }
        }
        // sqrt below 0 is undefined somewhere in the box: nothing is claimed there.
        let t = tape("sqrt(x)", &["x"]);
        assert_eq!(t.eval(&[iv(-1.0, 1.0)]), Interval::ENTIRE);
        assert!(t.eval_f64(&[-1.0]).is_nan());
    }

    #[test]
    fn even_powers_are_tight_and_literals_enclose_their_decimals() {
        let t = tape("x^2", &["x"]);
        let v = t.eval(&[iv(-1.0, 2.0)]);
        assert_eq!((v.inf(), v.sup()), (0.0, 4.0));
        let t = tape("0.1", &[]);
        let v = t.eval(&[]);
        assert!(v.inf() < 0.1 && 0.1 < v.sup());
    }
}
