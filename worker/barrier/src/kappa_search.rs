//! The search for `κ̄` of the additive decrease condition (Lemma 6.1's sos4, `κ̄` fixed in each
//! program because `κ̄·B` would be bilinear): golden section on `l = −ln(1 − κ̄)` over
//! `κ̄ ∈ [0.5, 0.9999]`, scored by Theorem 3.3. Larger κ̄ loosens sos4 (smaller η, c̄) but
//! weakens the bound; near 1 the bound tends to `η + c·T_d`. Both the SOS synthesis and the
//! CEGIS learner use it.

/// One evaluated point of the search.
pub struct Evaluated<T> {
    /// `κ̄` at which `value` was computed.
    pub kappa_bar: f64,
    /// Its score (smaller is better; `+∞` for a failed evaluation).
    pub score: f64,
    /// What the evaluation produced.
    pub value: T,
}

/// Golden section on `−ln(1 − κ̄) ∈ [−ln 0.5, −ln 10⁻⁴]` with `evals` evaluations (at least
/// two: the first two interior points, then one per step), shrinking towards the smaller score
/// (ties shrink the upper end). Returns every evaluation in the order it was made; an error of
/// `eval` stops the search.
pub fn golden_section<T, E>(
    evals: usize,
    mut eval: impl FnMut(f64) -> Result<T, E>,
    score: impl Fn(&T) -> f64,
) -> Result<Vec<Evaluated<T>>, E> {
    let to_k = |l: f64| 1.0 - (-l).exp();
    let mut out = Vec::new();
    let mut point = |x: f64, out: &mut Vec<Evaluated<T>>| -> Result<f64, E> {
        let kappa_bar = to_k(x);
        let value = eval(kappa_bar)?;
        let s = score(&value);
        out.push(Evaluated {
            kappa_bar,
            score: s,
            value,
        });
        Ok(s)
    };
    let (mut a, mut b) = (-(0.5f64.ln()), -(1e-4f64.ln()));
    let g = 0.618_033_988_749_895;
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let mut f1 = point(x1, &mut out)?;
    let mut f2 = point(x2, &mut out)?;
    for _ in 2..evals {
        if f1 <= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = point(x1, &mut out)?;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = point(x2, &mut out)?;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    #[test]
    fn finds_the_minimum_of_a_unimodal_score() {
        let target: f64 = 0.99;
        let pts = golden_section::<_, Infallible>(20, Ok, |k| {
            ((1.0 - k).ln() - (1.0 - target).ln()).abs()
        })
        .expect("no errors");
        assert_eq!(pts.len(), 20);
        let best = pts
            .iter()
            .min_by(|a, b| a.score.total_cmp(&b.score))
            .expect("points");
        assert!((best.kappa_bar - target).abs() < 1e-3, "{}", best.kappa_bar);
    }
}
