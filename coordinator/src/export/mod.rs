//! `smallgain export`: a report's certificates and controllers as files other tools load as
//! they are — JSON ([`json`]), a MATLAB function ([`matlab`]), Julia DynamicPolynomials
//! expressions ([`julia`]), sympy expressions ([`sympy`]) and C ([`c`]).
//!
//! What is exported is the certificate as proved, at full precision: for a centred polynomial
//! barrier (`worker/barrier/src/centring.rs`) the centred text `barrier_centred_text` with its
//! exact affine map `z_k = (x_k − c_k)/h_k` (so every target evaluates `B(x) = B_c(z(x))`, not
//! the rounded user-unit expansion); for a user-unit barrier (CEGIS) its text; for a tube
//! certificate its invariant box (there is no barrier); and every class's controller `u(x)`.
//! For an exponential certificate every target's `B` is `exp(q)` (the exponent `q` is given
//! beside it); every target carries the subsystem → class map (`class_of`).
//! Every coefficient is printed as the shortest decimal that reads back as the same `f64`.
//! Only verified certificates are exported; a class without one is listed as such.

pub mod c;
pub mod json;
pub mod julia;
pub mod matlab;
pub mod sympy;

use crate::report::load::Loaded;
use smallgain_barrier::centring::CentredAxis;
use smallgain_barrier::{CertificateMethod, SynthesisOutcome};
use smallgain_poly::{parse_poly, Poly, Var};
use std::collections::HashMap;

/// Why a report cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A certificate's printed polynomial does not parse over the case's states.
    #[error("class {class}: {what} `{text}` does not parse: {reason}")]
    Parse {
        /// The class.
        class: usize,
        /// `barrier`, `centred barrier` or `controller`.
        what: &'static str,
        /// The text.
        text: String,
        /// The parser's message.
        reason: String,
    },
    /// A spec report: its certificates are per partition set (not exported yet).
    #[error("a [spec] report: export supports safety reports (one certificate per class)")]
    Spec,
}

/// The certificate form, as exported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// A polynomial barrier from the SOS program.
    Sos,
    /// A polynomial barrier from CEGIS (user units).
    Cegis,
    /// An invariant box and a Gaussian tail.
    Tube,
    /// An exponential barrier `B = exp(q)`: the exported polynomial is the exponent `q`.
    Exp,
    /// A grid certificate: no polynomial; the table `log10 B_k(cell)` (JSON export; the other
    /// targets export the controller only).
    Grid,
}

impl Form {
    /// The word used in reports: `sos`, `cegis`, `tube`.
    pub fn word(self) -> &'static str {
        match self {
            Form::Sos => "sos",
            Form::Cegis => "cegis",
            Form::Tube => "tube",
            Form::Exp => "exp",
            Form::Grid => "grid",
        }
    }
}

/// One class's verified certificate, parsed for evaluation and printing.
#[derive(Clone, Debug)]
pub struct ClassCertificate {
    /// The class (index into the report's `classes`).
    pub class: usize,
    /// Its members.
    pub members: usize,
    /// The form.
    pub form: Form,
    /// `x_k = c_k + h_k z_k` per state; empty: the barrier is in user units.
    pub centring: Vec<CentredAxis>,
    /// The barrier's text as proved (the centred text when centred); `None` for a tube.
    pub barrier_text: Option<String>,
    /// The barrier (over `z` when centred); `None` for a tube.
    pub barrier: Option<Poly>,
    /// `η` and `β` of the barrier.
    pub eta_beta: (f64, f64),
    /// The controller's text per input (user units).
    pub controller_text: Vec<String>,
    /// The controller per input.
    pub controller: Vec<Poly>,
    /// The tube's invariant box `(state, lo, hi)`; `None` for a barrier.
    pub tube: Option<Vec<(String, f64, f64)>>,
    /// The grid form's table; `None` for the other forms.
    pub grid: Option<smallgain_barrier::forms::grid::GridTable>,
}

