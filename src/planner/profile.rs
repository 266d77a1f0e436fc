//! One-dimensional rest-to-rest motion profiles.
//!
//! The design follows the Ruckig pattern *input → calculator → analytic
//! object*: a constructor takes a signed distance and the kinematic limits
//! (and optionally a required duration), computes the phase durations in
//! closed form, and returns a small `Copy` value that can be queried at any
//! time with [`MotionProfile::at`].
//!
//! * [`Trapezoid`]: velocity-and-acceleration-limited profile (bang-coast-bang).
//!   Becomes a triangle when `v_max` is not reached.
//! * [`JerkLimited`]: seven-phase jerk-limited ("double S") profile after
//!   Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines and
//!   Robots*, §3.4, specialised to zero boundary velocity and acceleration.
//! * [`AxisProfile`]: either of the two, chosen by [`AxisLimits::j_max`].
//! * [`Synchronized`]: `N` axes (six for the machine, [`Synchronized6`]) that
//!   start and stop together; every axis is stretched to the duration of the
//!   slowest one.
//!
//! All profiles start at rest at position 0 and end at rest at position `d`
//! (the signed distance). Positions returned by the queries are relative to
//! the start. Units are arbitrary but must be consistent (e.g. m, m/s, m/s²,
//! m/s³ and s); the doc comments use "s" for time and "u" for the distance
//! unit.
//!
//! # Path parameter
//!
//! A profile for a scalar path parameter `s` running from `0` to a path length
//! `L` is simply a profile with `d = L` and the path-speed limits; the planner
//! evaluates `s(t)`, `ṡ(t)`, `s̈(t)` with [`MotionProfile::at`] (or
//! [`MotionProfile::position`]) and maps `s` onto the line or arc.
//! [`MotionProfile::progress`] gives the normalised parameter `s / L ∈ [0, 1]`.
//!
//! ```
//! use hexaslide::planner::{JerkLimited, MotionProfile};
//!
//! // Move 0.25 u along a straight line with path limits 0.5 u/s, 2 u/s², 20 u/s³.
//! let s = JerkLimited::new(0.25, 0.5, 2.0, 20.0)?;
//! let (start, end) = ([0.0, 0.0, 0.1], [0.25, 0.0, 0.1]);
//! let half = s.duration() / 2.0;
//! let lambda = s.progress(half); // fraction of the line covered at t = T/2
//! let point: Vec<f64> = (0..3).map(|k| start[k] + lambda * (end[k] - start[k])).collect();
//! assert!((point[0] - 0.125).abs() < 1e-12);
//! # Ok::<(), hexaslide::planner::ProfileError>(())
//! ```
//!
//! # Robustness
//!
//! Constructors never panic. Non-finite or non-positive limits, non-finite
//! distances and impossible durations are reported as [`ProfileError`]. If a
//! combination of finite inputs overflows `f64` (limits around `1e150` and
//! beyond), [`ProfileError::Overflow`] is returned rather than a profile
//! containing NaN or infinity. Queries never return NaN: a NaN time is treated
//! as `t = 0`.

#![warn(missing_docs)]

use core::f64::consts::PI;
use core::fmt;

/// Relative tolerance [dimensionless, fraction of the minimum duration] for
/// stretch requests.
///
/// A requested duration `T` with `T_min · (1 − STRETCH_REL_TOL) ≤ T < T_min`
/// is considered equal to the minimum duration `T_min` (it differs only by
/// rounding) and yields the time-optimal profile, whose duration is `T_min`.
/// Anything shorter is rejected with [`ProfileError::DurationTooShort`].
pub const STRETCH_REL_TOL: f64 = 1e-9;

/// Number of axes of the machine; see [`Synchronized6`].
const MACHINE_AXES: usize = 6;

// ---------------------------------------------------------------------------
// State, limits, errors
// ---------------------------------------------------------------------------

/// Kinematic state of a one-dimensional profile at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Position relative to the start of the profile [u].
    pub p: f64,
    /// Velocity [u/s].
    pub v: f64,
    /// Acceleration [u/s²].
    pub a: f64,
    /// Jerk [u/s³].
    pub j: f64,
}

impl State {
    /// The state at rest at position `p`.
    #[inline]
    pub const fn rest(p: f64) -> Self {
        Self { p, v: 0.0, a: 0.0, j: 0.0 }
    }
}

/// Names one kinematic limit, for error reporting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Limit {
    /// Maximum velocity `v_max` [u/s].
    Velocity,
    /// Maximum acceleration `a_max` [u/s²].
    Acceleration,
    /// Maximum jerk `j_max` [u/s³].
    Jerk,
}

impl fmt::Display for Limit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Velocity => "v_max",
            Self::Acceleration => "a_max",
            Self::Jerk => "j_max",
        })
    }
}

