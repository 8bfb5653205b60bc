//! The symbols of `[subsystem]`: every name (state, input, internal input, parameter, uncertain
//! parameter, noise variable) is declared exactly once, with one role, and expressions may use
//! only the roles their place allows.

use super::toml::{list_owned, truncated, Src, Val};
use super::R;
use std::collections::BTreeMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Role {
    State,
    Input,
    InternalInput,
    Parameter,
    Uncertain,
    Noise,
}

impl Role {
    pub(super) fn name(self) -> &'static str {
        match self {
            Role::State => "a state",
            Role::Input => "an external input",
            Role::InternalInput => "an internal input",
            Role::Parameter => "a parameter",
            Role::Uncertain => "an uncertain parameter",
            Role::Noise => "a noise variable",
        }
    }

    pub(super) fn plural(self) -> &'static str {
        match self {
            Role::State => "states",
            Role::Input => "inputs",
            Role::InternalInput => "internal inputs",
            Role::Parameter => "parameters",
            Role::Uncertain => "uncertain parameters",
            Role::Noise => "noise variables",
        }
    }
}

#[derive(Default)]
pub(super) struct Symbols {
    roles: BTreeMap<String, (Role, usize)>,
    order: Vec<(Role, String)>,
}

impl Symbols {
    pub(super) fn role(&self, name: &str) -> Option<Role> {
        self.roles.get(name).map(|r| r.0)
    }

    /// Declares `name` (given at `v`) in `role`.
    pub(super) fn declare(
        &mut self,
        src: &Src,
        v: &Val,
        at: usize,
        name: &str,
        role: Role,
    ) -> R<()> {
        if !is_identifier(name) {
            return Err(src.err(
                at,
                &v.key,
                format!(
                    "invalid name {}: expected a name of letters, digits and `_` that does not \
                     start with a digit",
                    truncated(name)
                ),
            ));
        }
        if smallgain_poly::Func::from_name(name).is_some() || name == smallgain_poly::PI_NAME {
            let reserved: Vec<String> = smallgain_poly::Func::ALL
                .iter()
                .map(|f| format!("`{}`", f.name()))
                .chain([format!("`{}`", smallgain_poly::PI_NAME)])
                .collect();
            return Err(src.err(
                at,
                &v.key,
                format!(
                    "`{name}` is a reserved name ({}); pick another name",
                    reserved.join(", ")
                ),
            ));
        }
        if let Some(&(old, old_at)) = self.roles.get(name) {
            let (line, _) = src.line_col(old_at);
            let what = if old == role {
                format!(
                    "`{name}` is declared twice as {} (first on line {line})",
                    role.name()
                )
            } else {
                format!(
                    "`{name}` is already declared as {} (line {line}); a symbol has exactly one \
                     role",
                    old.name()
                )
            };
            return Err(src.err(at, &v.key, what));
        }
        self.roles.insert(name.to_string(), (role, at));
        self.order.push((role, name.to_string()));
        Ok(())
    }

    pub(super) fn names(&self, role: Role) -> Vec<String> {
        self.order
            .iter()
            .filter(|(r, _)| *r == role)
            .map(|(_, n)| n.clone())
            .collect()
    }

    /// "states `T`; inputs `u`; …" over `roles`.
    pub(super) fn describe(&self, roles: &[Role]) -> String {
        let mut parts = Vec::new();
        for &r in roles {
            let names = self.names(r);
            if !names.is_empty() {
                parts.push(format!("{} {}", r.plural(), list_owned(&names)));
            }
        }
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join("; ")
        }
    }
}

fn is_identifier(s: &str) -> bool {
    let mut b = s.bytes();
    matches!(b.next(), Some(c) if c.is_ascii_alphabetic() || c == b'_')
        && b.all(|c| c.is_ascii_alphanumeric() || c == b'_')
}

pub(super) const ALL_ROLES: [Role; 6] = [
    Role::State,
    Role::Input,
    Role::InternalInput,
    Role::Parameter,
    Role::Uncertain,
    Role::Noise,
];
pub(super) const STATE_ROLES: [Role; 2] = [Role::State, Role::Parameter];
