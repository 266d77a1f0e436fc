//! Path geometry of arc moves, and the analytic choice of their path-speed limits.
//!
//! An arc turns the tool point C about an axis (a point `center` on it and the direction
//! `normal`, right-hand rule) from the start waypoint to the end waypoint, plus `turns` full
//! turns. The circle lies in the plane through the start point normal to the axis; its centre
//! is the axis' point in that plane, so `center` may be any point of the axis.
//!
//! * **Helix**: an end whose height along the axis differs from the start's rises linearly
//!   with the turning angle (G2/G3 with the third axis word).
//! * **Radius mismatch**: the end's distance from the axis may differ from the start's by
//!   LinuxCNC's rule ([`radius_mismatch_accepted`]: `e ≤ t`, or `e ≤ 100 t` and within 0.1% of
//!   the radius; `t` the waypoint's `radius_tolerance`, by default LinuxCNC's value for mm
//!   programs, [`DEFAULT_RADIUS_TOLERANCE`](super::types::DEFAULT_RADIUS_TOLERANCE)); as in
//!   LinuxCNC the centre is kept and the radius varies linearly with the turning angle (a
//!   spiral), so the path ends exactly at the end waypoint.
//!
//! The orientation is linear in the Euler angles with the same parameter.
//!
//! With the turning angle θ ∈ [0, Θ] as path parameter, radius ρ(θ), height h(θ) (both linear)
//! and the in-plane unit vectors r̂ = cos θ e₁ + sin θ e₂, t̂ = −sin θ e₁ + cos θ e₂:
//!
//! ```text
//! C  = c + h n + ρ r̂,     C' = h' n + ρ' r̂ + ρ t̂,     C'' = 2ρ' t̂ − ρ r̂,   C''' = −3ρ' r̂ − ρ t̂
//! ```
//!
//! For coordinate k of C, with m_k = √(1 − n_k²) (the largest in-plane component of a unit
//! vector) and G_k = |h' n_k| + m_k ρ̃, ρ̃ = ρ_max + 3|ρ'|, the rates are bounded by
//!
//! ```text
//! |ẋ_k| ≤ G_k ω,     |ẍ_k| ≤ G_k √(α² + ω⁴),     |x⃛_k| ≤ G_k (J + ω³ + 3 ω α)
//! ```
//!
//! for |θ̇| ≤ ω, |θ̈| ≤ α, |θ⃛| ≤ J (for a circle, ρ' = h' = 0, the first two are attained:
//! the acceleration is the tangential and the centripetal term, ρ√(θ̈² + θ̇⁴) in the plane).
//! The feed bounds |C'| ω ≤ √(ρ̃² + h'²) ω. The Euler angles move at Δo_k/Θ per radian. The
//! profile of θ uses the (ω, α, J) that minimise its duration under these bounds: α and J
//! follow from ω in closed form, and ω is found by golden-section search on the duration
//! (which is convex in ω for the trapezoid), with the upper end checked exactly so that a
//! binding feed is met exactly.

#![allow(clippy::needless_range_loop)] // index arithmetic over parallel arrays is the clearest form here

use core::f64::consts::TAU;

use crate::kinematics::PoseState;
use crate::model::Pose;

use super::profile::{AxisLimits, AxisProfile, Limit};
use super::types::{ARC_TOLERANCE, LimitSource, MinLimit, PathLimits, ProfileBindings};

/// Golden-section steps of the arc speed search (the bracket shrinks to 0.618^n).
const ARC_SEARCH_STEPS: usize = 90;

/// The data of one arc move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcSpec {
    /// Start pose.
    pub start: Pose,
    /// End pose.
    pub end: Pose,
    /// A point of the axis (m).
    pub center: [f64; 3],
    /// Axis direction (any length > 0).
    pub normal: [f64; 3],
    /// Extra full turns.
    pub turns: u32,
    /// The radius tolerance `t` (m) of LinuxCNC's rule (module docs).
    pub radius_tolerance: f64,
}

type V3 = [f64; 3];

fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &V3, b: &V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn norm(a: &V3) -> f64 {
    dot(a, a).sqrt()
}

/// LinuxCNC's rule for the radii `r1`, `r2` of an arc's start and end about its centre, with
/// tolerance `t`: the difference `e = |r1 − r2|` is accepted if `e ≤ t`, or if `e ≤ 100 t` and
/// `e ≤ 0.001 max(r1, r2)`.
pub fn radius_mismatch_accepted(r1: f64, r2: f64, t: f64) -> bool {
    let e = (r1 - r2).abs();
    e <= t || (e <= 100.0 * t && e <= 1e-3 * r1.max(r2))
}

/// An arc path, parametrised by its turning angle θ ∈ [0, Θ].
#[derive(Debug, Clone, PartialEq)]
pub struct ArcPath {
    /// Centre of the circle in the start's plane.
    c: V3,
    /// Unit axis.
    n: V3,
    /// In-plane unit vectors: e1 towards the start, e2 = n × e1.
    e1: V3,
    e2: V3,
    /// Radius and height (along n, from c) at θ = 0, and their rates per radian.
    rho0: f64,
    rho_rate: f64,
    h_rate: f64,
    /// Orientation at θ = 0 and its rate per radian.
    o0: V3,
    o_rate: V3,
    /// Total angle Θ (rad).
    angle: f64,
    end: Pose,
}

