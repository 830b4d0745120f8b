//! The budget of one command: a deadline and a cancel flag, made once where the command
//! starts and handed down, by reference, to every part that can run long — searches,
//! distance tables, refinement, validation (as lacam3's `main.cpp` hands one `Deadline*`
//! to every part). Nothing below re-derives a limit of its own: a part that may use only a
//! share of what is left asks for a [`Stop::share`], which keeps the same cancel flag.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::error::{Error, Result};

/// Why a [`Stop`] says stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The deadline has passed.
    Deadline,
    /// Someone set the cancel flag (an interrupt, a progress display, a caller).
    Cancelled,
}

impl StopReason {
    /// "time_limit" or "cancelled", the words plans and fronts record.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Deadline => "time_limit",
            StopReason::Cancelled => "cancelled",
        }
    }
}

/// A deadline (or none: no limit) and a cancel flag shared by every copy and every share.
///
/// Cheap to clone and to poll: [`Stop::reason`] reads the clock and one atomic. Loops whose
/// steps cost less than a microsecond poll through a [`Poll`], which reads the clock every
/// few hundred calls.
#[derive(Debug, Clone)]
pub struct Stop {
    deadline: Option<Instant>,
    cancel: Arc<AtomicBool>,
}

impl Default for Stop {
    fn default() -> Self {
        Stop::never()
    }
}

impl Stop {
    /// No deadline; stops only when cancelled.
    pub fn never() -> Stop {
        Stop { deadline: None, cancel: Arc::new(AtomicBool::new(false)) }
    }

    /// Stops at `deadline`.
    pub fn at(deadline: Instant) -> Stop {
        Stop { deadline: Some(deadline), cancel: Arc::new(AtomicBool::new(false)) }
    }

    /// Stops `limit` from now.
    pub fn after(limit: Duration) -> Stop {
        Stop::at(Instant::now() + limit)
    }

    /// Stops `seconds` from now: `None` or `+inf` is no limit (the one meaning of infinity
    /// everywhere); zero, a negative number or NaN is refused.
    pub fn after_seconds(seconds: Option<f64>) -> Result<Stop> {
        match seconds {
            None => Ok(Stop::never()),
            Some(s) if s == f64::INFINITY => Ok(Stop::never()),
            // Far beyond any run, and within what `Instant` can hold on every platform.
            Some(s) if s.is_finite() && s > 0.0 => Ok(Stop::after(Duration::from_secs_f64(s.min(1e9)))),
            Some(s) => {
                Err(Error::InvalidInput(format!("the time limit must be a positive number of seconds, got {s}")))
            }
        }
    }

    /// The same stop with `flag` as its cancel flag (e.g. one a caller already watches).
    pub fn with_flag(mut self, flag: Arc<AtomicBool>) -> Stop {
        self.cancel = flag;
        self
    }

    /// The deadline, if any.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// The shared cancel flag.
    pub fn flag(&self) -> &Arc<AtomicBool> {
        &self.cancel
    }

    /// Sets the cancel flag: this stop, every copy and every share stop.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// True once the cancel flag is set.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Why to stop now, if at all (cancellation first: it is what the user did).
    pub fn reason(&self) -> Option<StopReason> {
        if self.is_cancelled() {
            Some(StopReason::Cancelled)
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(StopReason::Deadline)
        } else {
            None
        }
    }

    /// True when the deadline has passed or the flag is set.
    pub fn expired(&self) -> bool {
        self.reason().is_some()
    }

    /// Time left before the deadline (zero once past it); `None` without a deadline.
    pub fn remaining(&self) -> Option<Duration> {
        self.deadline.map(|d| d.saturating_duration_since(Instant::now()))
    }

    /// A stop for a part that may take `fraction` (0..=1) of the time left: its deadline
    /// is that far from now (never later than this one's), its flag this one's. Without a
    /// deadline the share has none either. A fraction outside 0..=1 is clamped (NaN: 0).
    pub fn share(&self, fraction: f64) -> Stop {
        let fraction = if fraction.is_nan() { 0.0 } else { fraction.clamp(0.0, 1.0) };
        let now = Instant::now();
        let deadline = self.deadline.map(|d| (now + d.saturating_duration_since(now).mul_f64(fraction)).min(d));
        Stop { deadline, cancel: self.cancel.clone() }
    }

    /// A stop that ends at `at` or at this one's deadline, whichever comes first, with this
    /// one's flag.
    pub fn until(&self, at: Instant) -> Stop {
        let deadline = Some(self.deadline.map_or(at, |d| d.min(at)));
        Stop { deadline, cancel: self.cancel.clone() }
    }

