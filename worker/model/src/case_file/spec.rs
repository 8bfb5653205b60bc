//! The `[spec]` section: a temporal specification over the regions — an LTLf formula, a HOA or
//! MONA automaton file, or an inline DFA — with its horizon and initial regions; and the
//! safety task `smallgain csbc` derives from it when the case has no `[safety]`.

use super::toml::{list, suggestion, truncated, Src, Tbl, Val};
use super::{CaseError, R};
use crate::types::{Region, Safety, SpecTask};
use smallgain_spec::{ltlf, Dfa, ELSE};
use std::path::Path;

/// The `[spec]` section: one of `ltlf`, `hoa`, `mona`, `dfa`; `horizon`; `initial`.
pub(super) fn spec_section(src: &Src, t: &Tbl, regions: &[Region]) -> R<SpecTask> {
    t.deny_unknown(
        src,
        &[
            "ltlf", "hoa", "mona", "dfa", "horizon", "initial", "require",
        ],
    )?;
    if regions.iter().any(|r| r.name == ELSE) {
        return Err(src.err(
            t.at,
            &t.key,
            "a region is named `else`, which is the implicit label of states in no region; \
             rename the region to use a `[spec]`",
        ));
    }
    let mut alphabet: Vec<String> = regions.iter().map(|r| r.name.clone()).collect();
    alphabet.push(ELSE.to_string());
    let names: Vec<&str> = regions.iter().map(|r| r.name.as_str()).collect();
    let sv = the_source(src, t)?;
    let (source, dfa) = match sv.name.as_str() {
        "ltlf" => ltlf_dfa(src, &sv, &alphabet)?,
        "hoa" => {
            let (file, rel, text) = external(src, &sv, "HOA")?;
            let d = smallgain_spec::hoa::parse(&text, &alphabet).map_err(|e| match e {
                smallgain_spec::hoa::HoaError::Parse(p) => located(&file, &sv.key, &p),
                smallgain_spec::hoa::HoaError::Dfa(d) => sv.msg(src, format!("{file}: {d}")),
            })?;
            (format!("hoa: {rel}"), d)
        }
        "mona" => {
            let (file, rel, text) = external(src, &sv, "MONA")?;
            let d = smallgain_spec::mona::parse(&text, &alphabet).map_err(|e| match e {
                smallgain_spec::mona::MonaError::Parse(p) => located(&file, &sv.key, &p),
                smallgain_spec::mona::MonaError::Dfa(d) => sv.msg(src, format!("{file}: {d}")),
            })?;
            (format!("mona: {rel}"), d)
        }
        _ => (
            "inline".to_string(),
            inline_dfa(src, &sv, &alphabet, &names)?,
        ),
    };
    let hv = t.req(
        src,
        "horizon",
        "the horizon M in steps (a positive integer)",
    )?;
    let horizon = hv.int_in(
        src,
        1,
        i64::from(crate::limits::MAX_HORIZON),
        &format!(
            "a positive integer horizon M (steps, at most {})",
            crate::limits::MAX_HORIZON
        ),
    )? as u32;
    check_workload(src, &hv, &dfa, horizon)?;
    let initial = initial_regions(src, t, &names)?;
    Ok(SpecTask {
        source,
        dfa,
        horizon,
        initial,
    })
}

/// The decomposition's work (`smallgain_spec::decompose::workload` of `A^c` at `M`) within
/// [`crate::limits`]'s bounds, refused at the horizon before any of it is done.
fn check_workload(src: &Src, hv: &Val, dfa: &Dfa, horizon: u32) -> R<()> {
    use crate::limits::{MAX_SPEC_BITS, MAX_SPEC_ELEMENTS, MAX_SPEC_STEPS};
    let c = smallgain_spec::complement(dfa);
    let w = smallgain_spec::decompose::workload(&c, horizon as usize);
    let over = [
        (w.steps, MAX_SPEC_STEPS, "steps"),
        (w.bits, MAX_SPEC_BITS, "bits of horizon sets"),
        (w.elements, MAX_SPEC_ELEMENTS, "reachability elements"),
    ]
    .into_iter()
    .find(|&(v, max, _)| v > max);
    match over {
        None => Ok(()),
        Some((v, max, what)) => Err(hv.msg(
            src,
            format!(
                "the specification's decomposition at M = {horizon} needs an estimated {v} \
                 {what} (A^c: {} states, {} transitions, {} pairs of transitions, {} through a \
                 self-loop), above the limit of {max}; expected a smaller horizon or automaton",
                w.states, w.edges, w.pairs, w.looping_pairs
            ),
        )),
    }
}

