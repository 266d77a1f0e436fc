//! Speed, acceleration and load capacity at a pose.
//!
//! * Speed: at the pose, lambdadot = J Xdot ([`jacobian`]), so moving along coordinate k alone
//!   at rate v gives lambdadot_i = J_ik v: the largest v is v_max / max_i |J_ik|.
//! * Acceleration from rest: at zero speed the inverse dynamics is affine in the pose
//!   acceleration (no velocity terms, no friction: the Coulomb and viscous terms vanish at
//!   rest), so tau_i(a e_k) = c_i + a (tau_i(e_k) - c_i) with c the holding forces, and
//!   lambdaddot = J Xddot. The largest a keeps |tau_i| <= F and |J_ik a| <= a_max.
//! * Payload mass: at rest the forces are affine in the payload mass m (its weight acts at its
//!   CG; the inertia does not enter at rest): tau(m) = tau_0 + m (tau_1 - tau_0) with tau_0
//!   without payload and tau_1 with a 1 kg payload of the same shape.
//! * Tool force and moment: the external wrench enters linearly, tau(f e_k) = c + f t_k.

use nalgebra::Vector3;

use super::{
    Binding, Bound, CapacityError, CapacityOptions, Limit, Range, affine_limit, holding_force, unit_payload,
};
use crate::dynamics::{DynamicsOptions, inverse_dynamics};
use crate::kinematics::{PoseState, inverse_kinematics, jacobian};
use crate::model::{LEGS, MassProperties, Pose, Robot};

/// Load capacity at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Load {
    /// Largest payload mass (kg) held at rest, at the payload's CG and inertia per kg (a point
    /// mass at C without a payload).
    pub mass: Bound,
    /// Largest external force (N) at C along +x/-x, +y/-y, +z/-z (base frame; the force the
    /// environment applies to the platform, as evaluate's `wrench`), with the payload.
    pub force: [Range; 3],
    /// Largest external moment (N·m) about +x/-x, +y/-y, +z/-z, with the payload.
    pub moment: [Range; 3],
}

fn bound(value: f64, limit: Limit, leg: Option<usize>) -> Bound {
    Bound { value, binding: leg.map(|l| Binding { limit, leg: Some(l) }) }
}

/// The slider-speed bound on the rate of each pose coordinate at `pose` (m/s, rad/s).
pub fn speed_limits(robot: &Robot, pose: &Pose) -> Result<[Bound; 6], CapacityError> {
    let j = jacobian(robot, pose)?;
    let v = robot.limits().slider_speed;
    Ok(std::array::from_fn(|k| {
        let col: [f64; LEGS] = std::array::from_fn(|i| j[(i, k)]);
        let (value, leg) = affine_limit(&[0.0; LEGS], &col, v);
        bound(value, Limit::SliderSpeed, leg)
    }))
}

/// The smaller of two bounds (the first on a tie).
fn tighter(a: Bound, b: Bound) -> Bound {
    if b.value < a.value { b } else { a }
}

/// The largest acceleration from rest at `pose` along + and - of each coordinate (m/s²,
/// rad/s²), by the force limit and the slider acceleration limit. `robot` carries the payload.
pub fn acceleration_limits(
    robot: &Robot,
    pose: &Pose,
    opts: &CapacityOptions,
) -> Result<[Range; 6], CapacityError> {
    let c = holding_force(robot, pose, opts)?;
    super::check_holding(robot, &c)?;
    let j = jacobian(robot, pose)?;
    let lim = robot.limits();
    let mut out =
        [Range { plus: Bound { value: 0.0, binding: None }, minus: Bound { value: 0.0, binding: None } }; 6];
    for (k, r) in out.iter_mut().enumerate() {
        let mut acc = [0.0; 6];
        acc[k] = 1.0;
        let state = PoseState { pose: *pose, velocity: [0.0; 6], acceleration: acc };
        let kin = inverse_kinematics(robot, &state, opts.link_model)?;
        let t = inverse_dynamics(robot, &kin, &opts.dynamics)?.force;
        let a: [f64; LEGS] = std::array::from_fn(|i| t[i] - c[i]);
        let col: [f64; LEGS] = std::array::from_fn(|i| j[(i, k)]);
        for (sign, slot) in [(1.0, &mut r.plus), (-1.0, &mut r.minus)] {
            let a_s = a.map(|x| sign * x);
            let (f, fl) = affine_limit(&c, &a_s, lim.force);
            let (s, sl) = affine_limit(&[0.0; LEGS], &col.map(|x| sign * x), lim.slider_acceleration);
            *slot = tighter(bound(f, Limit::Force, fl), bound(s, Limit::SliderAcceleration, sl));
        }
    }
    Ok(out)
}

/// The actuator forces at rest at `pose` under `dynamics` (N).
fn static_force(
    robot: &Robot,
    pose: &Pose,
    opts: &CapacityOptions,
    dynamics: &DynamicsOptions,
) -> Result<[f64; LEGS], CapacityError> {
    holding_force(
        robot,
        pose,
        &CapacityOptions { link_model: opts.link_model, dynamics: *dynamics, ..Default::default() },
    )
}

/// Load capacity of `robot` (without payload) at `pose` carrying `payload`.
pub fn load_limits(
    robot: &Robot,
    payload: Option<&MassProperties>,
    pose: &Pose,
    opts: &CapacityOptions,
) -> Result<Load, CapacityError> {
    let f_max = robot.limits().force;
    // Payload mass: forces without payload, and with 1 kg of the payload's shape.
    let bare = static_force(robot, pose, opts, &opts.dynamics)?;
    super::check_holding(robot, &bare)?;
    let unit = robot.with_payload(&unit_payload(payload))?;
    let one = static_force(&unit, pose, opts, &opts.dynamics)?;
    let per_kg: [f64; LEGS] = std::array::from_fn(|i| one[i] - bare[i]);
    let (m, ml) = affine_limit(&bare, &per_kg, f_max);
    let mass = bound(m, Limit::Force, ml);
    // Tool wrench, with the payload.
    let loaded = match payload {
        Some(p) => robot.with_payload(p)?,
        None => robot.clone(),
    };
    let c = static_force(&loaded, pose, opts, &opts.dynamics)?;
    super::check_holding(&loaded, &c)?;
    let axis = |moment: bool, k: usize| -> Result<Range, CapacityError> {
        let mut d = opts.dynamics;
        let mut e = Vector3::zeros();
        e[k] = 1.0;
        if moment {
            d.wrench.moment += e;
        } else {
            d.wrench.force += e;
        }
        let t = static_force(&loaded, pose, opts, &d)?;
        let a: [f64; LEGS] = std::array::from_fn(|i| t[i] - c[i]);
        let (p, pl) = affine_limit(&c, &a, f_max);
        let (n, nl) = affine_limit(&c, &a.map(|x| -x), f_max);
        Ok(Range { plus: bound(p, Limit::Force, pl), minus: bound(n, Limit::Force, nl) })
    };
    let force = [axis(false, 0)?, axis(false, 1)?, axis(false, 2)?];
    let moment = [axis(true, 0)?, axis(true, 1)?, axis(true, 2)?];
    Ok(Load { mass, force, moment })
}
