//! The core's [`Stop`](paretoswarm_core::Stop) as a Python object: the budget of one
//! command, made where it starts and handed to every long-running function. Its cancel
//! flag is shared by every share of it and may be set from any thread (e.g. the one that
//! caught a KeyboardInterrupt while another waits in the core).

use std::time::Duration;

use paretoswarm_core as core;
use pyo3::prelude::*;

use crate::error::{invalid, BindingResult};

/// A deadline (or none) and a cancel flag.
#[pyclass(name = "Stop", module = "paretoswarm._core", frozen)]
pub struct PyStop {
    pub inner: core::Stop,
}

#[pymethods]
impl PyStop {
    /// A stop `seconds` from now; None or +inf: no deadline (only `cancel` stops it).
    /// Zero, a negative number, NaN or -inf is an InvalidInputError.
    #[new]
    #[pyo3(signature = (seconds=None))]
    fn new(seconds: Option<f64>) -> BindingResult<PyStop> {
        Ok(PyStop { inner: core::Stop::after_seconds(seconds)? })
    }

    /// Set the cancel flag: every function polling this stop, or a share of it, stops.
    fn cancel(&self) {
        self.inner.cancel();
    }

    /// True once `cancel` was called (on this stop or on one sharing its flag).
    #[getter]
    fn cancelled(&self) -> bool {
        self.inner.is_cancelled()
    }

    /// Seconds left before the deadline (0.0 once past it); None without a deadline.
    fn remaining(&self) -> Option<f64> {
        self.inner.remaining().map(|d| d.as_secs_f64())
    }

    /// True once the deadline has passed or the stop is cancelled.
    fn expired(&self) -> bool {
        self.inner.expired()
    }

    /// A stop for a part that may take `fraction` (0 to 1) of the time left; it shares
    /// this stop's cancel flag.
    fn share(&self, fraction: f64) -> BindingResult<PyStop> {
        if !(0.0..=1.0).contains(&fraction) {
            return Err(invalid(format!("a share of the time left is between 0 and 1, got {fraction}")));
        }
        Ok(PyStop { inner: self.inner.share(fraction) })
    }

    /// A stop that keeps `seconds` of the time left for what follows (its deadline that
    /// much earlier, never before now; +inf keeps it all); it shares this stop's cancel flag.
    fn keeping(&self, seconds: f64) -> BindingResult<PyStop> {
        if seconds.is_nan() || seconds < 0.0 {
            return Err(invalid(format!("the time kept must be a number of seconds ≥ 0, got {seconds}")));
        }
        let reserve = Duration::try_from_secs_f64(seconds).unwrap_or(Duration::MAX);
        Ok(PyStop { inner: self.inner.keeping(reserve) })
    }

    /// A stop `seconds` from now or at this one's deadline, whichever comes first (+inf:
    /// this one's); it shares this stop's cancel flag.
    fn within(&self, seconds: f64) -> BindingResult<PyStop> {
        if seconds.is_nan() || seconds < 0.0 {
            return Err(invalid(format!("the time must be a number of seconds ≥ 0, got {seconds}")));
        }
        match Duration::try_from_secs_f64(seconds.min(1e9)) {
            Ok(d) if seconds.is_finite() => Ok(PyStop { inner: self.inner.until(std::time::Instant::now() + d) }),
            _ => Ok(PyStop { inner: self.inner.clone() }),
        }
    }

    fn __repr__(&self) -> String {
        let state = if self.inner.is_cancelled() { ", cancelled" } else { "" };
        match self.inner.remaining() {
            Some(left) => format!("Stop(remaining={:.3}s{state})", left.as_secs_f64()),
            None => format!("Stop(no deadline{state})"),
        }
    }
}
