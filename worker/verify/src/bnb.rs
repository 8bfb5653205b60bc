//! Interval branch and bound: one driver ([`driver`]), two back-ends.
//!
//! - [`poly`]: polynomials ([`prove_at_least`], [`prove_at_most`]), bounded by the natural,
//!   mean-value and second-order forms;
//! - [`tape`]: expression tapes with `sin`, `cos`, `exp` ([`prove_tape_at_least`]), bounded by
//!   the natural and mean-value forms after monotonicity reductions, with δ-boxes.
//!
//! The driver owns the search — the queue, the budgets, the exact cover of the domain by the
//! boxes it splits, and the verdict — and each back-end supplies the rigorous enclosures, the
//! centre checks and the splits through [`driver::BoxEvaluator`]. Where the back-ends differ
//! (when the centre is checked, how many counterexamples to collect, whether a box that cannot
//! be split ends the search) they say so through [`driver::DriverOptions`].

mod driver;
mod poly;
mod tape;

pub use poly::{prove_at_least, prove_at_most, BnbOptions, Verdict};
pub use tape::{prove_tape_at_least, Counterexample, TapeBnbOptions, TapeVerdict};
