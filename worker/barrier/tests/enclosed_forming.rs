//! The verifier's condition polynomials contain the exact ones. A brute-force twin computes
//! sos1, sos4 and the input conditions of random small certificates (barrier, controller,
//! dynamics, centring, Gaussian noise with a non-zero mean) in exact rational arithmetic, and
//! every coefficient must lie in the interval the verifier formed (`verify::conditions`), with
//! no exact term missing.

use num_bigint::BigInt;
use num_rational::BigRational;
use smallgain_barrier::centring::centring_of;
use smallgain_barrier::forms::tube::TubeProof;
use smallgain_barrier::{forms, verify, CertificateMethod, CsbcProblem, Verification};
use smallgain_model::case_file;
use smallgain_poly::{Distribution, IntervalPoly, Monomial, Poly, Var};
use std::collections::BTreeMap;

const CASE: &str = r#"
name = "twin"
[network]
count = 2
topology = "ring"
[subsystem]
states = ["x"]
inputs = ["u"]
internal_inputs = ["w1", "w2"]
outputs = ["x"]
noise = { s = { normal = [0.1, 0.3] } }
[subsystem.dynamics]
x = "0.5*x + 0.1*u + 0.1*w1 + 0.1*w2 + s"
[subsystem.sets]
state = { x = [1.3, 50.7] }
input = { u = [-3, 3] }
[regions]
p0 = { box = { x = [20, 21] }, quantifier = "any" }
p1 = { box = { x = [1.3, 10.1] }, quantifier = "any" }
p2 = { box = { x = [40.3, 50.7] }, quantifier = "any" }
[safety]
initial = "p0"
unsafe = ["p1", "p2"]
horizon = 5
"#;

/// An exact rational polynomial (the twin's arithmetic).
type RPoly = BTreeMap<Monomial, BigRational>;

fn q(x: f64) -> BigRational {
    BigRational::from_float(x).expect("finite")
}

fn int(n: i64) -> BigRational {
    BigRational::from_integer(BigInt::from(n))
}

fn exact(p: &Poly) -> RPoly {
    p.terms().map(|(m, &c)| (m.clone(), q(c))).collect()
}

fn add_term(p: &mut RPoly, m: Monomial, c: BigRational) {
    let e = p.entry(m.clone()).or_insert_with(|| int(0));
    *e += c;
    if *e == int(0) {
        p.remove(&m);
    }
}

fn add(a: &RPoly, b: &RPoly, k: &BigRational) -> RPoly {
    let mut out = a.clone();
    for (m, c) in b {
        add_term(&mut out, m.clone(), c * k);
    }
    out
}

fn mul(a: &RPoly, b: &RPoly) -> RPoly {
    let mut out = RPoly::new();
    for (m1, c1) in a {
        for (m2, c2) in b {
            add_term(&mut out, m1.mul(m2), c1 * c2);
        }
    }
    out
}

fn constant(c: BigRational) -> RPoly {
    let mut p = RPoly::new();
    add_term(&mut p, Monomial::one(), c);
    p
}

fn compose(p: &RPoly, subs: &[(Var, RPoly)]) -> RPoly {
    let mut out = RPoly::new();
    for (m, c) in p {
        let mut prod = constant(c.clone());
        for &(v, e) in m.pairs() {
            let f = match subs.iter().find(|s| s.0 == v) {
                Some((_, s)) => s.clone(),
                None => RPoly::from([(Monomial::var(v), int(1))]),
            };
            for _ in 0..e {
                prod = mul(&prod, &f);
            }
        }
        out = add(&out, &prod, &int(1));
    }
    out
}

/// `E[(m + σZ)^k]` exactly.
fn normal_moment(k: u32, mean: &BigRational, std: &BigRational) -> BigRational {
    let z = |j: u32| -> BigRational {
        if j % 2 == 1 {
            int(0)
        } else {
            (1..j as i64).step_by(2).fold(int(1), |a, i| a * int(i))
        }
    };
    let mut s = int(0);
    let mut binom = int(1);
    for j in 0..=k {
        if j > 0 {
            binom = binom * int((k - j + 1) as i64) / int(j as i64);
        }
        let pow = |x: &BigRational, n: u32| (0..n).fold(int(1), |a, _| a * x);
        s += &binom * pow(mean, k - j) * pow(std, j) * z(j);
    }
    s
}

fn expectation(p: &RPoly, s: Var, mean: f64, std: f64) -> RPoly {
    let (mean, std) = (q(mean), q(std));
    let mut out = RPoly::new();
    for (m, c) in p {
        let (rest, e) = m.split_off(s);
        add_term(&mut out, rest, c * normal_moment(e, &mean, &std));
    }
    out
}

fn contains(ip: &IntervalPoly, exact: &RPoly) -> Result<(), String> {
    for (m, c) in exact {
        let iv = ip.coeff(m);
        if !(q(iv.inf()) <= *c && *c <= q(iv.sup())) {
            return Err(format!(
                "{m:?}: exact {c} outside [{:e}, {:e}]",
                iv.inf(),
                iv.sup()
            ));
        }
    }
    for (m, iv) in ip.terms() {
        if !exact.contains_key(m) && !iv.contains(0.0) {
            return Err(format!(
                "{m:?}: exact 0 outside [{:e}, {:e}]",
                iv.inf(),
                iv.sup()
            ));
        }
    }
    Ok(())
}

