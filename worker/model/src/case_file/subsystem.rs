//! The `[subsystem]` section: the template every subsystem instantiates — the declared names
//! (states, inputs, internal inputs, parameters, uncertain parameters, noise), the outputs
//! `h(x)` its neighbours receive, the dynamics `x⁺ = f(x, u, w, d, s)`, and `[subsystem.sets]`.

use super::expression::{expression, Checked, ExprRules};
use super::sets::{boxes, boxset, distribution, inequalities};
use super::symbols::{Role, Symbols, ALL_ROLES, STATE_ROLES};
use super::toml::{join, list_owned, Node, Src, Tbl, Val};
use super::R;
use crate::types::{BoxSet, Network, SetSpec, SubsystemTemplate, Topology, Unconnected};
use smallgain_poly::Expr;
use std::collections::BTreeMap;
use toml_edit::Value;

/// The names in an optional string array `key`, declared in `role`.
fn declare_names(src: &Src, t: &Tbl, key: &str, role: Role, syms: &mut Symbols) -> R<Vec<String>> {
    let mut names = Vec::new();
    let Some(v) = t.get(key) else {
        return Ok(names);
    };
    let expected = format!("an array of {} names such as [\"x\"]", role.plural());
    for e in v.array(src, &expected)? {
        let name = e.str(src, &format!("the name of {} as a string", role.name()))?;
        syms.declare(src, &e, e.at, name, role)?;
        names.push(name.to_string());
    }
    Ok(names)
}

/// The `[subsystem]` table, and the symbols it declares.
pub(super) fn subsystem(src: &Src, t: &Tbl, network: &Network) -> R<(SubsystemTemplate, Symbols)> {
    t.deny_unknown(
        src,
        &[
            "states",
            "inputs",
            "internal_inputs",
            "parameters",
            "uncertain",
            "outputs",
            "noise",
            "dynamics",
            "sets",
            "unconnected",
        ],
    )?;
    let mut syms = Symbols::default();
    let states_v = t.req(src, "states", "an array of state names such as [\"x\"]")?;
    let states = declare_names(src, t, "states", Role::State, &mut syms)?;
    if states.is_empty() {
        return Err(states_v.msg(src, "no states; expected at least one state name"));
    }
    let inputs = declare_names(src, t, "inputs", Role::Input, &mut syms)?;
    let internal_inputs = declare_names(src, t, "internal_inputs", Role::InternalInput, &mut syms)?;
    let unconnected = match t.get("unconnected") {
        None => None,
        Some(v) => Some(unconnected_value(src, &v)?),
    };
    let mut sub = SubsystemTemplate {
        states,
        inputs,
        internal_inputs,
        unconnected,
        ..SubsystemTemplate::default()
    };
    declare_values(src, t, &mut syms, &mut sub)?;
    (sub.outputs, sub.outputs_text) = outputs(src, t, &syms, &sub.parameters)?;
    if !sub.internal_inputs.is_empty() {
        internal_inputs_fit(src, t, network, &sub)?;
    }
    (sub.dynamics, sub.dynamics_text) = dynamics(src, t, &syms, &sub)?;
    sets(src, t, &syms, &mut sub)?;
    Ok((sub, syms))
}

/// `parameters`, `uncertain` and `noise`: tables of named values, declared in that order.
fn declare_values(src: &Src, t: &Tbl, syms: &mut Symbols, sub: &mut SubsystemTemplate) -> R<()> {
    if let Some(v) = t.get("parameters") {
        let pt = v.table(src, "a table of parameter values such as { a = 0.5 }")?;
        for e in pt.entries() {
            syms.declare(src, &e, e.key_at, &e.name, Role::Parameter)?;
            sub.parameters.insert(e.name.clone(), e.num(src)?);
        }
    }
    if let Some(v) = t.get("uncertain") {
        let ut = v.table(
            src,
            "a table of uncertain parameters such as { d = [-1, 1] }",
        )?;
        for e in ut.entries() {
            syms.declare(src, &e, e.key_at, &e.name, Role::Uncertain)?;
            sub.uncertain.push((e.name.clone(), e.interval(src)?));
        }
    }
    if let Some(v) = t.get("noise") {
        let nt = v.table(src, "a table of noise variables such as { s = \"normal\" }")?;
        for e in nt.entries() {
            syms.declare(src, &e, e.key_at, &e.name, Role::Noise)?;
            sub.noise.push((e.name.clone(), distribution(src, &e)?));
        }
    }
    Ok(())
}

