//! `run --plots` draws the plots a reader of the paper expects (the certificate, the network's
//! trajectories for every state coordinate, P(violation) against the horizon and the network
//! size on log scales), each decoded here; `export` writes certificates other tools load, and
//! the sympy (python3 + sympy) and C (cc) exports evaluate to the Rust value of the report's
//! certificate at 100 points.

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
    // The room (default forms: the tube wins): the certificate plot is its invariant box.
    let room = tmp.path().join("room");
    let r = run_plots(&room, None, &["--plot-subsystems", "12"]);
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
        let c = &report["classes"][0]["report"]["outcome"]["certificate"];
        let t = smallgain_poly::Var::new("T");
        let parse = |s: &str| {
            smallgain_poly::parse_poly(s, &|n| (n == "T").then_some(t), &|_| None)
                .expect("the certificate parses")
        };
        RustCert {
            barrier: parse(c["barrier_centred_text"].as_str().expect("centred text")),
            controller: parse(c["controller_text"][0].as_str().expect("controller")),
            centre: c["centring"][0]["centre"].as_f64().expect("centre"),
            half_width: c["centring"][0]["half_width"].as_f64().expect("h"),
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
    let rf = report_file.to_string_lossy().into_owned();
    let export = |to: &str, file: &str| {
        let f = tmp.path().join(file);
        let o = smallgain(&["export", &rf, "--to", to, "-o", &f.to_string_lossy()]);
        assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
        f
    };
    // Every target is written; the JSON export reads back with the report's texts.
    let j = export("json", "cert.json");
    let jv: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&j).expect("json")).expect("JSON");
    assert_eq!(jv["schema"], "smallgain-export/0");
    assert_eq!(
        jv["classes"][0]["barrier"]["text"],
        report["classes"][0]["report"]["outcome"]["certificate"]["barrier_centred_text"]
    );
    let m = std::fs::read_to_string(export("matlab", "room_cert.m")).expect("m");
    assert!(
        m.starts_with("function [B, u, in_box] = room_cert(x, cls)"),
        "{m}"
    );
    let jl = std::fs::read_to_string(export("julia", "cert.jl")).expect("jl");
    assert!(
        jl.contains("using DynamicPolynomials") && jl.contains("@polyvar T"),
        "{jl}"
    );
    let py = export("sympy", "cert.py");
    let c = export("c", "cert.c");

    // 100 points across the state set X = [1, 50], written as shortest round-trip decimals.
    let xs: Vec<f64> = (0..100).map(|i| 1.0 + 49.0 * i as f64 / 99.0).collect();
    let points: String = xs.iter().map(|x| format!("{x:?}\n")).collect();
    let want: Vec<((f64, f64), (f64, f64))> = xs
        .iter()
        .map(|&x| (rust.barrier(x), eval_abs(&rust.controller, x)))
        .collect();
    let check = |what: &str, got: &[(f64, f64)]| {
        assert_eq!(got.len(), xs.len(), "{what}");
        for ((x, (b, u)), ((wb, sb), (wu, su))) in xs.iter().zip(got).zip(&want) {
            assert!(agree(*b, *wb, *sb), "{what}: B({x}) = {b}, Rust {wb}");
            assert!(agree(*u, *wu, *su), "{what}: u({x}) = {u}, Rust {wu}");
        }
    };

    // C: compiled with cc and run.
    let main = tmp.path().join("main.c");
    std::fs::write(
        &main,
        format!(
            "#include <stdio.h>\n#include <stdlib.h>\n#include \"{}\"\nint main(void) {{\n    char line[64];\n    while (fgets(line, sizeof line, stdin)) {{\n        double x[1] = {{strtod(line, NULL)}}, u[1];\n        if (smallgain_controller(0, x, u) != 0) return 1;\n        printf(\"%.17g %.17g\\n\", smallgain_barrier(0, x), u[0]);\n    }}\n    return 0;\n}}\n",
            c.display()
        ),
    )
    .expect("main.c");
    let exe = tmp.path().join("cert");
    let cc = Command::new("cc")
        .args(["-std=c99", "-O0", "-Wall", "-Werror", "-o"])
        .arg(&exe)
        .arg(&main)
        .output()
        .expect("cc runs");
    assert!(
        cc.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let got = run_with_stdin(Command::new(&exe), &points);
    check("C", &numbers(&got));

    // sympy: loaded as it is, evaluated exactly at the same decimals.
    match python_with_sympy() {
        None => eprintln!("note: no python3 with sympy: the sympy export's round trip is skipped"),
        Some(python) => {
            let script = format!(
                "import sys, sympy\nexec(open({:?}).read())\nfor line in sys.stdin:\n    if not line.strip(): continue\n    x = sympy.Rational(line.strip())\n    b = B.subs(states[0], x)\n    v = u[0].subs(states[0], x)\n    print(repr(float(b)), repr(float(v)))\n",
                py.to_string_lossy()
            );
            let mut cmd = Command::new(python);
            cmd.args(["-c", &script]);
            let got = run_with_stdin(cmd, &points);
            check("sympy", &numbers(&got));
        }
    }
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