/// The one specification key of the table.
fn the_source<'a>(src: &Src, t: &Tbl<'a>) -> R<Val<'a>> {
    let sources: Vec<Val> = ["ltlf", "hoa", "mona", "dfa"]
        .iter()
        .filter_map(|k| t.get(k))
        .collect();
    match sources.as_slice() {
        [one] => Ok(one.clone()),
        [] => Err(src.err(
            t.at,
            &t.key,
            "missing the specification; expected exactly one of `ltlf = \"formula\"`, \
             `hoa = \"file\"`, `mona = \"file\"` or `dfa = { ... }`",
        )),
        [_, second, ..] => Err(src.err(
            second.key_at,
            &second.key,
            "a `[spec]` has exactly one of `ltlf`, `hoa`, `mona`, `dfa`",
        )),
    }
}

/// `ltlf = "formula"`: parsed, translated over `alphabet`, and required to accept something.
fn ltlf_dfa(src: &Src, sv: &Val, alphabet: &[String]) -> R<(String, Dfa)> {
    let text = sv.str(src, "an LTLf formula as a string")?;
    let f = ltlf::parse(text)
        .map_err(|e| sv.err_in_string(src, text, e.offset, &format!("LTLf: {}", e.message)))?;
    let d = ltlf::to_dfa(&f, alphabet).map_err(|e| match &e {
        ltlf::TranslateError::UnknownLabel { offset, .. } => {
            sv.err_in_string(src, text, *offset, &format!("LTLf: {e}"))
        }
        other => sv.msg(src, format!("LTLf: {other}")),
    })?;
    d.check_nonempty()
        .map_err(|e| sv.msg(src, format!("LTLf: {e}")))?;
    Ok((format!("ltlf: {text}"), d))
}

/// The (path as shown in messages, name as written in the case, contents) of the `what` file
/// named at `sv`, relative to the case file's folder. The name as written is what the case
/// records (`spec.source`): it does not depend on how the case's own path was given.
fn external(src: &Src, sv: &Val, what: &str) -> R<(String, String, String)> {
    let base_dir = Path::new(src.file)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let rel = sv.str(src, &format!("the path of a {what} file as a string"))?;
    let path = base_dir.join(rel);
    let text = src.read_named(rel, &path).map_err(|e| {
        sv.msg(
            src,
            format!("cannot read the {what} file `{}`: {e}", path.display()),
        )
    })?;
    Ok((path.display().to_string(), rel.to_string(), text))
}

/// An error in an automaton file, at its own line and column.
fn located(file: &str, key: &str, e: &smallgain_spec::ParseError) -> CaseError {
    CaseError::Invalid {
        file: file.to_string(),
        line: e.line,
        column: e.column,
        key: key.to_string(),
        message: e.message.clone(),
        also: Vec::new(),
    }
}

