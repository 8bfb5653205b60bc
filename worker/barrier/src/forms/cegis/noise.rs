//! Additive noise for CEGIS: `x_k⁺ = g_k(x, u, w, d) + n_k(s)` with `g_k` any expression
//! (`sin`, `cos`, `exp`) and `n_k` a polynomial in the noise variables only. Then
//! `E[B(x⁺)] = Q(g)` with `Q(y) = E[B(y + n(s))]` a polynomial in `y`, computed exactly from the
//! noise moments (the paper's sos4 expectation, eq. 6.1, for non-polynomial drift).

use super::error::CegisError;
use smallgain_poly::{expectation, AddOp, Distribution, Expr, Monomial, Poly, Var};
use std::collections::{BTreeSet, HashMap};

/// Dynamics split into drift and additive noise.
#[derive(Clone, Debug)]
pub struct AdditiveDynamics {
    /// `g_k`: the noise-free part, one per state.
    pub drift: Vec<Expr>,
    /// `n_k(s)`: the noise part, one per state (a polynomial in the noise variables).
    pub noise: Vec<Poly>,
}

/// Flattens `±` chains (and unary minus) into signed terms.
fn terms(e: &Expr, negative: bool, out: &mut Vec<(bool, Expr)>) {
    match e {
        Expr::Sum { first, rest } => {
            terms(first, negative, out);
            for (op, t) in rest {
                terms(t, negative ^ (*op == AddOp::Sub), out);
            }
        }
        Expr::Neg(a) => terms(a, !negative, out),
        other => out.push((negative, other.clone())),
    }
}

/// Splits each dynamics expression (parameters already substituted) into drift and noise;
/// an error names the state whose noise does not enter additively.
pub fn split_additive(
    dynamics: &[Expr],
    states: &[Var],
    noise: &[(Var, Distribution)],
) -> Result<AdditiveDynamics, CegisError> {
    let noise_names: BTreeSet<String> = noise.iter().map(|(v, _)| v.name()).collect();
    let mut drift = Vec::new();
    let mut noise_parts = Vec::new();
    for (f, x) in dynamics.iter().zip(states) {
        let mut ts = Vec::new();
        terms(f, false, &mut ts);
        let mut g_terms: Vec<(bool, Expr)> = Vec::new();
        let mut n = Poly::zero();
        for (neg, t) in ts {
            let syms = t.symbols();
            let noisy = syms.iter().any(|s| noise_names.contains(s));
            if !noisy {
                g_terms.push((neg, t));
                continue;
            }
            if let Some(other) = syms.iter().find(|s| !noise_names.contains(*s)) {
                return Err(CegisError::MultiplicativeNoise {
                    state: x.to_string(),
                    term: t.to_string(),
                    other: other.to_string(),
                });
            }
            let tp = t
                .to_poly(
                    &|name| Some(Var::new(name)).filter(|_| noise_names.contains(name)),
                    &|_| None,
                )
                .map_err(|source| CegisError::NoiseTerm {
                    state: x.to_string(),
                    term: t.to_string(),
                    source,
                })?;
            n = if neg { &n - &tp } else { &n + &tp };
        }
        let g = match g_terms.split_first() {
            None => Expr::num(0.0),
            Some(((neg, first), rest)) => {
                let first = if *neg {
                    Expr::Neg(Box::new(first.clone()))
                } else {
                    first.clone()
                };
                Expr::Sum {
                    first: Box::new(first),
                    rest: rest
                        .iter()
                        .map(|(neg, t)| (if *neg { AddOp::Sub } else { AddOp::Add }, t.clone()))
                        .collect(),
                }
            }
        };
        drift.push(g);
        noise_parts.push(n);
    }
    Ok(AdditiveDynamics {
        drift,
        noise: noise_parts,
    })
}

/// The fresh variable standing for the drift of state `x` in [`expected_next`].
pub fn next_var(x: Var) -> Var {
    Var::new(&format!("{}__next", x.name()))
}