/// Errors of the profile calculators.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ProfileError {
    /// A kinematic limit is NaN, infinite, zero or negative.
    #[error("{limit} must be finite and > 0, got {value}")]
    InvalidLimit {
        /// Which limit is wrong.
        limit: Limit,
        /// The offending value.
        value: f64,
    },
    /// The distance is NaN or infinite.
    #[error("distance must be finite, got {value}")]
    NonFiniteDistance {
        /// The offending value [u].
        value: f64,
    },
    /// The requested duration is NaN, infinite or negative.
    #[error("requested duration must be finite and >= 0, got {value} s")]
    InvalidDuration {
        /// The offending value [s].
        value: f64,
    },
    /// The requested duration is shorter than the time-optimal one, so the
    /// profile cannot be stretched to it.
    #[error("requested duration {requested} s is shorter than the minimum {minimum} s")]
    DurationTooShort {
        /// The requested duration [s].
        requested: f64,
        /// The minimum (time-optimal) duration [s].
        minimum: f64,
    },
    /// The inputs are finite but their combination overflows `f64` (or
    /// underflows so far that a non-zero move would take zero time or reach
    /// zero speed).
    #[error("profile computation out of f64 range (limits or distance too extreme)")]
    Overflow,
    /// An error on one axis of a synchronised move.
    #[error("axis {axis}: {source}")]
    Axis {
        /// Index of the failing axis.
        axis: usize,
        /// What went wrong on that axis.
        source: Box<ProfileError>,
    },
}

#[inline]
fn check_limit(limit: Limit, value: f64) -> Result<f64, ProfileError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ProfileError::InvalidLimit { limit, value })
    }
}

#[inline]
fn check_distance(value: f64) -> Result<f64, ProfileError> {
    if value.is_finite() { Ok(value) } else { Err(ProfileError::NonFiniteDistance { value }) }
}

/// Validates a requested duration against the minimum one. Returns `None`
/// when the time-optimal profile should be used (within [`STRETCH_REL_TOL`]).
#[inline]
fn check_stretch(requested: f64, minimum: f64) -> Result<Option<f64>, ProfileError> {
    if !(requested.is_finite() && requested >= 0.0) {
        return Err(ProfileError::InvalidDuration { value: requested });
    }
    if requested > minimum {
        Ok(Some(requested))
    } else if requested >= minimum * (1.0 - STRETCH_REL_TOL) {
        Ok(None)
    } else {
        Err(ProfileError::DurationTooShort { requested, minimum })
    }
}

/// Sign of a distance as a factor: `-1.0` for negative, `+1.0` otherwise.
#[inline]
fn sign_of(d: f64) -> f64 {
    if d < 0.0 { -1.0 } else { 1.0 }
}

/// Clamps a query time to `[0, duration]`, mapping NaN to 0.
#[inline]
fn clamp_time(t: f64, duration: f64) -> f64 {
    if t > 0.0 { if t < duration { t } else { duration } } else { 0.0 }
}

#[inline]
fn all_finite<const K: usize>(values: [f64; K]) -> bool {
    values.iter().all(|x| x.is_finite())
}

/// `true` if a profile over `distance` with this `duration` and peak speed
/// is representable: everything finite, and a non-zero distance does not
/// collapse to zero time or zero speed through underflow.
#[inline]
fn representable<const K: usize>(distance: f64, duration: f64, v_peak: f64, rest: [f64; K]) -> bool {
    duration.is_finite()
        && v_peak.is_finite()
        && all_finite(rest)
        && (distance == 0.0 || (duration > 0.0 && v_peak > 0.0))
}

/// `√(x / y)` for `x ≥ 0`, `y > 0`, without spurious underflow or overflow
/// of the quotient.
#[inline]
fn sqrt_ratio(x: f64, y: f64) -> f64 {
    let q = x / y;
    if (f64::MIN_POSITIVE..f64::INFINITY).contains(&q) || x == 0.0 { q.sqrt() } else { x.sqrt() / y.sqrt() }
}

/// `∛(x / y)` for `x ≥ 0`, `y > 0`, without spurious underflow or overflow
/// of the quotient.
#[inline]
fn cbrt_ratio(x: f64, y: f64) -> f64 {
    let q = x / y;
    if (f64::MIN_POSITIVE..f64::INFINITY).contains(&q) || x == 0.0 { q.cbrt() } else { x.cbrt() / y.cbrt() }
}

/// Acceleration part of a rest-to-rest double S reaching peak speed `v`:
/// `(T_j, T_c, a_peak)` = jerk-phase duration, constant-acceleration
/// duration and peak acceleration (B&M eq. 3.19 with zero initial speed).
#[inline]
fn accel_phase(v: f64, a: f64, j: f64) -> (f64, f64, f64) {
    // v J ≥ A², written as ratios to avoid overflow of the products.
    if v / a >= a / j {
        let t_j = a / j;
        (t_j, (v / a - t_j).max(0.0), a)
    } else {
        let t_j = sqrt_ratio(v, j);
        (t_j, 0.0, j * t_j)
    }
}

// ---------------------------------------------------------------------------
// Common query interface
// ---------------------------------------------------------------------------

/// Query interface shared by every rest-to-rest profile.
pub trait MotionProfile {
    /// State at time `t` [s] after the start. `t` is clamped to
    /// `[0, duration()]`; NaN is treated as 0. Before the start and after the
    /// end the profile is at rest (`v = a = j = 0`).
    fn at(&self, t: f64) -> State;

    /// Total duration `T` [s].
    fn duration(&self) -> f64;

    /// Signed distance `d` [u] travelled from start to end.
    fn distance(&self) -> f64;

    /// Position `p(t)` [u] relative to the start; see [`MotionProfile::at`].
    #[inline]
    fn position(&self, t: f64) -> f64 {
        self.at(t).p
    }

