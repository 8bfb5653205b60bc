//! LTLf (LTL on finite, non-empty traces) over the region labels, and its translation to a
//! DFA by formula progression plus minimisation — no external tool.
//!
//! Syntax (Spot-like): atoms are region names, `true`, `false`; unary `!`, `X` (strong next),
//! `N` (weak next), `F`, `G`; binary `U`, `R`, `W` (weak until), `&` / `&&`, `|` / `||`,
//! `->`, `<->`; parentheses. Precedence, loosest first: `<->`, `->` (right), `|`, `&`,
//! `U`/`R`/`W` (right), unary. At each position exactly one label holds (the alphabet is the
//! set of labels, Remark 4.3).

mod parser;
mod translate;

pub use parser::{parse, Formula};
pub use translate::{to_dfa, TranslateError};
