//! Specifications end to end through the real binary: the room spec (inline DFA) and the
//! Kuramoto spec (LTLf) through `smallgain run` and `smallgain verify`, tampering, and located
//! errors for bad DFA / HOA / MONA / LTLf input.

use crate::common::*;

fn run(case: &str, extra: &[&str]) -> (tempfile::TempDir, std::process::Output, serde_json::Value) {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_string_lossy().into_owned();
    let mut args = vec!["run", case, "--out", &out];
    args.extend_from_slice(extra);
    let o = smallgain(&args);
    let text = std::fs::read_to_string(dir.path().join("report.json"))
        .unwrap_or_else(|e| panic!("report.json ({e}): {}\n{}", stdout(&o), stderr(&o)));
    let v = serde_json::from_str(&text).expect("JSON");
    (dir, o, v)
}

fn verify(dir: &tempfile::TempDir) -> std::process::Output {
    let f = dir.path().join("report.json");
    smallgain(&["verify", &f.to_string_lossy()])
}

#[test]
fn room_spec_runs_and_verifies_and_tampering_is_caught() {
    // The paper's method alone: the tube form would prove a lower bound of 1, above any
    // tampered claim below.
    let (dir, o, r) = run("examples/room-spec.toml", &["--forms", "sos"]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let spec = &r["spec"];
    // The paper's decomposition: R^{p0}_M = {(q0, q1, q2)}, one element (q0, q1, q2, 9).
    let runs = spec["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 1);
    assert_eq!(runs[0]["states"], serde_json::json!(["q0", "q1", "q2"]));
    assert_eq!(runs[0]["word"][0], serde_json::json!(["p0"]));
    let els = spec["elements"].as_array().expect("elements");
    assert_eq!(els.len(), 1);
    assert_eq!(els[0]["horizon"], 9);
    assert_eq!(
        spec["partition_sets"][0]["targets"],
        serde_json::json!(["p1", "p2"])
    );
    assert_eq!(spec["partition_sets"][0]["classes"][0]["members"], 1000);
    assert!(spec["switching_automaton"]["modes"]
        .as_array()
        .is_some_and(|m| m.len() == 1));
    let l = &spec["initial_labels"][0];
    assert_eq!(l["upper_bound_dp"], l["upper_bound_enumerated"]);
    let v = verify(&dir);
    assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
    // A claimed lower bound above the recomputed one is caught.
    let f = dir.path().join("report.json");
    let mut t: serde_json::Value = r.clone();
    t["lower_bound"] = serde_json::json!(0.5);
    t["spec"]["initial_labels"][0]["lower_bound"] = serde_json::json!(0.5);
    std::fs::write(&f, serde_json::to_string(&t).expect("json")).expect("write");
    let v = verify(&dir);
    assert_eq!(v.status.code(), Some(4), "{}", stdout(&v));
    assert!(stdout(&v).contains("FAILED"), "{}", stdout(&v));
    // So is a changed horizon.
    let mut t = r.clone();
    t["spec"]["elements"][0]["horizon"] = serde_json::json!(3);
    std::fs::write(&f, serde_json::to_string(&t).expect("json")).expect("write");
    let v = verify(&dir);
    assert_eq!(v.status.code(), Some(4), "{}", stdout(&v));
}

#[test]
fn kuramoto_spec_end_to_end() {
    let (dir, o, r) = run("examples/kuramoto-spec.toml", &[]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let spec = &r["spec"];
    assert_eq!(spec["horizon"], 7);
    assert_eq!(r["network"]["count"], 100);
    // R^{p1}_M and R^{p4}_M: one run of three states each; elements (q0, ·, sink, 6).
    let els = spec["elements"].as_array().expect("elements");
    assert_eq!(els.len(), 2);
    assert!(els.iter().all(|e| e["horizon"] == 6), "{els:?}");
    let parts = spec["partition_sets"].as_array().expect("partition sets");
    let targets: Vec<&serde_json::Value> = parts.iter().map(|p| &p["targets"]).collect();
    assert!(
        targets.contains(&&serde_json::json!(["p0", "p2"])),
        "{targets:?}"
    );
    assert!(
        targets.contains(&&serde_json::json!(["p3", "p5"])),
        "{targets:?}"
    );
    let bound = |label: &str| {
        spec["initial_labels"]
            .as_array()
            .expect("labels")
            .iter()
            .find(|l| l["label"] == label)
            .and_then(|l| l["lower_bound"].as_f64())
            .expect("bound")
    };
    // The paper reports >= 0.94 from X^1 and >= 0.90 from X^4.
    assert!(bound("p1") >= 0.94, "{}", bound("p1"));
    assert!(bound("p4") >= 0.90, "{}", bound("p4"));
    let v = verify(&dir);
    assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
}

fn check_with_spec(spec: &str, files: &[(&str, &str)]) -> (i32, String, String) {
    let dir = tempfile::tempdir().expect("tmp");
    let text = std::fs::read_to_string(root().join("examples/room.toml")).expect("example");
    let i = text.find("[safety]").expect("safety");
    let j = text.find("[synthesis]").expect("synthesis");
    let case = format!("{}{spec}\n\n{}", &text[..i], &text[j..]);
    for (name, body) in files {
        std::fs::write(dir.path().join(name), body).expect("write");
    }
    let path = write_case(&dir, "bad.toml", &case);
    let o = smallgain(&["check", &path]);
    (o.status.code().unwrap_or(-1), stdout(&o), stderr(&o))
}

#[test]
fn spec_inputs_validate_and_report_labels() {
    let (code, out, err) = check_with_spec(
        "[spec]\nltlf = \"p0 & G !(p1 | p2)\"\nhorizon = 10\ninitial = [\"p0\"]",
        &[],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("1 reachability element(s)"), "{out}");
    assert!(out.contains("`else` (no region)"), "{out}");
    let hoa = "HOA: v1\nStates: 3\nStart: 0\nAP: 3 \"p0\" \"p1\" \"p2\"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0] 1\n[!0] 2\nState: 1 {0}\n[!1&!2] 1\n[1|2] 2\nState: 2\n[t] 2\n--END--\n";
    let (code, out, err) = check_with_spec(
        "[spec]\nhoa = \"room.hoa\"\nhorizon = 10\ninitial = [\"p0\"]",
        &[("room.hoa", hoa)],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("1 reachability element(s)"), "{out}");
    // Real `mona -w` output (examples/spec/room.mona.txt, from an m2l-str program).
    let mona =
        std::fs::read_to_string(root().join("examples/spec/room.mona.txt")).expect("fixture");
    let (code, out, err) = check_with_spec(
        "[spec]\nmona = \"room.mona.txt\"\nhorizon = 10\ninitial = [\"p0\"]",
        &[("room.mona.txt", &mona)],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("DFA of 3 states"), "{out}");
    assert!(out.contains("1 reachability element(s)"), "{out}");
}

#[test]
fn the_four_inputs_give_the_same_room_decomposition() {
    // Inline DFA (room-spec.toml), LTLf, HOA and MONA files: the same runs, elements, bounds.
    let text = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("example");
    let i = text.find("dfa = {").expect("inline dfa");
    let j = text[i..].find("] }").expect("end") + i + 3;
    let dir = tempfile::tempdir().expect("tmp");
    for f in ["room.hoa", "room.mona.txt"] {
        std::fs::copy(root().join("examples/spec").join(f), dir.path().join(f)).expect("copy");
    }
    let mut elements = Vec::new();
    for src in [
        &text[i..j],
        "ltlf = \"p0 & G !(p1 | p2)\"",
        "hoa = \"room.hoa\"",
        "mona = \"room.mona.txt\"",
    ] {
        let case = write_case(
            &dir,
            "case.toml",
            &format!("{}{src}{}", &text[..i], &text[j..]),
        );
        let out = dir.path().join("out");
        let o = smallgain(&["run", &case, "--out", &out.to_string_lossy()]);
        assert_eq!(o.status.code(), Some(0), "{src}: {}", stderr(&o));
        let r: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("report.json")).expect("report"),
        )
        .expect("json");
        let e = &r["spec"]["elements"];
        elements.push((
            e.as_array().map(|a| a.len()),
            e[0]["horizon"].clone(),
            r["spec"]["initial_labels"][0]["upper_bound_dp"].clone(),
        ));
    }
    assert!(elements.windows(2).all(|w| w[0] == w[1]), "{elements:?}");
}

/// (spec section, side files, needles the error must contain).
type BadSpec<'a> = (&'a str, &'a [(&'a str, &'a str)], &'a [&'a str]);

#[test]
fn bad_spec_input_gets_located_errors() {
    let cases: [BadSpec; 8] = [
        (
            "[spec]\nltlf = \"p0 & G !(p1 | \"\nhorizon = 10\ninitial = [\"p0\"]",
            &[],
            &["bad.toml:", "spec.ltlf", "LTLf: expected an operand"],
        ),
        (
            "[spec]\nltlf = \"p0 & G !(p1 | p7)\"\nhorizon = 10\ninitial = [\"p0\"]",
            &[],
            &["bad.toml:", "`p7` is no region"],
        ),
        (
            "[spec]\nltlf = \"p0 & false\"\nhorizon = 10\ninitial = [\"p0\"]",
            &[],
            &["no accepting state is reachable"],
        ),
        (
            "[spec]\nhorizon = 10\ninitial = [\"p0\"]\ndfa = { states = [\"a\", \"b\"], initial = \"a\", accepting = [\"b\"], transitions = [[\"a\", \"p0\", \"b\"], [\"a\", \"p0\", \"a\"]] }",
            &[],
            &["bad.toml:", "non-deterministic transition"],
        ),
        (
            "[spec]\nhorizon = 10\ninitial = [\"p0\"]\ndfa = { states = [\"a\", \"b\"], initial = \"a\", accepting = [\"b\"], transitions = [[\"a\", \"p9\", \"b\"]] }",
            &[],
            &["bad.toml:", "label \"p9\" is no region"],
        ),
        (
            "[spec]\nhorizon = 10\ninitial = [\"p0\"]\ndfa = { states = [\"a\", \"b\"], initial = \"a\", accepting = [\"b\"], transitions = [[\"a\", \"p0\", \"a\"]] }",
            &[],
            &["no accepting state is reachable"],
        ),
        (
            "[spec]\nhoa = \"x.hoa\"\nhorizon = 10\ninitial = [\"p0\"]",
            &[("x.hoa", "HOA: v1\nStart: 0\nAP: 1 \"p0\"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0 {0}\n[0 1\n--END--\n")],
            &["x.hoa:7:", "expected `]`"],
        ),
        (
            "[spec]\nmona = \"x.mona\"\nhorizon = 10\ninitial = [\"p0\"]",
            &[("x.mona", "DFA for formula with free variables: P0 Q\nInitial state: 0\n")],
            &["x.mona:1:", "free variable `Q` is no region"],
        ),
    ];
    for (spec, files, needles) in cases {
        let (code, out, err) = check_with_spec(spec, files);
        assert_eq!(code, 2, "{spec}\n{out}\n{err}");
        for n in needles {
            assert!(err.contains(n), "{spec}: `{n}` not in: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn spec_runs_use_the_worker_pool_the_cache_and_write_the_evidence() {
    let tmp = tempfile::tempdir().expect("tmp");
    let cache = tmp.path().join("cache");
    let cache = cache.to_string_lossy();
    let run_into = |name: &str, extra: &[&str]| {
        let out = tmp.path().join(name);
        let out_s = out.to_string_lossy().into_owned();
        let mut a = vec![
            "run",
            "examples/room-spec.toml",
            "--workers",
            "2",
            "--cache",
            &cache,
            "--out",
            &out_s,
        ];
        a.extend_from_slice(extra);
        let o = smallgain(&a);
        assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
        let text = std::fs::read_to_string(out.join("report.json")).expect("report.json");
        let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        (out, o, v)
    };
    let (first, o, r) = run_into("first", &["--plots"]);
    // Solved on worker processes, like a safety case; the report is self-contained.
    assert_eq!(r["execution"]["executor"], "workers", "{}", r["execution"]);
    assert_eq!(r["execution"]["solved"], 1, "{}", r["execution"]);
    assert_eq!(r["execution"]["from_cache"], 0);
    assert_eq!(r["status"], "complete");
    // One job: the pool starts one worker for it, which delivers it.
    let workers = r["workers"].as_array().expect("workers");
    let done: u64 = workers.iter().filter_map(|w| w["jobs_done"].as_u64()).sum();
    assert_eq!(done, 1, "{workers:?}");
    let source = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("case");
    assert_eq!(r["case_source"].as_str(), Some(source.as_str()));
    assert!(first.join("report.md").exists(), "{}", stdout(&o));
    assert!(first.join("throughput.png").exists(), "{}", stdout(&o));
    let md = std::fs::read_to_string(first.join("report.md")).expect("report.md");
    assert!(
        md.contains("Corollary 5.8") && md.contains("throughput.png"),
        "{md}"
    );
    // The second run finds its job in the cache and proves the same bound.
    let (_, o, again) = run_into("second", &[]);
    assert_eq!(again["execution"]["from_cache"], 1, "{}", stderr(&o));
    assert_eq!(again["execution"]["solved"], 0);
    // Equal apart from timing: a cached result is re-proved on read, and the exponential
    // barrier's re-proof records its own verification time.
    assert_eq!(strip(&again["spec"]), strip(&r["spec"]));
    // `verify` needs nothing but the report: run it from somewhere else.
    let elsewhere = tempfile::tempdir().expect("tmp");
    let f = first.join("report.json");
    let v = smallgain_in(elsewhere.path(), &["verify", &f.to_string_lossy()]);
    assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
    assert!(stdout(&v).contains("all checks hold"), "{}", stdout(&v));
}

/// `examples/room-spec.toml` with `count` rooms, its DFA replaced by `src` and its horizon by
/// `horizon`.
fn room_spec_with(src: &str, count: usize, horizon: u32) -> String {
    let text = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("example");
    let i = text.find("dfa = {").expect("inline dfa");
    let j = text[i..].find("] }").expect("end") + i + 3;
    format!("{}{src}{}", &text[..i], &text[j..])
        .replacen("count = 1000\n", &format!("count = {count}\n"), 1)
        .replacen("horizon = 10 ", &format!("horizon = {horizon} "), 1)
}

#[test]
fn a_spec_file_named_relative_to_a_relative_case_path_verifies() {
    // `spec.source` was the joined path (relative when the case path was), the recomputation's
    // absolute: `verify` failed on every HOA/MONA spec run with a relative case path.
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::create_dir(dir.path().join("spec")).expect("mkdir");
    std::fs::copy(
        root().join("examples/spec/room.hoa"),
        dir.path().join("spec/room.hoa"),
    )
    .expect("copy");
    std::fs::write(
        dir.path().join("case.toml"),
        room_spec_with("hoa = \"spec/room.hoa\"", 3, 10),
    )
    .expect("case");
    let o = smallgain_in(
        dir.path(),
        &["run", "case.toml", "--out", "out", "--forms", "sos"],
    );
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let r = report(&dir.path().join("out"));
    assert_eq!(r["spec"]["source"], "hoa: spec/room.hoa");
    for case_dir in [dir.path().to_path_buf(), root()] {
        let v = smallgain_in(
            &case_dir,
            &[
                "verify",
                &dir.path().join("out/report.json").to_string_lossy(),
            ],
        );
        assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
    }
}

#[test]
fn a_cycle_at_a_long_horizon_keeps_the_report_and_the_work_linear_in_m() {
    // A 2-cycle q0 ⇄ q1 at M = 3000: ~3000 runs of up to 3000 states. The runs were listed
    // one by one (74 s, 1.1 GB, a 337 MB report); now the enumeration stops at a budget of
    // states and the report summarises them.
    let cycle = "dfa = { states = [\"q0\", \"q1\", \"q2\"], initial = \"q0\", accepting = [\"q0\", \"q1\"], \
        transitions = [[\"q0\", \"p0\", \"q1\"], [\"q1\", \"p0\", \"q0\"], [\"q0\", [\"p1\", \"else\"], \"q0\"], \
        [\"q1\", [\"p1\", \"else\"], \"q1\"], [\"q0\", \"p2\", \"q2\"], [\"q1\", \"p2\", \"q2\"]] }";
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::write(dir.path().join("case.toml"), room_spec_with(cycle, 3, 3000)).expect("case");
    let o = smallgain_in(
        dir.path(),
        &[
            "run",
            "case.toml",
            "--out",
            "out",
            "--forms",
            "tube",
            "--in-process",
        ],
    );
    // No certificate can exist (`p0` is both start and target of the cycle's partition
    // sets): exit 3 with a report, which is what this test is about.
    assert!(
        matches!(o.status.code(), Some(0 | 3)),
        "{}\n{}",
        stdout(&o),
        stderr(&o)
    );
    let size = std::fs::metadata(dir.path().join("out/report.json"))
        .expect("report")
        .len();
    assert!(size < 20 << 20, "report of {size} bytes");
    let r = report(&dir.path().join("out"));
    assert!(
        r["spec"]["runs"].is_null(),
        "runs listed: {}",
        r["spec"]["runs"]
    );
    let v = smallgain_in(dir.path(), &["verify", "out/report.json"]);
    assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
}