/// `dfa = { states, initial, accepting, transitions }` over `alphabet` (the region `names`
/// and `else`).
fn inline_dfa(src: &Src, sv: &Val, alphabet: &[String], names: &[&str]) -> R<Dfa> {
    let dt = sv.table(
        src,
        "an inline DFA { states, initial, accepting, transitions }",
    )?;
    dt.deny_unknown(src, &["states", "initial", "accepting", "transitions"])?;
    let states = dfa_states(src, &dt)?;
    let index = StateIndex::new(&states);
    let initial = state_of(
        src,
        &index,
        &dt.req(src, "initial", "the initial state's name")?,
    )?;
    let mut accepting = vec![false; states.len()];
    let acc_v = dt.req(src, "accepting", "an array of accepting state names")?;
    for e in acc_v.array(src, "an array of accepting state names")? {
        accepting[state_of(src, &index, &e)?] = true;
    }
    let transitions = dfa_transitions(src, &dt, &index, alphabet, names)?;
    drop(index);
    let d = Dfa::from_transitions(states, alphabet.to_vec(), initial, accepting, &transitions)
        .map_err(|e| sv.msg(src, e.to_string()))?;
    d.check_nonempty().map_err(|e| sv.msg(src, e.to_string()))?;
    Ok(d)
}

/// The inline DFA's `states`: distinct names, at least one.
fn dfa_states(src: &Src, dt: &Tbl) -> R<Vec<String>> {
    let sv_states = dt.req(src, "states", "an array of state names")?;
    let mut states: Vec<String> = Vec::new();
    let mut seen: std::collections::HashSet<&str> = std::collections::HashSet::new();
    for e in sv_states.array(src, "an array of state names such as [\"q0\", \"q1\"]")? {
        let n = e.str(src, "a state name as a string")?;
        if n == smallgain_spec::SINK {
            return Err(e.msg(
                src,
                format!(
                    "the state name `{n}` is reserved for the rejecting sink that completes the \
                     transitions; rename the state"
                ),
            ));
        }
        if states.len() >= smallgain_spec::dfa::MAX_STATES {
            return Err(e.msg(
                src,
                format!(
                    "more than {} states, the limit of an automaton",
                    smallgain_spec::dfa::MAX_STATES
                ),
            ));
        }
        if !seen.insert(n) {
            return Err(e.msg(src, format!("state `{n}` is listed twice")));
        }
        states.push(n.to_string());
    }
    if states.is_empty() {
        return Err(sv_states.msg(src, "no states; expected at least one"));
    }
    Ok(states)
}

/// The states of an inline DFA by name.
struct StateIndex<'s> {
    names: &'s [String],
    index: std::collections::HashMap<&'s str, usize>,
}

impl<'s> StateIndex<'s> {
    fn new(names: &'s [String]) -> StateIndex<'s> {
        let index = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), i))
            .collect();
        StateIndex { names, index }
    }
}

/// The index of the state named at `v`.
fn state_of(src: &Src, states: &StateIndex, v: &Val) -> R<usize> {
    let n = v.str(src, "a state name as a string")?;
    states.index.get(n).copied().ok_or_else(|| {
        let refs: Vec<&str> = states.names.iter().map(String::as_str).collect();
        v.msg(
            src,
            format!(
                "no state named {}{}; the states are {}",
                truncated(n),
                suggestion(n, &refs[..refs.len().min(1000)]),
                list(&refs)
            ),
        )
    })
}

/// The letter (region or `else`) named at `v`.
fn label_of(src: &Src, alphabet: &[String], names: &[&str], v: &Val) -> R<usize> {
    let n = v.str(src, "a region name or `else`")?;
    alphabet.iter().position(|a| a == n).ok_or_else(|| {
        v.msg(
            src,
            format!(
                "label {} is no region{}; the labels are {} and `else`",
                truncated(n),
                suggestion(n, names),
                list(names)
            ),
        )
    })
}

