//! A polynomial compiled once for repeated evaluation over boxes: its terms, gradient and
//! Hessian, with variables replaced by axis indices.

use crate::arith::mul;
use crate::powers::{point, PowTable};
use crate::{BoxDomain, VerifyError};
use inari::Interval;
use smallgain_poly::{Poly, Var};

/// Largest exponent of a single variable [`CompiledPoly::new`] accepts.
pub const MAX_EXPONENT: u32 = 1024;

/// A flat list of terms `c · Π x_k^{e_k}` over axis indices.
///
/// `coeffs` are rigorous enclosures of the exact coefficients (points for the polynomial
/// itself; derivative coefficients `e · c` are products computed with outward rounding), and
/// `approx` the rounded-to-nearest floats for fast, non-rigorous point evaluation.
#[derive(Debug, Clone, Default)]
pub(crate) struct TermList {
    coeffs: Vec<Interval>,
    approx: Vec<f64>,
    /// Term `i` has factors `factors[starts[i]..starts[i + 1]]`, sorted by axis.
    starts: Vec<usize>,
    factors: Vec<(usize, u32)>,
    /// Term `i` is monomial `mono[i]` of the owning [`MonoDag`] (filled by
    /// [`MonoDag::build`]).
    mono: Vec<usize>,
}

impl TermList {
    fn push(
        &mut self,
        coeff: Interval,
        approx: f64,
        factors: impl IntoIterator<Item = (usize, u32)>,
    ) {
        if self.starts.is_empty() {
            self.starts.push(0);
        }
        self.coeffs.push(coeff);
        self.approx.push(approx);
        let start = self.factors.len();
        self.factors.extend(factors);
        self.factors[start..].sort_unstable_by_key(|f| f.0);
        self.starts.push(self.factors.len());
    }

    fn len(&self) -> usize {
        self.coeffs.len()
    }

    /// Whether the list has no terms (the zero polynomial).
    pub(crate) fn is_empty(&self) -> bool {
        self.coeffs.is_empty()
    }

    fn term_factors(&self, i: usize) -> &[(usize, u32)] {
        &self.factors[self.starts[i]..self.starts[i + 1]]
    }

    /// `∂/∂x_axis` of the list (exact: distinct monomials stay distinct, so no terms merge).
    fn derivative(&self, axis: usize) -> TermList {
        let mut out = TermList::default();
        for i in 0..self.len() {
            let fs = self.term_factors(i);
            let Some(&(_, e)) = fs.iter().find(|f| f.0 == axis) else {
                continue;
            };
            let ef = e as f64; // exact: e ≤ MAX_EXPONENT
            out.push(
                self.coeffs[i] * point(ef),
                self.approx[i] * ef,
                fs.iter().filter_map(|&(k, ek)| match (k == axis, ek) {
                    (true, 1) => None,
                    (true, _) => Some((k, ek - 1)),
                    (false, _) => Some((k, ek)),
                }),
            );
        }
        out
    }

    /// Natural interval evaluation, term by term, from the monomial enclosures `monos` of
    /// one box (see [`MonoDag::fill`]).
    pub(crate) fn eval_interval(&self, monos: &[Interval]) -> Interval {
        let mut acc = point(0.0);
        for (c, &m) in self.coeffs.iter().zip(&self.mono) {
            acc += mul(*c, monos[m]);
        }
        acc
    }

    /// Rounded-to-nearest value at `x` (not rigorous).
    pub(crate) fn eval_f64(&self, x: &[f64]) -> f64 {
        let mut acc = 0.0;
        for i in 0..self.len() {
            let mut m = self.approx[i];
            for &(k, e) in self.term_factors(i) {
                m *= x[k].powi(e as i32);
            }
            acc += m;
        }
        acc
    }
}

/// How one monomial of a [`MonoDag`] is built.
#[derive(Debug, Clone, Copy)]
enum MonoNode {
    /// The constant `1`.
    One,
    /// `x_k^e`.
    Power(usize, u32),
    /// Monomial `parent` times `x_k^e`.
    Times(usize, usize, u32),
    /// Not built (never produced; encloses as the whole line, which is sound).
    Unknown,
}