/// `Q(y) = E[b(y + n(s))]` over the noise, and `Q_abs`, the same with every coefficient of
/// `b` and `n` and every moment replaced by its absolute value: each coefficient of `Q` is a
/// sum of products whose absolute values add up to the coefficient of `Q_abs`, which bounds the
/// `f64` rounding error of forming `Q` (see [`ROUNDING`]).
pub fn expected_next(
    b: &Poly,
    states: &[Var],
    noise_polys: &[Poly],
    noise: &[(Var, Distribution)],
) -> Result<(Poly, Poly), CegisError> {
    let abs = |p: &Poly| {
        let mut out = Poly::zero();
        for (m, c) in p.terms() {
            out.add_term(m.clone(), &c.abs(), 1.0);
        }
        out
    };
    let subs: HashMap<Var, Poly> = states
        .iter()
        .zip(noise_polys)
        .map(|(&x, n)| (x, &Poly::var(next_var(x)) + n))
        .collect();
    let subs_abs: HashMap<Var, Poly> = states
        .iter()
        .zip(noise_polys)
        .map(|(&x, n)| (x, &Poly::var(next_var(x)) + &abs(n)))
        .collect();
    let max_order = b.degree() * noise_polys.iter().map(|n| n.degree()).max().unwrap_or(0);
    let abs_noise: Vec<(Var, Distribution)> = noise
        .iter()
        .map(|(v, d)| {
            let m: Result<Vec<f64>, _> = (1..=max_order.max(1))
                .map(|k| d.moment(k, *v).map(f64::abs))
                .collect();
            m.map(|m| (*v, Distribution::RawMoments(m)))
        })
        .collect::<Result<_, _>>()?;
    let q = expectation(&b.compose(&subs), noise)?;
    let q_abs = expectation(&abs(b).compose(&subs_abs), &abs_noise)?;
    Ok((q, q_abs))
}

/// Relative allowance for the `f64` rounding in forming `Q`: each coefficient of `Q` is
/// enclosed in `q ± ROUNDING·q_abs`. A coefficient is a sum of at most a few hundred products
/// of at most `2·deg` factors, each rounded once (relative error `≤ 2⁻⁵³` per operation), so its
/// error is below `~10⁻¹³·q_abs`; the allowance is ten times that.
pub const ROUNDING: f64 = 2e-12;

/// The interval `[q − ROUNDING·q_abs, q + ROUNDING·q_abs]` of the coefficient of `m`.
pub fn widened(q_abs: &Poly, m: &Monomial, c: f64) -> (f64, f64) {
    let e = ROUNDING * q_abs.coeff(m).abs() + f64::MIN_POSITIVE;
    (c - e, c + e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_poly::parse_expr;

    #[test]
    fn splits_kuramoto_dynamics_and_takes_the_expectation() {
        let f = parse_expr("theta + 0.001*sin(w1 - theta) - 0.1*u + 0.01*s").expect("parses");
        let (th, s) = (Var::new("theta"), Var::new("s"));
        let noise = vec![(s, Distribution::StandardNormal)];
        let d = split_additive(&[f], &[th], &noise).expect("additive");
        assert!(!d.drift[0].symbols().contains("s"));
        assert!((&d.noise[0] - &Poly::var(s).scale(0.01)).max_abs_coeff() < 1e-18);
        // E[(y + 0.01 s)²] = y² + 1e-4.
        let b = Poly::var(th).pow(2);
        let (q, q_abs) = expected_next(&b, &[th], &d.noise, &noise).expect("moments");
        let y = Poly::var(next_var(th));
        assert!((&q - &(&y.pow(2) + &Poly::constant(1e-4))).max_abs_coeff() < 1e-15);
        assert!(q_abs.coeff(&Monomial::one()) >= 1e-4);
    }

    #[test]
    fn multiplicative_noise_is_refused() {
        let f = parse_expr("x + x*s").expect("parses");
        let s = Var::new("s");
        let e = split_additive(&[f], &[Var::new("x")], &[(s, Distribution::StandardNormal)])
            .unwrap_err();
        assert!(e.to_string().contains("additive"), "{e}");
    }
}