/// The outputs `h(x)` (expressions in the states and parameters) and their texts.
pub(super) fn outputs(
    src: &Src,
    t: &Tbl,
    syms: &Symbols,
    parameters: &BTreeMap<String, f64>,
) -> R<(Vec<Expr>, Vec<String>)> {
    let mut outputs = Vec::new();
    let mut outputs_text = Vec::new();
    if let Some(v) = t.get("outputs") {
        let rules = ExprRules {
            what: "an output",
            allowed: &STATE_ROLES,
            polynomial_in: None,
        };
        for e in v.array(src, "an array of output expressions such as [\"x\"]")? {
            let c = expression(src, &e, syms, parameters, &rules)?;
            outputs.push(c.expr);
            outputs_text.push(c.text);
        }
    }
    Ok((outputs, outputs_text))
}

/// The internal inputs are groups of the neighbours' outputs: as many groups as the topology
/// gives in-neighbours.
fn internal_inputs_fit(src: &Src, t: &Tbl, network: &Network, sub: &SubsystemTemplate) -> R<()> {
    let iv = t.get("internal_inputs");
    let at = iv.as_ref().map_or(t.at, |v| v.at);
    let key = join(&t.key, "internal_inputs");
    let n_in = sub.internal_inputs.len();
    let n_out = sub.outputs.len();
    if n_out == 0 {
        return Err(src.err(
            at,
            &key,
            "internal inputs are bound to the neighbours' outputs, but `outputs` is empty; \
             expected `outputs = [...]` (what each subsystem sends its neighbours)",
        ));
    }
    let neighbours = match network.topology {
        Topology::Ring => Some(2),
        Topology::Complete => Some(network.count - 1),
        _ => None,
    };
    if let Some(k) = neighbours {
        if Some(n_in) != k.checked_mul(n_out) {
            return Err(src.err(
                at,
                &key,
                format!(
                    "{n_in} internal input(s), but in a `{}` network each subsystem receives \
                     {k} neighbour(s) x {n_out} output(s); expected {} internal inputs",
                    if network.topology == Topology::Ring {
                        "ring"
                    } else {
                        "complete"
                    },
                    k as u128 * n_out as u128
                ),
            ));
        }
    } else if !n_in.is_multiple_of(n_out) {
        return Err(src.err(
            at,
            &key,
            format!(
                "{n_in} internal input(s) is not a multiple of the {n_out} output(s); each \
                 neighbour contributes all its outputs"
            ),
        ));
    } else {
        in_degrees_fit(
            src,
            t,
            &key,
            at,
            network,
            n_in / n_out,
            sub.unconnected.is_some(),
        )?;
    }
    Ok(())
}

/// `[subsystem.dynamics]`: one update expression per state, returned in `states` order.
pub(super) fn dynamics(
    src: &Src,
    t: &Tbl,
    syms: &Symbols,
    sub: &SubsystemTemplate,
) -> R<(Vec<Expr>, Vec<String>)> {
    let dyn_v = t.req(
        src,
        "dynamics",
        "the `[subsystem.dynamics]` table, one entry per state",
    )?;
    let dt = dyn_v.table(src, "a table with one update expression per state")?;
    let rules = ExprRules {
        what: "the dynamics",
        allowed: &ALL_ROLES,
        polynomial_in: None,
    };
    let mut by_state: BTreeMap<String, Checked> = BTreeMap::new();
    for e in dt.entries() {
        if syms.role(&e.name) != Some(Role::State) {
            let what = match syms.role(&e.name) {
                Some(r) => format!("`{}` is {}, not a state", e.name, r.name()),
                None => format!("`{}` is not a state", e.name),
            };
            return Err(src.err(
                e.key_at,
                &e.key,
                format!(
                    "{what}; dynamics are given per state (states: {})",
                    list_owned(&sub.states)
                ),
            ));
        }
        by_state.insert(
            e.name.clone(),
            expression(src, &e, syms, &sub.parameters, &rules)?,
        );
    }
    let mut dynamics = Vec::new();
    let mut dynamics_text = Vec::new();
    for s in &sub.states {
        let Some(c) = by_state.remove(s) else {
            return Err(src.err(
                dt.at,
                &join(&dt.key, s),
                format!(
                    "missing the dynamics of state `{s}`; every state needs an update expression"
                ),
            ));
        };
        dynamics.push(c.expr);
        dynamics_text.push(c.text);
    }
    Ok((dynamics, dynamics_text))
}

