//! Proving an inequality for **every** polynomial in a coefficient box: the condition
//! polynomials of a certificate are formed in interval arithmetic
//! ([`smallgain_poly::IntervalPoly`]), so the exact polynomial is only known to lie in such a
//! box. With `mid` the midpoint polynomial and `rad_m` the radius of monomial `m`'s coefficient,
//! every `p` in the box satisfies, for `x` in the domain,
//!
//! `p(x) ≥ mid(x) − Σ_m rad_m · max_{x ∈ box} |m(x)| = mid(x) − slack`,
//!
//! so `mid ≥ margin + slack` (proved by any back-end: exact univariate, Bernstein, interval
//! branch and bound — each for `mid`'s `f64` coefficients exactly) proves `p ≥ margin` for all
//! of them. `max |m|` on a box is `Π_v max(|lo_v|, |hi_v|)^e_v`, and the slack is summed with
//! upward rounding. For centred coordinates (`|z| ≤ 1`) and coefficients formed from `f64`
//! data, the slack is of the order of `10⁻¹⁵` times the coefficients' sizes.

use crate::bnb::{prove_at_least, BnbOptions, Verdict};
use crate::{BoxDomain, VerifyError};
use inari::Interval;
use smallgain_poly::{ipow, point, IntervalPoly, Monomial};

/// `Σ_m rad_m · max_{x ∈ domain} |m(x)|`, rounded up (infinite when a monomial uses a variable
/// the domain does not bound, or a radius is infinite).
pub fn coefficient_slack(rad: &[(Monomial, f64)], domain: &BoxDomain) -> f64 {
    let mut total = point(0.0);
    for (m, r) in rad {
        let mut term = point(*r);
        for &(v, e) in m.pairs() {
            let Some(k) = domain.index_of(v) else {
                return f64::INFINITY;
            };
            let (lo, hi) = domain
                .bounds(k)
                .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
            let mag = lo.abs().max(hi.abs());
            term *= ipow(point(mag), e);
        }
        total += term;
    }
    let s = total.sup();
    if s.is_nan() {
        f64::INFINITY
    } else {
        s.max(0.0)
    }
}

fn down(a: f64, b: f64) -> f64 {
    (Interval::try_from((a, a)).unwrap_or(Interval::ENTIRE) - point(b)).inf()
}

/// Proves `p(x) ≥ margin` for every `x` in `domain` **and every polynomial `p` in the
/// coefficient box** of `ip`, by proving its midpoint `≥ margin + slack`
/// ([`coefficient_slack`]). The verdict's bounds are for the whole box: a proved lower bound
/// has the slack subtracted (rounded down); a point is a refutation only where even the
/// largest polynomial of the box is below the margin there (else the answer is undecided).
pub fn prove_enclosed_at_least(
    ip: &IntervalPoly,
    domain: &BoxDomain,
    margin: f64,
    opts: &BnbOptions,
) -> Result<Verdict, VerifyError> {
    let (mid, rad) = ip.split();
    let slack = coefficient_slack(&rad, domain);
    if !slack.is_finite() {
        return Ok(Verdict::Undecided {
            boxes: 0,
            worst_lower_bound: f64::NEG_INFINITY,
            worst_box: domain.named_bounds(),
        });
    }
    let target = (point(margin) + point(slack)).sup();
    let v = prove_at_least(&mid, domain, target, opts)?;
    Ok(match v {
        Verdict::Proved {
            boxes,
            min_lower_bound,
        } => Verdict::Proved {
            boxes,
            min_lower_bound: down(min_lower_bound, slack).max(margin),
        },
        Verdict::Refuted { point: at, value } => {
            let high = (point(value) + point(slack)).sup();
            if high < margin {
                Verdict::Refuted {
                    point: at,
                    value: high,
                }
            } else {
                Verdict::Undecided {
                    boxes: 0,
                    worst_lower_bound: down(value, slack),
                    worst_box: at.into_iter().map(|(n, x)| (n, x, x)).collect(),
                }
            }
        }
        Verdict::Undecided {
            boxes,
            worst_lower_bound,
            worst_box,
        } => Verdict::Undecided {
            boxes,
            worst_lower_bound: down(worst_lower_bound, slack),
            worst_box,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_poly::{Poly, Var};

    #[test]
    fn the_slack_is_the_radius_times_the_largest_monomial() {
        let x = Var::new("enc_x");
        let y = Var::new("enc_y");
        let d = BoxDomain::new(vec![(x, -2.0, 1.0), (y, 0.5, 3.0)]).unwrap();
        let rad = vec![
            (Monomial::from_pairs([(x, 2)]), 1e-3),
            (Monomial::from_pairs([(x, 1), (y, 1)]), 1e-4),
        ];
        let s = coefficient_slack(&rad, &d);
        assert!((4e-3 + 6e-4..=(4e-3 + 6e-4) * (1.0 + 1e-12)).contains(&s));
    }

    #[test]
    fn a_wide_coefficient_box_is_not_proved_where_some_member_fails() {
        let x = Var::new("enc_x2");
        let d = BoxDomain::new(vec![(x, -1.0, 1.0)]).unwrap();
        // x² + [−0.1, 0.2] ≥ 0 fails for the member x² − 0.1 at x = 0.
        let mut ip = IntervalPoly::from_poly(&Poly::var(x).pow(2));
        ip.add_term(Monomial::one(), Interval::try_from((-0.1, 0.2)).unwrap());
        let v = prove_enclosed_at_least(&ip, &d, 0.0, &BnbOptions::default()).unwrap();
        assert!(!v.is_proved(), "{v:?}");
        // x² + [0.1, 0.2] ≥ 0.05 holds for every member, with lower bound ≥ 0.1 − ε.
        let mut ok = IntervalPoly::from_poly(&Poly::var(x).pow(2));
        ok.add_term(Monomial::one(), Interval::try_from((0.1, 0.2)).unwrap());
        match prove_enclosed_at_least(&ok, &d, 0.05, &BnbOptions::default()).unwrap() {
            Verdict::Proved {
                min_lower_bound, ..
            } => assert!((0.05..=0.1).contains(&min_lower_bound)),
            v => panic!("{v:?}"),
        }
        // x² − [0.5, 0.6] < 0 at x = 0 for every member: refuted.
        let mut bad = IntervalPoly::from_poly(&Poly::var(x).pow(2));
        bad.add_term(Monomial::one(), Interval::try_from((-0.6, -0.5)).unwrap());
        let v = prove_enclosed_at_least(&bad, &d, 0.0, &BnbOptions::default()).unwrap();
        assert!(v.is_refuted(), "{v:?}");
    }
}