    /// Velocity `v(t)` [u/s]; see [`MotionProfile::at`].
    #[inline]
    fn velocity(&self, t: f64) -> f64 {
        self.at(t).v
    }

    /// Fraction of the distance covered at time `t`, `p(t) / d`, clamped to
    /// `[0, 1]` (the normalised path parameter). A zero-distance profile
    /// reports `1.0` (nothing is left to cover).
    #[inline]
    fn progress(&self, t: f64) -> f64 {
        let d = self.distance();
        if d == 0.0 { 1.0 } else { (self.at(t).p / d).clamp(0.0, 1.0) }
    }
}

// ---------------------------------------------------------------------------
// Trapezoid
// ---------------------------------------------------------------------------

/// Rest-to-rest trapezoidal velocity profile (acceleration-limited,
/// infinite jerk).
///
/// Three phases: constant acceleration `±a`, cruise at the peak velocity,
/// constant deceleration. The profile is symmetric in time. The time-optimal
/// profile ([`Trapezoid::new`]) uses `a = a_max` and cruises at `v_max`; when
/// `|d| < v_max² / a_max` the cruise vanishes and the profile is a triangle
/// with peak velocity `√(a_max |d|)`.
///
/// The jerk is a Dirac impulse at the acceleration switches; [`State::j`] is
/// always reported as 0. At exactly `t = 0` and `t = T` the profile is at rest
/// and the acceleration is reported as 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid {
    /// Signed distance [u].
    distance: f64,
    /// `±1`, sign of the distance.
    sign: f64,
    /// Acceleration magnitude used in the ramps [u/s²].
    accel: f64,
    /// Duration of each ramp [s].
    t_acc: f64,
    /// Total duration [s].
    duration: f64,
    /// Peak (cruise) speed, magnitude [u/s].
    v_peak: f64,
}

impl Trapezoid {
    /// The zero-length, zero-duration profile.
    const STILL: Self = Self { distance: 0.0, sign: 1.0, accel: 0.0, t_acc: 0.0, duration: 0.0, v_peak: 0.0 };

    /// Time-optimal rest-to-rest profile over the signed distance `d` [u]
    /// with limits `v_max` [u/s] and `a_max` [u/s²], both finite and `> 0`.
    ///
    /// Duration: `T = |d|/v_max + v_max/a_max` if `|d| ≥ v_max²/a_max`,
    /// otherwise `T = 2 √(|d|/a_max)` (triangle).
    pub fn new(d: f64, v_max: f64, a_max: f64) -> Result<Self, ProfileError> {
        let (v, a) = Self::check(v_max, a_max)?;
        let d = check_distance(d)?;
        Self::optimal_unchecked(d, v, a).finite()
    }

    /// Minimum (time-optimal) duration [s] for distance `d` with the given
    /// limits, without building the profile.
    pub fn min_duration(d: f64, v_max: f64, a_max: f64) -> Result<f64, ProfileError> {
        let (v, a) = Self::check(v_max, a_max)?;
        let d = check_distance(d)?;
        let t = Self::min_duration_unchecked(d.abs(), v, a);
        if t.is_finite() { Ok(t) } else { Err(ProfileError::Overflow) }
    }

    /// Rest-to-rest profile over `d` stretched to the given `duration` [s]
    /// (for synchronising axes).
    ///
    /// Family: the ramps keep `a = a_max` and the cruise velocity is lowered to
    /// the smaller root of `v² − a T v + a |d| = 0`,
    /// `v = (a T − √(a² T² − 4 a |d|)) / 2`, evaluated in the cancellation-free
    /// form `v = 2|d| / (T + √(T² − 4|d|/a))`. The cruise lasts `T − 2 v/a`.
    ///
    /// Errors: [`ProfileError::InvalidDuration`] for a NaN, infinite or
    /// negative `duration`; [`ProfileError::DurationTooShort`] if `duration`
    /// is below the minimum by more than [`STRETCH_REL_TOL`] (inside that band
    /// the time-optimal profile is returned). A zero distance gives a profile
    /// that stays still for `duration`.
    pub fn with_duration(d: f64, v_max: f64, a_max: f64, duration: f64) -> Result<Self, ProfileError> {
        let (v, a) = Self::check(v_max, a_max)?;
        let d = check_distance(d)?;
        let t_min = Self::min_duration_unchecked(d.abs(), v, a);
        if !t_min.is_finite() {
            return Err(ProfileError::Overflow);
        }
        match check_stretch(duration, t_min)? {
            Some(t) => Self::stretch_unchecked(d, v, a, t),
            None => Self::optimal_unchecked(d, v, a),
        }
        .finite()
    }

    #[inline]
    fn check(v_max: f64, a_max: f64) -> Result<(f64, f64), ProfileError> {
        Ok((check_limit(Limit::Velocity, v_max)?, check_limit(Limit::Acceleration, a_max)?))
    }

    #[inline]
    fn finite(self) -> Result<Self, ProfileError> {
        if representable(self.distance, self.duration, self.v_peak, [self.t_acc, self.accel]) {
            Ok(self)
        } else {
            Err(ProfileError::Overflow)
        }
    }

    /// `dist` is `|d|`.
    #[inline]
    fn min_duration_unchecked(dist: f64, v: f64, a: f64) -> f64 {
        if dist >= v * (v / a) { dist / v + v / a } else { 2.0 * sqrt_ratio(dist, a) }
    }

