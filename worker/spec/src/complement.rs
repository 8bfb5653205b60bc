//! The complement DFA `A^c = (Q, q0, Σ, δ, Q \ F)` (Section 4: swap accepting and
//! non-accepting states; the transition function is total, so this is exact).

use crate::dfa::Dfa;

/// `A^c`: the same automaton with `F̄ = Q \ F`.
pub fn complement(dfa: &Dfa) -> Dfa {
    let mut c = dfa.clone();
    for a in &mut c.accepting {
        *a = !*a;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dfa::ELSE;

    #[test]
    fn complement_accepts_exactly_the_other_words() {
        let d = Dfa::from_transitions(
            vec!["a".into(), "b".into()],
            vec!["p".into(), ELSE.into()],
            0,
            vec![false, true],
            &[(0, 0, 1), (0, 1, 0), (1, 0, 1), (1, 1, 0)],
        )
        .expect("builds");
        let c = complement(&d);
        for w in [vec![], vec![0], vec![1], vec![0, 1], vec![1, 0]] {
            assert_ne!(d.accepts(&w), c.accepts(&w));
        }
        assert_eq!(complement(&c), d);
    }
}
