//! The paper's Example 5.5 (and its continuation in Section 6.1): the DFA `A^c` reconstructed
//! from the runs and labels the text gives, and `R_4`, every `R^p_4`, every `P^p(q)` exactly
//! as printed.

use smallgain_spec::{
    accepting_runs, elements_of_run, partition_sets, reachability_elements, runs_from_label, Dfa,
    Element, Run, SwitchState, SwitchingAutomaton,
};

/// `A^c` of Fig. 1: AP = {p0, p1, p2, p3}, F̄ = {q5}, Q_z = {q1, q2, q3, q4}. Edges from the
/// printed words: σ(q0,q5) = p1 ∨ p3, σ(q0,q3,q5) = (p2, p1), σ(q0,q1,q2,q5) = (p0, p1, p3),
/// σ(q0,q3,q4,q5) = (p2, p0, p3); every other letter is a self-loop (R_4 has no other run).
fn example() -> Dfa {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let (p0, p1, p2, p3) = (0, 1, 2, 3);
    let mut t = vec![
        (0, p0, 1),
        (0, p2, 3),
        (0, p1, 5),
        (0, p3, 5),
        (1, p1, 2),
        (2, p3, 5),
        (3, p1, 5),
        (3, p0, 4),
        (4, p3, 5),
    ];
    for q in 1..=5 {
        for a in 0..4 {
            if !t.iter().any(|&(f, l, _)| f == q && l == a) {
                t.push((q, a, q));
            }
        }
    }
    Dfa::from_transitions(
        s(&["q0", "q1", "q2", "q3", "q4", "q5"]),
        s(&["p0", "p1", "p2", "p3"]),
        0,
        vec![false, false, false, false, false, true],
        &t,
    )
    .expect("builds")
}

fn run(v: &[usize]) -> Run {
    Run { states: v.to_vec() }
}

fn el(q: usize, q1: usize, q2: usize, horizon: u32) -> Element {
    Element { q, q1, q2, horizon }
}

fn sorted(mut v: Vec<Run>) -> Vec<Run> {
    v.sort();
    v
}

#[test]
fn self_loop_states_and_r4() {
    let c = example();
    let qz: Vec<usize> = (0..6).filter(|&q| q != 5 && c.has_self_loop(q)).collect();
    assert_eq!(
        qz,
        vec![1, 2, 3, 4],
        "Q_z (q5, the absorbing final state, aside)"
    );
    let r4 = accepting_runs(&c, 4, 1000).expect("few");
    assert_eq!(
        sorted(r4),
        sorted(vec![
            run(&[0, 5]),
            run(&[0, 3, 5]),
            run(&[0, 1, 2, 5]),
            run(&[0, 3, 4, 5])
        ])
    );
}

#[test]
fn r4_per_proposition() {
    let c = example();
    let r4 = accepting_runs(&c, 4, 1000).expect("few");
    assert_eq!(runs_from_label(&c, &r4, 0), vec![run(&[0, 1, 2, 5])]);
    assert_eq!(runs_from_label(&c, &r4, 1), vec![run(&[0, 5])]);
    assert_eq!(
        sorted(runs_from_label(&c, &r4, 2)),
        sorted(vec![run(&[0, 3, 5]), run(&[0, 3, 4, 5])])
    );
    assert_eq!(runs_from_label(&c, &r4, 3), vec![run(&[0, 5])]);
}

#[test]
fn elements_with_horizons() {
    let c = example();
    let m = 4;
    assert_eq!(
        elements_of_run(&c, &run(&[0, 1, 2, 5]), m),
        vec![el(0, 1, 2, 2), el(1, 2, 5, 2)]
    );
    assert_eq!(elements_of_run(&c, &run(&[0, 5]), m), vec![], "Remark 5.3");
    assert_eq!(
        elements_of_run(&c, &run(&[0, 3, 5]), m),
        vec![el(0, 3, 5, 3)]
    );
    assert_eq!(
        elements_of_run(&c, &run(&[0, 3, 4, 5]), m),
        vec![el(0, 3, 4, 2), el(3, 4, 5, 2)]
    );
}

#[test]
fn words_of_the_runs() {
    let c = example();
    assert_eq!(run(&[0, 5]).word(&c), vec![vec![1, 3]], "p1 ∨ p3");
    assert_eq!(run(&[0, 3, 5]).word(&c), vec![vec![2], vec![1]]);
    assert_eq!(run(&[0, 1, 2, 5]).word(&c), vec![vec![0], vec![1], vec![3]]);
    assert_eq!(run(&[0, 3, 4, 5]).word(&c), vec![vec![2], vec![0], vec![3]]);
}

#[test]
fn partition_sets_and_switching_automaton() {
    let c = example();
    let r4 = accepting_runs(&c, 4, 1000).expect("few");
    let els = reachability_elements(&c, &r4, 4);
    assert_eq!(els.len(), 5);
    let parts = partition_sets(&c, &els);
    // ϑ1 = (q0,q3,q4,2) and ϑ2 = (q0,q3,q5,3) share γ(q0, q3, {q4, q5}) (Section 6.1).
    let g03 = parts
        .iter()
        .find(|p| (p.q, p.q1) == (0, 3))
        .expect("γ(q0,q3)");
    assert_eq!(g03.exits, vec![4, 5]);
    let mut in_g03: Vec<Element> = g03.elements.iter().map(|&k| els[k]).collect();
    in_g03.sort();
    assert_eq!(in_g03, vec![el(0, 3, 4, 2), el(0, 3, 5, 3)]);
    assert_eq!(g03.initial_letters, vec![2]);
    assert_eq!(g03.target_letters, vec![0, 1]);
    assert_eq!(parts.len(), 4, "γ(q0,q1), γ(q1,q2), γ(q0,q3), γ(q3,q4)");
    let s = SwitchingAutomaton::new(&c);
    // q0s --p2--> (q0,q3,Δ(q3)) --p0--> (q3,q4,Δ(q4)) --p3--> q5.
    let a = s.step(s.initial(), 2);
    assert_eq!(s.states[a], SwitchState::Mode { q: 0, q1: 3 });
    assert_eq!(s.step(a, 2), a, "self-loop keeps the mode");
    let b = s.step(a, 0);
    assert_eq!(s.states[b], SwitchState::Mode { q: 3, q1: 4 });
    let f = s.step(b, 3);
    assert!(s.is_final(f));
    assert_eq!(s.name(a, &c), "(q0, q3, {q4,q5})");
    // Q_s = q0s, four modes, q5.
    assert_eq!(s.states.len(), 6);
}

#[test]
fn hybrid_controller_switches_along_the_run() {
    use smallgain_spec::HybridController;
    let c = example();
    let s = SwitchingAutomaton::new(&c);
    // One named controller per partition set γ(q, q'), a fallback elsewhere.
    let hc: HybridController<String> = HybridController::new(
        s,
        |q, q1| Some(format!("nu_g(q{q},q{q1})")),
        Some("fallback".to_string()),
    );
    // x(0) in p2, stays (p3 is a self-loop of q3), then p0 (to q4), then p3 (to q5).
    let mut qs = hc.initial();
    let mut used = Vec::new();
    for label in [2, 3, 0, 3] {
        let (u, next) = hc.control(&label, qs, |&l| l, |ctrl, _x| ctrl.clone());
        used.push(u.expect("a controller acts"));
        qs = next;
    }
    assert_eq!(
        used,
        vec!["nu_g(q0,q3)", "nu_g(q0,q3)", "nu_g(q3,q4)", "fallback"]
    );
    assert!(hc.decide(qs, 0).violated, "q5 is final");
}
