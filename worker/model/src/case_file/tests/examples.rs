//! Whole examples, the documentation's examples, loading, and the error format.

use super::*;

#[test]
fn base_parses() {
    let c = ok(BASE);
    assert_eq!(c.network.count, 3);
    assert_eq!(c.subsystem.states, vec!["x"]);
    assert_eq!(c.regions[0].quantifier, Quantifier::All);
    assert_eq!(c.synthesis, SynthesisOptions::default());
    assert!(c.subsystem.internal_input_set.is_none());
}

#[test]
fn room_example_is_the_paper_case() {
    let c = ok(ROOM);
    assert_eq!(c.network.count, 1000);
    assert_eq!(c.network.topology, Topology::Ring);
    let s = &c.subsystem;
    assert_eq!(s.states, vec!["T"]);
    assert_eq!(s.inputs, vec!["u"]);
    assert_eq!(s.internal_inputs, vec!["w1", "w2"]);
    assert_eq!(s.parameters["eps"], 0.005);
    assert_eq!(s.parameters["TE"], -15.0);
    assert_eq!(
        s.noise,
        vec![("s".to_string(), Distribution::StandardNormal)]
    );
    assert_eq!(
        s.state_set.boxes[0].get("T"),
        Some(Interval { lo: 1.0, hi: 50.0 })
    );
    assert_eq!(s.input_set.get("u"), Some(Interval { lo: 0.0, hi: 1.0 }));
    let names: Vec<_> = c.regions.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["p0", "p1", "p2"]);
    let q: Vec<_> = c.regions.iter().map(|r| r.quantifier).collect();
    assert_eq!(q, [Quantifier::All, Quantifier::Any, Quantifier::Any]);
    assert_eq!(
        c.regions[0].set.boxes[0].get("T"),
        Some(Interval { lo: 19.5, hi: 20.0 })
    );
    assert_eq!(c.safety.initial, "p0");
    assert_eq!(c.safety.unsafe_regions, ["p1", "p2"]);
    assert_eq!(c.safety.horizon, 10);
    assert_eq!(c.synthesis.method, ControllerMethod::Search);
    assert_eq!(
        c.synthesis.controller_text.as_deref(),
        Some(&["-0.012*T + 0.8".to_string()][..])
    );
    // The dynamics at T = 20, u = 0.5, w = 20, s = 0.
    let v = c.subsystem.dynamics[0]
        .eval(&|n| match n {
            "T" | "w1" | "w2" => Some(20.0),
            "u" => Some(0.5),
            "s" => Some(0.0),
            p => c.subsystem.parameters.get(p).copied(),
        })
        .unwrap();
    let want = (1.0 - 0.01 - 0.06) * 20.0 + 0.145 * 0.5 * 25.0 + 0.005 * 40.0 - 0.9;
    assert!((v - want).abs() < 1e-12);
    // No heterogeneity: every room has the nominal parameters.
    assert_eq!(c.parameters_for(999), c.subsystem.parameters);
}

#[test]
fn spec_examples_parse_and_derive_a_safety_task() {
    let k = ok(KURAMOTO_SPEC);
    let sp = k.spec.as_ref().expect("spec");
    assert_eq!(sp.horizon, 7);
    assert_eq!(sp.initial, ["p1", "p4"]);
    assert_eq!(sp.dfa.alphabet.last().map(String::as_str), Some("else"));
    // No [safety]: csbc certifies the first partition set, γ(q0, ·) from p1.
    assert_eq!(k.safety.initial, "p1");
    assert_eq!(k.safety.unsafe_regions, ["p0", "p2"]);
    assert_eq!(k.safety.horizon, 6);
    let r = ok(ROOM_SPEC);
    let sp = r.spec.as_ref().expect("spec");
    assert_eq!(sp.source, "inline");
    assert!(sp.dfa.accepts(&[0, 3, 0]));
    assert!(!sp.dfa.accepts(&[0, 1]));
    assert_eq!(r.safety.horizon, 9);
    // [safety] without [spec] is still required.
    let e = err(&ROOM.replace("[safety]", "[safetx]"));
    assert!(e.to_string().contains("safety"), "{e}");
    // An LTLf error points into the formula.
    let bad = KURAMOTO_SPEC.replace("G !(p3 | p5)", "G !(p3 | p5");
    let e = err(&bad);
    let line = line_of(&bad, "ltlf =");
    assert_eq!(e.line(), Some(line), "{e}");
    assert_eq!(e.key(), Some("spec.ltlf"), "{e}");
}

