//! The geometric path of one piece, independent of its timing: `q(s)` and its first two
//! derivatives for a path parameter `s ∈ [0, S]`, split into smooth segments.
//!
//! * a **line** (G1) is `q = start + s (end − start)`, `s ∈ [0, 1]`;
//! * an **arc** (G2/G3) is parametrised by its turning angle ([`ArcPath`]);
//! * a **blended chain** by its pose-space arc length ([`BlendedPath`]); its segments (lines
//!   and blend circles) join with a continuous tangent but a jump of `q''`, so a timing that
//!   works on a grid evaluates each interval with its own segment's one-sided derivatives.
//!
//! Machine timing ([`crate::planner::timing::machine`]) needs nothing else of a path.

use crate::kinematics::PoseState;
use crate::model::Pose;

use super::blend::{BlendedPath, Segment};
use super::path::ArcPath;

/// Position, first and second derivative with respect to the path parameter.
pub type Derivs = (Pose, Pose, Pose);

/// The geometry of one timed piece.
#[derive(Debug, Clone, PartialEq)]
pub enum PathGeom {
    /// A straight line in pose space, `s ∈ [0, 1]`.
    Line {
        /// Start pose.
        start: Pose,
        /// `end − start`.
        delta: Pose,
    },
    /// A circular arc of the tool point, `s` the turning angle (rad).
    Arc(ArcPath),
    /// Linear moves with rounded corners, `s` the arc length in pose space.
    Blended(BlendedPath),
}

impl PathGeom {
    /// A straight line from `start` to `end`.
    pub fn line(start: &Pose, end: &Pose) -> Self {
        Self::Line { start: *start, delta: core::array::from_fn(|k| end[k] - start[k]) }
    }

    /// The parameter's range `[0, S]`: `S`.
    pub fn length(&self) -> f64 {
        match self {
            Self::Line { .. } => 1.0,
            Self::Arc(a) => a.angle(),
            Self::Blended(b) => b.length(),
        }
    }

    /// Number of smooth segments.
    pub fn segment_count(&self) -> usize {
        match self {
            Self::Blended(b) => b.segments().len(),
            _ => 1,
        }
    }

    /// The parameter range `(s0, s1)` of segment `seg`.
    pub fn segment_range(&self, seg: usize) -> (f64, f64) {
        match self {
            Self::Blended(b) => {
                let g = &b.segments()[seg];
                (g.s0, g.s0 + g.len)
            }
            _ => (0.0, self.length()),
        }
    }

    /// The largest turning (rad) of the tangent over segment `seg` (0 on a line): the grid's
    /// density on curves.
    pub fn segment_turning(&self, seg: usize) -> f64 {
        match self {
            Self::Line { .. } => 0.0,
            Self::Arc(a) => a.angle(),
            Self::Blended(b) => {
                let g = &b.segments()[seg];
                match g.geom {
                    Segment::Line { .. } => 0.0,
                    Segment::Circle { r, .. } => g.len / r,
                }
            }
        }
    }

    /// The segment that holds parameter `s` (the earlier one at a junction).
    pub fn segment_at(&self, s: f64) -> usize {
        match self {
            Self::Blended(b) => {
                let segs = b.segments();
                segs.partition_point(|g| g.s0 + g.len < s).min(segs.len() - 1)
            }
            _ => 0,
        }
    }

    /// The feed of segment `seg`: a blended chain's segments carry their own (their moves'),
    /// a line or an arc has the path's `path_feed`.
    pub fn segment_feed(&self, seg: usize, path_feed: Option<f64>) -> Option<f64> {
        match self {
            Self::Blended(b) => b.segments()[seg].feed,
            _ => path_feed,
        }
    }

    /// `q, q', q''` at `s` on segment `seg` (`s` clamped to the segment).
    #[inline]
    pub fn derivs(&self, seg: usize, s: f64) -> Derivs {
        match self {
            Self::Line { start, delta } => {
                let s = s.clamp(0.0, 1.0);
                (core::array::from_fn(|k| start[k] + s * delta[k]), *delta, [0.0; 6])
            }
            Self::Arc(a) => {
                let st = a.state(s.clamp(0.0, a.angle()), 1.0, 0.0);
                (st.pose, st.velocity, st.acceleration)
            }
            Self::Blended(b) => {
                let g = &b.segments()[seg];
                g.geom.local((s - g.s0).clamp(0.0, g.len))
            }
        }
    }

    /// The pose state for path parameter `s` on segment `seg` moving at `ṡ`, `s̈`.
    #[inline]
    pub fn state(&self, seg: usize, s: f64, sd: f64, sdd: f64) -> PoseState {
        let (q, d1, d2) = self.derivs(seg, s);
        let sd2 = sd * sd;
        PoseState {
            pose: q,
            velocity: core::array::from_fn(|k| d1[k] * sd),
            acceleration: core::array::from_fn(|k| d1[k] * sdd + d2[k] * sd2),
        }
    }

    /// First pose.
    pub fn start_pose(&self) -> Pose {
        self.derivs(0, 0.0).0
    }

    /// Last pose (exactly the end waypoint).
    pub fn end_pose(&self) -> Pose {
        match self {
            Self::Line { start, delta } => core::array::from_fn(|k| start[k] + delta[k]),
            Self::Arc(a) => a.end_pose(),
            Self::Blended(b) => b.end(),
        }
    }
}