impl ArcPath {
    /// Checks and builds an arc. The error is a human-readable reason.
    pub fn new(spec: &ArcSpec) -> Result<Self, String> {
        let nn = norm(&spec.normal);
        if !(nn > 0.0 && nn.is_finite()) {
            return Err(format!("normal must be a non-zero vector, got {:?}", spec.normal));
        }
        let n = [spec.normal[0] / nn, spec.normal[1] / nn, spec.normal[2] / nn];
        let cs: V3 = [spec.start[0], spec.start[1], spec.start[2]];
        let ce: V3 = [spec.end[0], spec.end[1], spec.end[2]];
        let rs: V3 = core::array::from_fn(|k| cs[k] - spec.center[k]);
        let re: V3 = core::array::from_fn(|k| ce[k] - spec.center[k]);
        let (hs, he) = (dot(&rs, &n), dot(&re, &n));
        let ps: V3 = core::array::from_fn(|k| rs[k] - hs * n[k]);
        let pe: V3 = core::array::from_fn(|k| re[k] - he * n[k]);
        let (rho_s, rho_e) = (norm(&ps), norm(&pe));
        if !(rho_s > ARC_TOLERANCE) {
            return Err(format!(
                "the start point is on the arc's axis (radius {rho_s:.3e} m, the smallest planned is {ARC_TOLERANCE:.0e} m): no circle is defined"
            ));
        }
        if !(rho_e > ARC_TOLERANCE) {
            return Err(format!(
                "the end point is on the arc's axis (radius {rho_e:.3e} m, the smallest planned is {ARC_TOLERANCE:.0e} m): no circle is defined"
            ));
        }
        if !radius_mismatch_accepted(rho_s, rho_e, spec.radius_tolerance) {
            let t = spec.radius_tolerance;
            return Err(format!(
                "start and end are not on one circle about the centre: radii {rho_s} m and {rho_e} m differ by {:.3e} m, more than the radius tolerance {t:.3e} m (or more than 0.1% of the larger radius and up to {:.3e} m)",
                (rho_e - rho_s).abs(),
                100.0 * t
            ));
        }
        let e1: V3 = core::array::from_fn(|k| ps[k] / rho_s);
        let e2 = cross(&n, &e1);
        // Signed angle of the end about n, in (-π, π].
        let signed = dot(&pe, &e2).atan2(dot(&pe, &e1));
        let turns = f64::from(spec.turns);
        let angle = if (signed * rho_s).abs() <= ARC_TOLERANCE * 1e-3 {
            // The end point is the start point: full turns only.
            if spec.turns == 0 {
                return Err(
                    "start and end points coincide: set turns >= 1 for a full circle (a zero-angle arc does not move)"
                        .into(),
                );
            }
            TAU * turns + signed
        } else {
            let base = if signed > 0.0 { signed } else { signed + TAU };
            base + TAU * turns
        };
        let c: V3 = core::array::from_fn(|k| spec.center[k] + hs * n[k]);
        let o0: V3 = [spec.start[3], spec.start[4], spec.start[5]];
        let o_rate: V3 = core::array::from_fn(|k| (spec.end[3 + k] - o0[k]) / angle);
        Ok(Self {
            c,
            n,
            e1,
            e2,
            rho0: rho_s,
            rho_rate: (rho_e - rho_s) / angle,
            h_rate: (he - hs) / angle,
            o0,
            o_rate,
            angle,
            end: spec.end,
        })
    }

    /// Total turning angle Θ (rad).
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// Radius at the start (m).
    pub fn radius(&self) -> f64 {
        self.rho0
    }

    /// Centre of the circle (m).
    pub fn center(&self) -> [f64; 3] {
        self.c
    }

    /// Unit axis.
    pub fn normal(&self) -> [f64; 3] {
        self.n
    }

    /// The end waypoint's pose.
    pub fn end_pose(&self) -> Pose {
        self.end
    }

    /// Pose, velocity and acceleration at angle `th` with rates `th_dot`, `th_ddot`.
    #[inline]
    pub fn state(&self, th: f64, th_dot: f64, th_ddot: f64) -> PoseState {
        let (s, c) = th.sin_cos();
        let rho = self.rho0 + self.rho_rate * th;
        let h = self.h_rate * th;
        let mut out = PoseState::default();
        let w2 = th_dot * th_dot;
        for k in 0..3 {
            let r = c * self.e1[k] + s * self.e2[k];
            let t = -s * self.e1[k] + c * self.e2[k];
            let d1 = self.h_rate * self.n[k] + self.rho_rate * r + rho * t;
            let d2 = 2.0 * self.rho_rate * t - rho * r;
            out.pose[k] = self.c[k] + h * self.n[k] + rho * r;
            out.velocity[k] = d1 * th_dot;
            out.acceleration[k] = d1 * th_ddot + d2 * w2;
            out.pose[3 + k] = self.o0[k] + self.o_rate[k] * th;
            out.velocity[3 + k] = self.o_rate[k] * th_dot;
            out.acceleration[3 + k] = self.o_rate[k] * th_ddot;
        }
        out
    }

