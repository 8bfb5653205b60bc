//! `smallgain csbc`: synthesise and verify a control sub-barrier certificate (Definition 3.2,
//! Lemma 6.1) for one subsystem or all of them, and print it (text or JSON).

use crate::case_input::{load_with_settings, BadInput};
use crate::exit::Outcome;
use crate::options::{CsbcOptions, Which};
use smallgain_barrier::forms::tube::TubeProof;
use smallgain_barrier::{
    Certificate, CertificateMethod, SubsystemJob, SynthesisOutcome, SynthesisReport,
};

/// A certificate's form and what it means, as the first lines of `csbc` and `run` name it.
pub fn form_meaning(cert: &Certificate) -> (&'static str, &'static str) {
    match cert.method {
        CertificateMethod::Tube => (
            "tube",
            "an invariant box proved by interval arithmetic, plus the Gaussian tail of the noise \
             draws; no barrier polynomial",
        ),
        CertificateMethod::Exp => (
            "exp",
            "the barrier B(x) = exp(q(x)), decrease proved with the closed-form Gaussian MGF; \
             Theorem 3.3 bound",
        ),
        CertificateMethod::Sos => (
            "sos",
            "a polynomial barrier B(x) from the SOS program (Lemma 6.1); Theorem 3.3 bound",
        ),
        CertificateMethod::Cegis => (
            "cegis",
            "a polynomial barrier B(x) from counterexample-guided synthesis, proved by interval \
             arithmetic; Theorem 3.3 bound",
        ),
        CertificateMethod::Grid => (
            "grid",
            "a time-varying table B_k(cell) over a grid of cells, the worst-case dynamic \
             programme proved cell by cell by interval arithmetic; bound max of B_0 on X0; no \
             barrier polynomial",
        ),
    }
}

/// The `form:` line of one outcome.
fn form_line(outcome: &SynthesisOutcome) -> String {
    match outcome {
        SynthesisOutcome::Verified { certificate: c }
        | SynthesisOutcome::Unverified { certificate: c, .. } => {
            let (name, meaning) = form_meaning(c);
            format!("{name} = {meaning}")
        }
        SynthesisOutcome::NoCertificate { .. } => "none (no certificate)".into(),
    }
}

/// `run`'s lines naming the classes' forms: per form, how many classes and what it means.
pub fn forms_summary(reports: &[SynthesisReport]) -> Vec<String> {
    let mut seen: Vec<(String, usize)> = Vec::new();
    for r in reports {
        let line = form_line(&r.outcome);
        match seen.iter_mut().find(|(l, _)| *l == line) {
            Some((_, n)) => *n += 1,
            None => seen.push((line, 1)),
        }
    }
    seen.into_iter()
        .map(|(line, n)| {
            let (name, meaning) = line.split_once(" = ").unwrap_or((&line, ""));
            let classes = if n == 1 { "class" } else { "classes" };
            if meaning.is_empty() {
                format!("{name} ({n} {classes})")
            } else {
                format!("{name} ({n} {classes}): {meaning}")
            }
        })
        .collect()
}

/// A grid certificate as text: the grid, the controller and the bound (the table itself is in
/// the JSON output and in report.json).
fn print_grid(
    r: &SynthesisReport,
    cert: &Certificate,
    g: &smallgain_barrier::forms::grid::GridTable,
) {
    let axes: Vec<String> = g
        .states
        .iter()
        .zip(&g.cuts)
        .map(|(x, c)| {
            format!(
                "{x} in [{}, {}] in {} cells",
                c[0],
                c[c.len() - 1],
                c.len() - 1
            )
        })
        .collect();
    println!("  grid:        {}", axes.join(", "));
    println!(
        "  table:       B_k(cell) for k = 0..{} (log10 values; in the JSON output)",
        g.horizon
    );
    for u in &cert.controller_text {
        println!("  u(x)        = {u}");
    }
    println!(
        "  bound:       {:.6e} (log10 {:.3}) = max of B_0 over the cells meeting X0",
        cert.bound.value, g.log10_bound
    );
    for c in &cert.verification.conditions {
        println!("  proved:      {}", c.name);
    }
    println!(
        "  time:        {:.1} ms synthesis and proof",
        r.synthesis_seconds * 1e3
    );
}

/// The status of a verified certificate: never a bare "VERIFIED" beside a trivial bound (a
/// certificate whose bound is 1 proves nothing about `P(violation)`).
pub fn verified_status(bound: f64) -> String {
    if bound >= 1.0 {
        "VERIFIED certificate, but its bound is TRIVIAL (1): it proves nothing about \
         P(violation); `smallgain run --diagnose` names the cause"
            .into()
    } else {
        "VERIFIED certificate".into()
    }
}