    #[inline]
    fn optimal_unchecked(d: f64, v: f64, a: f64) -> Self {
        let dist = d.abs();
        if dist == 0.0 {
            return Self { distance: d, ..Self::STILL };
        }
        let (t_acc, duration, v_peak) = if dist >= v * (v / a) {
            let t_acc = v / a;
            (t_acc, dist / v + t_acc, v)
        } else {
            let t_acc = sqrt_ratio(dist, a);
            (t_acc, 2.0 * t_acc, a * t_acc)
        };
        Self { distance: d, sign: sign_of(d), accel: a, t_acc, duration, v_peak }
    }

    /// Requires `t` finite and `t > T_min`.
    #[inline]
    fn stretch_unchecked(d: f64, v: f64, a: f64, t: f64) -> Self {
        let dist = d.abs();
        if dist == 0.0 {
            return Self { distance: d, duration: t, ..Self::STILL };
        }
        // 4|d|/(a T²), computed without forming T² (overflow).
        let r = 4.0 * dist / (a * t) / t;
        let root = t * (1.0 - r).max(0.0).sqrt();
        let v_c = (2.0 * dist / (t + root)).min(v);
        let t_acc = (v_c / a).min(0.5 * t);
        Self { distance: d, sign: sign_of(d), accel: a, t_acc, duration: t, v_peak: v_c }
    }

    /// Unsigned state `(p, v, a)` of the first half at time `tau ≤ T/2`.
    #[inline]
    fn half(&self, tau: f64) -> (f64, f64, f64) {
        if tau < self.t_acc {
            (0.5 * self.accel * tau * tau, self.accel * tau, self.accel)
        } else {
            (self.v_peak * (tau - 0.5 * self.t_acc), self.v_peak, 0.0)
        }
    }

    /// Durations [s] of the three phases: acceleration, cruise, deceleration.
    /// The cruise is 0 for a triangular profile.
    #[inline]
    pub fn phase_durations(&self) -> [f64; 3] {
        let cruise = (self.duration - 2.0 * self.t_acc).max(0.0);
        [self.t_acc, cruise, self.t_acc]
    }

    /// Times [s] of the phase boundaries: `[0, t₁, t₂, T]` (start,
    /// end of acceleration, end of cruise, end).
    #[inline]
    pub fn phase_boundaries(&self) -> [f64; 4] {
        let t1 = self.t_acc.min(0.5 * self.duration);
        [0.0, t1, self.duration - t1, self.duration]
    }

    /// Peak (cruise) velocity [u/s], signed like the distance; its magnitude
    /// is at most `v_max`.
    #[inline]
    pub fn peak_velocity(&self) -> f64 {
        self.sign * self.v_peak
    }

    /// Acceleration [u/s²] during the first ramp, signed like the distance
    /// (the deceleration ramp has the opposite sign); 0 for a zero distance.
    #[inline]
    pub fn peak_acceleration(&self) -> f64 {
        if self.t_acc > 0.0 { self.sign * self.accel } else { 0.0 }
    }

    /// `true` if the profile has a cruise phase of positive length.
    #[inline]
    pub fn has_cruise(&self) -> bool {
        self.duration - 2.0 * self.t_acc > 0.0
    }
}

impl MotionProfile for Trapezoid {
    #[inline]
    fn at(&self, t: f64) -> State {
        let big_t = self.duration;
        let t = clamp_time(t, big_t);
        if t <= 0.0 {
            return State::rest(0.0);
        }
        if t >= big_t {
            return State::rest(self.distance);
        }
        let s = self.sign;
        if t <= 0.5 * big_t {
            let (p, v, a) = self.half(t);
            State { p: s * p, v: s * v, a: s * a, j: 0.0 }
        } else {
            let (p, v, a) = self.half(big_t - t);
            State { p: self.distance - s * p, v: s * v, a: -s * a, j: 0.0 }
        }
    }

    #[inline]
    fn duration(&self) -> f64 {
        self.duration
    }

    #[inline]
    fn distance(&self) -> f64 {
        self.distance
    }
}

// ---------------------------------------------------------------------------
// Jerk-limited (double S)
// ---------------------------------------------------------------------------

