//! `run --plots` draws the plots a reader of the paper expects (the certificate, the network's
//! trajectories for every state coordinate, P(violation) against the horizon and the network
//! size on log scales), each decoded here; `export` writes certificates other tools load, and
//! the C (cc), MATLAB (Octave, vectorised) and sympy (python3 + sympy) exports evaluate to the
//! Rust value of the report's certificate at 100 points (Julia, not installed here, is checked
//! for the shapes it is written in).

use crate::common::*;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A decoded PNG: width, height and its RGB pixels.
struct Png {
    width: u32,
    height: u32,
    pixels: Vec<[u8; 3]>,
}

fn decode(p: &Path) -> Png {
    let f = std::fs::File::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut reader = png::Decoder::new(f).read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG image data decodes");
    let n = info.color_type.samples();
    let pixels = buf[..info.buffer_size()]
        .chunks(n)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Png {
        width: info.width,
        height: info.height,
        pixels,
    }
}

impl Png {
    /// Whether some pixel is within 3 of `c` in every channel.
    fn has(&self, c: [u8; 3]) -> bool {
        self.pixels
            .iter()
            .any(|p| p.iter().zip(c).all(|(a, b)| a.abs_diff(b) <= 3))
    }

    /// The fraction of pixels that are not white.
    fn ink(&self) -> f64 {
        let n = self
            .pixels
            .iter()
            .filter(|p| **p != [255, 255, 255])
            .count();
        n as f64 / self.pixels.len().max(1) as f64
    }

    fn distinct(&self) -> usize {
        self.pixels.iter().collect::<HashSet<_>>().len()
    }
}

/// A colour shaded at `alpha` over white (how the legend's region boxes are drawn).
fn over_white(c: [u8; 3], alpha: f64) -> [u8; 3] {
    c.map(|v| (255.0 + (f64::from(v) - 255.0) * alpha).round() as u8)
}

/// The series palette of `report/plots.rs` (first 20 entries).
const PALETTE: [[u8; 3]; 20] = [
    [31, 119, 180],
    [255, 127, 14],
    [23, 190, 207],
    [188, 189, 34],
    [227, 119, 194],
    [127, 127, 127],
    [140, 86, 75],
    [148, 103, 189],
    [174, 199, 232],
    [255, 187, 120],
    [158, 218, 229],
    [219, 219, 141],
    [247, 182, 210],
    [199, 199, 199],
    [196, 156, 148],
    [197, 176, 213],
    [57, 59, 121],
    [99, 121, 57],
    [140, 109, 49],
    [123, 65, 115],
];
const RED: [u8; 3] = [214, 39, 40];
const PURPLE: [u8; 3] = [148, 103, 189];
const GREEN: [u8; 3] = [44, 160, 44];

/// The SVG parses as far as this test needs: one `<svg …>` element closed at the end, every
/// element closed, and the number of `<polyline` elements.
fn svg_polylines(p: &Path) -> usize {
    let t = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert!(
        t.contains("<svg") && t.trim_end().ends_with("</svg>"),
        "{}",
        p.display()
    );
    let opened = t.matches("<text").count();
    assert_eq!(opened, t.matches("</text>").count(), "{}", p.display());
    assert!(!t.contains("NaN"), "{}: a NaN coordinate", p.display());
    t.matches("<polyline").count()
}

fn run_plots(dir: &Path, case: Option<&str>, extra: &[&str]) -> serde_json::Value {
    let out = dir.to_string_lossy().into_owned();
    let mut args = vec!["run"];
    if let Some(c) = case {
        args.push(c);
    }
    args.extend(["--out", &out, "--in-process", "--plots"]);
    args.extend_from_slice(extra);
    let o = smallgain(&args);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    // The per-class breakdown is on stdout.
    assert!(stdout(&o).contains("class 0:"), "{}", stdout(&o));
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report.json");
    serde_json::from_str(&text).expect("JSON")
}

