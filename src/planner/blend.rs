//! Corner blending of consecutive linear moves (G64-like), after Kunz & Stilman,
//! "Time-Optimal Trajectory Generation for Path Following with Bounded Acceleration and
//! Velocity" (RSS 2012), the path model behind MoveIt's TOTG.
//!
//! The chain of straight lines through the waypoints (in the six-dimensional pose space, with
//! metres and radians as their own units, Euclidean norm) gets a circular arc at every interior
//! corner, tangent to both lines. At a corner with turning angle α between the unit directions
//! y₁ (in) and y₂ (out), the arc starts and ends at the distance ℓ from the corner along the
//! lines and has the radius r = ℓ / tan(α/2).
//!
//! **Tolerance definition** (CNC's, LinuxCNC's `G64 P`): the tolerance δ of a corner is the
//! largest distance of the blended path from the programmed polyline. Over the arc the
//! distance to the nearer line grows from 0 at the tangent points to r (1 − cos(α/2)) at the
//! arc's middle, so δ allows
//!
//! ```text
//! ℓ = min(L₁/2, L₂/2, δ / (tan(α/4) cos(α/2)))        (r (1 − cos(α/2)) = ℓ tan(α/4) cos(α/2))
//! ```
//!
//! (L₁, L₂ the line lengths: halving the lines keeps neighbouring blends apart). The distance
//! of the arc's middle from the corner point itself is larger, r (1/cos(α/2) − 1) = ℓ tan(α/4)
//! (δ / cos(α/2) when δ sets ℓ: the blend cuts the corner). Outside the blends the path is the polyline. The 6-D
//! distance bounds both the deviation of the tool point C (m) and that of every Euler angle
//! (rad) by δ; when the orientation does not change it is the distance of C. Each corner has
//! its own δ (a waypoint's `blend_tolerance`, else the path's).
//!
//! **Feed**: each line segment keeps the feed of its move; a blend arc takes the smaller of
//! its two moves' feeds.
//!
//! A corner is not rounded (the chain is split there, with an exact stop) when the path
//! reverses (α within [`REVERSAL_ANGLE`] of π). A corner with α below [`STRAIGHT_ANGLE`]
//! needs no rounding: the lines join with a continuous tangent.

use crate::model::Pose;

/// Corners turning by less than this (rad) are straight: no blend arc.
pub const STRAIGHT_ANGLE: f64 = 1e-9;
/// Corners within this angle (rad) of a full reversal are exact stops.
pub const REVERSAL_ANGLE: f64 = 1e-6;

/// One segment of a blended path: a line or a circular arc in pose space, parametrised by
/// arc length `sigma ∈ [0, len]` from its start.
#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    /// `q = p0 + sigma dir`, `|dir| = 1`.
    Line {
        /// Start.
        p0: Pose,
        /// Unit direction.
        dir: Pose,
    },
    /// `q = center + r (x cos φ + y sin φ)`, φ = sigma / r, x ⟂ y unit vectors.
    Circle {
        /// Centre.
        center: Pose,
        /// Unit vector from the centre to the arc's start.
        x: Pose,
        /// Unit tangent at the arc's start.
        y: Pose,
        /// Radius.
        r: f64,
    },
}

/// A segment and where it lies on the path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathSegment {
    /// Arc length at its start.
    pub s0: f64,
    /// Its length.
    pub len: f64,
    /// The geometry.
    pub geom: Segment,
    /// For a blend arc, the index (into the chain's poses) of the corner it rounds.
    pub corner: Option<usize>,
    /// Feed (path speed cap of C, m/s) on this segment; `None`: no feed.
    pub feed: Option<f64>,
}

/// A chain of linear moves with rounded corners, parametrised by arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct BlendedPath {
    segments: Vec<PathSegment>,
    /// Arc length at each interior corner `1..m`: the middle of its blend arc (the point of the
    /// arc nearest the corner), or the corner itself where the lines join straight.
    corners: Vec<f64>,
    length: f64,
    start: Pose,
    end: Pose,
}

/// Position, unit tangent and curvature vector (q, dq/ds, d²q/ds²) at a point of a path.
pub type Local = (Pose, Pose, Pose);

fn diff(a: &Pose, b: &Pose) -> Pose {
    core::array::from_fn(|k| b[k] - a[k])
}

fn norm(a: &Pose) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn dot(a: &Pose, b: &Pose) -> f64 {
    (0..6).map(|k| a[k] * b[k]).sum()
}

/// Unit direction of `b − a` and the length.
fn direction(a: &Pose, b: &Pose) -> (Pose, f64) {
    let d = diff(a, b);
    let l = norm(&d);
    (core::array::from_fn(|k| d[k] / l), l)
}

/// Turning angle (rad) at the corner `b` of the path `a → b → c`.
pub fn corner_angle(a: &Pose, b: &Pose, c: &Pose) -> f64 {
    let (y1, _) = direction(a, b);
    let (y2, _) = direction(b, c);
    // atan2 of |y1 × y2| and y1·y2, via |y2 − (y1·y2) y1|: accurate near 0 and π.
    let cs = dot(&y1, &y2);
    let w: Pose = core::array::from_fn(|k| y2[k] - cs * y1[k]);
    norm(&w).atan2(cs)
}

/// Whether the corner at `b` (from `a`, to `c`) can be rounded (it is not a reversal).
pub fn can_blend(a: &Pose, b: &Pose, c: &Pose) -> bool {
    let alpha = corner_angle(a, b, c);
    alpha.is_finite() && alpha < core::f64::consts::PI - REVERSAL_ANGLE
}

