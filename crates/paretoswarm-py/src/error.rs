//! Core errors as `paretoswarm.errors` exceptions, and the one guarded way into the core.

use std::panic::{catch_unwind, AssertUnwindSafe};

use paretoswarm_core as core;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// Name of the `paretoswarm.errors` class for a core error.
pub fn error_class(err: &core::Error) -> &'static str {
    match err {
        core::Error::InvalidInput(_) => "InvalidInputError",
        core::Error::NoSolution(_) => "NoSolutionError",
        core::Error::LimitReached(_) => "LimitReachedError",
    }
}

/// A core error turned into the matching `paretoswarm.errors` exception.
pub struct CoreError(pub core::Error);

impl From<core::Error> for CoreError {
    fn from(e: core::Error) -> Self {
        CoreError(e)
    }
}

impl From<CoreError> for PyErr {
    fn from(CoreError(err): CoreError) -> PyErr {
        Python::attach(|py| {
            let exception = py
                .import("paretoswarm.errors")
                .and_then(|m| m.getattr(error_class(&err)))
                .and_then(|cls| cls.call1((err.to_string(),)));
            match exception {
                Ok(value) => PyErr::from_value(value),
                Err(e) => e,
            }
        })
    }
}

/// Shorthand: a core result as a Python result.
pub fn py_result<T>(r: core::Result<T>) -> PyResult<T> {
    r.map_err(|e| CoreError(e).into())
}

/// Turn a core error into the matching `paretoswarm.errors` exception (the form for code
/// that holds a `Python` token).
#[allow(dead_code)]
pub fn to_py_err(_py: Python<'_>, err: core::Error) -> PyErr {
    CoreError(err).into()
}

/// Run core code without the GIL, turning a Rust panic into a Python RuntimeError
/// instead of letting it cross into Python as a PanicException.
pub fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(|_| PyRuntimeError::new_err("internal error in paretoswarm-core (please report it with the input)"))
}
