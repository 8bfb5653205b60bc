//! `[regions]` and `[safety]`.

use super::*;
use std::fmt::Write as _;

#[test]
fn regions_and_safety() {
    check(
        &edit("unsafe = [\"p1\"]", "unsafe = [\"p1\", \"p7\"]"),
        line_of(BASE, "unsafe"),
        "safety.unsafe[1]",
        &["no region named \"p7\"", "`p0`, `p1`"],
    );
    check(
        &edit("initial = \"p0\"", "initial = \"p9\""),
        line_of(BASE, "initial"),
        "safety.initial",
        &["no region named"],
    );
    check(
        &edit("unsafe = [\"p1\"]", "unsafe = [\"p0\"]"),
        line_of(BASE, "unsafe"),
        "safety.unsafe[0]",
        &["initial region"],
    );
    check(
        &edit("unsafe = [\"p1\"]", "unsafe = []"),
        line_of(BASE, "unsafe"),
        "safety.unsafe",
        &["no unsafe regions"],
    );
    check(
        &edit("horizon = 5", "horizon = 0"),
        line_of(BASE, "horizon"),
        "safety.horizon",
        &["positive integer horizon", "found 0"],
    );
    check(
        &edit(
            "p0 = { box = { x = [4, 5] } }",
            "p0 = { box = { y = [4, 5] } }",
        ),
        line_of(BASE, "p0 ="),
        "regions.p0.box.y",
        &["`y` is not a state"],
    );
    check(
        &edit("quantifier = \"any\"", "quantifier = \"some\""),
        line_of(BASE, "p1 ="),
        "regions.p1.quantifier",
        &["unknown quantifier", "`any`"],
    );
    check(
        &edit(
            "p0 = { box = { x = [4, 5] } }",
            "p0 = { quantifier = \"all\" }",
        ),
        line_of(BASE, "p0 ="),
        "regions.p0.box",
        &["missing the region's set"],
    );
    let u = ok(&edit(
        "p0 = { box = { x = [4, 5] } }",
        "p0 = { boxes = [{ x = [4, 5] }, { x = [6, 7] }], inequalities = [\"x - 4\"] }",
    ));
    assert_eq!(u.regions[0].set.boxes.len(), 2);
    assert_eq!(u.regions[0].set.ineqs.len(), 1);
}

#[test]
fn region_file_order_is_kept() {
    let names = ["zeta", "alpha", "mid", "b", "a"];
    let mut regions = String::new();
    for (k, n) in names.iter().enumerate() {
        let _ = writeln!(regions, "{n} = {{ box = {{ x = [{k}, {}] }} }}", k + 1);
    }
    let text = BASE
        .replace(
            "p0 = { box = { x = [4, 5] } }\np1 = { box = { x = [0, 1] }, quantifier = \"any\" }\n",
            &regions,
        )
        .replace("\"p0\"", "\"mid\"")
        .replace("\"p1\"", "\"a\"");
    let c = ok(&text);
    let got: Vec<_> = c.regions.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(got, names);
    // Sub-table form too.
    let text = BASE.replace(
        "[regions]\np0 = { box = { x = [4, 5] } }\np1 = { box = { x = [0, 1] }, quantifier = \"any\" }\n",
        "[regions.p1]\nbox = { x = [0, 1] }\nquantifier = \"any\"\n\n[regions.p0]\nbox = { x = [4, 5] }\n",
    );
    let c = ok(&text);
    let got: Vec<_> = c.regions.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(got, ["p1", "p0"]);
}