/// What is exported from a report: the case's names and every class.
#[derive(Clone, Debug)]
pub struct Export {
    /// The case's name.
    pub name: String,
    /// The report's case file as shown.
    pub case: String,
    /// State names, in order (`x[k]` is `states[k]`).
    pub states: Vec<String>,
    /// Input names, in order.
    pub inputs: Vec<String>,
    /// Per class: its verified certificate, or its member count and why it has none.
    pub classes: Vec<Result<ClassCertificate, (usize, String)>>,
    /// Per subsystem `i` (0-based), its class (0-based index into `classes`): which
    /// certificate and controller subsystem `i` runs.
    pub class_of: Vec<usize>,
}

fn parse(
    text: &str,
    states: &[String],
    class: usize,
    what: &'static str,
) -> Result<Poly, ExportError> {
    let vars: Vec<Var> = states.iter().map(|s| Var::new(s)).collect();
    parse_poly(
        text,
        &|n| vars.iter().copied().find(|v| v.name() == n),
        &|_| None,
    )
    .map_err(|e| ExportError::Parse {
        class,
        what,
        text: text.to_string(),
        reason: e.to_string(),
    })
}

impl Export {
    /// The export of a loaded safety report.
    pub fn of(l: &Loaded) -> Result<Export, ExportError> {
        if l.report.as_spec().is_some() {
            return Err(ExportError::Spec);
        }
        let states = l.case.subsystem.states.clone();
        let mut classes = Vec::new();
        for (k, (cl, r)) in l.classes.iter().zip(&l.reports).enumerate() {
            let cert = match &r.outcome {
                SynthesisOutcome::Verified { certificate } => certificate,
                SynthesisOutcome::Unverified { reason, .. } => {
                    classes.push(Err((
                        cl.members.len(),
                        format!("its certificate failed verification ({reason})"),
                    )));
                    continue;
                }
                SynthesisOutcome::NoCertificate { reason } => {
                    classes.push(Err((
                        cl.members.len(),
                        format!("no certificate ({reason})"),
                    )));
                    continue;
                }
            };
            let controller = cert
                .controller_text
                .iter()
                .map(|t| parse(t, &states, k, "controller"))
                .collect::<Result<Vec<_>, _>>()?;
            let (form, barrier_text, centring) = match (&cert.tube, cert.method) {
                (Some(_), _) | (None, CertificateMethod::Tube) => (Form::Tube, None, Vec::new()),
                (None, CertificateMethod::Grid) => (Form::Grid, None, Vec::new()),
                (None, CertificateMethod::Exp) => (
                    Form::Exp,
                    Some(if cert.centring.is_empty() {
                        cert.barrier_text.clone()
                    } else {
                        cert.barrier_centred_text.clone()
                    }),
                    cert.centring.clone(),
                ),
                (None, m) if !cert.centring.is_empty() => (
                    if m == CertificateMethod::Cegis {
                        Form::Cegis
                    } else {
                        Form::Sos
                    },
                    Some(cert.barrier_centred_text.clone()),
                    cert.centring.clone(),
                ),
                (None, m) => (
                    if m == CertificateMethod::Cegis {
                        Form::Cegis
                    } else {
                        Form::Sos
                    },
                    Some(cert.barrier_text.clone()),
                    Vec::new(),
                ),
            };
            let barrier = match &barrier_text {
                Some(t) => Some(parse(
                    t,
                    &states,
                    k,
                    if centring.is_empty() {
                        "barrier"
                    } else {
                        "centred barrier"
                    },
                )?),
                None => None,
            };
            classes.push(Ok(ClassCertificate {
                class: k,
                members: cl.members.len(),
                form,
                centring,
                barrier_text,
                barrier,
                eta_beta: (cert.eta, cert.beta),
                controller_text: cert.controller_text.clone(),
                controller,
                tube: cert.tube.as_ref().map(|t| t.tube.clone()),
                grid: cert.grid.clone(),
            }));
        }
        Ok(Export {
            name: l.case.name.clone(),
            case: l.report.case().to_string(),
            states,
            inputs: l.case.subsystem.inputs.clone(),
            classes,
            class_of: crate::report::load::class_of(&l.classes, l.case.network.count),
        })
    }
}

