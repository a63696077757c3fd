//! The work budget of one exact computation: a deterministic bound on time.
//!
//! The polynomial arithmetic counts its elementary steps (a product of two
//! terms, a term rewritten, a term added) in units of [`MAX_WORK`]. A
//! computation that would exceed the budget stops, and the entry point
//! (simplify, expand, the zero proof) reports [`Error::TooLarge`](crate::Error::TooLarge) naming the
//! expression and the limit. The count depends only on the input, never on
//! a clock, so the same expression succeeds or fails the same way on every
//! machine.
//!
//! The count lives in a thread-local, because the arithmetic of [`Poly`]
//! returns values, not results: once the budget is spent, every further
//! operation returns at once with a meaningless value, and the entry point
//! discards whatever it computed.
//!
//! [`Poly`]: crate::poly::Poly

use crate::error::Result;
use std::cell::Cell;

/// The largest number of work units one simplification, expansion or zero
/// proof may spend. The derivations of the three models spend at most
/// 10,720 in one call. A unit is not a fixed time: in a release build on
/// the project's machine, 1.36 × 10⁶ units of `(sin x + cos x)¹⁰⁰` took
/// 17 ms, and 1.4 × 10⁵ units of a 30,000-term product of multiple angles
/// 0.11 s, which is why each term of a result is charged too.
pub const MAX_WORK: u64 = 1_000_000;

thread_local! {
    static SPENT: Cell<u64> = const { Cell::new(0) };
    static DEPTH: Cell<u32> = const { Cell::new(0) };
    static LIMIT: Cell<u64> = const { Cell::new(MAX_WORK) };
    static PEAK: Cell<u64> = const { Cell::new(0) };
}

/// The most work any one computation on this thread has spent so far: how
/// close a workload comes to [`MAX_WORK`].
pub fn peak() -> u64 {
    PEAK.with(Cell::get)
}

/// Spends `units`; whether the budget still holds. Once it is exceeded it
/// stays exceeded until the outermost [`budgeted`] call returns.
pub(crate) fn charge(units: u64) -> bool {
    SPENT.with(|s| {
        let v = s.get().saturating_add(units);
        s.set(v);
        v <= LIMIT.with(Cell::get)
    })
}

/// Whether the budget of the current computation is spent.
pub(crate) fn exhausted() -> bool {
    SPENT.with(Cell::get) > LIMIT.with(Cell::get)
}

/// The work spent so far by the current computation.
pub fn spent() -> u64 {
    SPENT.with(Cell::get)
}

/// Restores the nesting depth when a budgeted call ends, even by a panic,
/// so that one failed computation cannot leave the next without a budget.
struct Depth(u32);

impl Drop for Depth {
    fn drop(&mut self) {
        DEPTH.with(|d| d.set(self.0));
        if self.0 == 0 {
            PEAK.with(|p| p.set(p.get().max(SPENT.with(Cell::get))));
            SPENT.with(|s| s.set(0));
        }
    }
}

/// Runs `f` under the work budget. Nested calls share the outermost
/// budget. When it is spent, the result is `Err(limit)`, whatever `f`
/// returned, and the caller names the expression in
/// [`Error::TooLarge`](crate::Error::TooLarge).
pub(crate) fn budgeted<T>(f: impl FnOnce() -> Result<T>) -> Result<Result<T>, u64> {
    let depth = DEPTH.with(|d| d.replace(d.get() + 1));
    if depth == 0 {
        SPENT.with(|s| s.set(0));
    }
    let guard = Depth(depth);
    let r = f();
    let over = exhausted();
    drop(guard);
    if over {
        return Err(LIMIT.with(Cell::get));
    }
    Ok(r)
}

/// Runs `f` with the budget set to `limit` units instead of [`MAX_WORK`]:
/// for tests of the limit itself.
pub fn with_limit<T>(limit: u64, f: impl FnOnce() -> T) -> T {
    let old = LIMIT.with(|l| l.replace(limit));
    let r = f();
    LIMIT.with(|l| l.set(old));
    r
}
