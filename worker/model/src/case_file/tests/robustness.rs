//! No input makes the reader panic: line mutations of the examples and fuzzing.

use super::*;
use proptest::prelude::*;

/// Every line of `text` mutated in a few ways: each must parse or fail cleanly.
fn mutations(text: &str) -> Vec<String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for k in 0..lines.len() {
        let mut drop = lines.clone();
        drop.remove(k);
        out.push(drop.join("\n"));
        let mut dup = lines.clone();
        dup.insert(k, lines[k]);
        out.push(dup.join("\n"));
    }
    out
}

#[test]
fn line_mutations_of_examples_never_panic() {
    for text in [
        ROOM,
        ROOM_HET,
        KURAMOTO,
        INFEASIBLE,
        BASE,
        KURAMOTO_SPEC,
        ROOM_SPEC,
    ] {
        for m in mutations(text) {
            if let Err(CaseError::Invalid { line, column, .. }) = parse(&m, "m.toml") {
                assert!(line >= 1 && column >= 1);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = parse(&text, "fuzz.toml");
    }

    #[test]
    fn mutated_examples_never_panic(
        which in 0usize..5,
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..4, any::<char>()), 1..6),
    ) {
        let mut text = [ROOM, ROOM_HET, KURAMOTO, INFEASIBLE, BASE][which].to_string();
        for (at, op, ch) in edits {
            let chars: Vec<char> = text.chars().collect();
            let i = at.index(chars.len() + 1);
            let mut chars = chars;
            match op {
                0 => chars.insert(i, ch),
                1 if i < chars.len() => { chars.remove(i); }
                2 if i < chars.len() => chars[i] = ch,
                _ => {
                    // Insert a TOML-significant character.
                    let pool = ['[', ']', '{', '}', '"', '=', ',', '\n', '.', '-', '5', '#'];
                    chars.insert(i, pool[(ch as usize) % pool.len()]);
                }
            }
            text = chars.into_iter().collect();
        }
        match parse(&text, "m.toml") {
            Ok(case) => {
                // A valid mutant is fully usable.
                let _ = case.parameters_for(3);
            }
            Err(e) => {
                let shown = e.to_string();
                prop_assert!(shown.starts_with("m.toml:"), "{}", shown);
                prop_assert!(e.line().unwrap_or(0) >= 1);
            }
        }
    }
}