impl Segment {
    /// Position, unit tangent and curvature vector at `sigma` from the segment's start.
    #[inline]
    pub fn local(&self, sigma: f64) -> Local {
        match self {
            Self::Line { p0, dir } => (core::array::from_fn(|k| p0[k] + sigma * dir[k]), *dir, [0.0; 6]),
            Self::Circle { center, x, y, r } => {
                let (s, c) = (sigma / r).sin_cos();
                let ir = 1.0 / r;
                (
                    core::array::from_fn(|k| center[k] + r * (c * x[k] + s * y[k])),
                    core::array::from_fn(|k| -s * x[k] + c * y[k]),
                    core::array::from_fn(|k| -ir * (c * x[k] + s * y[k])),
                )
            }
        }
    }
}

impl BlendedPath {
    /// The segments, in path order.
    pub fn segments(&self) -> &[PathSegment] {
        &self.segments
    }

    /// Arc length at which the path passes each interior corner (chain poses `1..m`, in
    /// order): the middle of the corner's blend arc, or the corner where the lines join
    /// straight.
    pub fn corner_parameters(&self) -> &[f64] {
        &self.corners
    }

    /// Total arc length (pose-space units).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// First pose.
    pub fn start(&self) -> Pose {
        self.start
    }

    /// Last pose.
    pub fn end(&self) -> Pose {
        self.end
    }

    /// Position, tangent and curvature vector at arc length `s` (clamped).
    pub fn local(&self, s: f64) -> Local {
        let i = self.segments.partition_point(|g| g.s0 + g.len < s).min(self.segments.len() - 1);
        let g = &self.segments[i];
        g.geom.local((s - g.s0).clamp(0.0, g.len))
    }
}

/// The distance ℓ from a corner at which its blend arc starts, for turning angle `alpha`
/// (rad, in (0, π)) and tolerance `tolerance` (the largest distance from the polyline), before
/// the cap by the half line lengths: `δ / (tan(α/4) cos(α/2))`.
pub fn blend_distance(alpha: f64, tolerance: f64) -> f64 {
    tolerance / ((0.25 * alpha).tan() * (0.5 * alpha).cos())
}

/// Builds the blended path through `poses` (at least two, consecutive ones distinct, no
/// reversal at an interior corner: see [`can_blend`]); `tolerance[c]` (> 0) is the tolerance
/// of corner `c` (entries 0 and the last are unused), `feed[i]` the feed of the move from
/// pose `i` to pose `i + 1`.
pub fn build_blended_path(poses: &[Pose], tolerance: &[f64], feed: &[Option<f64>]) -> BlendedPath {
    let m = poses.len() - 1;
    debug_assert!(tolerance.len() == m + 1 && feed.len() == m);
    let min_feed = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) | (None, x) => x,
    };
    let dirs: Vec<(Pose, f64)> = (0..m).map(|i| direction(&poses[i], &poses[i + 1])).collect();
    // Blend distance ℓ, radius and angle at each corner 1..m-1 (index = pose index).
    let mut ell = vec![0.0; m + 1];
    let mut arcs: Vec<Option<(f64, f64)>> = vec![None; m + 1];
    for c in 1..m {
        let alpha = corner_angle(&poses[c - 1], &poses[c], &poses[c + 1]);
        if !(alpha >= STRAIGHT_ANGLE) {
            continue;
        }
        let l = (0.5 * dirs[c - 1].1).min(0.5 * dirs[c].1).min(blend_distance(alpha, tolerance[c]));
        let r = l / (0.5 * alpha).tan();
        if l > 0.0 && r > 0.0 && r.is_finite() {
            ell[c] = l;
            arcs[c] = Some((r, alpha));
        }
    }
    let mut segments = Vec::with_capacity(2 * m);
    let mut corners = Vec::with_capacity(m.saturating_sub(1));
    let mut s = 0.0;
    for i in 0..m {
        let (dir, len) = dirs[i];
        let l_in = ell[i];
        let l_out = ell[i + 1];
        let line_len = len - l_in - l_out;
        if line_len > 0.0 {
            let p0: Pose = core::array::from_fn(|k| poses[i][k] + l_in * dir[k]);
            segments.push(PathSegment {
                s0: s,
                len: line_len,
                geom: Segment::Line { p0, dir },
                corner: None,
                feed: feed[i],
            });
            s += line_len;
        }
        if i + 1 < m && arcs[i + 1].is_none() {
            corners.push(s);
        }
        if let Some((r, alpha)) = arcs[i + 1] {
            let c = i + 1;
            let y = dir;
            let y2 = dirs[c].0;
            let cs = dot(&y, &y2);
            let w: Pose = core::array::from_fn(|k| y2[k] - cs * y[k]);
            let wn = norm(&w);
            let x: Pose = core::array::from_fn(|k| -w[k] / wn);
            let start: Pose = core::array::from_fn(|k| poses[c][k] - l_out * y[k]);
            let center: Pose = core::array::from_fn(|k| start[k] - r * x[k]);
            let len = r * alpha;
            corners.push(s + 0.5 * len);
            segments.push(PathSegment {
                s0: s,
                len,
                geom: Segment::Circle { center, x, y, r },
                corner: Some(c),
                feed: min_feed(feed[i], feed[c]),
            });
            s += len;
        }
    }
    BlendedPath { segments, corners, length: s, start: poses[0], end: poses[m] }
}
