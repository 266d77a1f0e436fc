//! Travel ranges: from the reference pose, how far each pose coordinate can move, the other
//! five held, before a geometric limit (stroke, joint deflection, singularity, reach) is met.
//!
//! The search scans outward in steps of [`TRAVEL_STEP_LINEAR`] (m) or [`TRAVEL_STEP_ANGULAR`]
//! (rad) up to the search range, then bisects between the last pose that keeps every limit and
//! the first that breaks one, to [`TRAVEL_TOLERANCE`]. The travel is the first exit from the
//! reference along the line: a limit region thinner than one step could be stepped over, which
//! the steps (2 mm, 4 mrad) make implausible for machines of this size.

use super::{Binding, Bound, CapacityError, Limit, PoseMeasures, Range, pose_measures};
use crate::kinematics::{Kinematics, LinkModel};
use crate::model::{Pose, Robot};

/// Largest travel searched along x, y, z (m).
pub const TRAVEL_RANGE_LINEAR: f64 = 1.0;
/// Largest travel searched along psi, theta, phi (rad): pi/2, where the Euler-angle rates of
/// Eq. 2 become singular (psi) or the orientation parametrisation folds.
pub const TRAVEL_RANGE_ANGULAR: f64 = std::f64::consts::FRAC_PI_2;
/// Scan step along x, y, z (m).
pub const TRAVEL_STEP_LINEAR: f64 = 0.002;
/// Scan step along psi, theta, phi (rad).
pub const TRAVEL_STEP_ANGULAR: f64 = 0.004;
/// Width of the final bisection bracket (m or rad).
pub const TRAVEL_TOLERANCE: f64 = 1e-10;

/// Why a pose is outside: the limit broken, or `None` inside.
fn outside(robot: &Robot, pose: &Pose, model: LinkModel, kin: &mut Kinematics) -> Option<Binding> {
    match pose_measures(robot, pose, model, kin) {
        Ok(m) => m.first_broken(robot),
        Err(b) => Some(b),
    }
}

/// The largest travel along coordinate `coord` (0..6) in direction `sign` (+1 or -1) from
/// `reference`, and the limit that ends it. `reference` must keep every limit.
pub fn travel(robot: &Robot, reference: &Pose, coord: usize, sign: f64, model: LinkModel) -> Bound {
    let (range, step) = if coord < 3 {
        (TRAVEL_RANGE_LINEAR, TRAVEL_STEP_LINEAR)
    } else {
        (TRAVEL_RANGE_ANGULAR, TRAVEL_STEP_ANGULAR)
    };
    let mut kin = Kinematics::default();
    let at = |s: f64| {
        let mut p = *reference;
        p[coord] += sign * s;
        p
    };
    let mut inside = 0.0;
    let mut out = None;
    let mut s = 0.0;
    while s < range {
        let next = (s + step).min(range);
        if let Some(b) = outside(robot, &at(next), model, &mut kin) {
            out = Some((next, b));
            break;
        }
        inside = next;
        s = next;
    }
    let Some((mut hi, mut binding)) = out else {
        return Bound { value: range, binding: Some(Binding { limit: Limit::SearchRange, leg: None }) };
    };
    let mut lo = inside;
    while hi - lo > TRAVEL_TOLERANCE {
        let mid = 0.5 * (lo + hi);
        match outside(robot, &at(mid), model, &mut kin) {
            Some(b) => {
                hi = mid;
                binding = b;
            }
            None => lo = mid,
        }
    }
    Bound { value: lo, binding: Some(binding) }
}

/// [`travel`] in both directions of all six coordinates. Refuses a reference pose that breaks
/// a limit.
pub fn travel_limits(robot: &Robot, reference: &Pose, model: LinkModel) -> Result<[Range; 6], CapacityError> {
    check_reference(robot, reference, model)?;
    Ok(std::array::from_fn(|k| Range {
        plus: travel(robot, reference, k, 1.0, model),
        minus: travel(robot, reference, k, -1.0, model),
    }))
}

/// The reference's [`PoseMeasures`], or why it is outside.
pub fn check_reference(
    robot: &Robot,
    reference: &Pose,
    model: LinkModel,
) -> Result<PoseMeasures, CapacityError> {
    if let Some((index, &value)) = reference.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(CapacityError::Kinematics(crate::kinematics::IkError::NotFinite {
            field: "pose",
            index,
            value,
        }));
    }
    let mut kin = Kinematics::default();
    let m = pose_measures(robot, reference, model, &mut kin)
        .map_err(|binding| CapacityError::ReferenceOutside { binding, value: f64::NAN, limit: f64::NAN })?;
    if let Some(binding) = m.first_broken(robot) {
        let (value, limit) = m.value_and_limit(robot, &binding);
        return Err(CapacityError::ReferenceOutside { binding, value, limit });
    }
    Ok(m)
}
