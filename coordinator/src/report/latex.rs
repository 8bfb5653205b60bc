//! `DIR/tables.tex`: the certificates in the layout of the paper's Tables 1 and 2, with
//! full-precision coefficients (exactly the printed, verified certificate text).

use super::load::Loaded;
use smallgain_barrier::SynthesisOutcome;
use std::fmt::Write as _;

const GREEK: [&str; 24] = [
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
    "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
    "omega", "varphi",
];

fn name_tex(n: &str, sub: &str) -> String {
    // A centred coordinate `z_<state>` (report/barrier_text.rs): `z_{state,sub}`.
    if let Some(state) = n.strip_prefix("z_").filter(|s| !s.is_empty()) {
        let comma = if sub.is_empty() { "" } else { "," };
        return format!("z_{{{}{comma}{sub}}}", name_tex(state, ""));
    }
    let base = if GREEK.contains(&n) {
        format!("\\{n}")
    } else if n.len() == 1 {
        n.to_string()
    } else {
        format!("\\mathrm{{{}}}", n.replace('_', "\\_"))
    };
    if sub.is_empty() {
        base
    } else {
        format!("{base}_{{{sub}}}")
    }
}

fn number_tex(s: &str) -> String {
    match s.split_once(['e', 'E']) {
        Some((m, e)) => {
            let e = e.trim_start_matches('+');
            if m == "1" || m == "1.0" {
                format!("10^{{{e}}}")
            } else {
                format!("{m} \\times 10^{{{e}}}")
            }
        }
        None => s.to_string(),
    }
}

/// A certificate's barrier as proved (`report/barrier_text.rs`), in LaTeX: `$B$` in user
/// units, or `$B_c(z)$, $z_{T,i} = (T_i - c)/h$` in the centred coordinates it was proved in
/// (never the rounded user-unit expansion); for `exp`, `$\exp(q)$` likewise.
fn barrier_tex(c: &smallgain_barrier::Certificate, sub: &str) -> String {
    let (body, maps) = barrier_tex_parts(c, sub);
    match maps {
        Some(m) => format!("${body}$, ${m}$"),
        None => format!("${body}$"),
    }
}

/// [`barrier_tex`]'s function and, with a centring, its maps (math without `$`).
fn barrier_tex_parts(c: &smallgain_barrier::Certificate, sub: &str) -> (String, Option<String>) {
    let p = super::barrier_text::PrintedBarrier::of(c);
    let body = poly_tex(&p.proved, sub);
    let body = if c.method == smallgain_barrier::CertificateMethod::Exp {
        format!("\\exp({body})")
    } else {
        body
    };
    if p.map.is_empty() {
        return (body, None);
    }
    let maps: Vec<String> = p
        .map
        .iter()
        .map(|a| {
            let x = name_tex(&a.state, sub);
            let z = name_tex(&super::barrier_text::centred_name(&a.state), sub);
            let sign = if a.centre < 0.0 { '+' } else { '-' };
            format!("{z} = ({x} {sign} {:?})/{:?}", a.centre.abs(), a.half_width)
        })
        .collect();
    (body, Some(maps.join(",\\ ")))
}