/// The plots every `run --plots` of a safety case writes, checked as images.
fn check_common_plots(dir: &Path, subsystems: usize) {
    for f in ["certificate", "network", "trajectories", "bound", "scaling"] {
        let png = decode(&dir.join(format!("{f}.png")));
        assert!(
            png.width >= 800 && png.height >= 300,
            "{f}: {}×{}",
            png.width,
            png.height
        );
        assert!(png.ink() > 0.02, "{f}.png is blank");
        assert!(
            png.distinct() > 20,
            "{f}.png has {} colours",
            png.distinct()
        );
        svg_polylines(&dir.join(format!("{f}.svg")));
    }
    // Trajectories: both unsafe regions shaded, each its own colour, and the initial region.
    let t = decode(&dir.join("trajectories.png"));
    for c in [RED, PURPLE, GREEN] {
        assert!(
            t.has(over_white(c, 0.35)),
            "trajectories: legend colour {c:?} missing"
        );
    }
    // Network: one colour per drawn subsystem (the legend lists each), and no black series.
    let n = decode(&dir.join("network.png"));
    let seen = PALETTE.iter().filter(|c| n.has(**c)).count();
    assert!(
        seen >= subsystems,
        "network: {seen} of {subsystems} series colours"
    );
    // P(violation) against the horizon: the Monte Carlo interval is drawn (orange).
    let b = decode(&dir.join("bound.png"));
    assert!(b.has([255, 127, 14]), "bound: no Monte Carlo interval");
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    for f in ["certificate", "network", "trajectories", "bound", "scaling"] {
        assert!(
            md.contains(&format!("![{f}]({f}.png)")),
            "{f} not in report.md"
        );
    }
    assert!(md.contains("## Bound breakdown"), "{md}");
    assert!(md.contains("P(satisfy) falls to 0.99, 0.9 and 0"), "{md}");
}

#[test]
fn run_plots_on_the_room_and_kuramoto() {
    let tmp = tempfile::tempdir().expect("tmp");
    // The room with the tube form alone: the certificate plot is its invariant box (the grid
    // form wins by default).
    let room = tmp.path().join("room");
    let r = run_plots(&room, None, &["--plot-subsystems", "12", "--forms", "tube"]);
    assert_eq!(r["classes"][0]["breakdown"]["form"], "tube");
    check_common_plots(&room, 12);
    let cert = decode(&room.join("certificate.png"));
    assert!(
        cert.has(over_white([31, 119, 180], 0.45)),
        "tube box not drawn"
    );
    // Kuramoto (100 oscillators, 20 drawn).
    let kur = tmp.path().join("kuramoto");
    let k = run_plots(&kur, Some("examples/kuramoto.toml"), &[]);
    assert!(k["classes"][0]["breakdown"]["bound"].as_f64().is_some());
    check_common_plots(&kur, 20);
    // The reports stay verifiable with their breakdown.
    for d in [&room, &kur] {
        let v = smallgain(&["verify", &d.join("report.json").to_string_lossy()]);
        assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
    }
}

/// A Python with sympy: the project venv, else python3 if it has sympy.
fn python_with_sympy() -> Option<PathBuf> {
    let venv = std::env::var_os("HOME")
        .map(|h| PathBuf::from(h).join(".cache/smallgain-venv/bin/python3"));
    let candidates = venv.into_iter().chain([PathBuf::from("python3")]);
    candidates.into_iter().find(|p| {
        Command::new(p)
            .args(["-c", "import sympy"])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    })
}

/// The room's SOS certificate in Rust: `B(x) = B_c((x − c)/h)` and `u(x)`, with the sum of
/// the absolute values of the terms (the scale of the rounding error).
struct RustCert {
    barrier: smallgain_poly::Poly,
    controller: smallgain_poly::Poly,
    centre: f64,
    half_width: f64,
}

fn eval_abs(p: &smallgain_poly::Poly, x: f64) -> (f64, f64) {
    let mut sum = 0.0;
    let mut abs = 0.0;
    for (m, c) in p.terms() {
        let v = c * m.eval_with(|_| Some(x)).expect("one variable");
        sum += v;
        abs += v.abs();
    }
    (sum, abs)
}

impl RustCert {
    fn of(report: &serde_json::Value) -> RustCert {
        let c = &report["classes"][0]["report"]["outcome"]["certificate"]["proof"];
        let t = smallgain_poly::Var::new("T");
        let parse = |s: &str| {
            smallgain_poly::parse_poly(s, &|n| (n == "T").then_some(t), &|_| None)
                .expect("the certificate parses")
        };
        let centred = c["centring"].as_array().is_some_and(|a| !a.is_empty());
        // An exp certificate carries its exponent q (B = exp(q)); an SOS one its barrier.
        let text = if c["form"] == "exp" {
            "exponent"
        } else if centred {
            "barrier_centred_text"
        } else {
            "barrier_text"
        };
        RustCert {
            barrier: parse(c[text].as_str().expect("barrier text")),
            controller: parse(
                report["classes"][0]["report"]["outcome"]["certificate"]["controller_text"][0]
                    .as_str()
                    .expect("controller"),
            ),
            centre: c["centring"][0]["centre"].as_f64().unwrap_or(0.0),
            half_width: c["centring"][0]["half_width"].as_f64().unwrap_or(1.0),
        }
    }

