//! Limit checks of one instant: stroke (with margins), slider speed, acceleration and force,
//! universal- and spherical-joint deflection, and nearness to a parallel singularity. The
//! planner builds its trajectory-wide report on these.

use crate::kinematics::{Kinematics, Singularity};
use crate::model::{LEGS, Robot};

/// Which limit a [`Violation`] breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum ViolationKind {
    /// lambda outside [margin, stroke - margin].
    Stroke,
    /// |lambdadot| above the slider speed limit.
    SliderSpeed,
    /// |lambdaddot| above the slider acceleration limit.
    SliderAcceleration,
    /// |d³λ/dt³| above the slider jerk limit of a jerk-limited plan (trajectory checks only).
    SliderJerk,
    /// |tau| above the actuator force limit.
    Force,
    /// Universal-joint deflection above its limit.
    UJoint,
    /// Spherical-joint deflection above its limit.
    SJoint,
    /// Condition number of T1 above its limit (near a parallel singularity).
    Singularity,
}

impl ViolationKind {
    /// The wire name (snake_case).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Stroke => "stroke",
            Self::SliderSpeed => "slider_speed",
            Self::SliderAcceleration => "slider_acceleration",
            Self::SliderJerk => "slider_jerk",
            Self::Force => "force",
            Self::UJoint => "u_joint",
            Self::SJoint => "s_joint",
            Self::Singularity => "singularity",
        }
    }
}

/// One broken limit at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// Which limit.
    pub kind: ViolationKind,
    /// The leg (None for the singularity measure, which belongs to the whole machine).
    pub leg: Option<usize>,
    /// The offending value (m, m/s, m/s², N, rad, or a condition number).
    pub value: f64,
    /// The limit it broke (for the stroke: the end of the allowed range it crossed).
    pub limit: f64,
}

/// Distance of each slider to the nearer end of its allowed range
/// [`crate::model::Leg::lambda_range`] (m); negative outside.
pub fn stroke_margins(robot: &Robot, kin: &Kinematics) -> [f64; LEGS] {
    let m = robot.limits().stroke_margin;
    std::array::from_fn(|i| robot.legs()[i].stroke_margin(m, kin.legs[i].lambda))
}

/// Every limit broken at this instant. `force` is checked when given; `singularity` likewise.
pub fn violations(
    robot: &Robot,
    kin: &Kinematics,
    force: Option<&[f64; LEGS]>,
    singularity: Option<&Singularity>,
) -> Vec<Violation> {
    let lim = robot.limits();
    let mut out = Vec::new();
    let u = kin.u_angles(robot);
    let s = kin.s_angles(robot);
    for (i, leg) in robot.legs().iter().enumerate() {
        let k = &kin.legs[i];
        let (lo, hi) = leg.lambda_range(lim.stroke_margin);
        if k.lambda < lo {
            out.push(Violation { kind: ViolationKind::Stroke, leg: Some(i), value: k.lambda, limit: lo });
        } else if k.lambda > hi {
            out.push(Violation { kind: ViolationKind::Stroke, leg: Some(i), value: k.lambda, limit: hi });
        }
        let mut over = |kind, value: f64, limit: f64| {
            if value.abs() > limit {
                out.push(Violation { kind, leg: Some(i), value, limit });
            }
        };
        over(ViolationKind::SliderSpeed, k.lambda_dot, lim.slider_speed);
        over(ViolationKind::SliderAcceleration, k.lambda_ddot, lim.slider_acceleration);
        if let Some(f) = force {
            over(ViolationKind::Force, f[i], lim.force);
        }
        over(ViolationKind::UJoint, u[i], lim.u_angle);
        over(ViolationKind::SJoint, s[i], lim.s_angle);
    }
    if let Some(sg) = singularity
        && !(sg.t1_condition <= lim.max_condition)
    {
        out.push(Violation {
            kind: ViolationKind::Singularity,
            leg: None,
            value: sg.t1_condition,
            limit: lim.max_condition,
        });
    }
    out
}