/// Rest-to-rest jerk-limited seven-phase ("double S") profile.
///
/// Phases (jerk of each, for a positive distance): `+j, 0, −j, 0 (cruise),
/// −j, 0, +j`. Position, velocity and acceleration are continuous; the
/// profile is symmetric in time (`v(t) = v(T−t)`, `a(t) = −a(T−t)`).
///
/// The time-optimal profile ([`JerkLimited::new`]) is one of the closed-form
/// cases of Biagiotti & Melchiorri §3.4 with `v₀ = v₁ = a₀ = a₁ = 0`
/// (`D = |d|`, `V = v_max`, `A = a_max`, `J = j_max`):
///
/// 1. `V` reached (cruise present) iff `D ≥ V·T_a(V)`, where the acceleration
///    time to reach `V` is `T_a = A/J + V/A` if `V J ≥ A²` and `2√(V/J)`
///    otherwise; then `T = D/V + T_a`
///    (with `A` reached: `T = D/V + V/A + A/J`).
/// 2. `V` not reached, `A` reached iff `D ≥ 2A³/J²`: peak velocity
///    `v = (−A²/J + √(A⁴/J² + 4 A D)) / 2`, `T = 2 (A/J + v/A)`.
/// 3. Neither reached: `T_j = ∛(D/(2J))`, `T = 4 T_j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JerkLimited {
    /// Signed distance [u].
    distance: f64,
    /// `±1`, sign of the distance.
    sign: f64,
    /// Jerk magnitude [u/s³].
    jerk: f64,
    /// Duration of each jerk phase [s].
    t_j: f64,
    /// Duration of each constant-acceleration phase [s].
    t_c: f64,
    /// Duration of the whole acceleration part, `2 t_j + t_c` [s].
    t_a: f64,
    /// Total duration [s].
    duration: f64,
    /// Peak acceleration magnitude [u/s²].
    a_peak: f64,
    /// Peak (cruise) speed magnitude [u/s].
    v_peak: f64,
    /// Unsigned position and velocity at the end of phase 1.
    p1: f64,
    v1: f64,
    /// Unsigned position at the end of phase 3 (start of the cruise).
    p3: f64,
}

impl JerkLimited {
    /// Time-optimal rest-to-rest profile over the signed distance `d` [u]
    /// with limits `v_max` [u/s], `a_max` [u/s²] and `j_max` [u/s³], all
    /// finite and `> 0`. See the type docs for the closed forms.
    pub fn new(d: f64, v_max: f64, a_max: f64, j_max: f64) -> Result<Self, ProfileError> {
        let (v, a, j) = Self::check(v_max, a_max, j_max)?;
        let d = check_distance(d)?;
        let (v_opt, t_min) = Self::optimal_peak(d.abs(), v, a, j);
        Self::build(d, a, j, v_opt, t_min).finite()
    }

    /// Minimum (time-optimal) duration [s] for distance `d` with the given
    /// limits, without building the profile.
    pub fn min_duration(d: f64, v_max: f64, a_max: f64, j_max: f64) -> Result<f64, ProfileError> {
        let (v, a, j) = Self::check(v_max, a_max, j_max)?;
        let d = check_distance(d)?;
        let (v_opt, t) = Self::optimal_peak(d.abs(), v, a, j);
        if t.is_finite() && v_opt.is_finite() { Ok(t) } else { Err(ProfileError::Overflow) }
    }

    /// Rest-to-rest profile over `d` stretched to the given `duration` [s].
    ///
    /// Family: same `a_max` and `j_max`, lower peak (cruise) velocity `v`.
    /// The duration `T(v) = D/v + T_a(v)` is strictly decreasing in `v` on the
    /// feasible range `(0, v_opt]`, so the `v` reaching `T` is unique. It is
    /// found in closed form (no iteration):
    ///
    /// * if `v ≥ A²/J` (the acceleration limit is still reached), `v` is the
    ///   smaller root of `v² − (A T − A²/J) v + A D = 0`;
    /// * otherwise (`T_a = 2√(v/J)`), `u = √v` is the smallest positive root
    ///   of the cubic `2u³/√J − T u² + D = 0`, given by the trigonometric
    ///   formula `u = (2T√J/3) sin(θ/6) sin(2π/3 − θ/6)` with
    ///   `sin(θ/2) = √(27 D / (J T³))`.
    ///
    /// Errors as for [`Trapezoid::with_duration`].
    pub fn with_duration(
        d: f64,
        v_max: f64,
        a_max: f64,
        j_max: f64,
        duration: f64,
    ) -> Result<Self, ProfileError> {
        let (v, a, j) = Self::check(v_max, a_max, j_max)?;
        let d = check_distance(d)?;
        let dist = d.abs();
        let (v_opt, t_min) = Self::optimal_peak(dist, v, a, j);
        if !(t_min.is_finite() && v_opt.is_finite()) {
            return Err(ProfileError::Overflow);
        }
        match check_stretch(duration, t_min)? {
            Some(t) => Self::stretch_unchecked(d, a, j, v_opt, t)?,
            None => Self::build(d, a, j, v_opt, t_min),
        }
        .finite()
    }

    #[inline]
    fn check(v_max: f64, a_max: f64, j_max: f64) -> Result<(f64, f64, f64), ProfileError> {
        Ok((
            check_limit(Limit::Velocity, v_max)?,
            check_limit(Limit::Acceleration, a_max)?,
            check_limit(Limit::Jerk, j_max)?,
        ))
    }

    #[inline]
    fn finite(self) -> Result<Self, ProfileError> {
        if representable(
            self.distance,
            self.duration,
            self.v_peak,
            [self.t_j, self.t_c, self.t_a, self.a_peak, self.p1, self.v1, self.p3],
        ) {
            Ok(self)
        } else {
            Err(ProfileError::Overflow)
        }
    }