/// A small deterministic generator (the twin must not depend on a seed that changes).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    /// A coefficient that is not a short dyadic (so every product rounds in f64).
    fn coeff(&mut self, scale: f64) -> f64 {
        (self.next() * scale * 1e6).round() / 1e6 / 3.0
    }
}

fn problem() -> CsbcProblem {
    let case = case_file::parse(CASE, "twin.toml").expect("parses");
    CsbcProblem::from_case(&case, 0).expect("problem")
}

#[test]
fn the_enclosed_conditions_contain_the_exact_rational_ones() {
    let base = problem();
    let (x, u) = (base.states[0], base.inputs[0]);
    let (w, w2, s) = (base.internal[0], base.internal[1], base.noise[0].0);
    let Distribution::Normal { mean, std } = base.noise[0].1 else {
        panic!("normal noise");
    };
    let mut g = Lcg(0x5eed);
    for case in 0..24 {
        let mut p = base.clone();
        // f = a x + b u + c w1 + e w2 + d x u + s, the controller K = k0 + k1 x + k2 x².
        let mono = |v: &[(Var, u32)]| Poly::term(Monomial::from_pairs(v.iter().copied()), 1.0);
        let f = &(&(&mono(&[(x, 1)]).scale(0.5 + g.coeff(0.4))
            + &mono(&[(u, 1)]).scale(g.coeff(1.0)))
            + &(&mono(&[(w, 1)]).scale(g.coeff(0.2))
                + &mono(&[(x, 1), (u, 1)]).scale(g.coeff(0.01))))
            + &(&mono(&[(s, 1)]) + &mono(&[(w2, 1)]).scale(g.coeff(0.2)));
        p.dynamics = vec![f];
        let k = &(&Poly::constant(g.coeff(1.0)) + &mono(&[(x, 1)]).scale(g.coeff(0.1)))
            + &mono(&[(x, 2)]).scale(g.coeff(0.001));
        let degree = 2 + 2 * (case % 2) as u32;
        let barrier = (0..=degree).fold(Poly::zero(), |b, e| {
            &b + &mono(&[(x, e)]).scale(g.coeff(2.0) + if e == degree { 3.0 } else { 0.0 })
        });
        let centred = case % 3 != 2;
        let mut c = forms::tube_certificate(
            &p,
            vec![k.clone()],
            TubeProof {
                tube: Vec::new(),
                radius: 0.0,
                draws: 0,
                tail: 0.0,
                bound: 1.0,
                controller_text: vec![k.to_string()],
                verification: Verification::default(),
            },
        );
        c.method = CertificateMethod::Sos;
        c.tube = None;
        c.eta = g.coeff(1.0).abs();
        c.beta = 1.0;
        c.alpha = g.coeff(0.1).abs();
        c.sum_form.kappa_bar = 0.5 + g.coeff(0.4);
        c.sum_form.rho_bar = g.coeff(0.5).abs();
        c.sum_form.c_bar = g.coeff(0.1).abs();
        if centred {
            c.centring = centring_of(&p);
            c.barrier_centred = barrier.clone();
        } else {
            c.barrier = barrier.clone();
        }
        let (qp, _) = verify::centred(&p, &c);
        let conds = verify::conditions(&p, &qp, &c);

        // The twin: x = c + h z, K(z) = K(c + h z), z⁺ = (f(c + h z, K(z), w, s) − c)/h.
        let (cx, hx) = match c.centring.first() {
            Some(a) => (a.centre, a.half_width),
            None => (0.0, 1.0),
        };
        let z_to_x = add(&constant(q(cx)), &exact(&Poly::var(x)), &q(hx));
        let kz = compose(&exact(&k), &[(x, z_to_x.clone())]);
        let fz = compose(
            &exact(&p.dynamics[0]),
            &[(x, z_to_x.clone()), (u, kz.clone())],
        );
        let next = add(&fz, &constant(q(cx)), &int(-1));
        let next: RPoly = next.into_iter().map(|(m, v)| (m, v / q(hx))).collect();
        let b = exact(&barrier);
        let eb = expectation(&compose(&b, &[(x, next)]), s, mean, std);
        let mut sos4 = add(&constant(q(c.sum_form.c_bar)), &b, &q(c.sum_form.kappa_bar));
        let ww = RPoly::from([
            (Monomial::from_pairs([(w, 2)]), int(1)),
            (Monomial::from_pairs([(w2, 2)]), int(1)),
        ]);
        sos4 = add(&sos4, &ww, &(q(c.sum_form.rho_bar) / int(2)));
        sos4 = add(&sos4, &eb, &int(-1));
        let hh = mul(&z_to_x, &z_to_x);
        let sos1 = add(&b, &hh, &(-q(c.alpha)));
        let u_lo = add(&kz, &constant(int(3)), &int(1));
        let u_hi = add(&constant(int(3)), &kz, &int(-1));
        let twin = [
            ("sos1", sos1),
            ("sos4", sos4),
            ("u >= -3", u_lo),
            ("u <= 3", u_hi),
        ];
        for (name, want) in twin {
            let got = conds
                .iter()
                .find(|k| k.name == name || k.name.starts_with(&format!("{name}[")))
                .unwrap_or_else(|| panic!("case {case}: no condition {name}"));
            if let Err(e) = contains(&got.poly, &want) {
                panic!("case {case} (centred {centred}), {name}: {e}");
            }
            // Rounding was enclosed, not avoided: some coefficient interval is not a point.
            if name == "sos4" {
                assert!(got.poly.terms().any(|(_, iv)| iv.inf() < iv.sup()));
            }
        }
    }
}
