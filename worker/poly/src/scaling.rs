//! Affine rescaling of indeterminates from a box to `[-1, 1]` and back.
//!
//! Interior-point solvers fail on raw units (e.g. temperatures in `[1, 50]`, see the project
//! notes); every SOS program is built in unit coordinates `t = (x − c)/h` and results are mapped
//! back to user units.

use crate::{Coefficient, Poly, Polynomial, Var};
use std::collections::HashMap;

/// For each variable, its box `[lo, hi]`; `x = c + h·t` with `c` the centre, `h` the half-width.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoxScaling {
    map: Vec<(Var, f64, f64)>, // (var, centre, half-width)
}

impl BoxScaling {
    /// No scaling.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `var ∈ [lo, hi]` (requires `lo < hi`, both finite; otherwise `None`).
    pub fn with(mut self, var: Var, lo: f64, hi: f64) -> Option<Self> {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return None;
        }
        self.map.retain(|e| e.0 != var);
        self.map.push((var, 0.5 * (lo + hi), 0.5 * (hi - lo)));
        Some(self)
    }

    /// Adds `var = centre + half_width·t` (requires both finite, `half_width > 0`; otherwise
    /// `None`): the same map as [`BoxScaling::with`] without rounding `lo` and `hi`.
    pub fn with_centre(mut self, var: Var, centre: f64, half_width: f64) -> Option<Self> {
        if !(centre.is_finite() && half_width.is_finite() && half_width > 0.0) {
            return None;
        }
        self.map.retain(|e| e.0 != var);
        self.map.push((var, centre, half_width));
        Some(self)
    }

    /// `(centre, half-width)` of `var`, when scaled.
    pub fn get(&self, var: Var) -> Option<(f64, f64)> {
        self.map.iter().find(|e| e.0 == var).map(|e| (e.1, e.2))
    }

    /// The user value of `var` at unit coordinate `t`.
    pub fn to_user_value(&self, var: Var, t: f64) -> f64 {
        self.get(var).map(|(c, h)| c + h * t).unwrap_or(t)
    }

    /// The unit coordinate of `var` at user value `x`.
    pub fn to_unit_value(&self, var: Var, x: f64) -> f64 {
        self.get(var).map(|(c, h)| (x - c) / h).unwrap_or(x)
    }

    /// `p` expressed in unit coordinates: substitutes `x ↦ c + h·x` for every scaled variable
    /// (the same [`Var`] now stands for the unit coordinate).
    pub fn to_unit<C: Coefficient>(&self, p: &Polynomial<C>) -> Polynomial<C> {
        let subs: HashMap<Var, Poly> = self
            .map
            .iter()
            .map(|&(v, c, h)| (v, &Poly::constant(c) + &Poly::var(v).scale(h)))
            .collect();
        p.compose(&subs)
    }

    /// `p` given in unit coordinates, expressed in user units: `t ↦ (x − c)/h`.
    pub fn to_user<C: Coefficient>(&self, p: &Polynomial<C>) -> Polynomial<C> {
        let subs: HashMap<Var, Poly> = self
            .map
            .iter()
            .map(|&(v, c, h)| (v, &Poly::var(v).scale(1.0 / h) - &Poly::constant(c / h)))
            .collect();
        p.compose(&subs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[test]
    fn round_trip() {
        let t = Var::new("sc_T");
        let s = BoxScaling::new().with(t, 1.0, 50.0).unwrap();
        let p = &(&Poly::var(t).pow(2).scale(0.7659) - &Poly::var(t).scale(30.24))
            + &Poly::constant(298.5);
        let u = s.to_unit(&p);
        // p(x) == u((x-c)/h)
        for x in [1.0, 17.0, 23.0, 50.0] {
            let pv = p.eval(&HashMap::from([(t, x)])).unwrap();
            let uv = u
                .eval(&HashMap::from([(t, s.to_unit_value(t, x))]))
                .unwrap();
            assert!((pv - uv).abs() < 1e-9 * pv.abs().max(1.0));
        }
        let back = s.to_user(&u);
        assert!((&back - &p).max_abs_coeff() < 1e-9);
        assert!(BoxScaling::new().with(t, 2.0, 1.0).is_none());
    }
}
