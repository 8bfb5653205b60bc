//! LTLf → DFA cross-checked against MONA: each formula is translated by us and, encoded in
//! M2L-Str, by `mona -w`; the two DFAs (MONA's read by `smallgain_spec::mona`) must agree on
//! every word of length ≤ 8 over the alphabet {p0, p1, p2, else} (checked exactly, over the
//! product automaton breadth first).
//!
//! Needs Debian's `mona` (deploy/setup.sh installs it). Without it the test fails when `CI` is
//! set and is skipped (with a message) otherwise.

use smallgain_spec::ltlf::{parse, to_dfa, Formula};
use std::process::Command;

const FORMULAS: [&str; 36] = [
    "p0",
    "!p0",
    "X p1",
    "N p1",
    "!X p1",
    "F p2",
    "G p0",
    "G !p0",
    "p0 U p1",
    "p0 R p1",
    "p0 W p1",
    "F G p1",
    "G F p1",
    "X X p0",
    "N N false",
    "X true",
    "G (p0 -> X p1)",
    "G (p0 -> N p1)",
    "G (p0 -> F p1)",
    "p1 & G !(p0 | p2)",
    "p0 & G !(p1 | p2)",
    "p1 & G !(p0 | p2) | p2 & G !(p0 | p1)",
    "(p0 U p1) <-> (p2 R p0)",
    "!(p0 U (p1 & X p2))",
    "F (p0 & X (p1 & X p2))",
    "G (p0 -> X (!p0 U p1))",
    "(F p0) -> (F p1)",
    "p0 U (p1 U p2)",
    "(p0 U p1) U p2",
    "G (p1 | p2) & F p2",
    "X (p0 R (p1 | X p2))",
    "F (p1 & N false)",
    "G (p0 <-> X p1)",
    "!F G !p2",
    "(p0 W p2) & F p1",
    "true U (p0 & (false R p1))",
];

fn mso(f: &Formula, x: &str, fresh: &mut usize) -> String {
    use Formula as F;
    let mut var = || {
        *fresh += 1;
        format!("v{fresh}")
    };
    match f {
        F::True => "true".into(),
        F::False => "false".into(),
        F::Atom(a, _) => format!("{x} in {}", a.to_uppercase()),
        F::Not(a) => format!("~({})", mso(a, x, fresh)),
        F::Next(a) => {
            let y = var();
            format!("(ex1 {y}: {y} = {x} + 1 & ({}))", mso(a, &y, fresh))
        }
        F::WeakNext(a) => {
            let y = var();
            format!("(all1 {y}: {y} = {x} + 1 => ({}))", mso(a, &y, fresh))
        }
        F::Eventually(a) => {
            let y = var();
            format!("(ex1 {y}: {x} <= {y} & ({}))", mso(a, &y, fresh))
        }
        F::Always(a) => {
            let y = var();
            format!("(all1 {y}: {x} <= {y} => ({}))", mso(a, &y, fresh))
        }
        F::Until(a, b) => {
            let (y, z) = (var(), var());
            let (ta, tb) = (mso(a, &z, fresh), mso(b, &y, fresh));
            format!(
                "(ex1 {y}: {x} <= {y} & ({tb}) & (all1 {z}: ({x} <= {z} & {z} < {y}) => ({ta})))"
            )
        }
        F::Release(a, b) => {
            let (y, z) = (var(), var());
            let (ta, tb) = (mso(a, &z, fresh), mso(b, &y, fresh));
            format!(
                "(all1 {y}: {x} <= {y} => (({tb}) | (ex1 {z}: {x} <= {z} & {z} < {y} & ({ta}))))"
            )
        }
        F::WeakUntil(a, b) => {
            let u = F::Until(a.clone(), b.clone());
            let g = F::Always(a.clone());
            format!("(({}) | ({}))", mso(&u, x, fresh), mso(&g, x, fresh))
        }
        F::And(a, b) => format!("(({}) & ({}))", mso(a, x, fresh), mso(b, x, fresh)),
        F::Or(a, b) => format!("(({}) | ({}))", mso(a, x, fresh), mso(b, x, fresh)),
        F::Implies(a, b) => format!("(({}) => ({}))", mso(a, x, fresh), mso(b, x, fresh)),
        F::Iff(a, b) => format!("(({}) <=> ({}))", mso(a, x, fresh), mso(b, x, fresh)),
    }
}

fn mona_available() -> bool {
    Command::new("mona").output().is_ok()
}

#[test]
fn ltlf_translation_agrees_with_mona_on_all_words_up_to_length_8() {
    if !mona_available() {
        if std::env::var_os("CI").is_some() {
            panic!(
                "`mona` is not installed but CI is set: the MONA cross-check cannot run \
                 (deploy/setup.sh installs Debian's `mona`)"
            );
        }
        eprintln!("SKIPPED: `mona` not found (install Debian's `mona`; in CI this test fails)");
        return;
    }
    let alphabet: Vec<String> = ["p0", "p1", "p2", "else"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let dir = std::env::temp_dir().join(format!("smallgain-mona-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut checked = 0;
    for (k, text) in FORMULAS.iter().enumerate() {
        let f = parse(text).expect("parses");
        let ours = to_dfa(&f, &alphabet).expect("translates");
        let mut fresh = 0;
        let body = mso(&f, "x0", &mut fresh);
        let program = format!("m2l-str;\nvar2 P0, P1, P2;\nex1 x0: x0 = 0 & ({body});\n");
        let file = dir.join(format!("f{k}.mona"));
        std::fs::write(&file, &program).expect("write");
        let out = Command::new("mona")
            .arg("-q")
            .arg("-w")
            .arg(&file)
            .output()
            .expect("runs mona");
        assert!(
            out.status.success(),
            "mona failed on {text}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let printed = String::from_utf8_lossy(&out.stdout);
        let theirs = match smallgain_spec::mona::parse(&printed, &alphabet) {
            Ok(d) => d,
            Err(smallgain_spec::mona::MonaError::Dfa(
                smallgain_spec::DfaError::AcceptingUnreachable { .. },
            )) => {
                // MONA's automaton accepts nothing: ours must accept nothing either.
                smallgain_spec::Dfa::from_transitions(
                    vec!["e".into()],
                    alphabet.clone(),
                    0,
                    vec![false],
                    &[],
                )
                .expect("builds")
            }
            Err(e) => panic!("{text}: cannot read mona's output: {e}\n{printed}"),
        };
        if let Err(w) = ours.agree_up_to(&theirs, 8) {
            let word: Vec<&str> = w.iter().map(|&l| alphabet[l].as_str()).collect();
            panic!("{text}: ours and MONA's DFAs differ on {word:?}\nMONA program:\n{program}\n{printed}");
        }
        checked += 1;
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(checked >= 30, "{checked} formulas");
}