    /// Time-optimal peak speed and duration for `dist = |d|`.
    #[inline]
    fn optimal_peak(dist: f64, v: f64, a: f64, j: f64) -> (f64, f64) {
        if dist == 0.0 {
            return (0.0, 0.0);
        }
        // Acceleration time needed to reach v_max.
        let (t_j, t_c, _) = accel_phase(v, a, j);
        let t_a_v = 2.0 * t_j + t_c;
        if dist >= v * t_a_v {
            // Case 1: cruise at v_max.
            return (v, dist / v + t_a_v);
        }
        let a_j = a / j;
        let v_p = if dist >= 2.0 * a * a_j * a_j {
            // Case 2: a_max reached, v_max not. v² + b v − A D = 0, b = A²/J.
            // Positive root 2AD / (b + √(b² + 4AD)), written with q = AD/b = D J/A
            // and x = 4AD/b² as 2q / (1 + √(1 + x)) (no overflow of b², AD).
            let q = dist / a_j;
            let x = 4.0 * q / (a * a_j);
            if x.is_finite() {
                2.0 * q / (1.0 + (1.0 + x).sqrt())
            } else {
                a.sqrt() * dist.sqrt() // limit b → 0
            }
        } else {
            // Case 3: neither reached. T_j = ∛(D / (2J)), v = J T_j².
            let t_j = cbrt_ratio(dist, 2.0 * j);
            j * t_j * t_j
        }
        .min(v);
        // No cruise: T = 2 T_a, with T_a computed exactly as `build` does.
        let (t_j, t_c, _) = accel_phase(v_p, a, j);
        (v_p, 2.0 * (2.0 * t_j + t_c))
    }

    /// Requires finite `t > T_min` and `v_opt` the optimal peak speed.
    #[inline]
    fn stretch_unchecked(d: f64, a: f64, j: f64, v_opt: f64, t: f64) -> Result<Self, ProfileError> {
        let dist = d.abs();
        if dist == 0.0 {
            return Ok(Self::build(d, a, j, 0.0, t));
        }
        let a_j = a / j;
        // The acceleration limit is still reached iff v ≥ A²/J, i.e. iff
        // T ≤ T(A²/J) = D J/A² + 2A/J (T(v) is decreasing). Ratios are
        // ordered to avoid spurious overflow.
        let use_quadratic = v_opt / a > a_j && t <= (dist / a) / a_j + 2.0 * a_j;
        let v = if use_quadratic {
            // v² − A (T − A/J) v + A D = 0, smaller root. With w = T − A/J > 0,
            // q = D/w and r = 4AD/(A w)² = 4q/(A w): v = 2q / (1 + √(1 − r)).
            let w = t - a_j;
            let q = dist / w;
            let r = 4.0 * q / w / a;
            2.0 * q / (1.0 + (1.0 - r).max(0.0).sqrt())
        } else {
            // Smallest positive root of 2u³/√J − T u² + D = 0, u = √v:
            // sin(θ/2) = √(27 D / (J T³)), u = (2T√J/3) sin(θ/6) sin(2π/3 − θ/6).
            let s = (27.0_f64.sqrt() * dist.sqrt() / (j.sqrt() * t) / t.sqrt()).min(1.0);
            let sixth = s.asin() / 3.0;
            let u = (2.0 / 3.0) * (t * sixth.sin()) * j.sqrt() * (2.0 * PI / 3.0 - sixth).sin();
            u * u
        };
        if !v.is_finite() {
            return Err(ProfileError::Overflow);
        }
        Ok(Self::build(d, a, j, v.min(v_opt), t))
    }

    /// Builds the profile from the peak speed `v` and the total duration `t`
    /// (the cruise fills `t − 2 T_a(v)`).
    #[inline]
    fn build(d: f64, a: f64, j: f64, v: f64, t: f64) -> Self {
        let (t_j, t_c, a_peak) = accel_phase(v, a, j);
        let t_a = 2.0 * t_j + t_c;
        let v1 = 0.5 * j * t_j * t_j;
        let p1 = v1 * t_j / 3.0;
        Self {
            distance: d,
            sign: sign_of(d),
            jerk: j,
            t_j,
            t_c,
            t_a,
            duration: t,
            a_peak,
            v_peak: v,
            p1,
            v1,
            p3: 0.5 * v * t_a,
        }
    }

    /// Unsigned state `(p, v, a, j)` of the first half at time `tau ≤ T/2`.
    #[inline]
    fn half(&self, tau: f64) -> (f64, f64, f64, f64) {
        let j = self.jerk;
        if tau < self.t_j {
            (j * tau * tau * tau / 6.0, 0.5 * j * tau * tau, j * tau, j)
        } else if tau < self.t_j + self.t_c {
            let u = tau - self.t_j;
            (self.p1 + self.v1 * u + 0.5 * self.a_peak * u * u, self.v1 + self.a_peak * u, self.a_peak, 0.0)
        } else if tau < self.t_a {
            // Phase 3, written backwards from its end.
            let w = self.t_a - tau;
            (self.p3 - self.v_peak * w + j * w * w * w / 6.0, self.v_peak - 0.5 * j * w * w, j * w, -j)
        } else {
            (self.p3 + self.v_peak * (tau - self.t_a), self.v_peak, 0.0, 0.0)
        }
    }

    /// Durations [s] of the seven phases (jerk `+j, 0, −j, 0, −j, 0, +j` for a
    /// positive distance). Phases that do not occur have duration 0.
    #[inline]
    pub fn phase_durations(&self) -> [f64; 7] {
        let cruise = (self.duration - 2.0 * self.t_a).max(0.0);
        let (tj, tc) = (self.t_j, self.t_c);
        [tj, tc, tj, cruise, tj, tc, tj]
    }

