//! The `[heterogeneity]` section — which parameters vary across subsystems and how (scaled
//! uniform, uniform, or a cyclic list), with the seed — and [`Case::parameters_for`], which
//! draws them deterministically per subsystem.

use super::symbols::Symbols;
use super::toml::{join, list, suggestion, Src, Tbl};
use super::R;
use crate::hash::fnv1a;
use crate::types::{Case, Draw, Heterogeneity, SubsystemTemplate};
use std::collections::BTreeMap;

impl Case {
    /// The parameters of subsystem `i`: the nominal values with [`Heterogeneity`] applied.
    ///
    /// Deterministic in `(seed, i, parameter name)`: each draw uses its own SplitMix64 stream
    /// seeded from those three, so the result does not depend on the order in which
    /// subsystems are evaluated, nor on which other parameters vary.
    pub fn parameters_for(&self, i: usize) -> BTreeMap<String, f64> {
        let mut params = self.subsystem.parameters.clone();
        let seed = self.heterogeneity.seed;
        for (name, draw) in &self.heterogeneity.draws {
            let Some(value) = params.get_mut(name) else {
                continue;
            };
            let u = || unit_draw(seed, i, name);
            *value = match draw {
                Draw::ScaleUniform(a, b) => *value * lerp(*a, *b, u()),
                Draw::Uniform(a, b) => lerp(*a, *b, u()),
                Draw::List(list) if !list.is_empty() => list[i % list.len()],
                Draw::List(_) => *value,
            };
        }
        params
    }
}

/// `a + (b − a)·t`, kept inside `[a, b]` despite rounding.
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    (a + (b - a) * t).clamp(a.min(b), a.max(b))
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in `[0, 1)` determined by `(seed, i, name)`.
fn unit_draw(seed: u64, i: usize, name: &str) -> f64 {
    let h = fnv1a(name.as_bytes());
    let s = splitmix64(splitmix64(splitmix64(seed) ^ i as u64) ^ h);
    (s >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

pub(super) fn heterogeneity(
    src: &Src,
    t: &Tbl,
    sub: &SubsystemTemplate,
    syms: &Symbols,
) -> R<Heterogeneity> {
    let mut h = Heterogeneity::default();
    let mut seed = None;
    let mut random = None;
    let names: Vec<&str> = sub.parameters.keys().map(String::as_str).collect();
    for e in t.entries() {
        if e.name == "seed" {
            seed = Some(e.int_in(src, 0, i64::MAX, "a non-negative integer seed")? as u64);
            continue;
        }
        if !sub.parameters.contains_key(&e.name) {
            let what = match syms.role(&e.name) {
                Some(r) => format!("`{}` is {}, not a parameter", e.name, r.name()),
                None => format!("there is no parameter `{}`", e.name),
            };
            return Err(src.err(
                e.key_at,
                &e.key,
                format!(
                    "{what}{}; heterogeneity varies the entries of `subsystem.parameters` ({})",
                    suggestion(&e.name, &names),
                    list(&names)
                ),
            ));
        }
        let dt = e.table(
            src,
            "a draw: { scale_uniform = [a, b] }, { uniform = [a, b] } or { list = [...] }",
        )?;
        let inner = dt.one_of(src, &["scale_uniform", "uniform", "list"], "a draw")?;
        let draw = match inner.name.as_str() {
            "list" => Draw::List(inner.numbers(src, "a non-empty array of values")?),
            kind => {
                let iv = inner.interval(src)?;
                random.get_or_insert(e.key_at);
                if kind == "scale_uniform" {
                    let nominal = sub.parameters.get(&e.name).copied().unwrap_or(0.0);
                    let most = nominal.abs() * iv.lo.abs().max(iv.hi.abs());
                    if most > crate::limits::MAX_MAGNITUDE {
                        return Err(inner.msg(
                            src,
                            format!(
                                "scaled values reach {most:e}; expected the nominal value {nominal} \
                                 times the factors to stay of magnitude at most {:e}",
                                crate::limits::MAX_MAGNITUDE
                            ),
                        ));
                    }
                    Draw::ScaleUniform(iv.lo, iv.hi)
                } else {
                    Draw::Uniform(iv.lo, iv.hi)
                }
            }
        };
        h.draws.insert(e.name.clone(), draw);
    }
    match (seed, random) {
        (Some(s), _) => h.seed = s,
        (None, Some(_)) => {
            return Err(src.err(
                t.at,
                &join(&t.key, "seed"),
                "missing `seed`: random draws need an explicit integer seed (results are \
                 reproducible from it)",
            ))
        }
        (None, None) => {}
    }
    Ok(h)
}
