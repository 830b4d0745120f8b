//! The binding's one error type and its one way into the core (as polars' `PyPolarsErr` and
//! `enter_polars`): a core error, a Python error or a panic become the matching exception,
//! so that every binding function is a chain of `?`.

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

use paretoswarm_core as core;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// What a binding function can fail with.
#[derive(Debug)]
pub enum BindingError {
    /// A core error: the `paretoswarm.errors` class of the same name.
    Core(core::Error),
    /// A Python exception (raised by a callback, or by a conversion), passed on as it is.
    Python(PyErr),
    /// A panic in the core: a bug, reported as a RuntimeError instead of aborting Python.
    Internal(String),
}

/// Shorthand of every fallible binding function.
pub type BindingResult<T> = Result<T, BindingError>;

impl From<core::Error> for BindingError {
    fn from(e: core::Error) -> Self {
        BindingError::Core(e)
    }
}

impl From<PyErr> for BindingError {
    fn from(e: PyErr) -> Self {
        BindingError::Python(e)
    }
}

impl From<BindingError> for PyErr {
    fn from(err: BindingError) -> PyErr {
        match err {
            BindingError::Core(e) => Python::attach(|py| core_exception(py, &e)),
            BindingError::Python(e) => e,
            BindingError::Internal(message) => PyRuntimeError::new_err(format!(
                "internal error in paretoswarm-core: {message} (please report it with the input)"
            )),
        }
    }
}

/// Name of the `paretoswarm.errors` class for a core error.
pub fn error_class(err: &core::Error) -> &'static str {
    match err {
        core::Error::InvalidInput(_) => "InvalidInputError",
        core::Error::NoSolution(_) => "NoSolutionError",
        core::Error::LimitReached(_) => "LimitReachedError",
    }
}

/// The `paretoswarm.errors` exception for `err` (or the error met importing it).
fn core_exception(py: Python<'_>, err: &core::Error) -> PyErr {
    let exception = py
        .import("paretoswarm.errors")
        .and_then(|m| m.getattr(error_class(err)))
        .and_then(|cls| cls.call1((err.to_string(),)));
    match exception {
        Ok(value) => PyErr::from_value(value),
        Err(e) => e,
    }
}

/// An `InvalidInputError` saying `message`.
pub fn invalid(message: impl Into<String>) -> BindingError {
    BindingError::Core(core::Error::InvalidInput(message.into()))
}

/// Run `f` (core work) without the GIL, so that other Python threads run meanwhile (a
/// progress display, the thread that cancels a stop), with its error and any panic turned
/// into a [`BindingError`].
pub fn enter<T: Send>(py: Python<'_>, f: impl FnOnce() -> core::Result<T> + Send) -> BindingResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(result) => result.map_err(BindingError::Core),
        Err(panic) => Err(BindingError::Internal(panic_message(panic.as_ref()))),
    }
}

/// The text a panic was raised with, when it has one.
fn panic_message(panic: &(dyn Any + Send)) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".into()
    }
}