/// A verified certificate's word in a progress line: `verified`, or `verified, trivial bound
/// 1` (never `verified` alone beside a bound of 1).
pub fn verified_word(bound: f64) -> &'static str {
    if bound >= 1.0 {
        "verified, but TRIVIAL (bound 1)"
    } else {
        "verified"
    }
}

/// One subsystem's result as text. `coupled`: the subsystem has internal inputs (without, the
/// `|w|` term, the max form and the gain `ρ/α` mean nothing and are not printed).
fn print_report(r: &SynthesisReport, coupled: bool) {
    println!("subsystem {}:", r.subsystem);
    println!("  form:        {}", form_line(&r.outcome));
    let cert = match &r.outcome {
        SynthesisOutcome::Verified { certificate } => {
            println!("  status:      {}", verified_status(r.outcome.bound()));
            certificate
        }
        SynthesisOutcome::Unverified {
            certificate,
            reason,
        } => {
            println!("  status:      UNVERIFIED — the solver's certificate failed: {reason}");
            println!("               it is not used for any bound (bound = 1)");
            certificate
        }
        SynthesisOutcome::NoCertificate { reason } => {
            println!("  status:      NO CERTIFICATE — {reason}");
            println!("  bound:       1 (trivial)");
            println!(
                "  time:        {:.1} ms, {} SDP solves",
                r.synthesis_seconds * 1e3,
                r.solves
            );
            return;
        }
    };
    if let Some(t) = cert
        .tube
        .as_ref()
        .filter(|_| cert.method == CertificateMethod::Tube)
    {
        print_tube(r, cert, t);
        return;
    }
    if let Some(g) = cert
        .grid
        .as_ref()
        .filter(|_| cert.method == CertificateMethod::Grid)
    {
        print_grid(r, cert, g);
        return;
    }
    crate::report::barrier_text::print_barrier(cert);
    for u in &cert.controller_text {
        println!("  u(x)        = {u}");
    }
    let s = cert.sum_form;
    println!(
        "  eta = {:.6e}  beta = {}{}",
        cert.eta,
        cert.beta,
        if coupled {
            format!("  alpha = {:.6e}", cert.alpha)
        } else {
            String::new()
        }
    );
    if !coupled {
        println!(
            "  sum form:   E[B(x+)] <= {:.6}·B + {:.6e}",
            s.kappa_bar, s.c_bar
        );
    } else {
        print_coupling(cert);
    }
    println!(
        "  bound (Thm 3.3, {}): P(reach unsafe) <= {:.6e}",
        cert.bound.case, cert.bound.value
    );
    print_evidence(r, cert);
}

/// The sum form with its `|w|` term, the max form and the gain of a coupled subsystem.
fn print_coupling(cert: &Certificate) {
    let (s, m) = (cert.sum_form, cert.max_form);
    println!(
        "  sum form:   E[B(x+)] <= {:.6}·B + {:.6e}·|w|^2 + {:.6e}",
        s.kappa_bar, s.rho_bar, s.c_bar
    );
    println!(
        "  max form:   kappa = {:.6}, rho = {:.6e}, c = {:.6e}  ({} conversion, pi = {:.4}, delta = {:.4e}{})",
        m.kappa,
        m.rho,
        m.c,
        m.conversion,
        m.pi,
        m.delta_bar,
        m.pi_bar.map(|p| format!(", pi_bar = {p:.3}")).unwrap_or_default()
    );
    println!("  gain rho/alpha = {:.6}", cert.gain);
}

/// The solver's evidence, the verification and the timing.
fn print_evidence(r: &SynthesisReport, cert: &Certificate) {
    println!(
        "  solver:     {} (min Gram eig {:.2e}, projected residual {:.2e})",
        cert.solver.status, cert.solver.min_gram_eigenvalue, cert.solver.max_projected_residual
    );
    println!("  verification ({:.2} s):", cert.verification.seconds);
    for c in &cert.verification.conditions {
        println!(
            "    {:<14} {}  sampled min {:+.3e}  proved lower bound {}",
            c.name,
            if c.proved { "proved " } else { "FAILED " },
            c.sampled_min,
            c.proved_lower_bound
                .map(|v| format!("{v:+.3e}"))
                .unwrap_or_else(|| "-".into())
        );
    }
    println!(
        "  time:       synthesis {:.1} ms ({} SDP solves), verification {:.1} ms",
        r.synthesis_seconds * 1e3,
        r.solves,
        r.verification_seconds * 1e3
    );
}