/// The distinct monomials of a polynomial, its gradient and its Hessian, each built from a
/// parent monomial times one tabulated power: `x^α = x^{α'} · x_k^{α_k}` with `k` the last axis
/// of `α`. Enclosing all of them over a box costs one interval product per monomial, shared
/// by every term list.
#[derive(Debug, Clone, Default)]
pub(crate) struct MonoDag {
    /// In an order where parents precede their children.
    nodes: Vec<MonoNode>,
    /// Monomials `0..first` are all the polynomial and its gradient need.
    first: usize,
}

impl MonoDag {
    /// Interns the monomials of all `lists` and their ancestors, and points every term at
    /// its monomial; those of `lists[..first]` (and their ancestors) come first.
    fn build(lists: &mut [TermList], first: usize) -> MonoDag {
        use std::collections::HashMap;
        let mut index: HashMap<Vec<(usize, u32)>, usize> = HashMap::new();
        let mut keys: Vec<Vec<(usize, u32)>> = Vec::new();
        let mut tier_end = 0;
        for (l, list) in lists.iter_mut().enumerate() {
            if l == first {
                tier_end = keys.len();
            }
            list.mono.clear();
            for i in 0..list.len() {
                let key = list.term_factors(i).to_vec();
                // Intern all prefixes of the monomial: its ancestors, then itself.
                for len in 1..=key.len() {
                    if !index.contains_key(&key[..len]) {
                        index.insert(key[..len].to_vec(), keys.len());
                        keys.push(key[..len].to_vec());
                    }
                }
                let id = match index.get(&key) {
                    Some(&id) => id,
                    None => {
                        index.insert(key.clone(), keys.len());
                        keys.push(key);
                        keys.len() - 1
                    }
                };
                list.mono.push(id);
            }
        }
        if first >= lists.len() {
            tier_end = keys.len();
        }
        // Renumber: by tier, then by number of factors (a parent has one factor fewer).
        let mut order: Vec<usize> = (0..keys.len()).collect();
        order.sort_by_key(|&i| (i >= tier_end, keys[i].len()));
        let mut new_id = vec![0usize; keys.len()];
        for (new, &old) in order.iter().enumerate() {
            new_id[old] = new;
        }
        let nodes = order
            .iter()
            .map(|&old| match keys[old].split_last() {
                None => MonoNode::One,
                Some((&(k, e), [])) => MonoNode::Power(k, e),
                Some((&(k, e), prefix)) => match index.get(prefix) {
                    Some(&p) => MonoNode::Times(new_id[p], k, e),
                    None => MonoNode::Unknown, // unreachable: every prefix is interned
                },
            })
            .collect();
        for list in lists.iter_mut() {
            for m in list.mono.iter_mut() {
                *m = new_id[*m];
            }
        }
        MonoDag {
            nodes,
            first: tier_end,
        }
    }

