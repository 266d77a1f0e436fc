//! Rapid (G0) moves: slider-space motion.
//!
//! Each slider runs its own rest-to-rest profile from `lambda(start)` to `lambda(end)` (inverse
//! kinematics of the two waypoints), all six synchronised ([`Synchronized6`]) under the slider
//! limits. The pose at time t is the forward kinematics of `lambda(t)`; the pose rates follow
//! from the Jacobian J = dλ/dX: `Xdot = J⁻¹ λdot` and `Xddot = J⁻¹ (λddot − Jdot Xdot)`, where
//! `Jdot Xdot` is the slider acceleration of the inverse kinematics at (X, Xdot, Xddot = 0).
//! So the returned pose state is exactly consistent with the slider profiles.
//!
//! Forward kinematics is warm-started: at planning time the move is solved at
//! [`RAPID_KNOTS`] + 1 evenly spaced instants, each from the previous solution (which also
//! proves the move solvable there); a query starts Newton's method from the cubic Hermite
//! interpolation of the two neighbouring knots' poses and velocities, which is within a few
//! micrometres, so one or two Newton steps converge.

use crate::kinematics::{FkOptions, LinkModel, PoseState, forward_kinematics, inverse_kinematics, jacobian};
use crate::linalg::Lu6;
use crate::model::{LEGS, Pose, Robot};

use super::profile::{AxisLimits, AxisProfile, Limit, Synchronized6};
use super::types::{
    Binding, LimitSource, LocalPhases, PathLimits, ProfileBindings, TrajectoryError, profile_phases,
};
use crate::kinematics::ForwardKinematicsError;

/// Number of warm-start intervals of a rapid move.
pub const RAPID_KNOTS: usize = 32;
/// Forward-kinematics tolerance of a rapid move (m of slider residual).
pub const RAPID_FK_TOLERANCE: f64 = 1e-13;
/// Newton iteration budget per query.
const RAPID_FK_ITERATIONS: usize = 50;

/// A rapid move.
#[derive(Debug, Clone, PartialEq)]
pub struct RapidMotion {
    lambda0: [f64; LEGS],
    sync: Synchronized6,
    start: Pose,
    end: Pose,
    /// Knot poses and pose velocities at `i * T / RAPID_KNOTS`.
    knots: Vec<(Pose, Pose)>,
}

impl RapidMotion {
    /// Plans a rapid move; `last` is the index of the end waypoint (for error fields).
    pub fn new(
        robot: &Robot,
        start: &Pose,
        end: &Pose,
        lim: &PathLimits,
        last: usize,
    ) -> Result<Self, TrajectoryError> {
        let ik = |pose: &Pose, i: usize| {
            crate::kinematics::inverse_kinematics_position(robot, pose).map(|(l, _)| l).map_err(|source| {
                TrajectoryError::Unreachable { field: format!("waypoints[{i}].pose"), source }
            })
        };
        let lambda0 = ik(start, last - 1)?;
        let lambda1 = ik(end, last)?;
        let d: [f64; LEGS] = core::array::from_fn(|i| lambda1[i] - lambda0[i]);
        let axis =
            AxisLimits { v_max: lim.slider_velocity, a_max: lim.slider_acceleration, j_max: lim.slider_jerk };
        let sync = Synchronized6::new(&d, &[axis; LEGS])
            .map_err(|source| TrajectoryError::Profile { field: format!("waypoints[{last}]"), source })?;
        let mut r =
            Self { lambda0, sync, start: *start, end: *end, knots: Vec::with_capacity(RAPID_KNOTS + 1) };
        let big_t = sync.duration();
        let mut guess = *start;
        for i in 0..=RAPID_KNOTS {
            let tau = big_t * i as f64 / RAPID_KNOTS as f64;
            let s = r.solve(robot, tau, &guess).map_err(|source| TrajectoryError::ForwardKinematics {
                field: format!("waypoints[{last}]"),
                t: tau,
                source,
            })?;
            r.knots.push((s.pose, s.velocity));
            // Next guess: first-order extrapolation.
            let h = big_t / RAPID_KNOTS as f64;
            guess = core::array::from_fn(|c| s.pose[c] + h * s.velocity[c]);
        }
        Ok(r)
    }

