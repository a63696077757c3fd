//! Errors are values: every failure of the engine is one of these.

use thiserror::Error;

/// A position in a source text, 1-based, rendered as `line:col`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Pos {
    /// Line, from 1.
    pub line: u32,
    /// Column in characters, from 1.
    pub col: u32,
}

impl std::fmt::Display for Pos {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// A parse error: where, what was found and what was expected.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{pos}: found {found}, expected {expected}")]
pub struct ParseError {
    /// Where the error is.
    pub pos: Pos,
    /// What the parser saw there.
    pub found: String,
    /// What it would have accepted.
    pub expected: String,
    /// For well-formed text that names an expression without a value, such
    /// as `1/(2 − 2)` or `ln(−3)`: the engine's error, whose message names
    /// the expression as the printer writes it.
    #[source]
    pub cause: Option<Box<Error>>,
}

/// Everything that can go wrong in the engine.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum Error {
    /// A division whose divisor is exactly zero, including zero to a
    /// negative power.
    #[error("division by zero in {expr}")]
    DivisionByZero {
        /// The division, as printed (`a/0`, `1/0²`).
        expr: String,
    },
    /// `0⁰`, which has no value.
    #[error("the power {expr} is undefined")]
    ZeroPowZero {
        /// The power, as printed (`0⁰`).
        expr: String,
    },
    /// An even root of a negative constant.
    #[error("even root of a negative number in {expr}")]
    NegativeRoot {
        /// The power, as printed (`√(−4)`, `(−8)^(3/4)`).
        expr: String,
    },
    /// A function applied outside its real domain, such as `ln(−1)`.
    #[error("{expr} is undefined: {func} needs {expected}")]
    Domain {
        /// The function.
        func: &'static str,
        /// Its argument, as printed.
        arg: String,
        /// The application, as printed (`ln(−3)`, `ln 0`).
        expr: String,
        /// The domain it needs.
        expected: &'static str,
    },
    /// A derivative of a higher order than a coordinate node can hold.
    #[error("the derivative of {expr} has an order above {max}")]
    OrderTooHigh {
        /// The coordinate, as printed.
        expr: String,
        /// The highest order.
        max: u8,
    },
    /// A power whose expansion in the normal form would need an exponent
    /// beyond the limit of the polynomial arithmetic.
    #[error("{expr} is too large to expand: its normal form needs exponents above {max}")]
    ExponentTooLarge {
        /// The expression, as printed.
        expr: String,
        /// The largest exponent a normal form may hold.
        max: u32,
    },
    /// An exact computation that would exceed the work budget
    /// ([`MAX_WORK`](crate::work::MAX_WORK)): too many terms, or terms too
    /// large, for the normal form to be reached quickly.
    #[error(
        "{expr} is too large to simplify: its normal form needs more than {max} units of work, expected a smaller expression (expand less, or abbreviate a factor)"
    )]
    TooLarge {
        /// The expression, as printed (shortened when long).
        expr: String,
        /// The work budget.
        max: u64,
    },
    /// An expression that the numeric probe found infinite or undefined at
    /// every point it tried, such as a quotient by a denominator that is
    /// zero everywhere.
    #[error(
        "{expr} has no finite value at any of {points} random points, expected an expression defined almost everywhere (is a denominator identically zero?)"
    )]
    NoFiniteValue {
        /// The expression, as printed (shortened when long).
        expr: String,
        /// How many points were tried.
        points: usize,
    },
    /// A name the context does not know.
    #[error("unknown name `{name}`")]
    UnknownName {
        /// The name.
        name: String,
    },
    /// Differentiation with respect to something that is not a symbol.
    #[error(
        "cannot differentiate with respect to {expr}: expected a parameter, coordinate or velocity"
    )]
    NotAVariable {
        /// The would-be variable.
        expr: String,
    },
    /// A time derivative of something that is a function of another variable.
    #[error("{expr} depends on {var}, which is not a function of {indep}")]
    WrongVariable {
        /// The expression.
        expr: String,
        /// The variable it depends on.
        var: String,
        /// The independent variable of the derivative.
        indep: String,
    },
    /// A name used as the wrong kind of symbol.
    #[error("`{name}` is {actual}, expected {expected}")]
    WrongKind {
        /// The name.
        name: String,
        /// What it is.
        actual: &'static str,
        /// What was needed.
        expected: &'static str,
    },
    /// An integrand that is not a polynomial in the integration variable.
    #[error("cannot integrate {expr} in {var}: expected a polynomial in {var}")]
    NotPolynomial {
        /// The integrand.
        expr: String,
        /// The variable.
        var: String,
    },
    /// An expression that should be linear in some quantity is not.
    #[error("{expr} is not linear in {var}")]
    NotLinear {
        /// The expression.
        expr: String,
        /// The quantity.
        var: String,
    },
    /// A numeric evaluation that needs a value nobody supplied.
    #[error("no value for {name} in the numeric evaluation")]
    Unbound {
        /// The symbol or function.
        name: String,
    },
    /// A parse error.
    #[error(transparent)]
    Parse(#[from] ParseError),
}

impl Error {
    /// The engine's error behind this one: for a parse error caused by an
    /// expression without a value, that cause; otherwise `self`.
    pub fn cause(&self) -> &Error {
        match self {
            Error::Parse(ParseError { cause: Some(c), .. }) => c.cause(),
            other => other,
        }
    }

    /// Where in the parsed text the error is, when it comes from parsing.
    pub fn pos(&self) -> Option<Pos> {
        match self {
            Error::Parse(p) => Some(p.pos),
            _ => None,
        }
    }
}

/// The engine's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