/// The inline DFA's `transitions` as `(from, letter, to)`: a label may be an array of letters;
/// one state and letter never lead to two states.
fn dfa_transitions(
    src: &Src,
    dt: &Tbl,
    states: &StateIndex,
    alphabet: &[String],
    names: &[&str],
) -> R<Vec<(usize, usize, usize)>> {
    let tv = dt.req(src, "transitions", "an array of [from, label, to] triples")?;
    let mut transitions = Vec::new();
    let mut target: std::collections::HashMap<(usize, usize), usize> =
        std::collections::HashMap::new();
    for e in tv.array(src, "an array of [from, label, to] triples")? {
        let parts = e.array(
            src,
            "a transition [\"from\", \"label\", \"to\"] (label: a region, `else`, or an array of them)",
        )?;
        let [from, label, to] = parts.as_slice() else {
            return Err(e.msg(
                src,
                format!(
                    "a transition has 3 entries [from, label, to], found {}",
                    parts.len()
                ),
            ));
        };
        let (q, r) = (state_of(src, states, from)?, state_of(src, states, to)?);
        let letters: Vec<usize> = if label.is_array() {
            label
                .array(src, "an array of labels")?
                .iter()
                .map(|l| label_of(src, alphabet, names, l))
                .collect::<R<Vec<_>>>()?
        } else {
            vec![label_of(src, alphabet, names, label)?]
        };
        for a in letters {
            if let Some(&old) = target.get(&(q, a)) {
                if old != r {
                    return Err(e.msg(
                        src,
                        format!(
                            "non-deterministic transition: state `{}` on `{}` goes to both `{}` and `{}`",
                            states.names[q], alphabet[a], states.names[old], states.names[r]
                        ),
                    ));
                }
            }
            if transitions.len() >= smallgain_spec::dfa::MAX_TRANSITIONS {
                return Err(e.msg(
                    src,
                    format!(
                        "more than {} transitions (state × letter), the limit of an automaton",
                        smallgain_spec::dfa::MAX_TRANSITIONS
                    ),
                ));
            }
            target.insert((q, a), r);
            transitions.push((q, a, r));
        }
    }
    Ok(transitions)
}

/// `initial = [...]`: distinct region names, at least one.
fn initial_regions(src: &Src, t: &Tbl, names: &[&str]) -> R<Vec<String>> {
    let iv = t.req(
        src,
        "initial",
        "an array of initial region names whose bounds are reported, such as [\"p1\"]",
    )?;
    let mut initial = Vec::new();
    for e in iv.array(src, "an array of initial region names such as [\"p1\"]")? {
        let n = e.str(src, "a region name as a string")?;
        if !names.contains(&n) {
            return Err(e.msg(
                src,
                format!(
                    "no region named {}{}; the regions are {}",
                    truncated(n),
                    suggestion(n, names),
                    list(names)
                ),
            ));
        }
        if initial.iter().any(|s: &String| s == n) {
            return Err(e.msg(src, format!("`{n}` is listed twice")));
        }
        initial.push(n.to_string());
    }
    if initial.is_empty() {
        return Err(iv.msg(src, "no initial regions; expected at least one region name"));
    }
    Ok(initial)
}

/// The task `smallgain csbc` certifies for a case with a `[spec]` and no `[safety]`: the first
/// partition set's (initial region, target regions, largest horizon); without one, the first
/// initial region with no target.
pub(super) fn safety_of_spec(sp: &SpecTask) -> Safety {
    use smallgain_spec::{complement, partition_sets, reachable_elements};
    let c = complement(&sp.dfa);
    let labels: Vec<usize> = sp.initial.iter().filter_map(|p| c.letter(p)).collect();
    let els = reachable_elements(&c, sp.horizon as usize, &labels);
    let parts = partition_sets(&c, &els);
    let regions_of = |ls: &[usize]| -> Vec<String> {
        ls.iter()
            .map(|&l| c.alphabet[l].clone())
            .filter(|a| a != smallgain_spec::ELSE)
            .collect()
    };
    match parts.first() {
        Some(g) => Safety {
            initial: regions_of(&g.initial_letters)
                .into_iter()
                .next()
                .unwrap_or_else(|| sp.initial[0].clone()),
            unsafe_regions: regions_of(&g.target_letters),
            horizon: g.max_horizon.max(1),
        },
        None => Safety {
            initial: sp.initial[0].clone(),
            unsafe_regions: Vec::new(),
            horizon: sp.horizon,
        },
    }
}