/// A polynomial's terms as `(coefficient, [(state index, exponent)])`, in the polynomial's
/// order; a variable that is not a state is an error of the caller (the parser admits states
/// only).
pub fn terms(p: &Poly, states: &[String]) -> Vec<(f64, Vec<(usize, u32)>)> {
    let index: HashMap<String, usize> = states
        .iter()
        .enumerate()
        .map(|(i, s)| (s.clone(), i))
        .collect();
    p.terms()
        .map(|(m, c)| {
            let pows = m
                .pairs()
                .iter()
                .filter_map(|(v, e)| Some((*index.get(&v.name())?, *e)))
                .collect();
            (*c, pows)
        })
        .collect()
}

/// The shortest decimal that reads back as `x` (Rust's `{:?}`: `20.0`, `4.47e-5`).
pub fn number(x: f64) -> String {
    format!("{x:?}")
}

/// How a target writes a polynomial.
#[derive(Clone, Copy)]
pub struct Syntax<'a> {
    /// State `k`'s variable.
    pub var: &'a dyn Fn(usize) -> String,
    /// `v` to the power `e ≥ 2`.
    pub pow: &'a dyn Fn(&str, u32) -> String,
    /// The product sign.
    pub mul: &'a str,
    /// A coefficient.
    pub num: &'a dyn Fn(f64) -> String,
}

impl<'a> Syntax<'a> {
    /// The same syntax for other variables (the centred `z` beside the state `x`).
    pub fn with_var(self, var: &'a dyn Fn(usize) -> String) -> Self {
        Syntax { var, ..self }
    }
}

/// A polynomial as text in a target's syntax: `var(k)` names state `k`'s variable, `pow(v, e)`
/// writes a power (`e ≥ 2`), `mul` joins factors, `num` writes a coefficient. Negative
/// coefficients are parenthesised.
pub fn render(p: &Poly, states: &[String], syntax: &Syntax) -> String {
    let Syntax { var, pow, mul, num } = *syntax;
    let ts = terms(p, states);
    if ts.is_empty() {
        return "0.0".into();
    }
    ts.iter()
        .map(|(c, pows)| {
            let mut f = vec![if *c < 0.0 {
                format!("({})", num(*c))
            } else {
                num(*c)
            }];
            for (k, e) in pows {
                let v = var(*k);
                f.push(if *e == 1 { v } else { pow(&v, *e) });
            }
            f.join(mul)
        })
        .collect::<Vec<_>>()
        .join(" + ")
}

impl ClassCertificate {
    /// The barrier's coordinates at `x`: `z = (x − c)/h` when centred, else `x`.
    pub fn coordinates(&self, x: &[f64]) -> Vec<f64> {
        if self.centring.is_empty() {
            return x.to_vec();
        }
        x.iter()
            .zip(&self.centring)
            .map(|(v, a)| (v - a.centre) / a.half_width)
            .collect()
    }

    /// `B(x)` in user units (`None` for a tube).
    pub fn barrier_at(&self, states: &[String], x: &[f64]) -> Option<f64> {
        let z = self.coordinates(x);
        let v = eval(self.barrier.as_ref()?, states, &z)?;
        Some(if self.form == Form::Exp { v.exp() } else { v })
    }

    /// The barrier's expression from its rendered polynomial: `exp(q)` for the exponential
    /// form (`exp` names the target's exponential), the polynomial itself otherwise.
    pub fn barrier_expr(&self, rendered: String, exp: &str) -> String {
        if self.form == Form::Exp {
            format!("{exp}({rendered})")
        } else {
            rendered
        }
    }

    /// The controller, one polynomial per input, as text in a target's syntax.
    pub fn controller_text_in(&self, states: &[String], syntax: &Syntax) -> Vec<String> {
        self.controller
            .iter()
            .map(|p| render(p, states, syntax))
            .collect()
    }

    /// `u(x)` per input.
    pub fn controller_at(&self, states: &[String], x: &[f64]) -> Vec<f64> {
        self.controller
            .iter()
            .map(|p| eval(p, states, x).unwrap_or(f64::NAN))
            .collect()
    }
}

/// A polynomial over the states at a point.
pub fn eval(p: &Poly, states: &[String], x: &[f64]) -> Option<f64> {
    p.eval_with(|v| {
        let n = v.name();
        states
            .iter()
            .position(|s| *s == n)
            .and_then(|i| x.get(i).copied())
    })
}
