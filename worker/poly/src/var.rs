//! Named indeterminates, interned process-wide so a [`Var`] is a cheap copyable id.

use std::collections::HashMap;
use std::fmt;
use std::sync::{OnceLock, RwLock};

/// An indeterminate (state, input, noise variable, ...), identified by its name.
///
/// Two `Var`s with the same name are the same variable. Ordering follows interning order,
/// which is deterministic within one process; anything that crosses a process boundary
/// uses names, never ids.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Var(u32);

struct Interner {
    names: Vec<String>,
    ids: HashMap<String, u32>,
}

fn interner() -> &'static RwLock<Interner> {
    static I: OnceLock<RwLock<Interner>> = OnceLock::new();
    I.get_or_init(|| {
        RwLock::new(Interner {
            names: Vec::new(),
            ids: HashMap::new(),
        })
    })
}

impl Var {
    /// The variable called `name` (created on first use).
    pub fn new(name: &str) -> Var {
        {
            let r = interner().read().unwrap_or_else(|e| e.into_inner());
            if let Some(&id) = r.ids.get(name) {
                return Var(id);
            }
        }
        let mut w = interner().write().unwrap_or_else(|e| e.into_inner());
        if let Some(&id) = w.ids.get(name) {
            return Var(id);
        }
        let id = w.names.len() as u32;
        w.names.push(name.to_string());
        w.ids.insert(name.to_string(), id);
        Var(id)
    }

    /// The variable's name.
    pub fn name(self) -> String {
        let r = interner().read().unwrap_or_else(|e| e.into_inner());
        r.names[self.0 as usize].clone()
    }

    /// The process-local id (for dense indexing only; never serialise it).
    pub fn id(self) -> u32 {
        self.0
    }
}

impl fmt::Debug for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.name())
    }
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_name_same_var() {
        assert_eq!(Var::new("x_var_test"), Var::new("x_var_test"));
        assert_ne!(Var::new("x_var_test"), Var::new("y_var_test"));
        assert_eq!(Var::new("x_var_test").name(), "x_var_test");
    }
}