/// A tube certificate: the invariant box, the noise radius and the tail bound (it has no
/// barrier polynomial).
fn print_tube(r: &SynthesisReport, cert: &Certificate, t: &TubeProof) {
    for (x, lo, hi) in &t.tube {
        println!("  box:         {x} in [{lo}, {hi}]");
    }
    for u in &cert.controller_text {
        println!("  u(x)        = {u}");
    }
    println!(
        "  noise:       within {} standard deviations, {} draws over the horizon, P(|s| > r) <= {:.3e}",
        t.radius, t.draws, t.tail
    );
    println!(
        "  bound ({}): P(reach unsafe) <= {:.6e}",
        cert.bound.case, cert.bound.value
    );
    println!("  verification ({:.2} s):", cert.verification.seconds);
    for c in &cert.verification.conditions {
        println!(
            "    {:<14} {}",
            c.name,
            if c.proved { "proved " } else { "FAILED " }
        );
    }
    println!(
        "  time:       synthesis {:.1} ms, verification {:.1} ms",
        r.synthesis_seconds * 1e3,
        r.verification_seconds * 1e3
    );
}

/// The first line of `csbc`'s text: the forms the portfolio tries.
fn forms_tried(names: &[String]) -> String {
    if names.is_empty() {
        "forms tried: the default portfolio (tube, exp where cheap, sos), cheapest first; the \
         smallest verified bound is kept"
            .into()
    } else {
        format!(
            "forms tried: {}, cheapest first; the smallest verified bound is kept",
            names.join(", ")
        )
    }
}

/// `0-3, 7, 9-12`: ascending indices as ranges.
fn ranges(members: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < members.len() {
        let mut j = i;
        while j + 1 < members.len() && members[j + 1] == members[j] + 1 {
            j += 1;
        }
        parts.push(if j == i {
            members[i].to_string()
        } else {
            format!("{}-{}", members[i], members[j])
        });
        i = j + 1;
    }
    parts.join(", ")
}

/// What one certificate covers: `subsystem 4` or `subsystems 0-999 (1000 identical)`.
fn covers(members: &[usize]) -> String {
    match members {
        [one] => format!("subsystem {one}"),
        _ => format!(
            "subsystems {} ({} identical)",
            ranges(members),
            members.len()
        ),
    }
}

/// `smallgain csbc`.
pub fn csbc(o: &CsbcOptions) -> anyhow::Result<Outcome> {
    let json = o.json;
    let all = o.which == Which::All;
    let mut input = load_with_settings(o.case.as_deref(), o.method)?;
    input.restrict_forms(o.method, o.forms.as_deref())?;
    let (case, settings) = (&input.case, &input.settings);
    if !json {
        println!("{}", forms_tried(&case.synthesis.forms));
    }
    // Per index solved: the subsystems its certificate covers.
    let groups: Vec<(usize, Vec<usize>)> = match o.which {
        Which::All => smallgain_compose::classes(case)
            .map_err(|e| BadInput::new(format!("network: {e}")))?
            .into_iter()
            .map(|c| (c.representative, c.members))
            .collect(),
        Which::One(subsystem) if subsystem >= case.network.count => {
            return Err(BadInput::new(format!(
                "--subsystem {subsystem}: the network has {} subsystems (0..{})",
                case.network.count,
                case.network.count - 1
            ))
            .into());
        }
        Which::One(subsystem) => vec![(subsystem, vec![subsystem])],
    };
    let mut reports = Vec::new();
    for (i, members) in &groups {
        let i = *i;
        let r = SubsystemJob::from_case(case, i, settings)
            .solve()
            .map_err(|e| BadInput::new(format!("{}: {e}", input.shown)))?;
        if !json {
            print_report(&r, !case.subsystem.internal_inputs.is_empty());
            if all {
                println!("  covers:     {}", covers(members));
            }
        } else if all {
            // Progress for long --all runs goes to stderr, so stdout stays pure JSON.
            let what = match &r.outcome {
                SynthesisOutcome::Verified { .. } => verified_word(r.outcome.bound()),
                SynthesisOutcome::Unverified { .. } => "UNVERIFIED",
                SynthesisOutcome::NoCertificate { .. } => "no certificate",
            };
            eprintln!(
                "[{}/{}] subsystem {i}: {what}, bound {:.3e}, {:.0} ms; covers {}",
                reports.len() + 1,
                groups.len(),
                r.outcome.bound(),
                (r.synthesis_seconds + r.verification_seconds) * 1e3,
                covers(members)
            );
        }
        reports.push(r);
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    } else if all {
        let v = reports
            .iter()
            .filter(|r| matches!(r.outcome, SynthesisOutcome::Verified { .. }))
            .count();
        let worst = reports
            .iter()
            .map(|r| r.outcome.bound())
            .fold(0.0, f64::max);
        println!(
            "{v}/{} verified certificates ({} classes of identical subsystems, {} subsystems); \
             worst subsystem bound {worst:.3e}",
            reports.len(),
            groups.len(),
            case.network.count
        );
    }
    Ok(Outcome::of_reports(&reports))
}
