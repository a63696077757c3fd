//! `tethys-derive`: a small, exact, deterministic symbolic engine for
//! deriving equations of motion.
//!
//! It knows nothing of tethers. Expressions live in a [`Ctx`] arena as
//! interned nodes ([`Id`]); the canonicalising constructors keep sums and
//! products flat, collected and structurally ordered. [`Ctx::simplify`]
//! brings an expression to a rational-function normal form with
//! trigonometric reduction, and [`Ctx::prove_equal`] proves identities
//! exactly and checks them numerically.
//!
//! ```
#![doc = include_str!("../examples/pendulum.rs")]
//! ```

mod dag;
mod diff;
pub mod error;
pub mod eval;
pub mod expr;
pub mod generate;
mod integrate;
mod lagrange;
pub mod number;
pub mod parse;
pub mod poly;
pub mod present;
pub mod print;
pub mod prove;
pub mod simplify;
pub mod sound;
mod subs;
pub mod tape;
pub mod work;

pub use error::{Error, ParseError, Pos, Result};
pub use eval::{Counterexample, Point};
pub use expr::{Ctx, FnRef, Func, Id, Name, Node};
pub use number::Rational;
pub use parse::{Env, derivative_base, is_name_char, is_name_start, parse, parse_at};
pub use present::Presentation;
pub use print::{latex, text};
pub use prove::Proof;
pub use tape::Tape;
#[cfg(test)]
mod proptests;
#[cfg(test)]
mod robust_tests;
#[cfg(test)]
mod tests;