    /// Limits of the turning angle's profile (rad/s, rad/s², rad/s³) under which every
    /// coordinate limit and the feed hold, chosen to minimise the duration (module docs), and
    /// which limit binds each.
    pub fn profile_limits(&self, lim: &PathLimits) -> (AxisLimits, ProfileBindings) {
        let rho_t = self.rho0.max(self.rho0 + self.rho_rate * self.angle) + 3.0 * self.rho_rate.abs();
        let g: [f64; 3] = core::array::from_fn(|k| {
            (self.h_rate * self.n[k]).abs() + (1.0 - self.n[k] * self.n[k]).max(0.0).sqrt() * rho_t
        });
        // Upper end of the speed search, and what sets it.
        let mut w_cap = MinLimit::NONE;
        // Constant (ω-independent) caps of α and J: the Euler angles.
        let mut a_const = MinLimit::NONE;
        let mut j_const = MinLimit::NONE;
        for k in 0..3 {
            let d = self.o_rate[k].abs();
            if d > 0.0 {
                w_cap.offer(lim.velocity[3 + k] / d, LimitSource::Coordinate(3 + k), Limit::Velocity);
                a_const.offer(
                    lim.acceleration[3 + k] / d,
                    LimitSource::Coordinate(3 + k),
                    Limit::Acceleration,
                );
                if let Some(j) = &lim.jerk {
                    j_const.offer(j[3 + k] / d, LimitSource::Coordinate(3 + k), Limit::Jerk);
                }
            }
            if g[k] > 0.0 {
                w_cap.offer(lim.velocity[k] / g[k], LimitSource::Coordinate(k), Limit::Velocity);
                // Centripetal: ω² < a_k / G_k (reached only with zero tangential acceleration).
                w_cap.offer(
                    (lim.acceleration[k] / g[k]).sqrt(),
                    LimitSource::Coordinate(k),
                    Limit::Acceleration,
                );
                if let Some(j) = &lim.jerk {
                    w_cap.offer((j[k] / g[k]).cbrt(), LimitSource::Coordinate(k), Limit::Jerk);
                }
            }
        }
        if let Some(f) = lim.feed {
            let speed = (rho_t * rho_t + self.h_rate * self.h_rate).sqrt();
            w_cap.offer(f / speed, LimitSource::Feed, Limit::Velocity);
        }
        let jerk = lim.jerk.is_some();
        // α(ω), J(ω) and the duration for a speed bound ω.
        let eval = |w: f64| -> (AxisLimits, MinLimit, MinLimit) {
            let mut a = a_const;
            let mut j = j_const;
            let w2 = w * w;
            for k in 0..3 {
                if g[k] > 0.0 {
                    let ak = lim.acceleration[k] / g[k];
                    a.offer(
                        ((ak - w2) * (ak + w2)).max(0.0).sqrt(),
                        LimitSource::Coordinate(k),
                        Limit::Acceleration,
                    );
                }
            }
            if let Some(jl) = &lim.jerk {
                // Half of the jerk budget left after the centripetal jerk ω³ goes to 3ωα.
                for k in 0..3 {
                    if g[k] > 0.0 {
                        let jk = jl[k] / g[k] - w2 * w;
                        a.offer((jk / (6.0 * w)).max(0.0), LimitSource::Coordinate(k), Limit::Jerk);
                    }
                }
                for k in 0..3 {
                    if g[k] > 0.0 {
                        let jk = jl[k] / g[k] - w2 * w - 3.0 * w * a.value;
                        j.offer(jk.max(0.0), LimitSource::Coordinate(k), Limit::Jerk);
                    }
                }
            }
            (AxisLimits { v_max: w, a_max: a.value, j_max: jerk.then_some(j.value) }, a, j)
        };
        let duration = |w: f64| -> f64 {
            let (l, _, _) = eval(w);
            AxisProfile::min_duration(self.angle, &l).unwrap_or(f64::INFINITY)
        };
        let w_max = w_cap.value;
        let mut best = w_max;
        let best_t = duration(w_max);
        if w_max.is_finite() {
            // Golden section on (0, w_max].
            let (x, f) = crate::linalg::golden_section_min(duration, 0.0, w_max, ARC_SEARCH_STEPS);
            if f < best_t {
                best = x;
            }
        }
        let (limits, a, j) = eval(best);
        let velocity = if best == w_max {
            w_cap.binding
        } else {
            // An interior optimum trades the centripetal against the tangential acceleration.
            a.binding
        };
        (limits, ProfileBindings { velocity, acceleration: a.binding, jerk: j.binding })
    }
}
