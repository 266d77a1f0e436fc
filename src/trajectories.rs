//! The paper's Section 4 test trajectories, sampled analytically.

use crate::kinematics::PoseState;
use crate::model::Robot;

/// The circle of Section 4: C(t) = (r cos wt, r sin wt, z_home), zero orientation,
/// w = rpm 2 pi / 60, with its exact derivatives.
pub fn circle(robot: &Robot, radius: f64, rpm: f64, t: f64) -> PoseState {
    let w = rpm * 2.0 * std::f64::consts::PI / 60.0;
    let (s, c) = (w * t).sin_cos();
    let z = robot.home()[2];
    PoseState {
        pose: [radius * c + robot.home()[0], radius * s + robot.home()[1], z, 0.0, 0.0, 0.0],
        velocity: [-radius * w * s, radius * w * c, 0.0, 0.0, 0.0, 0.0],
        acceleration: [-radius * w * w * c, -radius * w * w * s, 0.0, 0.0, 0.0, 0.0],
    }
}

/// Eq. 33: from rest at home, Xddot = +A for t < t_switch and -A from t_switch on.
pub fn constant_acceleration(robot: &Robot, accel: [f64; 6], t_switch: f64, t: f64) -> PoseState {
    let home = robot.home();
    let mut s = PoseState::at_rest(home);
    for k in 0..6 {
        let a = accel[k];
        if t < t_switch {
            s.pose[k] = home[k] + 0.5 * a * t * t;
            s.velocity[k] = a * t;
            s.acceleration[k] = a;
        } else {
            let ts = t_switch;
            let dt = t - ts;
            s.pose[k] = home[k] + 0.5 * a * ts * ts + a * ts * dt - 0.5 * a * dt * dt;
            s.velocity[k] = a * ts - a * dt;
            s.acceleration[k] = -a;
        }
    }
    s
}

/// The accelerations of Eq. 33 (m/s², rad/s²).
pub const PAPER_CONSTANT_ACCELERATION: [f64; 6] = [0.1, 0.1, 0.1, 0.05, 0.05, 0.1];