    fn barrier(&self, x: f64) -> (f64, f64) {
        eval_abs(&self.barrier, (x - self.centre) / self.half_width)
    }
}

/// `|a − b| ≤ 1e-12 · max(|a|, |b|, scale)`: relative, with the terms' magnitude as the floor
/// where a value is a cancellation of larger terms.
fn agree(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(scale)
}

fn numbers(text: &str) -> Vec<(f64, f64)> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let mut it = l
                .split_whitespace()
                .map(|v| v.parse::<f64>().expect("a number"));
            (it.next().expect("B"), it.next().expect("u"))
        })
        .collect()
}

/// `smallgain export REPORT --to TO -o DIR/FILE`.
fn export(report: &Path, to: &str, file: &Path) {
    let (r, f) = (report.to_string_lossy(), file.to_string_lossy());
    let o = smallgain(&["export", &r, "--to", to, "-o", &f]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
}

/// The C export compiled with `cc` (and `-lm`) and run on one state per line: `B u` of
/// class 0 per point, then the subsystem → class map at `probe` (and at -1 and `probe + 1`).
fn c_eval(dir: &Path, c: &Path, points: &str, probe: usize) -> (Vec<(f64, f64)>, String) {
    let main = dir.join("main.c");
    std::fs::write(
        &main,
        format!(
            "#include <stdio.h>\n#include <stdlib.h>\n#include \"{}\"\nint main(void) {{\n    char line[64];\n    printf(\"class_of %d %d %d\\n\", smallgain_class_of({probe}), smallgain_class_of(-1), smallgain_class_of({}));\n    while (fgets(line, sizeof line, stdin)) {{\n        double x[1] = {{strtod(line, NULL)}}, u[1];\n        if (smallgain_controller(0, x, u) != 0) return 1;\n        printf(\"%.17g %.17g\\n\", smallgain_barrier(0, x), u[0]);\n    }}\n    return 0;\n}}\n",
            c.display(),
            probe + 1
        ),
    )
    .expect("main.c");
    let exe = dir.join("cert");
    let cc = Command::new("cc")
        .args(["-std=c99", "-O0", "-Wall", "-Werror", "-o"])
        .arg(&exe)
        .arg(&main)
        .arg("-lm")
        .output()
        .expect("cc runs");
    assert!(
        cc.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let got = run_with_stdin(Command::new(&exe), points);
    let (head, rest) = got.split_once('\n').expect("a class_of line");
    (numbers(rest), head.to_string())
}

/// The MATLAB export run by Octave (`octave-cli`, Debian's `octave`; `None` without it) on
/// the points as ONE call on an N-by-1 matrix, class 1: `B u` per point, and the class map's
/// length and whether every entry is 1.
fn octave_eval(dir: &Path, m: &Path, points: &str) -> Option<(Vec<(f64, f64)>, String)> {
    let found = Command::new("octave-cli")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        eprintln!("note: no octave-cli (deploy/setup.sh installs it): MATLAB export not run");
        return None;
    }
    let pts = dir.join("points.txt");
    std::fs::write(&pts, points).expect("points");
    let stem = m.file_stem().expect("stem").to_string_lossy().into_owned();
    let script = format!(
        "addpath('{}'); x = load('{}'); [B, u, in_box, class_of] = {stem}(x, 1); \
         assert(isequal(size(B), [rows(x), 1]) && isequal(size(u), [rows(x), 1])); \
         assert(all(isnan(in_box))); \
         printf('class_of %d %d\\n', numel(class_of), all(class_of == 1)); \
         printf('%.17g %.17g\\n', [B, u]');",
        m.parent().expect("dir").display(),
        pts.display()
    );
    let o = Command::new("octave-cli")
        .args(["--norc", "--quiet", "--eval", &script])
        .output()
        .expect("octave-cli runs");
    assert!(
        o.status.success(),
        "octave: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let got = String::from_utf8_lossy(&o.stdout).into_owned();
    let (head, rest) = got.split_once('\n').expect("a class_of line");
    Some((numbers(rest), head.to_string()))
}

/// The sympy export loaded as it is and evaluated exactly at the points (class 0), with the
/// class map's length; `None` without a python3 that has sympy.
fn sympy_eval(py: &Path, points: &str) -> Option<(Vec<(f64, f64)>, String)> {
    let Some(python) = python_with_sympy() else {
        eprintln!("note: no python3 with sympy: the sympy export's round trip is skipped");
        return None;
    };
    let script = format!(
        "import sys, sympy\nexec(open({:?}).read())\nprint('class_of', len(class_of), set(class_of))\nfor line in sys.stdin:\n    if not line.strip(): continue\n    x = sympy.Rational(line.strip())\n    b = B.subs(states[0], x)\n    v = u[0].subs(states[0], x)\n    print(repr(float(b)), repr(float(v)))\n",
        py.to_string_lossy()
    );
    let mut cmd = Command::new(python);
    cmd.args(["-c", &script]);
    let got = run_with_stdin(cmd, points);
    let (head, rest) = got.split_once('\n').expect("a class_of line");
    Some((numbers(rest), head.to_string()))
}

/// The shapes of a Julia script this export writes, checked without Julia (none here): the
/// brackets balance on every line, every line is a comment, `using`, `@polyvar`, an
/// assignment or a one-line function definition, and `exp` is applied only to a number (the
/// exponent polynomial evaluated at a point: `exp` of a DynamicPolynomials polynomial is not
/// defined).
fn check_julia_shapes(jl: &str) {
    let ident = |s: &str| {
        s.chars()
            .next()
            .is_some_and(|c| c.is_alphabetic() || c == '_')
            && s.chars().all(|c| c.is_alphanumeric() || c == '_')
    };
    let mut depth = 0i64;
    let mut open_line = String::new();
    for line in jl.lines() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        if depth == 0 {
            open_line = t.to_string();
            let ok = t.starts_with("using ")
                || t.starts_with("@polyvar ")
                || t.split_once(" = ").is_some_and(|(lhs, _)| {
                    ident(lhs)
                        || lhs
                            .strip_suffix(')')
                            .and_then(|l| l.split_once('('))
                            .is_some_and(|(f, args)| ident(f) && args.split(", ").all(ident))
                });
            assert!(ok, "not a Julia statement this export writes: {t}\n{jl}");
        }
        for ch in t.chars() {
            match ch {
                '(' | '[' | '{' => depth += 1,
                ')' | ']' | '}' => depth -= 1,
                _ => {}
            }
            assert!(depth >= 0, "unbalanced: {t}");
        }
        for (at, _) in t.match_indices("exp(") {
            assert!(
                t[at..].starts_with("exp(_at(q_"),
                "exp of something other than an evaluated exponent: {t}"
            );
        }
    }
    assert_eq!(depth, 0, "unclosed bracket from: {open_line}");
}

/// Per point, Rust's `(B, scale of B)` and `(u, scale of u)` (a scale: its terms' magnitude).
type Want = ((f64, f64), (f64, f64));

/// The C (cc), MATLAB (Octave, one vectorised call on all points) and sympy exports of a
/// one-state report agree with `want` (Rust's `B` and `u` with their terms' magnitudes) and
/// with each other at every point; the subsystem → class map is in each. Returns the C values.
fn check_targets(
    tmp: &Path,
    report: &Path,
    xs: &[f64],
    want: &[Want],
    subsystems: usize,
) -> Vec<(f64, f64)> {
    let points: String = xs.iter().map(|x| format!("{x:?}\n")).collect();
    let check = |what: &str, got: &[(f64, f64)]| {
        assert_eq!(got.len(), xs.len(), "{what}");
        for ((x, (b, u)), ((wb, sb), (wu, su))) in xs.iter().zip(got).zip(want) {
            assert!(agree(*b, *wb, *sb), "{what}: B({x}) = {b}, Rust {wb}");
            assert!(agree(*u, *wu, *su), "{what}: u({x}) = {u}, Rust {wu}");
        }
    };
    let c = tmp.join("cert.c");
    export(report, "c", &c);
    let (from_c, map) = c_eval(tmp, &c, &points, subsystems - 1);
    check("C", &from_c);
    assert_eq!(map, "class_of 0 -1 -1", "C class map");
    let m = tmp.join("room_cert.m");
    export(report, "matlab", &m);
    let text = std::fs::read_to_string(&m).expect("m");
    assert!(
        text.starts_with("function [B, u, in_box, class_of] = room_cert(x, cls)"),
        "{text}"
    );
    if let Some((from_octave, map)) = octave_eval(tmp, &m, &points) {
        check("MATLAB (Octave)", &from_octave);
        for ((x, (o, c)), w) in xs.iter().zip(from_octave.iter().zip(&from_c)).zip(want) {
            assert!(
                agree(o.0, c.0, w.0 .1),
                "Octave B({x}) = {} vs C {}",
                o.0,
                c.0
            );
            assert!(
                agree(o.1, c.1, w.1 .1),
                "Octave u({x}) = {} vs C {}",
                o.1,
                c.1
            );
        }
        assert_eq!(map, format!("class_of {subsystems} 1"), "MATLAB class map");
    }
    let py = tmp.join("cert.py");
    export(report, "sympy", &py);
    if let Some((from_sympy, map)) = sympy_eval(&py, &points) {
        check("sympy", &from_sympy);
        assert_eq!(
            map,
            format!("class_of {subsystems} {{0}}"),
            "sympy class map"
        );
    }
    let jl = tmp.join("cert.jl");
    export(report, "julia", &jl);
    let jl = std::fs::read_to_string(&jl).expect("jl");
    assert!(
        jl.contains("using DynamicPolynomials") && jl.contains("@polyvar T"),
        "{jl}"
    );
    let map = jl
        .split_once("class_of = [")
        .and_then(|(_, r)| r.split_once(']'))
        .map(|(m, _)| m.split(',').map(str::trim).collect::<Vec<_>>())
        .expect("class_of in the Julia export");
    assert_eq!(map, vec!["1"; subsystems], "Julia class map");
    check_julia_shapes(&jl);
    from_c
}

#[test]
fn exports_of_the_room_certificate_round_trip() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path().join("room");
    let out = dir.to_string_lossy().into_owned();
    let o = smallgain(&["run", "--out", &out, "--in-process", "--forms", "sos"]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let report_file = dir.join("report.json");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report_file).expect("report"))
            .expect("JSON");
    assert_eq!(report["classes"][0]["breakdown"]["form"], "sos");
    // The configured degree 4, raised by the SOS form's degree ladder (the class has 1000
    // members) in even steps up to 12.
    let degree = report["classes"][0]["breakdown"]["barrier_degree"]
        .as_u64()
        .expect("degree");
    assert!(
        (4..=12).contains(&degree) && degree.is_multiple_of(2),
        "{degree}"
    );
    let rust = RustCert::of(&report);
    // The JSON export reads back with the report's texts and the class map.
    let j = tmp.path().join("cert.json");
    export(&report_file, "json", &j);
    let jv: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&j).expect("json")).expect("JSON");
    assert_eq!(jv["schema"], "smallgain-export/1");
    assert_eq!(
        jv["classes"][0]["barrier"]["text"],
        report["classes"][0]["report"]["outcome"]["certificate"]["proof"]["barrier_centred_text"]
    );
    assert_eq!(jv["class_of"], report["class_of"]);
    // 100 points across the state set X = [1, 50], written as shortest round-trip decimals.
    let xs: Vec<f64> = (0..100).map(|i| 1.0 + 49.0 * i as f64 / 99.0).collect();
    let want: Vec<Want> = xs
        .iter()
        .map(|&x| (rust.barrier(x), eval_abs(&rust.controller, x)))
        .collect();
    check_targets(tmp.path(), &report_file, &xs, &want, 1000);
}