/// A polynomial's text (as printed by the tool) in LaTeX math; every variable gets the
/// subscript `sub` (e.g. `i`). Numbers are kept digit for digit.
pub fn poly_tex(text: &str, sub: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c.is_ascii_digit() || c == '.' {
            let st = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                i += 1;
                if i < b.len() && (b[i] == b'-' || b[i] == b'+') {
                    i += 1;
                }
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
            out.push_str(&number_tex(&text[st..i]));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let st = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push_str(&name_tex(&text[st..i], sub));
        } else if c == '^' {
            i += 1;
            let st = i;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
            let _ = write!(out, "^{{{}}}", &text[st..i]);
        } else if c == '*' {
            out.push_str("\\,");
            i += 1;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn num(x: f64) -> String {
    number_tex(&format!("{x:?}"))
}

/// The reachability element's label `ϑ` for the safety task.
fn element(l: &Loaded) -> String {
    let s = &l.case.safety;
    format!(
        "$({}, \\{{{}\\}}, {})$",
        s.initial,
        s.unsafe_regions.join(", "),
        s.horizon
    )
}

/// Both tables as a LaTeX fragment (needs `booktabs`).
pub fn tables(l: &Loaded) -> String {
    let mut t = String::new();
    let el = element(l);
    table_1(&mut t, l, &el);
    table_2(&mut t, l, &el);
    t
}

/// Table 1: per class, the certificate, controller and constants.
fn table_1(t: &mut String, l: &Loaded, el: &str) {
    let _ = writeln!(
        t,
        "% Generated by smallgain from {}. Coefficients at full precision: exactly the verified\n\
         % certificate text of report.json (no rounding), in the centred coordinates z it was\n\
         % proved in where it has a centring (the rounded user-unit expansion is not printed).\n\
         % Table 1 layout of the paper; one row per class of identical subsystems.",
        l.report.case()
    );
    t.push_str("\\begin{table*}[t]\n\\footnotesize\n\\caption{CSBC, controller, and parameters obtained for the reachability element $\\vartheta$, per class of identical subsystems.}\n\\begin{tabular}{@{}ccp{14em}p{8em}ccccccc@{}}\n\\toprule\n");
    t.push_str("$\\vartheta$ & class (members) & $\\mathcal B_i$ & $\\nu_{i\\vartheta}$ & $\\eta_i$ & $\\beta_i$ & $c_i$ & $\\alpha_i(s)$ & $\\kappa_i(s)$ & $\\rho_i(s)$ & status \\\\\n\\midrule\n");
    for (k, (c, r)) in l.classes.iter().zip(&l.reports).enumerate() {
        match &r.outcome {
            SynthesisOutcome::Verified { certificate: cert }
            | SynthesisOutcome::Unverified {
                certificate: cert, ..
            } => {
                let status = if matches!(r.outcome, SynthesisOutcome::Verified { .. }) {
                    "verified"
                } else {
                    "FAILED verification"
                };
                let u: Vec<String> = cert
                    .controller_text
                    .iter()
                    .map(|u| format!("${}$", poly_tex(u, "i")))
                    .collect();
                let _ = writeln!(
                    t,
                    "{el} & {k} ({}) & ${}$ & {} & ${}$ & ${}$ & ${}$ & ${}\\,s$ & ${}\\,s$ & ${}\\,s$ & {status} \\\\",
                    c.members.len(),
                    barrier_tex(cert, "i"),
                    u.join("; "),
                    num(cert.eta),
                    num(cert.beta),
                    num(cert.max_form.c),
                    num(cert.alpha),
                    num(cert.max_form.kappa),
                    num(cert.max_form.rho),
                );
            }
            SynthesisOutcome::NoCertificate { reason } => {
                let _ = writeln!(
                    t,
                    "{el} & {k} ({}) & \\multicolumn{{9}}{{l}}{{no certificate: {}}} \\\\",
                    c.members.len(),
                    reason.replace('_', "\\_").replace('%', "\\%")
                );
            }
        }
    }
    t.push_str("\\bottomrule\n\\end{tabular}\n\\end{table*}\n\n");
}

/// Table 2: the network (the paper's composition, not proved) and the proved bound.
fn table_2(t: &mut String, l: &Loaded, el: &str) {
    let proved = l.report.lower_bound();
    let paper = l.report.as_safety().map(|r| &r.bound.paper_theorem_4_2);
    let upper = l.report.as_safety().map_or(1.0, |r| r.bound.upper_bound);
    t.push_str("% Table 2 layout of the paper. The paper's Theorem 4.2 composition is NOT proved (its proof\n% uses E[max_i B_i] <= max_i E[B_i], false for independent noise); the proved bound is the\n% last column (union bound over subsystems for `any` unsafe regions, see report.md).\n");
    t.push_str("\\begin{table*}[t]\n\\footnotesize\n\\centering\n\\caption{CBC, controller, and probabilistic guarantees for the interconnected system. Columns $\\eta$ to $\\varkappa_{\\vartheta}$: the paper's Theorem~4.2 composition (not proved); last column: the proved bound.}\n\\begin{tabular}{@{}cp{15em}p{10em}cccccc@{}}\n\\toprule\n");
    t.push_str("$\\vartheta$ & $\\mathcal B(x)$ & $\\nu_{\\vartheta}(x)$ & $\\eta$ & $\\beta$ & $c$ & $\\kappa(s)$ & $\\varkappa_{\\vartheta}$ (Thm 4.2) & proved $P(\\text{violate}) \\le$ \\\\\n\\midrule\n");
    let first_cert = l.reports.iter().find_map(|r| r.outcome.certificate());
    let (bx, ux) = match first_cert {
        Some(c) if l.classes.len() == 1 => (
            match barrier_tex_parts(c, "i") {
                (b, Some(m)) => format!("$\\max_i \\{{{b}\\}}$, ${m}$"),
                (b, None) => format!("$\\max_i \\{{{b}\\}}$"),
            },
            format!(
                "$[{}]_{{i=1}}^{{{}}}$",
                c.controller_text
                    .iter()
                    .map(|u| poly_tex(u, "i"))
                    .collect::<Vec<_>>()
                    .join("; "),
                l.case.network.count
            ),
        ),
        _ => (
            "$\\max_i \\varrho_i^{-1}\\mathcal B_i(x_i)$ (Table 1)".to_string(),
            "$[\\nu_{i\\vartheta}(x_i)]_i$ (Table 1)".to_string(),
        ),
    };
    match paper {
        Some(Ok(p)) => {
            let _ = writeln!(
                t,
                "{el} & {bx} & {ux} & ${}$ & ${}$ & ${}$ & ${}\\,s$ & ${}$ & ${}$ \\\\",
                num(p.eta),
                num(p.beta),
                num(p.c),
                num(p.kappa),
                num(p.bound.value),
                num(upper)
            );
        }
        _ => {
            // As before the typed report: the cell reads "not formed", without the reason.
            let why = "not formed";
            let _ = writeln!(
                t,
                "{el} & {bx} & {ux} & \\multicolumn{{5}}{{l}}{{Thm 4.2 not formed: {}}} & ${}$ \\\\",
                why.replace('_', "\\_"),
                num(upper)
            );
        }
    }
    let _ = writeln!(
        t,
        "\\bottomrule\n\\end{{tabular}}\n\\end{{table*}}\n% proved: P(satisfy) >= {proved:?}"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_text_to_latex() {
        assert_eq!(
            poly_tex("0.5*T^2 - 4.7e-7*T*theta + 298.5", "i"),
            "0.5\\,T_{i}^{2} - 4.7 \\times 10^{-7}\\,T_{i}\\,\\theta_{i} + 298.5"
        );
        assert_eq!(poly_tex("x1^10", ""), "\\mathrm{x1}^{10}");
    }
}