/// `[subsystem.sets]`: the state set `X` (boxes and inequalities), the input box `U` (required
/// when there are inputs) and the optional internal input box `W`.
fn sets(src: &Src, t: &Tbl, syms: &Symbols, sub: &mut SubsystemTemplate) -> R<()> {
    let sets_v = t.req(src, "sets", "the `[subsystem.sets]` table")?;
    let st = sets_v.table(src, "the `[subsystem.sets]` table")?;
    st.deny_unknown(
        src,
        &["state", "state_inequalities", "input", "internal_input"],
    )?;
    let state_v = st.req(
        src,
        "state",
        "the state set: a box such as { x = [0, 1] } or an array of boxes",
    )?;
    let mut state_set = SetSpec {
        boxes: boxes(src, &state_v, &sub.states, Role::State)?,
        ..SetSpec::default()
    };
    if let Some(v) = st.get("state_inequalities") {
        inequalities(src, &v, syms, &sub.parameters, &mut state_set)?;
    }
    sub.state_set = state_set;
    let inputs = &sub.inputs;
    sub.input_set = match st.get("input") {
        Some(v) => boxset(src, &v, inputs, Role::Input)?,
        None if inputs.is_empty() => BoxSet::default(),
        None => {
            return Err(src.err(
                st.at,
                &join(&st.key, "input"),
                format!(
                    "missing the input set; expected a box over the inputs {} such as \
                     {{ {} = [0, 1] }}",
                    list_owned(inputs),
                    inputs[0]
                ),
            ))
        }
    };
    sub.internal_input_set = match st.get("internal_input") {
        Some(v) => Some(boxset(src, &v, &sub.internal_inputs, Role::InternalInput)?),
        None => None,
    };
    Ok(())
}

/// `unconnected = <number>` or `unconnected = "free"`.
fn unconnected_value(src: &Src, v: &Val) -> R<Unconnected> {
    if let Node::Value(Value::String(s)) = v.node {
        return match s.value().as_str() {
            "free" => Ok(Unconnected::Free),
            _ => Err(v.bad(
                src,
                "a number (the value of an internal input no neighbour feeds) or \"free\" (any value in W)",
            )),
        };
    }
    v.num(src).map(Unconnected::Value)
}

/// For topologies whose in-degree varies (grid, star, edges): every subsystem has at most
/// `groups` in-neighbours, and fewer only if the template says what unfed inputs take.
fn in_degrees_fit(
    src: &Src,
    t: &Tbl,
    key: &str,
    at: usize,
    network: &Network,
    groups: usize,
    has_unconnected: bool,
) -> R<()> {
    let degree = |i| crate::topology::in_degree(network, i);
    if let Some(i) = (0..network.count).find(|&i| degree(i) > groups) {
        return Err(src.err(
            at,
            key,
            format!(
                "subsystem {i} has {} in-neighbours but the template has internal inputs for \
                 {groups}; expected one group of internal inputs (one per output) per \
                 in-neighbour",
                degree(i)
            ),
        ));
    }
    if !has_unconnected {
        if let Some(i) = (0..network.count).find(|&i| degree(i) < groups) {
            return Err(src.err(
                t.at,
                &join(&t.key, "unconnected"),
                format!(
                    "subsystem {i} has {} in-neighbour(s) but the template has internal inputs \
                     for {groups}; say what the unfed internal inputs are: `unconnected = <number>` \
                     (a fixed value, e.g. the temperature beyond a boundary wall) or \
                     `unconnected = \"free\"` (any value in W)",
                    degree(i)
                ),
            ));
        }
    }
    Ok(())
}