    /// Times [s] of the eight phase boundaries, from `0` to `T`.
    #[inline]
    pub fn phase_boundaries(&self) -> [f64; 8] {
        let big_t = self.duration;
        let t_a = self.t_a.min(0.5 * big_t);
        let t1 = self.t_j.min(t_a);
        let t2 = (self.t_j + self.t_c).min(t_a);
        [0.0, t1, t2, t_a, big_t - t_a, big_t - t2, big_t - t1, big_t]
    }

    /// Jerk [u/s³] of each of the seven phases, signed for this distance.
    #[inline]
    pub fn phase_jerks(&self) -> [f64; 7] {
        let j = self.sign * self.jerk;
        [j, 0.0, -j, 0.0, -j, 0.0, j]
    }

    /// Peak (cruise) velocity [u/s], signed like the distance.
    #[inline]
    pub fn peak_velocity(&self) -> f64 {
        self.sign * self.v_peak
    }

    /// Peak acceleration [u/s²] of the acceleration part, signed like the
    /// distance; its magnitude is at most `a_max`.
    #[inline]
    pub fn peak_acceleration(&self) -> f64 {
        self.sign * self.a_peak
    }

    /// Jerk magnitude [u/s³] used by the jerk phases (`j_max`).
    #[inline]
    pub fn jerk(&self) -> f64 {
        self.jerk
    }
}

impl MotionProfile for JerkLimited {
    #[inline]
    fn at(&self, t: f64) -> State {
        let big_t = self.duration;
        let t = clamp_time(t, big_t);
        if t <= 0.0 {
            return State::rest(0.0);
        }
        if t >= big_t {
            return State::rest(self.distance);
        }
        let s = self.sign;
        if t <= 0.5 * big_t {
            let (p, v, a, j) = self.half(t);
            State { p: s * p, v: s * v, a: s * a, j: s * j }
        } else {
            let (p, v, a, j) = self.half(big_t - t);
            State { p: self.distance - s * p, v: s * v, a: -s * a, j: s * j }
        }
    }

    #[inline]
    fn duration(&self) -> f64 {
        self.duration
    }

    #[inline]
    fn distance(&self) -> f64 {
        self.distance
    }
}

// ---------------------------------------------------------------------------
// Per-axis calculator and synchronisation
// ---------------------------------------------------------------------------

/// Kinematic limits of one axis (or of a path parameter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisLimits {
    /// Maximum velocity [u/s], finite and `> 0`.
    pub v_max: f64,
    /// Maximum acceleration [u/s²], finite and `> 0`.
    pub a_max: f64,
    /// Maximum jerk [u/s³], finite and `> 0`; `None` selects the
    /// [`Trapezoid`] profile, `Some` the [`JerkLimited`] one.
    pub j_max: Option<f64>,
}

impl AxisLimits {
    /// Limits for a trapezoidal (acceleration-limited) axis.
    #[inline]
    pub const fn trapezoid(v_max: f64, a_max: f64) -> Self {
        Self { v_max, a_max, j_max: None }
    }

    /// Limits for a jerk-limited axis.
    #[inline]
    pub const fn jerk_limited(v_max: f64, a_max: f64, j_max: f64) -> Self {
        Self { v_max, a_max, j_max: Some(j_max) }
    }
}

/// A rest-to-rest profile of either kind, as selected by [`AxisLimits`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisProfile {
    /// Acceleration-limited profile.
    Trapezoid(Trapezoid),
    /// Jerk-limited profile.
    JerkLimited(JerkLimited),
}

impl AxisProfile {
    /// Time-optimal profile over `d` [u] for the given limits.
    pub fn new(d: f64, limits: &AxisLimits) -> Result<Self, ProfileError> {
        match limits.j_max {
            None => Trapezoid::new(d, limits.v_max, limits.a_max).map(Self::Trapezoid),
            Some(j) => JerkLimited::new(d, limits.v_max, limits.a_max, j).map(Self::JerkLimited),
        }
    }

    /// Profile over `d` [u] stretched to `duration` [s]; see
    /// [`Trapezoid::with_duration`] and [`JerkLimited::with_duration`].
    pub fn with_duration(d: f64, limits: &AxisLimits, duration: f64) -> Result<Self, ProfileError> {
        match limits.j_max {
            None => Trapezoid::with_duration(d, limits.v_max, limits.a_max, duration).map(Self::Trapezoid),
            Some(j) => {
                JerkLimited::with_duration(d, limits.v_max, limits.a_max, j, duration).map(Self::JerkLimited)
            }
        }
    }

    /// Minimum (time-optimal) duration [s] over `d` for the given limits.
    pub fn min_duration(d: f64, limits: &AxisLimits) -> Result<f64, ProfileError> {
        match limits.j_max {
            None => Trapezoid::min_duration(d, limits.v_max, limits.a_max),
            Some(j) => JerkLimited::min_duration(d, limits.v_max, limits.a_max, j),
        }
    }

    /// Peak velocity [u/s], signed like the distance.
    #[inline]
    pub fn peak_velocity(&self) -> f64 {
        match self {
            Self::Trapezoid(p) => p.peak_velocity(),
            Self::JerkLimited(p) => p.peak_velocity(),
        }
    }
}

impl MotionProfile for AxisProfile {
    #[inline]
    fn at(&self, t: f64) -> State {
        match self {
            Self::Trapezoid(p) => p.at(t),
            Self::JerkLimited(p) => p.at(t),
        }
    }

