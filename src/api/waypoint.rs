//! The waypoint of a plan request (`waypoints[]`), shared by the plan request
//! ([`super::plan`]) and the G-code translation ([`super::gcode`]) that produces waypoints.

use serde::{Deserialize, Serialize};

/// How to get from the previous waypoint to this one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MoveDto {
    /// Straight line in pose space (G1), the default.
    #[default]
    Linear,
    /// Circular arc of C (G2/G3) about `center` in the plane normal to `normal`.
    Arc,
    /// Slider-space move, all sliders synchronised (G0).
    Rapid,
}

/// One waypoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointDto {
    /// [x, y, z, psi, theta, phi] (m, rad).
    pub pose: [f64; 6],
    /// The move that reaches this waypoint (ignored on the first). Default "linear".
    #[serde(default, rename = "move")]
    pub motion: MoveDto,
    /// Arc only: centre of the circle (base frame, m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    /// Arc only: normal of the circle's plane; the arc turns about it by the right-hand rule.
    /// Default (0, 0, 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 3]>,
    /// Arc only: extra full turns (a full circle when start = end and turns >= 1). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turns: Option<u32>,
    /// Arc only: radius tolerance t (m) of LinuxCNC's rule for the start and end radii:
    /// accepted if they differ by at most t, or by at most 100 t and 0.1% of the radius.
    /// Default 2.83e-5 (LinuxCNC's for mm programs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_tolerance: Option<f64>,
    /// Feed (m/s) of the linear or arc move that reaches this waypoint, in place of
    /// `limits.feed`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feed: Option<f64>,
    /// Corner tolerance (m) at this waypoint, in place of the request's `blend_tolerance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blend_tolerance: Option<f64>,
    /// Rest here (s) before the next move: an exact stop. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dwell: Option<f64>,
}
