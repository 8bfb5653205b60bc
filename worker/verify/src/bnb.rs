//! Branch and bound: one driver ([`driver`]), three back-ends, and an exact univariate pre-pass.
//!
//! - [`poly`]: polynomials ([`prove_at_least`], [`prove_at_most`]), bounded by the natural,
//!   mean-value and second-order forms — after the exact univariate proof
//!   ([`crate::exact1d`]) for conditions in one variable and the [`bernstein`] back-end for
//!   2–4 variables, which scale with the degree where interval forms do not;
//! - [`bernstein`]: polynomials in their tensor Bernstein basis, split by de Casteljau;
//! - [`tape`]: expression tapes with `sin`, `cos`, `exp` ([`prove_tape_at_least`]), bounded by
//!   the natural and mean-value forms after monotonicity reductions, with δ-boxes.
//!
//! The driver owns the search — the queue, the budgets, the exact cover of the domain by the
//! boxes it splits, and the verdict — and each back-end supplies the rigorous enclosures, the
//! centre checks and the splits through [`driver::BoxEvaluator`]. Where the back-ends differ
//! (when the centre is checked, how many counterexamples to collect, whether a box that cannot
//! be split ends the search) they say so through [`driver::DriverOptions`].

mod bernstein;
mod driver;
mod poly;
mod tape;

pub use poly::{prove_at_least, prove_at_most, BnbOptions, Verdict};
pub use tape::{prove_tape_at_least, Counterexample, TapeBnbOptions, TapeVerdict};