/// An exponential certificate: every target's `B` is `exp(q)` (q from the report, evaluated in
/// Rust), and the Julia export applies `exp` only to the evaluated exponent.
#[test]
fn exports_of_an_exp_certificate_evaluate_exp_of_q() {
    let tmp = tempfile::tempdir().expect("tmp");
    let room = std::fs::read_to_string(root().join("examples/room.toml")).expect("room");
    let case = write_case(
        &tmp,
        "room10.toml",
        &room.replace("count = 1000", "count = 10"),
    );
    let dir = tmp.path().join("room");
    let out = dir.to_string_lossy().into_owned();
    let o = smallgain(&[
        "run",
        &case,
        "--out",
        &out,
        "--in-process",
        "--forms",
        "exp",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let report_file = dir.join("report.json");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report_file).expect("report"))
            .expect("JSON");
    assert_eq!(report["classes"][0]["breakdown"]["form"], "exp", "{report}");
    let rust = RustCert::of(&report);
    // Inside X0 ∪ the safe band, where exp(q) is of moderate size.
    let xs: Vec<f64> = (0..100).map(|i| 17.0 + 6.0 * i as f64 / 99.0).collect();
    let want: Vec<Want> = xs
        .iter()
        .map(|&x| {
            let (q, sq) = rust.barrier(x);
            // exp amplifies q's rounding error by |exp(q)|: the scale is exp(q)·(|terms|).
            (
                (q.exp(), q.exp() * sq.max(1.0)),
                eval_abs(&rust.controller, x),
            )
        })
        .collect();
    let from_c = check_targets(tmp.path(), &report_file, &xs, &want, 10);
    assert!(from_c.iter().all(|(b, _)| *b > 0.0), "B = exp(q) > 0");
}

fn run_with_stdin(mut cmd: Command, input: &str) -> String {
    use std::io::Write;
    let mut child = cmd
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input.as_bytes())
        .expect("write stdin");
    let o = child.wait_with_output().expect("wait");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}
