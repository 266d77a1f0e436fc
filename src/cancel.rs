//! Cooperative cancellation of long computations: a token the caller can trip (a client that
//! went away) and that trips itself at a deadline. The planner, machine timing, the G-code
//! translation, evaluate and the capacity maps call [`Cancel::check`] at points a few
//! milliseconds of work apart, so that a cancelled request stops within that time instead of
//! running to its end on a worker nobody waits for.
//!
//! The token is part of the core (no I/O, no async: an atomic flag and a monotonic instant);
//! the service creates one per request and trips it when the request's deadline passes or its
//! client disconnects. [`Cancel::default`] never trips (the command line, the tests).

use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// A cancellation token; clones share it.
#[derive(Clone, Default)]
pub struct Cancel(Option<Arc<Inner>>);

struct Inner {
    tripped: AtomicBool,
    deadline: Option<Instant>,
    /// Tripping the parent trips this one (a server that stops cancels every request).
    parent: Option<Cancel>,
}

/// Why a computation stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the computation was cancelled: its deadline passed or its client went away")]
pub struct Cancelled;

impl Cancel {
    /// A token that trips at `deadline` (if any) or when [`Cancel::cancel`] is called.
    pub fn new(deadline: Option<Instant>) -> Self {
        Self(Some(Arc::new(Inner { tripped: AtomicBool::new(false), deadline, parent: None })))
    }

    /// A token that trips at `deadline` (if any), when cancelled, or when `self` trips.
    pub fn child(&self, deadline: Option<Instant>) -> Self {
        Self(Some(Arc::new(Inner { tripped: AtomicBool::new(false), deadline, parent: Some(self.clone()) })))
    }

    /// Trips the token (every clone sees it).
    pub fn cancel(&self) {
        if let Some(i) = &self.0 {
            i.tripped.store(true, Ordering::Relaxed);
        }
    }

    /// Whether the token has tripped or its deadline has passed.
    pub fn is_cancelled(&self) -> bool {
        match &self.0 {
            None => false,
            Some(i) => {
                if i.tripped.load(Ordering::Relaxed) {
                    return true;
                }
                let now = i.deadline.is_some_and(|d| Instant::now() >= d)
                    || i.parent.as_ref().is_some_and(Cancel::is_cancelled);
                if now {
                    i.tripped.store(true, Ordering::Relaxed);
                }
                now
            }
        }
    }

    /// `Err(Cancelled)` once the token has tripped.
    pub fn check(&self) -> Result<(), Cancelled> {
        if self.is_cancelled() { Err(Cancelled) } else { Ok(()) }
    }

    /// Whether the token can ever trip (a default token cannot).
    pub fn is_active(&self) -> bool {
        self.0.is_some()
    }
}

impl fmt::Debug for Cancel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            None => f.write_str("Cancel(never)"),
            Some(_) => write!(f, "Cancel(cancelled: {})", self.is_cancelled()),
        }
    }
}

/// Tokens compare equal: a token is how a computation is run, not what it computes (options
/// holding one compare by their values).
impl PartialEq for Cancel {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Calls `check` on `cancel` every `every` calls of [`Checkpoint::tick`]: for loops whose
/// single step is cheaper than a clock read is worth.
#[derive(Debug)]
pub struct Checkpoint<'a> {
    cancel: &'a Cancel,
    every: u32,
    count: u32,
}

impl<'a> Checkpoint<'a> {
    /// A checkpoint of `cancel` every `every` (at least 1) ticks.
    pub fn new(cancel: &'a Cancel, every: u32) -> Self {
        Self { cancel, every: every.max(1), count: 0 }
    }

    /// Counts one step; every `every` steps, the token's verdict.
    #[inline]
    pub fn tick(&mut self) -> Result<(), Cancelled> {
        self.count += 1;
        if self.count >= self.every {
            self.count = 0;
            return self.cancel.check();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_token_trips_when_cancelled_or_at_its_deadline_and_clones_share_it() {
        assert!(Cancel::default().check().is_ok());
        let c = Cancel::new(None);
        let clone = c.clone();
        assert!(clone.check().is_ok());
        c.cancel();
        assert_eq!(clone.check(), Err(Cancelled));
        let d = Cancel::new(Some(Instant::now() + Duration::from_millis(20)));
        assert!(d.check().is_ok());
        std::thread::sleep(Duration::from_millis(30));
        assert_eq!(d.check(), Err(Cancelled));
        let parent = Cancel::new(None);
        let child = parent.child(None);
        assert!(child.check().is_ok());
        child.cancel();
        assert!(parent.check().is_ok(), "a child does not trip its parent");
        let other = parent.child(None);
        parent.cancel();
        assert_eq!(other.check(), Err(Cancelled), "the parent trips its children");
        let past = Cancel::new(Some(Instant::now()));
        let mut cp = Checkpoint::new(&past, 3);
        assert!(cp.tick().is_ok() && cp.tick().is_ok());
        assert_eq!(cp.tick(), Err(Cancelled));
    }
}
