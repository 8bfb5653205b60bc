//! How a polynomial certificate is printed where a reader calls it B (report.md, `csbc`'s
//! stdout, tables.tex): the text that was proved. A certificate with a centring is proved in
//! the centred coordinates `z_k = (x_k − c_k)/h_k` (`worker/barrier/src/centring.rs`), so B is
//! printed as `B_c(z)` with each `z_k` named `z_<state>` and its exact map; the user-unit
//! expansion (`barrier_text`, coefficients rounded) is printed only as an approximation, never
//! as B: its rounding can make it wrong by more than the certificate's margins (−5e-6 inside
//! X0 on the room).

use smallgain_barrier::centring::CentredAxis;
use smallgain_barrier::{Certificate, CertificateMethod};
use smallgain_poly::{parse_poly, Poly, Var};
use std::collections::HashMap;

/// A certificate's barrier (or, for the exponential form, its exponent `q`, `B = exp(q)`) as
/// it is printed.
#[derive(Clone, Debug, PartialEq)]
pub struct PrintedBarrier {
    /// `B` (or `q`) as proved: in `z_<state>` when [`PrintedBarrier::map`] is not empty, else in
    /// the states. Full precision: it parses back to the verified polynomial.
    pub proved: String,
    /// `z_<state> = (<state> − c)/h` per state (exact decimals of `c` and `h`); empty: the
    /// proved text is in user units.
    pub map: Vec<CentredAxis>,
    /// The user-unit expansion, rounded: an approximation, for reading only (`None` when the
    /// proved text is already in user units).
    pub approximation: Option<String>,
}

/// The name of a state's centred coordinate in printed text.
pub fn centred_name(state: &str) -> String {
    format!("z_{state}")
}

impl PrintedBarrier {
    /// The printed form of `c`'s barrier (its exponent for `exp`). A centred text that does not
    /// parse (a report not re-checked) is shown as stored, with each state standing for its
    /// centred coordinate, as the report schema says.
    pub fn of(c: &Certificate) -> PrintedBarrier {
        PrintedBarrier::of_texts(&c.barrier_text, &c.centring, &c.barrier_centred_text)
    }

    /// [`PrintedBarrier::of`] from a certificate's `barrier_text`, `centring` and
    /// `barrier_centred_text`.
    pub fn of_texts(user: &str, centring: &[CentredAxis], centred: &str) -> PrintedBarrier {
        if centring.is_empty() {
            return PrintedBarrier {
                proved: user.to_string(),
                map: Vec::new(),
                approximation: None,
            };
        }
        let states: Vec<Var> = centring.iter().map(|a| Var::new(&a.state)).collect();
        let renamed = parse_poly(
            centred,
            &|n| states.iter().copied().find(|v| v.name() == n),
            &|_| None,
        )
        .map(|p| {
            let subs: HashMap<Var, Poly> = states
                .iter()
                .map(|&v| (v, Poly::var(Var::new(&centred_name(&v.name())))))
                .collect();
            p.compose(&subs).to_string()
        })
        .unwrap_or_else(|_| centred.to_string());
        PrintedBarrier {
            proved: renamed,
            map: centring.to_vec(),
            approximation: Some(user.to_string()),
        }
    }