    #[inline]
    fn duration(&self) -> f64 {
        match self {
            Self::Trapezoid(p) => p.duration(),
            Self::JerkLimited(p) => p.duration(),
        }
    }

    #[inline]
    fn distance(&self) -> f64 {
        match self {
            Self::Trapezoid(p) => p.distance(),
            Self::JerkLimited(p) => p.distance(),
        }
    }
}

/// `N` rest-to-rest axis profiles that start together and end together.
///
/// Each axis' minimum duration is computed, the common duration is their
/// maximum, and every axis is stretched to it ([`AxisProfile::with_duration`]
/// family: same acceleration and jerk limits, lower cruise velocity). The
/// limiting axis keeps its time-optimal profile. Zero-distance axes stay
/// still for the whole move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Synchronized<const N: usize> {
    profiles: [AxisProfile; N],
    min_durations: [f64; N],
    duration: f64,
    limiting_axis: Option<usize>,
}

/// Synchronised move of the six machine axes.
pub type Synchronized6 = Synchronized<MACHINE_AXES>;

/// Per-axis minimum duration and the data needed to stretch it.
#[derive(Clone, Copy)]
enum Planned {
    Trapezoid { d: f64, v: f64, a: f64 },
    Jerk { d: f64, a: f64, j: f64, v_opt: f64 },
}

impl<const N: usize> Synchronized<N> {
    /// Synchronises `N` axes with signed distances `distances` [u] and limits
    /// `limits`. Errors are wrapped in [`ProfileError::Axis`] with the index
    /// of the first failing axis.
    pub fn new(distances: &[f64; N], limits: &[AxisLimits; N]) -> Result<Self, ProfileError> {
        let axis_err = |axis: usize| move |e: ProfileError| ProfileError::Axis { axis, source: Box::new(e) };
        let mut planned = [Planned::Trapezoid { d: 0.0, v: 0.0, a: 0.0 }; N];
        let mut min_durations = [0.0; N];
        let mut duration = 0.0_f64;
        let mut limiting_axis = None;
        for i in 0..N {
            let lim = &limits[i];
            let (plan, t_min) = Self::plan(distances[i], lim).map_err(axis_err(i))?;
            planned[i] = plan;
            min_durations[i] = t_min;
            if t_min > duration {
                duration = t_min;
                limiting_axis = Some(i);
            }
        }
        let mut profiles = [AxisProfile::Trapezoid(Trapezoid::STILL); N];
        for i in 0..N {
            let stretch = duration > min_durations[i];
            profiles[i] = match planned[i] {
                Planned::Trapezoid { d, v, a } => AxisProfile::Trapezoid(
                    if stretch {
                        Trapezoid::stretch_unchecked(d, v, a, duration)
                    } else {
                        Trapezoid::optimal_unchecked(d, v, a)
                    }
                    .finite()
                    .map_err(axis_err(i))?,
                ),
                Planned::Jerk { d, a, j, v_opt } => AxisProfile::JerkLimited(
                    if stretch {
                        JerkLimited::stretch_unchecked(d, a, j, v_opt, duration).map_err(axis_err(i))?
                    } else {
                        JerkLimited::build(d, a, j, v_opt, min_durations[i])
                    }
                    .finite()
                    .map_err(axis_err(i))?,
                ),
            };
        }
        Ok(Self { profiles, min_durations, duration, limiting_axis })
    }

    #[inline]
    fn plan(d: f64, lim: &AxisLimits) -> Result<(Planned, f64), ProfileError> {
        match lim.j_max {
            None => {
                let (v, a) = Trapezoid::check(lim.v_max, lim.a_max)?;
                let d = check_distance(d)?;
                let t = Trapezoid::min_duration_unchecked(d.abs(), v, a);
                if !t.is_finite() {
                    return Err(ProfileError::Overflow);
                }
                Ok((Planned::Trapezoid { d, v, a }, t))
            }
            Some(j) => {
                let (v, a, j) = JerkLimited::check(lim.v_max, lim.a_max, j)?;
                let d = check_distance(d)?;
                let (v_opt, t) = JerkLimited::optimal_peak(d.abs(), v, a, j);
                if !(t.is_finite() && v_opt.is_finite()) {
                    return Err(ProfileError::Overflow);
                }
                Ok((Planned::Jerk { d, a, j, v_opt }, t))
            }
        }
    }

    /// States of all axes at time `t` [s] (clamped to `[0, T]`).
    #[inline]
    pub fn at(&self, t: f64) -> [State; N] {
        core::array::from_fn(|i| self.profiles[i].at(t))
    }

    /// Common duration `T` [s] = maximum of the per-axis minimum durations.
    #[inline]
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Per-axis minimum (time-optimal) durations [s].
    #[inline]
    pub fn min_durations(&self) -> &[f64; N] {
        &self.min_durations
    }

    /// Index of the axis with the longest minimum duration (the first one on
    /// ties); `None` if every axis has zero distance (`T = 0`).
    #[inline]
    pub fn limiting_axis(&self) -> Option<usize> {
        self.limiting_axis
    }

    /// The per-axis profiles, all of duration [`Synchronized::duration`].
    #[inline]
    pub fn profiles(&self) -> &[AxisProfile; N] {
        &self.profiles
    }
}