    /// Number of monomials.
    pub(crate) fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Encloses monomials `from..to` over the box tabulated in `t`, into `out` (length
    /// [`MonoDag::len`]); their parents must be filled already.
    pub(crate) fn fill(&self, t: &PowTable, out: &mut [Interval], from: usize, to: usize) {
        for i in from..to.min(self.nodes.len()) {
            out[i] = match self.nodes[i] {
                MonoNode::One => point(1.0),
                MonoNode::Power(k, e) => t.get(k, e),
                MonoNode::Times(p, k, e) => mul(out[p], t.get(k, e)),
                MonoNode::Unknown => Interval::ENTIRE,
            };
        }
    }

    /// End of the monomials the polynomial and its gradient need.
    pub(crate) fn first_tier(&self) -> usize {
        self.first
    }
}

/// A [`Poly`] compiled against a fixed axis order, for fast rigorous evaluation over many
/// boxes: the term list, the `n` gradient components and the `n(n+1)/2` distinct Hessian
/// entries are all precomputed, so evaluating over a box allocates nothing polynomial-shaped.
#[derive(Debug, Clone)]
pub struct CompiledPoly {
    axes: Vec<Var>,
    max_exp: Vec<u32>,
    degree: u32,
    poly: TermList,
    grad: Vec<TermList>,
    /// Upper triangle, row-major: entry `(j, k)` with `j ≤ k` at [`tri_index`].
    hess: Vec<TermList>,
    dag: MonoDag,
}

/// Index of Hessian entry `(j, k)`, `j ≤ k < n`, in a row-major upper triangle.
pub(crate) fn tri_index(n: usize, j: usize, k: usize) -> usize {
    j * n - j * (j + 1) / 2 + k
}

impl CompiledPoly {
    /// Compiles `p` with axis `k` standing for `axes[k]`. Variables of `axes` that `p` does
    /// not use are fine; a variable of `p` missing from `axes`, a repeated axis, a non-finite
    /// coefficient or an exponent above [`MAX_EXPONENT`] is an error.
    pub fn new(p: &Poly, axes: &[Var]) -> Result<CompiledPoly, VerifyError> {
        for (i, v) in axes.iter().enumerate() {
            if axes[..i].contains(v) {
                return Err(VerifyError::DuplicateVar(v.name()));
            }
        }
        let n = axes.len();
        let mut max_exp = vec![0u32; n];
        let mut poly = TermList::default();
        for (m, &c) in p.terms() {
            if !c.is_finite() {
                return Err(VerifyError::NonFiniteCoefficient {
                    monomial: m.to_string(),
                    coeff: c,
                });
            }
            let mut fs = Vec::with_capacity(m.pairs().len());
            for &(v, e) in m.pairs() {
                let k = axes
                    .iter()
                    .position(|a| *a == v)
                    .ok_or_else(|| VerifyError::UnknownVar(v.name()))?;
                if e > MAX_EXPONENT {
                    return Err(VerifyError::ExponentTooLarge {
                        var: v.name(),
                        exponent: e,
                        max: MAX_EXPONENT,
                    });
                }
                max_exp[k] = max_exp[k].max(e);
                fs.push((k, e));
            }
            poly.push(point(c), c, fs);
        }
        let grad: Vec<TermList> = (0..n).map(|k| poly.derivative(k)).collect();
        let mut hess = Vec::with_capacity(n * (n + 1) / 2);
        for (j, gj) in grad.iter().enumerate() {
            for k in j..n {
                hess.push(gj.derivative(k));
            }
        }
        // One flat list for interning: the polynomial, its gradient, then its Hessian.
        let mut all: Vec<TermList> = std::iter::once(poly).chain(grad).chain(hess).collect();
        let dag = MonoDag::build(&mut all, n + 1);
        let hess = all.split_off(n + 1);
        let grad = all.split_off(1);
        let poly = all.pop().unwrap_or_default();
        Ok(CompiledPoly {
            axes: axes.to_vec(),
            max_exp,
            degree: p.degree(),
            poly,
            grad,
            hess,
            dag,
        })
    }

    /// Compiles `p` against the axes of `domain` (see [`CompiledPoly::new`]).
    pub fn for_domain(p: &Poly, domain: &BoxDomain) -> Result<CompiledPoly, VerifyError> {
        CompiledPoly::new(p, &domain.vars())
    }

    /// The axes, in order.
    pub fn axes(&self) -> &[Var] {
        &self.axes
    }

    /// Number of axes.
    pub fn dim(&self) -> usize {
        self.axes.len()
    }

    /// Total degree of the polynomial.
    pub fn degree(&self) -> u32 {
        self.degree
    }

    /// Number of terms.
    pub fn num_terms(&self) -> usize {
        self.poly.len()
    }

    /// Whether the polynomial depends on axis `k`.
    pub fn uses_axis(&self, k: usize) -> bool {
        self.max_exp.get(k).is_some_and(|&e| e > 0)
    }

    /// Rounded-to-nearest value at `x` (one coordinate per axis; missing coordinates count
    /// as NaN). Fast, not rigorous: see [`CompiledPoly::eval_rigorous`].
    pub fn eval(&self, x: &[f64]) -> f64 {
        if x.len() < self.dim() {
            return f64::NAN;
        }
        self.poly.eval_f64(x)
    }

    /// Rigorous enclosure of the exact value at `x` (evaluation over the point box); the whole
    /// line when `x` has too few or non-finite coordinates.
    pub fn eval_rigorous(&self, x: &[f64]) -> Interval {
        if x.len() < self.dim() || x.iter().any(|v| !v.is_finite()) {
            return Interval::ENTIRE;
        }
        let mut t = self.pow_table();
        let pts: Vec<Interval> = x[..self.dim()].iter().map(|&v| point(v)).collect();
        t.fill(&pts);
        let mut monos = vec![point(0.0); self.dag.len()];
        self.dag.fill(&t, &mut monos, 0, self.dag.first_tier());
        self.poly.eval_interval(&monos)
    }

    /// Rounded-to-nearest gradient at `x`, written to `out` (resized to the number of axes).
    pub fn gradient(&self, x: &[f64], out: &mut Vec<f64>) {
        out.clear();
        if x.len() < self.dim() {
            out.resize(self.dim(), f64::NAN);
            return;
        }
        out.extend(self.grad.iter().map(|g| g.eval_f64(x)));
    }