    /// The function's name in print: `B`, or `q` for the exponential form.
    pub fn symbol(c: &Certificate) -> &'static str {
        if c.method == CertificateMethod::Exp {
            "q"
        } else {
            "B"
        }
    }

    /// The maps as plain text: `z_T = (T - 25.5)/32, …` (`-` for a negative centre's `+`).
    pub fn map_text(&self) -> String {
        self.map
            .iter()
            .map(|a| {
                let shift = if a.centre < 0.0 {
                    format!("{} + {:?}", a.state, -a.centre)
                } else {
                    format!("{} - {:?}", a.state, a.centre)
                };
                format!("{} = ({shift})/{:?}", centred_name(&a.state), a.half_width)
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The printed barrier evaluated at a user-unit point (`x` by state name): the proved
    /// text through its map. `None` when a state is missing or the text does not parse.
    pub fn eval_at(&self, x: &HashMap<String, f64>) -> Option<f64> {
        let mut point: HashMap<String, f64> = HashMap::new();
        if self.map.is_empty() {
            point.clone_from(x);
        } else {
            for a in &self.map {
                point.insert(
                    centred_name(&a.state),
                    (x.get(&a.state)? - a.centre) / a.half_width,
                );
            }
        }
        let vars: Vec<Var> = point.keys().map(|n| Var::new(n)).collect();
        let p = parse_poly(
            &self.proved,
            &|n| vars.iter().copied().find(|v| v.name() == n),
            &|_| None,
        )
        .ok()?;
        p.eval_with(|v| point.get(&v.name()).copied())
    }
}

/// The barrier as proved in one markdown phrase: ``B(x) = `…` `` in user units, else
/// ``B(x) = B_c(z), z_T = (T - c)/h: `…` `` (for `exp`, `q` and `B = exp(q)`).
pub fn inline_md(c: &Certificate) -> String {
    let p = PrintedBarrier::of(c);
    let f = PrintedBarrier::symbol(c);
    let exp = if f == "q" { "B(x) = exp(q(x)), " } else { "" };
    if p.map.is_empty() {
        format!("{exp}{f}(x) = `{}`", p.proved)
    } else {
        format!(
            "{exp}{f}(x) = {f}_c(z) with `{}`, {f}_c(z) = `{}`",
            p.map_text(),
            p.proved
        )
    }
}

/// `csbc`'s lines for the barrier: B (or `B = exp(q)` and q) as proved, then the map, then
/// the user-unit expansion labelled as an approximation.
pub fn print_barrier(c: &Certificate) {
    let p = PrintedBarrier::of(c);
    let f = PrintedBarrier::symbol(c);
    if f == "q" {
        println!("  B(x)        = exp(q(x))");
    }
    if p.map.is_empty() {
        println!("  {f}(x)        = {}", p.proved);
        return;
    }
    println!("  {f}(x)        = {f}_c(z), the certificate as proved:");
    println!("  {f}_c(z)      = {}", p.proved);
    println!("  z           : {}", p.map_text());
    if let Some(a) = &p.approximation {
        println!("  {f}(x) approx = {a}   (user-unit expansion, rounded: not the certificate)");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A certificate proved in z = (T − 25.5)/32 as `0.5*T^2 - 0.25*T + 0.125` (T standing for
    /// z), with a user-unit expansion rounded to 3 digits.
    const USER: &str = "0.000488*T^2 - 0.0327*T + 0.769";
    const CENTRED: &str = "0.5*T^2 - 0.25*T + 0.125";

    fn map() -> Vec<CentredAxis> {
        vec![CentredAxis {
            state: "T".into(),
            centre: 25.5,
            half_width: 32.0,
        }]
    }

    #[test]
    fn the_printed_b_is_the_proved_centred_text_with_its_map() {
        let p = PrintedBarrier::of_texts(USER, &map(), CENTRED);
        assert_eq!(p.proved, "0.5*z_T^2 - 0.25*z_T + 0.125");
        assert_eq!(p.map_text(), "z_T = (T - 25.5)/32.0");
        assert_eq!(p.approximation.as_deref(), Some(USER));
        // Parsed back and evaluated through the map, it is the certificate at every point.
        for t in [1.0, 19.5, 20.0, 25.5, 33.25, 50.0] {
            let z: f64 = (t - 25.5) / 32.0;
            let exact = 0.5 * z * z - 0.25 * z + 0.125;
            let got = p.eval_at(&HashMap::from([("T".to_string(), t)])).unwrap();
            assert_eq!(got, exact, "at T = {t}");
        }
    }

    #[test]
    fn a_certificate_in_user_units_prints_its_own_text() {
        let p = PrintedBarrier::of_texts("2.0*T - 1.0", &[], CENTRED);
        assert_eq!(p.proved, "2.0*T - 1.0");
        assert!(p.map.is_empty() && p.approximation.is_none());
        assert_eq!(
            p.eval_at(&HashMap::from([("T".to_string(), 3.0)])),
            Some(5.0)
        );
    }
}