    /// A stop that keeps `reserve` of the time left for what follows (e.g. writing the
    /// result): its deadline is `reserve` before this one's, but never before now.
    pub fn keeping(&self, reserve: Duration) -> Stop {
        let now = Instant::now();
        let deadline = self.deadline.map(|d| d.checked_sub(reserve).map_or(now, |t| t.max(now)));
        Stop { deadline, cancel: self.cancel.clone() }
    }

    /// `Err(LimitReached)` naming `what` when it is time to stop.
    pub fn check(&self, what: &str) -> Result<()> {
        self.reason().map_or(Ok(()), |reason| Err(reason.error(what)))
    }
}

impl StopReason {
    /// The `LimitReached` error of `what` stopped for this reason.
    pub fn error(self, what: &str) -> Error {
        match self {
            StopReason::Deadline => Error::LimitReached(format!("{what} reached the time limit")),
            StopReason::Cancelled => Error::LimitReached(format!("{what} was stopped")),
        }
    }
}

/// Polls a [`Stop`] from a hot loop: the clock is read every `every` calls, and once the
/// stop has said stop it keeps saying so.
#[derive(Debug)]
pub struct Poll<'s> {
    stop: &'s Stop,
    every: u32,
    count: u32,
    stopped: Option<StopReason>,
}

impl<'s> Poll<'s> {
    /// Reads the clock every `every` calls (at least 1).
    pub fn new(stop: &'s Stop, every: u32) -> Poll<'s> {
        Poll { stop, every: every.max(1), count: 0, stopped: None }
    }

    /// Why to stop, if it is time to.
    pub fn reason(&mut self) -> Option<StopReason> {
        if self.stopped.is_none() {
            self.count += 1;
            if self.count >= self.every {
                self.count = 0;
                self.stopped = self.stop.reason();
            }
        }
        self.stopped
    }

    /// True when it is time to stop.
    pub fn expired(&mut self) -> bool {
        self.reason().is_some()
    }

    /// `Err(LimitReached)` naming `what` when it is time to stop.
    pub fn check(&mut self, what: &str) -> Result<()> {
        self.reason().map_or(Ok(()), |reason| Err(reason.error(what)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infinity_and_none_mean_no_limit_and_bad_limits_are_refused() {
        assert!(Stop::after_seconds(None).unwrap().deadline().is_none());
        assert!(Stop::after_seconds(Some(f64::INFINITY)).unwrap().deadline().is_none());
        for bad in [0.0, -1.0, f64::NAN, f64::NEG_INFINITY] {
            assert!(matches!(Stop::after_seconds(Some(bad)), Err(Error::InvalidInput(_))), "{bad}");
        }
        assert!(Stop::after_seconds(Some(1e300)).unwrap().deadline().is_some());
    }

    #[test]
    fn a_share_never_outlives_its_parent_and_shares_its_flag() {
        let parent = Stop::after(Duration::from_secs(10));
        let half = parent.share(0.5);
        let left = half.remaining().unwrap();
        assert!(left <= Duration::from_secs(5) && left > Duration::from_secs(4));
        assert!(parent.share(2.0).deadline().unwrap() <= parent.deadline().unwrap());
        assert!(parent.until(Instant::now() + Duration::from_secs(100)).deadline() == parent.deadline());
        half.cancel();
        assert_eq!(parent.reason(), Some(StopReason::Cancelled));
        assert!(Stop::never().share(0.1).deadline().is_none());
        assert!(parent.share(f64::NAN).remaining().unwrap() <= Duration::from_millis(1));
        assert!(parent.keeping(Duration::MAX).remaining().unwrap() <= Duration::from_millis(1));
    }

    #[test]
    fn a_past_deadline_stops_and_a_reserve_never_goes_back_in_time() {
        let stop = Stop::at(Instant::now() - Duration::from_millis(1));
        assert_eq!(stop.reason(), Some(StopReason::Deadline));
        assert!(matches!(stop.check("the search"), Err(Error::LimitReached(m)) if m.contains("time limit")));
        let short = Stop::after(Duration::from_millis(10)).keeping(Duration::from_secs(5));
        assert!(short.remaining().unwrap() <= Duration::from_millis(1));
        let mut poll = Poll::new(&stop, 3);
        assert_eq!((poll.expired(), poll.expired(), poll.expired()), (false, false, true));
        assert!(poll.expired());
    }
}
