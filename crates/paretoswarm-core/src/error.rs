//! The one error type of the core. Every public function returns `Result<T>`;
//! the binding maps each variant to a Python exception class.

use std::fmt;

/// What went wrong, with enough context for a one-line message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Error {
    /// The input does not describe a valid problem (bad dimensions, a cell out of bounds, ...).
    InvalidInput(String),
    /// The input is valid but has no solution (a goal that cannot be reached, a deadlock, ...).
    NoSolution(String),
    /// A search stopped at its node or time limit before it found or ruled out a solution.
    LimitReached(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidInput(m) | Error::NoSolution(m) | Error::LimitReached(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

/// Shorthand used by every fallible function of the core.
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn invalid<T>(message: impl Into<String>) -> Result<T> {
    Err(Error::InvalidInput(message.into()))
}
