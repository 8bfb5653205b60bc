//! Expressions compiled for fast point evaluation: every symbol becomes a slot index into a
//! value array, so evaluation is a walk over a small tree without name lookups.

use smallgain_poly::{AddOp, Expr, Func, MulOp};

/// A compiled expression: evaluate with [`Compiled::eval`] over a slot array.
#[derive(Clone, Debug)]
pub struct Compiled {
    root: Node,
}

#[derive(Clone, Debug)]
enum Node {
    Num(f64),
    Slot(usize),
    Neg(Box<Node>),
    Sum(Vec<(bool, Node)>),
    Product(Vec<(bool, Node)>),
    Pow(Box<Node>, u32),
    Call(Func, Vec<Node>),
}

/// A symbol the slot layout does not know.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown symbol `{0}`")]
pub struct UnknownSymbol(pub String);

impl Compiled {
    /// Compiles `e`; `slot(name)` gives each symbol's index in the value array.
    pub fn new(e: &Expr, slot: &dyn Fn(&str) -> Option<usize>) -> Result<Compiled, UnknownSymbol> {
        Ok(Compiled {
            root: node(e, slot)?,
        })
    }

    /// The value with symbol values `v` (IEEE arithmetic: a division by zero gives an
    /// infinity or NaN, which the simulator's monitors treat as leaving the state set).
    #[inline]
    pub fn eval(&self, v: &[f64]) -> f64 {
        eval(&self.root, v)
    }

    /// The slot, when the expression is a bare symbol (e.g. an output `y = x`).
    pub fn as_slot(&self) -> Option<usize> {
        match self.root {
            Node::Slot(k) => Some(k),
            _ => None,
        }
    }
}

fn node(e: &Expr, slot: &dyn Fn(&str) -> Option<usize>) -> Result<Node, UnknownSymbol> {
    Ok(match e {
        Expr::Num(x) => Node::Num(*x),
        Expr::Sym { name, .. } => {
            Node::Slot(slot(name).ok_or_else(|| UnknownSymbol(name.clone()))?)
        }
        Expr::Neg(a) => match node(a, slot)? {
            Node::Num(x) => Node::Num(-x),
            n => Node::Neg(Box::new(n)),
        },
        Expr::Sum { first, rest } => {
            let mut terms = vec![(true, node(first, slot)?)];
            for (op, t) in rest {
                terms.push((*op == AddOp::Add, node(t, slot)?));
            }
            Node::Sum(terms)
        }
        Expr::Product { first, rest } => {
            let mut f = vec![(true, node(first, slot)?)];
            for (op, t, _) in rest {
                f.push((*op == MulOp::Mul, node(t, slot)?));
            }
            Node::Product(f)
        }
        Expr::Pow { base, exp, .. } => Node::Pow(Box::new(node(base, slot)?), *exp),
        Expr::Call { func, args, .. } => Node::Call(
            *func,
            args.iter()
                .map(|a| node(a, slot))
                .collect::<Result<_, _>>()?,
        ),
    })
}