    /// A power table laid out for this polynomial's exponents.
    pub(crate) fn pow_table(&self) -> PowTable {
        PowTable::new(&self.max_exp)
    }

    /// The shared monomials of the polynomial, gradient and Hessian.
    pub(crate) fn dag(&self) -> &MonoDag {
        &self.dag
    }

    /// The polynomial's terms.
    pub(crate) fn terms(&self) -> &TermList {
        &self.poly
    }

    /// Gradient component `k`.
    pub(crate) fn grad(&self, k: usize) -> &TermList {
        &self.grad[k]
    }

    /// Hessian entry `(j, k)`, `j ≤ k`.
    pub(crate) fn hess(&self, j: usize, k: usize) -> &TermList {
        &self.hess[tri_index(self.dim(), j, k)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_poly::Monomial;
    use std::collections::HashMap;

    #[test]
    fn compiled_matches_poly() {
        let (x, y) = (Var::new("cx"), Var::new("cy"));
        let p = Poly::term(Monomial::from_pairs([(x, 3), (y, 1)]), 0.1)
            + Poly::term(Monomial::from_pairs([(y, 2)]), -2.5)
            + Poly::constant(0.3);
        let c = CompiledPoly::new(&p, &[y, x, Var::new("cunused")]).unwrap();
        let pt = [0.7, -1.3, 5.0];
        let map = HashMap::from([(x, -1.3), (y, 0.7)]);
        let v = p.eval(&map).unwrap();
        assert!((c.eval(&pt) - v).abs() < 1e-12);
        assert!(c.eval_rigorous(&pt).contains(c.eval(&pt)));
        let mut g = Vec::new();
        c.gradient(&pt, &mut g);
        assert!((g[0] - p.derivative(y).eval(&map).unwrap()).abs() < 1e-12);
        assert!((g[1] - p.derivative(x).eval(&map).unwrap()).abs() < 1e-12);
        assert_eq!(g[2], 0.0);
        // d²/dx² of 0.1 x³ y = 0.6 x y.
        let mut t = c.pow_table();
        t.fill(&pt.map(point));
        let mut m = vec![point(0.0); c.dag().len()];
        c.dag().fill(&t, &mut m, 0, c.dag().len());
        assert!(c.hess(1, 1).eval_interval(&m).contains(0.6 * -1.3 * 0.7));
        assert!(c.hess(0, 1).eval_interval(&m).contains(0.3 * 1.3 * 1.3));
        assert_eq!(c.hess(2, 2).eval_interval(&m), point(0.0));
        // The constant, x³y, y², and the derivatives' x²y, x³, y, xy, x², x (as prefixes or
        // terms): shared, with the polynomial's and gradient's first.
        assert!(c.dag().first_tier() <= c.dag().len());
        assert_eq!(c.degree(), 4);
        assert!(c.uses_axis(0) && c.uses_axis(1) && !c.uses_axis(2) && !c.uses_axis(3));
        assert_eq!(c.num_terms(), 3);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let x = Var::new("cx");
        let p = Poly::var(x);
        assert_eq!(
            CompiledPoly::new(&p, &[Var::new("cy")]).err(),
            Some(VerifyError::UnknownVar("cx".into()))
        );
        assert!(matches!(
            CompiledPoly::new(&p, &[x, x]),
            Err(VerifyError::DuplicateVar(_))
        ));
        assert!(matches!(
            CompiledPoly::new(&Poly::constant(f64::NAN), &[]),
            Err(VerifyError::NonFiniteCoefficient { .. })
        ));
        assert!(matches!(
            CompiledPoly::new(&p.pow(2000), &[x]),
            Err(VerifyError::ExponentTooLarge { .. })
        ));
        let c = CompiledPoly::new(&p, &[x]).unwrap();
        assert!(c.eval(&[]).is_nan());
        assert_eq!(c.eval_rigorous(&[f64::INFINITY]), Interval::ENTIRE);
    }

    #[test]
    fn tri_indices_are_dense() {
        let n = 4;
        let mut seen = Vec::new();
        for j in 0..n {
            for k in j..n {
                seen.push(tri_index(n, j, k));
            }
        }
        assert_eq!(seen, (0..n * (n + 1) / 2).collect::<Vec<_>>());
    }
}
