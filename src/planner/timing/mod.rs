//! Timings of a geometric path: how fast the platform runs along it.
//!
//! * [`coordinate`]: time-optimal under per-pose-coordinate velocity and acceleration limits
//!   and the feed (the phase-plane parametrisation of blended chains; lines and arcs are timed
//!   in closed form by [`crate::planner::profile`]);
//! * [`reachability`]: a generic TOPP-RA solver (Pham & Pham 2018) over constraint rows
//!   affine in (s̈, ṡ²) on a grid of the path parameter;
//! * [`machine`]: the machine's own limits (slider speed, slider acceleration, actuator force
//!   from the full inverse dynamics, feed, optional coordinate limits) turned into those rows,
//!   with Coulomb friction handled by linearise-solve-verify rounds;
//! * [`jerk`]: with a slider jerk limit, a double-S profile of the path parameter under bounds
//!   that keep every machine limit and the slider jerk.

pub mod coordinate;
pub mod jerk;
pub mod machine;
pub mod reachability;

use core::sync::atomic::{AtomicUsize, Ordering};

/// The interval of the previous query of a timing, remembered so that sequential queries (the
/// planner samples in time order) check it and its successor before searching. Any value is
/// valid: it is checked before use. Relaxed atomics keep the timings `Sync`; clones copy it,
/// comparisons ignore it.
#[derive(Debug, Default)]
pub(crate) struct Hint(AtomicUsize);

impl Clone for Hint {
    fn clone(&self) -> Self {
        Self(AtomicUsize::new(self.0.load(Ordering::Relaxed)))
    }
}

impl PartialEq for Hint {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Hint {
    /// The interval `i` of `times` (start times of n intervals, then the end) that holds
    /// `tau`: `times[i] <= tau < times[i + 1]`, the last one everything after its start.
    #[inline]
    pub(crate) fn locate(&self, times: &[f64], tau: f64) -> usize {
        let n = times.len() - 1;
        let inside = |i: usize| i < n && times[i] <= tau && (i + 1 == n || tau < times[i + 1]);
        let h = self.0.load(Ordering::Relaxed);
        let i = if inside(h) {
            h
        } else if inside(h + 1) {
            h + 1
        } else {
            times[1..n].partition_point(|&t| t <= tau)
        };
        self.0.store(i, Ordering::Relaxed);
        i
    }
}