fn eval(n: &Node, v: &[f64]) -> f64 {
    match n {
        Node::Num(x) => *x,
        Node::Slot(i) => v[*i],
        Node::Neg(a) => -eval(a, v),
        Node::Sum(t) => t.iter().fold(0.0, |acc, (add, x)| {
            let y = eval(x, v);
            if *add {
                acc + y
            } else {
                acc - y
            }
        }),
        Node::Product(f) => {
            let mut acc = eval(&f[0].1, v);
            for (mul, x) in &f[1..] {
                let y = eval(x, v);
                if *mul {
                    acc *= y
                } else {
                    acc /= y
                }
            }
            acc
        }
        Node::Pow(b, e) => eval(b, v).powi(*e as i32),
        Node::Call(f, a) => match a.as_slice() {
            [x] => f.apply(&[eval(x, v)]),
            [x, y, z] => f.apply(&[eval(x, v), eval(y, v), eval(z, v)]),
            _ => f64::NAN,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_poly::parse_expr;

    #[test]
    fn matches_the_tree_evaluator() {
        let text = "(1 - 2*eps - iota)*T + mu*u*(TH - T) / 2 + eps*(w1 + w2)^2 - sin(T) + -3";
        let e = parse_expr(text).unwrap();
        let names = ["T", "u", "w1", "w2", "eps", "iota", "mu", "TH"];
        let vals = [20.5, 0.3, 19.0, 21.0, 0.005, 0.06, 0.145, 45.0];
        let c = Compiled::new(&e, &|n| names.iter().position(|x| *x == n)).unwrap();
        let want = e
            .eval(&|n| names.iter().position(|x| *x == n).map(|i| vals[i]))
            .unwrap();
        assert!((c.eval(&vals) - want).abs() <= 1e-12 * want.abs().max(1.0));
        // The flat form with the parameters substituted per subsystem agrees too.
        let dynamic = ["T", "u", "w1", "w2"];
        let params: Vec<std::collections::BTreeMap<String, f64>> = [0.005, 0.007]
            .iter()
            .map(|eps| {
                [("eps", *eps), ("iota", 0.06), ("mu", 0.145), ("TH", 45.0)]
                    .iter()
                    .map(|(k, v)| (k.to_string(), *v))
                    .collect()
            })
            .collect();
        let poly_text = "(1 - 2*eps - iota)*T + mu*u*(TH - T) / 2 + eps*(w1 + w2)^2 - 3";
        let pe = parse_expr(poly_text).unwrap();
        let flat = FlatPoly::new(&pe, &dynamic, &params).unwrap();
        let tree = Compiled::new(&pe, &|n| names.iter().position(|x| *x == n)).unwrap();
        for (i, eps) in [0.005, 0.007].iter().enumerate() {
            let mut v = vals;
            v[4] = *eps;
            let want = tree.eval(&v);
            assert!(
                (flat.eval(i, &v[..4]) - want).abs() <= 1e-12 * want.abs(),
                "{i}"
            );
        }
        assert!(
            FlatPoly::new(&e, &dynamic, &params).is_none(),
            "sin is not polynomial"
        );
        assert_eq!(
            Compiled::new(&e, &|n| (n == "T").then_some(0)).unwrap_err(),
            UnknownSymbol("eps".into())
        );
    }
}

/// A polynomial right-hand side with per-subsystem coefficients: the parameters of each
/// subsystem are substituted once, so a step is `Σ_k coeff[i][k] · Π v[slot]^e` over a flat
/// term list shared by all subsystems (several times faster than walking the tree).
#[derive(Clone, Debug)]
pub struct FlatPoly {
    /// Per monomial: its `(slot, exponent)` factors.
    monomials: Vec<Vec<(usize, u32)>>,
    /// `coeffs[i·m + k]`: subsystem `i`'s coefficient of monomial `k`.
    coeffs: Vec<f64>,
}

impl FlatPoly {
    /// `e` with subsystem `i`'s parameters `params[i]` substituted; `names` are the slot
    /// names of the variables. `None` if `e` is not a polynomial in them.
    pub fn new(
        e: &Expr,
        names: &[&str],
        params: &[std::collections::BTreeMap<String, f64>],
    ) -> Option<FlatPoly> {
        use smallgain_poly::Var;
        use std::collections::HashMap;
        let vars: HashMap<String, Var> =
            names.iter().map(|n| (n.to_string(), Var::new(n))).collect();
        let slot_of: HashMap<u32, usize> = names
            .iter()
            .enumerate()
            .map(|(k, n)| (vars[*n].id(), k))
            .collect();
        let mut index: HashMap<Vec<(usize, u32)>, usize> = HashMap::new();
        let mut monomials: Vec<Vec<(usize, u32)>> = Vec::new();
        let mut per: Vec<Vec<(usize, f64)>> = Vec::with_capacity(params.len());
        for p in params {
            let poly = e
                .to_poly(&|n| vars.get(n).copied(), &|n| p.get(n).copied())
                .ok()?;
            let mut row = Vec::new();
            for (m, c) in poly.terms() {
                let key: Vec<(usize, u32)> = m
                    .pairs()
                    .iter()
                    .map(|(v, e)| slot_of.get(&v.id()).map(|s| (*s, *e)))
                    .collect::<Option<_>>()?;
                let k = *index.entry(key.clone()).or_insert_with(|| {
                    monomials.push(key);
                    monomials.len() - 1
                });
                row.push((k, *c));
            }
            per.push(row);
        }
        let m = monomials.len();
        let mut coeffs = vec![0.0; m * params.len()];
        for (i, row) in per.iter().enumerate() {
            for &(k, c) in row {
                coeffs[i * m + k] = c;
            }
        }
        Some(FlatPoly { monomials, coeffs })
    }

    /// Subsystem `i`'s value at `v`.
    #[inline]
    pub fn eval(&self, i: usize, v: &[f64]) -> f64 {
        let m = self.monomials.len();
        let c = &self.coeffs[i * m..(i + 1) * m];
        let mut acc = 0.0;
        for (ck, mono) in c.iter().zip(&self.monomials) {
            let mut t = *ck;
            for &(s, e) in mono {
                t *= if e == 1 { v[s] } else { v[s].powi(e as i32) };
            }
            acc += t;
        }
        acc
    }
}