    /// The end waypoint's pose.
    pub fn end_pose(&self) -> Pose {
        self.end
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.sync.duration()
    }

    /// Slider positions, velocities and accelerations at `tau` (s, clamped).
    pub fn sliders(&self, tau: f64) -> [(f64, f64, f64); LEGS] {
        let st = self.sync.at(tau);
        core::array::from_fn(|i| (self.lambda0[i] + st[i].p, st[i].v, st[i].a))
    }

    /// The synchronised slider profiles (positions relative to the start).
    pub fn profiles(&self) -> &Synchronized6 {
        &self.sync
    }

    /// Phases of the limiting slider, with its limits as bindings.
    pub fn phases(&self) -> LocalPhases {
        match self.sync.limiting_axis() {
            None => Vec::new(),
            Some(i) => {
                let b = |limit| Some(Binding { source: LimitSource::Slider(i), limit });
                let profile: &AxisProfile = &self.sync.profiles()[i];
                profile_phases(
                    profile,
                    &ProfileBindings {
                        velocity: b(Limit::Velocity),
                        acceleration: b(Limit::Acceleration),
                        jerk: b(Limit::Jerk),
                    },
                )
            }
        }
    }

    /// Pose state at `tau`; on failure the time and the reason.
    pub fn state(&self, robot: &Robot, tau: f64) -> Result<PoseState, (f64, ForwardKinematicsError)> {
        let big_t = self.duration();
        if !(tau > 0.0) {
            return Ok(PoseState::at_rest(self.start));
        }
        if tau >= big_t {
            return Ok(PoseState::at_rest(self.end));
        }
        let h = big_t / RAPID_KNOTS as f64;
        let i = ((tau / h) as usize).min(RAPID_KNOTS - 1);
        let (p0, v0) = &self.knots[i];
        let (p1, v1) = &self.knots[i + 1];
        let x = (tau - h * i as f64) / h;
        let (x2, x3) = (x * x, x * x * x);
        let (h00, h10, h01, h11) =
            (2.0 * x3 - 3.0 * x2 + 1.0, x3 - 2.0 * x2 + x, -2.0 * x3 + 3.0 * x2, x3 - x2);
        let guess: Pose =
            core::array::from_fn(|c| h00 * p0[c] + h10 * h * v0[c] + h01 * p1[c] + h11 * h * v1[c]);
        self.solve(robot, tau, &guess).map_err(|e| (tau, e))
    }

    fn solve(&self, robot: &Robot, tau: f64, guess: &Pose) -> Result<PoseState, ForwardKinematicsError> {
        let sl = self.sliders(tau);
        let lambda: [f64; LEGS] = core::array::from_fn(|i| sl[i].0);
        let opts = FkOptions {
            initial: Some(*guess),
            tolerance: RAPID_FK_TOLERANCE,
            max_iterations: RAPID_FK_ITERATIONS,
        };
        let fk = forward_kinematics(robot, &lambda, &opts)?;
        let pose = fk.pose;
        let j = jacobian(robot, &pose).map_err(ForwardKinematicsError::BadInitial)?;
        let rows: [[f64; 6]; 6] = core::array::from_fn(|r| core::array::from_fn(|c| j[(r, c)]));
        let lu =
            Lu6::factor(rows).map_err(|_| ForwardKinematicsError::Singular { iteration: fk.iterations })?;
        let lambda_dot: [f64; LEGS] = core::array::from_fn(|i| sl[i].1);
        let velocity = lu.solve(&lambda_dot);
        // Jdot Xdot = slider acceleration of the IK with zero pose acceleration.
        let k = inverse_kinematics(
            robot,
            &PoseState { pose, velocity, acceleration: [0.0; 6] },
            LinkModel::Slender,
        )
        .map_err(ForwardKinematicsError::BadInitial)?;
        let jdot_xdot = k.lambda_ddot();
        let rhs: [f64; LEGS] = core::array::from_fn(|i| sl[i].2 - jdot_xdot[i]);
        let acceleration = lu.solve(&rhs);
        Ok(PoseState { pose, velocity, acceleration })
    }
}