#[test]
fn other_examples_parse() {
    let h = ok(ROOM_HET);
    assert_eq!(h.network.count, 100);
    assert_eq!(h.heterogeneity.draws.len(), 3);
    assert_eq!(h.heterogeneity.draws["mu"], Draw::ScaleUniform(0.9, 1.1));
    let k = ok(KURAMOTO);
    assert_eq!(k.network.topology, Topology::Complete);
    assert_eq!(
        k.subsystem.uncertain,
        vec![(
            "d".to_string(),
            Interval {
                lo: -99.0,
                hi: 99.0
            }
        )]
    );
    assert!(k.subsystem.internal_inputs.is_empty() && k.subsystem.outputs.is_empty());
    assert_eq!(k.regions.len(), 6);
    assert_eq!(k.safety.initial, "p1");
    assert_eq!(k.safety.unsafe_regions, ["p0", "p2"]);
    assert_eq!(k.safety.horizon, 7);
    assert_eq!(k.synthesis.barrier_degree, 4);
    let top = k.regions[5].set.boxes[0].get("theta").unwrap().hi;
    assert_eq!(top, 2.0 * std::f64::consts::PI);
    let inf = ok(INFEASIBLE);
    assert_eq!(inf.regions[1].set.boxes[0].get("T").unwrap().hi, 19.7);
}

#[test]
fn load_reads_files_and_reports_io_errors() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    for f in [
        "room.toml",
        "room-heterogeneous.toml",
        "kuramoto.toml",
        "infeasible.toml",
    ] {
        load(&dir.join(f)).unwrap_or_else(|e| panic!("{e}"));
    }
    let missing = dir.join("no-such-case.toml");
    let e = load(&missing).unwrap_err();
    assert!(matches!(e, CaseError::Io { .. }));
    assert!(e.to_string().contains("no-such-case.toml"), "{e}");
    assert_eq!(e.line(), None);
}

#[test]
fn display_format() {
    let text = edit("count = 3", "count = 0");
    let e = err(&text);
    assert_eq!(
        e.to_string(),
        "t.toml:4:9: key `network.count`: expected a positive integer number of \
         subsystems, found 0"
    );
    assert_eq!(e.column(), Some(9));
    assert_eq!(e.file(), "t.toml");
    assert!(e.message().starts_with("expected a positive integer"));
}

#[test]
fn toml_syntax_error() {
    let text = edit("horizon = 5", "horizon = = 5");
    let e = check(&text, line_of(BASE, "horizon"), "", &["TOML syntax error"]);
    assert_eq!(e.column(), Some(11), "{e}");
    // A duplicate key is a TOML error too, at the second occurrence.
    let text = edit("horizon = 5", "horizon = 5\nhorizon = 6");
    check(&text, line_of(BASE, "horizon") + 1, "", &["duplicate key"]);
}
#[test]
fn doc_examples_parse() {
    let doc = include_str!("../../../../../docs/case-format.md");
    let blocks: Vec<&str> = doc
        .split("```toml\n")
        .skip(1)
        .filter_map(|b| b.split("```").next())
        .collect();
    assert_eq!(blocks.len(), 2);
    for b in &blocks {
        ok(b);
    }
    let two = ok(blocks[1]);
    assert_eq!(two.network.topology, Topology::Grid2d { rows: 4, cols: 4 });
    assert_eq!(two.subsystem.state_set.boxes.len(), 2);
    assert_eq!(two.subsystem.noise.len(), 2);
    assert_eq!(two.regions[1].quantifier, Quantifier::Any);
    assert_eq!(two.parameters_for(1)["dt"], 0.04);
}
