//! One subsystem's concrete CSBC problem (Definition 3.2 for one `(X0, Xu)` pair): polynomial
//! dynamics with the parameters of subsystem `i` substituted, and the sets the conditions are
//! imposed on — all in user units.

use serde::{Deserialize, Serialize};
use smallgain_model::{BoxSet, Case, Quantifier, SetSpec};
use smallgain_poly::{Distribution, Expr, Poly, Var};
use std::collections::BTreeMap;

/// An axis-aligned box over some variables; a side may be unbounded (`±∞`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Piece {
    /// `(variable name, lo, hi)`.
    pub bounds: Vec<(String, f64, f64)>,
}

impl Piece {
    /// The bounds with interned variables.
    pub fn vars(&self) -> Vec<(Var, f64, f64)> {
        self.bounds
            .iter()
            .map(|(n, lo, hi)| (Var::new(n), *lo, *hi))
            .collect()
    }

    /// Whether every side is finite.
    pub fn is_bounded(&self) -> bool {
        self.bounds
            .iter()
            .all(|b| b.1.is_finite() && b.2.is_finite())
    }

    fn from_box(b: &BoxSet) -> Piece {
        Piece {
            bounds: b
                .bounds
                .iter()
                .map(|(n, i)| (n.clone(), i.lo, i.hi))
                .collect(),
        }
    }

