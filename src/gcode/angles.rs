//! A/B/C words (degrees about X/Y/Z) to the pose angles `(psi, theta, phi)` of
//! `R = R_Y(theta) R_X(psi) R_Z(phi)`, and back.
//!
//! - [`AngleConvention::Direct`]: psi = A, theta = B, phi = C.
//! - [`AngleConvention::LinuxcncRpy`]: LinuxCNC's hexapod kinematics (genhexkins),
//!   `R = R_Z(C) R_Y(B) R_X(A)`.
//! - [`AngleConvention::PiUvw`]: PI hexapods (U, V, W about the moving X, Y, Z),
//!   `R = R_X(A) R_Y(B) R_Z(C)`.
//!
//! For the last two, `psi = asin(−R₁₂)`, `theta = atan2(R₀₂, R₂₂)`, `phi = atan2(R₁₀, R₁₁)`
//! (0-based row, column), with the 2π branch of theta and phi nearest the previous pose's.
//!
//! In a work frame W ([`super::frame`]) the words' rotation is in work axes: the pose angles
//! are those of `W R Wᵀ` ([`super::frame::pose_angles_in`]), and the words of a base pose
//! those of `Wᵀ R W` ([`super::frame::word_angles_in`]). The identity and a diagonal W (a half
//! turn about a base axis) keep exact arithmetic (a half turn about x with `direct`: psi = A,
//! theta = -B, phi = -C); any other W reads the angles back from the matrix as above, for
//! `direct` too.

use core::f64::consts::{FRAC_PI_2, TAU};

/// How A/B/C map onto the pose angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AngleConvention {
    /// psi = A, theta = B, phi = C (degrees to radians).
    #[default]
    Direct,
    /// Roll, pitch, yaw of LinuxCNC's genhexkins: R = Rz(C) Ry(B) Rx(A).
    LinuxcncRpy,
    /// PI hexapods' U, V, W about the moving axes: R = Rx(A) Ry(B) Rz(C).
    PiUvw,
}

/// Smallest accepted distance (rad) of psi from ±90°, where theta and phi are not defined.
pub const GIMBAL_MARGIN: f64 = 1e-9;

pub(crate) type M3 = [[f64; 3]; 3];

pub(crate) fn mul(a: &M3, b: &M3) -> M3 {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn rx(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

fn ry(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

fn rz(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// The rotation of the pose angles: `R_Y(theta) R_X(psi) R_Z(phi)`.
pub fn pose_matrix(psi: f64, theta: f64, phi: f64) -> M3 {
    mul(&ry(theta), &mul(&rx(psi), &rz(phi)))
}

/// The rotation of A, B, C (rad) under `conv`.
pub fn word_matrix(conv: AngleConvention, a: f64, b: f64, c: f64) -> M3 {
    match conv {
        AngleConvention::Direct => pose_matrix(a, b, c),
        AngleConvention::LinuxcncRpy => mul(&rz(c), &mul(&ry(b), &rx(a))),
        AngleConvention::PiUvw => mul(&rx(a), &mul(&ry(b), &rz(c))),
    }
}

/// `x + 2πk` nearest `near`.
fn nearest_branch(x: f64, near: f64) -> f64 {
    let k = ((near - x) / TAU).round();
    if k.is_finite() { x + k * TAU } else { x }
}

/// The pose angles of a rotation matrix: theta and phi on the 2π branch nearest `previous`
/// (rad). `Err(psi)` when psi is within [`GIMBAL_MARGIN`] of ±90°.
pub(crate) fn read_pose_angles(r: &M3, previous: [f64; 3]) -> Result<[f64; 3], f64> {
    let psi = (-r[1][2]).clamp(-1.0, 1.0).asin();
    if (psi.abs() - FRAC_PI_2).abs() <= GIMBAL_MARGIN {
        return Err(psi);
    }
    let theta = nearest_branch(r[0][2].atan2(r[2][2]), previous[1]);
    let phi = nearest_branch(r[1][0].atan2(r[1][1]), previous[2]);
    Ok([psi, theta, phi])
}

pub(crate) fn gimbal(abc: [f64; 3], psi: f64) -> String {
    format!(
        "A{} B{} C{} gives psi = {}°: within 1e-9 rad of ±90°, where the pose angles theta and phi are not defined",
        abc[0] + 0.0,
        abc[1] + 0.0,
        abc[2] + 0.0,
        psi.to_degrees()
    )
}

/// The pose angles (rad) of the words `abc` (degrees); `previous` (rad) picks the 2π branch
/// of theta and phi. `Err` when psi is within [`GIMBAL_MARGIN`] of ±90°.
pub fn pose_angles(conv: AngleConvention, abc: [f64; 3], previous: [f64; 3]) -> Result<[f64; 3], String> {
    let [a, b, c] = abc.map(f64::to_radians);
    if conv == AngleConvention::Direct {
        return Ok([a, b, c]);
    }
    read_pose_angles(&word_matrix(conv, a, b, c), previous).map_err(|psi| gimbal(abc, psi))
}

/// The words A, B, C (rad) of a rotation under `conv` (one of the solutions).
pub(crate) fn read_word_angles(conv: AngleConvention, r: &M3) -> [f64; 3] {
    match conv {
        // psi = asin(-R12), theta = atan2(R02, R22), phi = atan2(R10, R11).
        AngleConvention::Direct => {
            [(-r[1][2]).clamp(-1.0, 1.0).asin(), r[0][2].atan2(r[2][2]), r[1][0].atan2(r[1][1])]
        }
        // R = Rz(C) Ry(B) Rx(A): B = asin(-R20), A = atan2(R21, R22), C = atan2(R10, R00).
        AngleConvention::LinuxcncRpy => {
            [r[2][1].atan2(r[2][2]), (-r[2][0]).clamp(-1.0, 1.0).asin(), r[1][0].atan2(r[0][0])]
        }
        // R = Rx(A) Ry(B) Rz(C): B = asin(R02), A = atan2(-R12, R22), C = atan2(-R01, R00).
        AngleConvention::PiUvw => {
            [(-r[1][2]).atan2(r[2][2]), r[0][2].clamp(-1.0, 1.0).asin(), (-r[0][1]).atan2(r[0][0])]
        }
    }
}

/// The words A, B, C (degrees) of pose angles (rad) under `conv` (one of the solutions).
pub fn word_angles(conv: AngleConvention, angles: [f64; 3]) -> [f64; 3] {
    let abc = match conv {
        AngleConvention::Direct => angles,
        _ => read_word_angles(conv, &pose_matrix(angles[0], angles[1], angles[2])),
    };
    abc.map(f64::to_degrees)
}
