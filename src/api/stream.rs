//! A plan whose samples are computed on demand, in pieces: the trajectory and its checks first
//! ([`PreparedPlan::plan_unsampled`]: the answer without its samples, with the exact sample
//! count the plan has), then the samples, a chunk at a time, from a [`SampleCursor`] that owns
//! what it needs. The service streams long plans from it (memory bounded by a chunk however
//! long the plan) and builds whole answers from it too (the same numbers: the same sample
//! times, the same evaluation as the planner's own sampling).

use std::sync::Arc;

use super::error::ApiError;
use super::plan::{PlanResponse, PlanSampleOut, PreparedPlan, plan_error};
use crate::model::Robot;
use crate::planner::check::Evaluator;
use crate::planner::plan::{PlanOptions, plan, sample_count};
use crate::planner::trajectory::Trajectory;

/// The samples of a planned trajectory, in order, a chunk at a time.
#[derive(Debug, Clone)]
pub struct SampleCursor {
    robot: Arc<Robot>,
    trajectory: Trajectory,
    opts: PlanOptions,
    pose_state: bool,
    gcode: Option<crate::gcode::Translation>,
    count: usize,
    next: usize,
}

impl PreparedPlan {
    /// Plans the trajectory and checks it (slow-down stretches included), without sampling it:
    /// the answer with an empty `samples` and the `sample_count` the plan has at the request's
    /// period, and the cursor of those samples. No sample cap applies here (the check grid is
    /// bounded by `opts.max_samples`, as in a whole plan): the caller bounds the count.
    pub fn plan_unsampled(self) -> Result<(PlanResponse, SampleCursor), ApiError> {
        // One sample (the end) instead of all of them: the planner's options otherwise as
        // asked; the checks do not depend on the period.
        let mut opts = self.opts.clone();
        opts.sample_period = f64::MAX;
        let planned =
            plan(&self.prepared.robot, &self.input, &opts).map_err(|e| self.error(plan_error(e)))?;
        let mut header = self.response(&planned);
        header.samples = Vec::new();
        let count = sample_count(planned.trajectory.duration(), self.opts.sample_period);
        header.sample_count = count;
        let cursor = SampleCursor {
            robot: self.prepared.robot,
            trajectory: planned.trajectory,
            opts: self.opts,
            pose_state: self.pose_state,
            gcode: self.gcode,
            count,
            next: 0,
        };
        Ok((header, cursor))
    }
}

impl SampleCursor {
    /// The number of samples of the plan.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The index of the next sample.
    pub fn position(&self) -> usize {
        self.next
    }

    /// Sets the token the next chunks ask (each streamed chunk runs under a deadline of its
    /// own).
    pub fn set_cancel(&mut self, cancel: crate::cancel::Cancel) {
        self.opts.cancel = cancel;
    }

    /// Whether every sample has been given.
    pub fn is_done(&self) -> bool {
        self.next >= self.count
    }

    /// Whether the samples carry the pose state (`include`).
    pub fn pose_state(&self) -> bool {
        self.pose_state
    }

    /// Whether the samples carry the motor setpoints (the robot has drives).
    pub fn motor(&self) -> bool {
        self.robot.drives().is_some()
    }

    /// The sample period (s).
    pub fn period(&self) -> f64 {
        self.opts.sample_period
    }

    /// The time of sample `k`: `k` periods, the last one the end of the trajectory (the
    /// planner's `sample_times`).
    pub fn time(&self, k: usize) -> f64 {
        if k + 1 >= self.count { self.trajectory.duration() } else { k as f64 * self.opts.sample_period }
    }

    /// The next at most `max` samples (none when done); an error names the instant (and for a
    /// G-code plan the program line) where the trajectory cannot be evaluated.
    pub fn next_chunk(&mut self, max: usize) -> Result<Vec<PlanSampleOut>, ApiError> {
        let end = self.count.min(self.next.saturating_add(max.max(1)));
        let mut out = Vec::with_capacity(end.saturating_sub(self.next));
        let mut ev = Evaluator::new(&self.robot, &self.trajectory, &self.opts);
        for k in self.next..end {
            let t = self.time(k);
            let s = ev.sample(t).map_err(|e| {
                let e = plan_error(e);
                match &self.gcode {
                    Some(tr) => super::gcode::locate(e, tr),
                    None => e,
                }
            })?;
            out.push(PlanSampleOut::new(&s, self.pose_state, self.robot.drives()));
        }
        self.next = end;
        Ok(out)
    }
}

/// The exact decimal text of sample `k`'s time in a CSV row: `k` periods rounded to the
/// period's own decimals (`0.009`, not `0.009000000000000001`), the last sample (the end of
/// the trajectory, not a multiple of the period) in full.
pub fn time_text(k: usize, count: usize, period: f64, t: f64) -> String {
    if k + 1 >= count {
        return format!("{t}");
    }
    let decimals = format!("{period}").split_once('.').map_or(0, |(_, d)| d.len());
    format!("{:.*}", decimals, k as f64 * period)
}

#[cfg(test)]
mod tests {
    use super::time_text;

    #[test]
    fn times_are_the_multiples_of_the_period() {
        assert_eq!(time_text(9, 100, 0.001, 9.0 * 0.001), "0.009");
        assert_eq!(format!("{}", 9.0 * 0.001), "0.009000000000000001", "the case it fixes");
        assert_eq!(time_text(0, 100, 0.001, 0.0), "0.000");
        assert_eq!(time_text(3, 100, 0.0005, 0.0015), "0.0015");
        assert_eq!(time_text(7, 100, 2.0, 14.0), "14");
        assert_eq!(time_text(99, 100, 0.001, 0.098765), "0.098765", "the end in full");
    }
}