    /// The bounds in the order of `names` (one per name): code zips boxes with variable lists.
    fn ordered_by(&self, names: &[String]) -> Result<Piece, ProblemError> {
        let bounds = names
            .iter()
            .map(|n| {
                self.bounds
                    .iter()
                    .find(|b| &b.0 == n)
                    .cloned()
                    .ok_or_else(|| ProblemError::Sets(format!("the set of `{n}` is not given")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Piece { bounds })
    }

    /// Intersection with another piece over the same variables (`None` if empty).
    fn intersect(&self, other: &Piece) -> Option<Piece> {
        let mut out = self.clone();
        for b in out.bounds.iter_mut() {
            if let Some(o) = other.bounds.iter().find(|o| o.0 == b.0) {
                b.1 = b.1.max(o.1);
                b.2 = b.2.min(o.2);
                if b.1 > b.2 {
                    return None;
                }
            }
        }
        Some(out)
    }
}

/// Errors turning a case into a problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    /// A dynamics or output expression is not a polynomial.
    #[error("{what} is not polynomial ({reason}); use an uncertain parameter to bound it, or method = \"cegis\"")]
    NotPolynomial {
        /// Which expression.
        what: String,
        /// Why.
        reason: String,
    },
    /// A region named by the safety task does not exist.
    #[error("region `{0}` is not defined")]
    UnknownRegion(String),
    /// Something about the sets makes the problem ill-posed.
    #[error("{0}")]
    Sets(String),
    /// No certificate can exist (an answer, not an input error: the bound is 1).
    #[error("{0}")]
    Infeasible(String),
}

/// The concrete problem for subsystem `index`.
#[derive(Clone, Debug)]
pub struct CsbcProblem {
    /// Subsystem index in the network.
    pub index: usize,
    /// States `x`.
    pub states: Vec<Var>,
    /// External inputs `u`.
    pub inputs: Vec<Var>,
    /// Internal inputs `w`.
    pub internal: Vec<Var>,
    /// Uncertain parameters `d`.
    pub uncertain: Vec<Var>,
    /// Noise variables and distributions.
    pub noise: Vec<(Var, Distribution)>,
    /// `x_k⁺ = f_k(x, u, w, d, noise)`, user units. Empty when the dynamics are not
    /// polynomial (a problem built by [`CsbcProblem::from_case_expr`]; only CEGIS uses those).
    pub dynamics: Vec<Poly>,
    /// The same dynamics as expression trees with the parameters substituted (`sin`, `cos`,
    /// `exp` allowed): what CEGIS learns and verifies against.
    pub dynamics_expr: Vec<Expr>,
    /// `h(x)`.
    pub outputs: Vec<Poly>,
    /// Bounding box of `X` (scaling box of the states).
    pub x_box: Piece,
    /// `U`.
    pub u_box: Piece,
    /// `W` (given, or derived from `h` over the decrease domain).
    pub w_box: Piece,
    /// Ranges of the uncertain parameters.
    pub d_box: Piece,
    /// Extra inequalities of `X` (`g(x) ≥ 0`).
    pub state_ineqs: Vec<Poly>,
    /// `X0` pieces (∩ X).
    pub initial: Vec<Piece>,
    /// Pieces where `B ≥ β` is required.
    pub unsafe_pieces: Vec<Piece>,
    /// Pieces where sos1 and sos4 are required (`X`, or the safe set `X \ Xu` for `any`).
    pub decrease_domain: Vec<Piece>,
    /// Quantifier of the unsafe region.
    pub unsafe_quantifier: Quantifier,
    /// Horizon `T_d`.
    pub horizon: u32,
    /// Parameter values used.
    pub parameters: BTreeMap<String, f64>,
}

fn to_poly(e: &Expr, what: &str, params: &BTreeMap<String, f64>) -> Result<Poly, ProblemError> {
    e.to_poly(
        &|n| Some(Var::new(n)).filter(|_| !params.contains_key(n)),
        &|n| params.get(n).copied(),
    )
    .map_err(|err| ProblemError::NotPolynomial {
        what: what.to_string(),
        reason: err.to_string(),
    })
}

fn set_pieces(s: &SetSpec) -> Vec<Piece> {
    s.boxes.iter().map(Piece::from_box).collect()
}

/// `a \ b` for boxes over the same variables: at most `2n` boxes (closed; shared faces kept).
fn subtract(a: &Piece, b: &Piece) -> Vec<Piece> {
    let Some(inter) = a.intersect(b) else {
        return vec![a.clone()];
    };
    let mut out = Vec::new();
    let mut rest = a.clone();
    for k in 0..a.bounds.len() {
        let (lo, hi) = (rest.bounds[k].1, rest.bounds[k].2);
        let (ilo, ihi) = (inter.bounds[k].1, inter.bounds[k].2);
        if ilo > lo {
            let mut p = rest.clone();
            p.bounds[k].2 = ilo;
            out.push(p);
        }
        if ihi < hi {
            let mut p = rest.clone();
            p.bounds[k].1 = ihi;
            out.push(p);
        }
        rest.bounds[k].1 = ilo;
        rest.bounds[k].2 = ihi;
    }
    out
}

/// The unsafe pieces (`Xu ∩ X`) and their quantifier (`any` if one region says so); an error
/// where an unsafe region meets the initial set (no barrier can separate them there).
fn unsafe_pieces(
    case: &Case,
    initial_name: &str,
    initial: &[Piece],
    x_pieces: &[Piece],
) -> Result<(Vec<Piece>, Quantifier), ProblemError> {
    let mut unsafe_pieces = Vec::new();
    let mut quantifier = Quantifier::All;
    for name in &case.safety.unsafe_regions {
        let r = case
            .regions
            .iter()
            .find(|r| &r.name == name)
            .ok_or_else(|| ProblemError::UnknownRegion(name.to_string()))?;
        // B ≤ η < β on X0 and B ≥ β on Xu cannot both hold where they meet.
        for a in initial {
            for b in set_pieces(&r.set) {
                if let Some(common) = a.intersect(&b) {
                    let at: Vec<String> = common
                        .bounds
                        .iter()
                        .map(|(n, lo, hi)| format!("{n} ∈ [{lo}, {hi}]"))
                        .collect();
                    return Err(ProblemError::Infeasible(format!(
                        "the initial region `{}` and the unsafe region `{}` overlap at {}: no barrier can be ≤ η < β and ≥ β there",
                        initial_name,
                        r.name,
                        at.join(", ")
                    )));
                }
            }
        }
        if r.quantifier == Quantifier::Any {
            quantifier = Quantifier::Any;
        }
        for p in set_pieces(&r.set) {
            for x in x_pieces {
                if let Some(q) = p.intersect(x) {
                    unsafe_pieces.push(q);
                }
            }
        }
    }
    Ok((unsafe_pieces, quantifier))
}

impl CsbcProblem {
    /// How many variables the decrease condition's proof runs over: states, internal inputs
    /// and uncertain parameters (the size the cost policy judges, [`crate::synthesis::Effort`]).
    pub fn verification_variables(&self) -> usize {
        self.states.len() + self.internal.len() + self.uncertain.len()
    }

    /// Builds the problem of subsystem `index` for the case's safety task (polynomial
    /// dynamics required).
    pub fn from_case(case: &Case, index: usize) -> Result<CsbcProblem, ProblemError> {
        Self::build(case, index, true)
    }

    /// Like [`CsbcProblem::from_case`], but dynamics that are not polynomial are accepted:
    /// [`CsbcProblem::dynamics`] is then empty and only [`CsbcProblem::dynamics_expr`] is set.
    /// Outputs and state inequalities must still be polynomial.
    pub fn from_case_expr(case: &Case, index: usize) -> Result<CsbcProblem, ProblemError> {
        Self::build(case, index, false)
    }

    /// Whether the polynomial dynamics are available.
    pub fn is_polynomial(&self) -> bool {
        self.dynamics.len() == self.states.len()
    }

    fn build(case: &Case, index: usize, polynomial: bool) -> Result<CsbcProblem, ProblemError> {
        let t = &case.subsystem;
        let params = case.parameters_for(index);
        let dynamics_expr: Vec<Expr> = t
            .dynamics
            .iter()
            .map(|e| e.substitute_params(&|n| params.get(n).copied()))
            .collect();
        let dynamics = t
            .dynamics
            .iter()
            .zip(&t.states)
            .map(|(e, s)| to_poly(e, &format!("dynamics of `{s}`"), &params))
            .collect::<Result<Vec<_>, _>>();
        let dynamics = match dynamics {
            Ok(d) => d,
            Err(ProblemError::NotPolynomial { .. }) if !polynomial => Vec::new(),
            Err(e) => return Err(e),
        };
        let outputs = t
            .outputs
            .iter()
            .enumerate()
            .map(|(k, e)| to_poly(e, &format!("output {k}"), &params))
            .collect::<Result<Vec<_>, _>>()?;
        let state_ineqs = t
            .state_set
            .ineqs
            .iter()
            .map(|e| to_poly(e, "state inequality", &params))
            .collect::<Result<Vec<_>, _>>()?;
        let region = |name: &str| {
            case.regions
                .iter()
                .find(|r| r.name == name)
                .ok_or_else(|| ProblemError::UnknownRegion(name.to_string()))
        };
        let x_pieces = set_pieces(&t.state_set);
        let x_box = bounding_box(&x_pieces, &t.states)
            .ok_or_else(|| ProblemError::Sets("the state set is empty".into()))?;
        let init_region = region(&case.safety.initial)?;
        let initial: Vec<Piece> = set_pieces(&init_region.set)
            .iter()
            .flat_map(|p| x_pieces.iter().filter_map(move |x| p.intersect(x)))
            .collect();
        if initial.is_empty() {
            return Err(ProblemError::Sets(format!(
                "initial region `{}` does not meet the state set",
                init_region.name
            )));
        }
        let (unsafe_pieces, quantifier) =
            unsafe_pieces(case, &init_region.name, &initial, &x_pieces)?;
        // With an `any` unsafe region the network is stopped as soon as one subsystem is
        // unsafe, so sos1/sos4 are needed only on the safe set X \ Xu (and neighbours'
        // outputs range over h of it). With `all` (product) sets they are needed on all of X.
        let decrease_domain = match quantifier {
            Quantifier::All => x_pieces.clone(),
            Quantifier::Any => {
                let mut safe = x_pieces.clone();
                for u in &unsafe_pieces {
                    safe = safe.iter().flat_map(|s| subtract(s, u)).collect();
                }
                safe.retain(|p| p.bounds.iter().all(|b| b.1 <= b.2));
                if safe.is_empty() {
                    return Err(ProblemError::Sets(
                        "the unsafe regions cover the whole state set".into(),
                    ));
                }
                safe
            }
        };
        let mut problem = CsbcProblem {
            index,
            states: t.states.iter().map(|s| Var::new(s)).collect(),
            inputs: t.inputs.iter().map(|s| Var::new(s)).collect(),
            internal: t.internal_inputs.iter().map(|s| Var::new(s)).collect(),
            uncertain: t.uncertain.iter().map(|(s, _)| Var::new(s)).collect(),
            noise: t
                .noise
                .iter()
                .map(|(s, d)| (Var::new(s), d.clone()))
                .collect(),
            dynamics,
            dynamics_expr,
            outputs,
            x_box,
            u_box: Piece::from_box(&t.input_set).ordered_by(&t.inputs)?,
            w_box: Piece { bounds: vec![] },
            d_box: Piece {
                bounds: t
                    .uncertain
                    .iter()
                    .map(|(n, i)| (n.clone(), i.lo, i.hi))
                    .collect(),
            },
            state_ineqs,
            initial,
            unsafe_pieces,
            decrease_domain,
            unsafe_quantifier: quantifier,
            horizon: case.safety.horizon,
            parameters: params,
        };
        problem.w_box = match &t.internal_input_set {
            Some(b) => Piece::from_box(b).ordered_by(&t.internal_inputs)?,
            None => problem.derived_internal_box()?,
        };
        Ok(problem)
    }

    /// `W` as the bounding box of `h` over the decrease domain (neighbours are copies of this
    /// subsystem): internal input `k` ranges over output `k mod q`.
    fn derived_internal_box(&self) -> Result<Piece, ProblemError> {
        if self.internal.is_empty() {
            return Ok(Piece { bounds: vec![] });
        }
        if self.outputs.is_empty() {
            return Err(ProblemError::Sets(
                "internal inputs need outputs (or an explicit internal_input set)".into(),
            ));
        }
        let mut ranges = Vec::new();
        for h in &self.outputs {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for p in &self.decrease_domain {
                let r = poly_range(h, p);
                lo = lo.min(r.0);
                hi = hi.max(r.1);
            }
            ranges.push((lo, hi));
        }
        Ok(Piece {
            bounds: self
                .internal
                .iter()
                .enumerate()
                .map(|(k, w)| {
                    let (lo, hi) = ranges[k % ranges.len()];
                    (w.name(), lo, hi)
                })
                .collect(),
        })
    }
}

/// Bounding box of pieces over `vars`.
fn bounding_box(pieces: &[Piece], vars: &[String]) -> Option<Piece> {
    if pieces.is_empty() {
        return None;
    }
    Some(Piece {
        bounds: vars
            .iter()
            .map(|v| {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for p in pieces {
                    if let Some(b) = p.bounds.iter().find(|b| &b.0 == v) {
                        lo = lo.min(b.1);
                        hi = hi.max(b.2);
                    }
                }
                (v.clone(), lo, hi)
            })
            .collect(),
    })
}

/// A rigorous enclosure of the range of a polynomial over a bounded box (interval arithmetic,
/// outward rounded); `(−∞, ∞)` when the box is unbounded or misses a variable of `p`.
pub fn poly_range(p: &Poly, b: &Piece) -> (f64, f64) {
    use smallgain_verify::{enclose, BoxDomain, CompiledPoly};
    let whole = (f64::NEG_INFINITY, f64::INFINITY);
    let Ok(dom) = BoxDomain::new(b.vars()) else {
        return whole;
    };
    let Ok(c) = CompiledPoly::for_domain(p, &dom) else {
        return whole;
    };
    let iv = enclose(&c, &dom);
    (iv.inf(), iv.sup())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piece(b: &[(&str, f64, f64)]) -> Piece {
        Piece {
            bounds: b.iter().map(|(n, l, h)| (n.to_string(), *l, *h)).collect(),
        }
    }

    #[test]
    fn room_safe_set() {
        let x = piece(&[("T", 1.0, 50.0)]);
        let s1 = subtract(&x, &piece(&[("T", 1.0, 17.0)]));
        let s2: Vec<Piece> = s1
            .iter()
            .flat_map(|p| subtract(p, &piece(&[("T", 23.0, 50.0)])))
            .collect();
        assert_eq!(s2, vec![piece(&[("T", 17.0, 23.0)])]);
    }

    #[test]
    fn input_boxes_follow_the_declared_input_order() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/room.toml"
        ))
        .expect("example")
        .replace("inputs = [\"u\"]", "inputs = [\"u\", \"v\"]")
        .replace(
            "input = { u = [0, 1] }",
            "input = { v = [5, 6], u = [0, 1] }",
        )
        .replace("mu*u*(TH - T)", "mu*u*(TH - T) + 0*v")
        .replace(
            "controller = { u = \"-0.012*T + 0.8\" }",
            "controller = { u = \"-0.012*T + 0.8\", v = \"5.5\" }",
        );
        let case = smallgain_model::case_file::parse(&text, "two-inputs.toml").expect("parses");
        let p = CsbcProblem::from_case(&case, 0).expect("problem");
        let names: Vec<&str> = p.u_box.bounds.iter().map(|b| b.0.as_str()).collect();
        assert_eq!(names, vec!["u", "v"]);
        assert_eq!(p.u_box.bounds[1].1, 5.0);
    }

    #[test]
    fn subtract_2d_covers_rest() {
        let a = piece(&[("x", 0.0, 4.0), ("y", 0.0, 4.0)]);
        let b = piece(&[("x", 1.0, 2.0), ("y", 1.0, 2.0)]);
        let r = subtract(&a, &b);
        assert_eq!(r.len(), 4);
        let area: f64 = r
            .iter()
            .map(|p| p.bounds.iter().map(|b| b.2 - b.1).product::<f64>())
            .sum();
        assert!((area - 15.0).abs() < 1e-12);
    }
}
