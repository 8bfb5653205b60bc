//! The exponential barrier form end to end: `run --forms exp` on the embedded room proves a
//! certificate `B = exp(q)`, the report says the form won, `verify` re-proves it from the
//! printed exponent, and a tampered exponent or bound is re-proved with its own recomputed
//! bound or rejected, never accepted with the old bound.

use crate::common::*;

#[test]
fn an_exp_certificate_is_re_proved_and_tampering_is_caught() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_string_lossy().into_owned();
    let o = smallgain(&["run", "--forms", "exp", "--in-process", "--out", &out]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("exp form"), "{}", stdout(&o));
    let file = dir.path().join("report.json");
    let text = std::fs::read_to_string(&file).expect("report");
    let r: serde_json::Value = serde_json::from_str(&text).expect("json");
    assert_eq!(r["classes"][0]["breakdown"]["form"], "exp");
    let cert = &r["classes"][0]["report"]["outcome"]["certificate"];
    assert_eq!(cert["proof"]["form"], "exp", "{cert}");
    let bound = cert["bound"]["value"].as_f64().expect("bound");
    assert!(bound > 0.0 && bound < 1e-9, "{bound}");
    assert!(std::fs::read_to_string(dir.path().join("report.md"))
        .expect("report.md")
        .contains("form: **exp**"));
    let ok = smallgain(&["verify", &file.to_string_lossy()]);
    assert_eq!(ok.status.code(), Some(0), "{}", stdout(&ok));
    exports_write_exp_of_the_exponent(dir.path(), cert);
    let verify_with = |what: &str, edit: &dyn Fn(&mut serde_json::Value)| -> i32 {
        let mut t = r.clone();
        edit(&mut t["classes"][0]["report"]["outcome"]["certificate"]);
        let path = dir.path().join(format!("tampered-{what}.json"));
        std::fs::write(&path, t.to_string()).expect("write");
        let v = smallgain(&["verify", &path.to_string_lossy()]);
        v.status.code().unwrap_or(-1)
    };
    let q = cert["proof"]["exponent"]
        .as_str()
        .expect("exponent")
        .to_string();
    // The last printed digit of a coefficient: η is recomputed from the printed exponent, so
    // either the recomputation equals every stored claim (re-proved with its own bound) or a
    // claim differs (rejected).
    let code = verify_with("digit", &|c| {
        c["proof"]["exponent"] = bump_last_digit(&q).into()
    });
    assert!(code == 0 || code == 4, "exit {code}");
    // B scaled by e (q + 1): η changes, the stored η and bound are not reproduced.
    let shifted = format!("{q} + 1");
    assert_eq!(
        verify_with("shift", &|c| c["proof"]["exponent"] =
            shifted.clone().into()),
        4
    );
    // A smaller stored bound, and a smaller c̄, than the certificate supports.
    assert_eq!(
        verify_with("bound", &|c| c["bound"]["value"] = (bound / 10.0).into()),
        4
    );
    let c_bar = cert["proof"]["c_bar"].as_f64().expect("c_bar");
    assert_eq!(
        verify_with("c_bar", &|c| c["proof"]["c_bar"] = (c_bar / 1e6).into()),
        4
    );
}

/// `export` writes `B = exp(q)`, not the exponent `q` as if it were `B`: the JSON names the
/// form, and the C export (compiled with `cc -lm`) evaluates `exp(q(T))`.
fn exports_write_exp_of_the_exponent(dir: &std::path::Path, cert: &serde_json::Value) {
    let report = dir.join("report.json").to_string_lossy().into_owned();
    let json = dir.join("cert.json");
    let o = smallgain(&[
        "export",
        &report,
        "--to",
        "json",
        "-o",
        &json.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("parse");
    assert_eq!(j["classes"][0]["form"], "exp", "{j}");
    let c = dir.join("cert.h");
    let o = smallgain(&["export", &report, "--to", "c", "-o", &c.to_string_lossy()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let header = std::fs::read_to_string(&c).expect("c");
    assert!(header.contains("return exp("), "{header}");
    let t = smallgain_poly::Var::new("T");
    let q = smallgain_poly::parse_poly(
        cert["proof"]["exponent"].as_str().expect("exponent"),
        &|n| (n == "T").then_some(t),
        &|_| None,
    )
    .expect("the exponent parses");
    let main = dir.join("main.c");
    std::fs::write(
        &main,
        format!(
            "#include <stdio.h>\n#include \"{}\"\nint main(void) {{\n    const double xs[3] = {{18.0, 19.5, 21.0}};\n    for (int i = 0; i < 3; i++) {{ double x[1] = {{xs[i]}}; printf(\"%.17g\\n\", smallgain_barrier(0, x)); }}\n    return 0;\n}}\n",
            c.display()
        ),
    )
    .expect("main.c");
    let exe = dir.join("cert");
    let cc = std::process::Command::new("cc")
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
    let run = std::process::Command::new(&exe).output().expect("runs");
    let got: Vec<f64> = String::from_utf8_lossy(&run.stdout)
        .lines()
        .map(|l| l.trim().parse().expect("a number"))
        .collect();
    for (x, b) in [18.0, 19.5, 21.0].iter().zip(&got) {
        let want = q.eval_with(|_| Some(*x)).expect("one variable").exp();
        assert!(
            (b - want).abs() <= 1e-9 * want.abs().max(1.0),
            "B({x}) = {b}, exp(q({x})) = {want}"
        );
    }
}
