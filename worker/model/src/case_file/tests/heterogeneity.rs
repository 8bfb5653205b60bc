//! `[heterogeneity]` and `Case::parameters_for`.

use super::*;

#[test]
fn heterogeneity_validation() {
    let add = |h: &str| edit("[regions]", &format!("[heterogeneity]\n{h}\n\n[regions]"));
    let line = line_of(BASE, "[regions]") + 1;
    check(
        &add("seed = 1\nc = { uniform = [0, 1] }"),
        line + 1,
        "heterogeneity.c",
        &["there is no parameter `c`", "`a`, `b`"],
    );
    check(
        &add("seed = 1\nx = { uniform = [0, 1] }"),
        line + 1,
        "heterogeneity.x",
        &["`x` is a state, not a parameter"],
    );
    check(
        &add("a = { uniform = [0, 1] }"),
        line - 1,
        "heterogeneity.seed",
        &["missing `seed`"],
    );
    check(
        &add("seed = 1\na = { scale_uniform = [1.1, 0.9] }"),
        line + 1,
        "heterogeneity.a.scale_uniform",
        &["empty interval"],
    );
    check(
        &add("seed = 1\na = { gaussian = [0, 1] }"),
        line + 1,
        "heterogeneity.a.gaussian",
        &["exactly one of `scale_uniform`, `uniform`, `list`"],
    );
    check(
        &add("seed = -1"),
        line,
        "heterogeneity.seed",
        &["non-negative integer seed"],
    );
    let c = ok(&add("a = { list = [1, 2, 3] }"));
    assert_eq!(c.parameters_for(4)["a"], 2.0);
    assert_eq!(c.parameters_for(4)["b"], 2.0);
}

#[test]
fn parameters_for_is_deterministic_and_in_range() {
    let c = ok(ROOM_HET);
    let nominal = c.subsystem.parameters.clone();
    let forward: Vec<_> = (0..100).map(|i| c.parameters_for(i)).collect();
    let backward: Vec<_> = (0..100).rev().map(|i| c.parameters_for(i)).collect();
    for (i, p) in forward.iter().enumerate() {
        assert_eq!(p, &backward[99 - i]);
        assert_eq!(p, &c.clone().parameters_for(i));
        for name in ["eps", "iota", "mu"] {
            let f = p[name] / nominal[name];
            assert!(
                (0.9 - 1e-12..=1.1 + 1e-12).contains(&f),
                "{name} factor {f}"
            );
        }
        assert_eq!(p["TH"], 45.0);
        assert_eq!(p["TE"], -15.0);
    }
    // The draws really vary, per room and per parameter.
    let eps: Vec<f64> = forward.iter().map(|p| p["eps"]).collect();
    assert!(eps.windows(2).any(|w| w[0] != w[1]));
    assert!(forward
        .iter()
        .any(|p| p["eps"] / nominal["eps"] != p["mu"] / nominal["mu"]));
    let spread = eps.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - eps.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        spread > 0.005 * 0.1,
        "draws cover the range: spread {spread}"
    );
    // Another seed gives other values.
    let mut other = c.clone();
    other.heterogeneity.seed += 1;
    assert_ne!(other.parameters_for(0), forward[0]);
}
