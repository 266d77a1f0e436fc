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
//! combination of finite inputs leaves the range of `f64` (magnitudes or
//! ratios of limits, distance and duration beyond about `1e150`),
//! [`ProfileError::Overflow`] is returned rather than a profile containing NaN
//! or infinity. Queries never return NaN: a NaN time is treated
//! as `t = 0`.

#![warn(missing_docs)]

use core::f64::consts::PI;
use core::fmt;

/// Relative tolerance (dimensionless, fraction of the minimum duration) for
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
    /// Position relative to the start of the profile (u).
    pub p: f64,
    /// Velocity (u/s).
    pub v: f64,
    /// Acceleration (u/s²).
    pub a: f64,
    /// Jerk (u/s³).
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
    /// Maximum velocity `v_max` (u/s).
    Velocity,
    /// Maximum acceleration `a_max` (u/s²).
    Acceleration,
    /// Maximum jerk `j_max` (u/s³).
    Jerk,
    /// An actuator force limit (N): named by machine timing's bindings, never by a profile.
    Force,
}

impl fmt::Display for Limit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Velocity => "v_max",
            Self::Acceleration => "a_max",
            Self::Jerk => "j_max",
            Self::Force => "f_max",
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
        /// The offending value (u).
        value: f64,
    },
    /// The requested duration is NaN, infinite or negative.
    #[error("requested duration must be finite and >= 0, got {value} s")]
    InvalidDuration {
        /// The offending value (s).
        value: f64,
    },
    /// The requested duration is shorter than the time-optimal one, so the
    /// profile cannot be stretched to it.
    #[error("requested duration {requested} s is shorter than the minimum {minimum} s")]
    DurationTooShort {
        /// The requested duration (s).
        requested: f64,
        /// The minimum (time-optimal) duration (s).
        minimum: f64,
    },
    /// The inputs are finite but their combination overflows `f64` (or
    /// underflows so far that a non-zero move would take zero time).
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

#[cold]
fn axis_error(axis: usize, e: ProfileError) -> ProfileError {
    ProfileError::Axis { axis, source: Box::new(e) }
}

#[inline]
fn check_limit(limit: Limit, value: f64) -> Result<f64, ProfileError> {
    if value > 0.0 && value < f64::INFINITY {
        Ok(value)
    } else {
        Err(ProfileError::InvalidLimit { limit, value })
    }
}

#[inline]
fn check_distance(value: f64) -> Result<f64, ProfileError> {
    if finite(value) { Ok(value) } else { Err(ProfileError::NonFiniteDistance { value }) }
}

/// Validates a requested duration against the minimum one. Returns `None`
/// when the time-optimal profile should be used (within [`STRETCH_REL_TOL`]).
#[inline]
fn check_stretch(requested: f64, minimum: f64) -> Result<Option<f64>, ProfileError> {
    if !(0.0..f64::INFINITY).contains(&requested) {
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

/// `true` if a profile over `distance` with these (non-negative) values is
/// representable: all finite, and a non-zero distance does not collapse to
/// zero time through underflow. A sum of non-negative numbers is finite iff
/// every term is (NaN propagates), so one test covers all.
///
/// A peak speed that underflows to 0 is accepted: the move is then so small
/// for its duration (`|d| < 2.5·10⁻³²⁴ · T`) that it is carried out as a
/// jump of `d` at `T/2`.
#[inline]
fn representable(distance: f64, duration: f64, v_peak: f64, others: f64) -> bool {
    finite(duration + v_peak + others) & ((distance == 0.0) | (duration > 0.0))
}

/// Clamps a query time to `[0, duration]`, mapping NaN to 0.
#[inline]
fn clamp_time(t: f64, duration: f64) -> f64 {
    if t > 0.0 { if t < duration { t } else { duration } } else { 0.0 }
}

/// `true` if `x` is finite (NaN gives `false`): one mask and one comparison.
#[inline]
fn finite(x: f64) -> bool {
    x.abs() < f64::INFINITY
}

/// `true` if `q` is a normal positive number, i.e. a product or quotient
/// that neither underflowed nor overflowed.
#[inline]
fn normal_positive(q: f64) -> bool {
    (f64::MIN_POSITIVE..f64::INFINITY).contains(&q)
}

/// `max(x, y)` as one `maxsd` (returns `y` if either is NaN). The fast
/// path's lane-wise `min` is the same with `<` (`minsd` / `minpd`).
#[inline]
fn max(x: f64, y: f64) -> f64 {
    if x > y { x } else { y }
}

/// `√(x / y)` for `x ≥ 0`, `y > 0`, without spurious underflow or overflow
/// of the quotient.
#[inline]
fn sqrt_ratio(x: f64, y: f64) -> f64 {
    let q = x / y;
    if normal_positive(q) || x == 0.0 { q.sqrt() } else { sqrt_ratio_split(x, y) }
}

#[cold]
#[inline(never)]
fn sqrt_ratio_split(x: f64, y: f64) -> f64 {
    x.sqrt() / y.sqrt()
}

/// `√(x · y)` for `x, y ≥ 0`, without spurious underflow or overflow of the
/// product.
#[inline]
fn sqrt_product(x: f64, y: f64) -> f64 {
    let q = x * y;
    if normal_positive(q) || x == 0.0 { q.sqrt() } else { sqrt_product_split(x, y) }
}

#[cold]
#[inline(never)]
fn sqrt_product_split(x: f64, y: f64) -> f64 {
    x.sqrt() * y.sqrt()
}

/// `∛(x / y)` for `x ≥ 0`, `y > 0`, without spurious underflow or overflow
/// of the quotient.
#[inline]
fn cbrt_ratio(x: f64, y: f64) -> f64 {
    let q = x / y;
    if normal_positive(q) || x == 0.0 { q.cbrt() } else { cbrt_ratio_split(x, y) }
}

#[cold]
#[inline(never)]
fn cbrt_ratio_split(x: f64, y: f64) -> f64 {
    x.cbrt() / y.cbrt()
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
    /// State at time `t` (s) after the start. `t` is clamped to
    /// `[0, duration()]`; NaN is treated as 0. Before the start and after the
    /// end the profile is at rest (`v = a = j = 0`).
    fn at(&self, t: f64) -> State;

    /// Total duration `T` (s).
    fn duration(&self) -> f64;

    /// Signed distance `d` (u) travelled from start to end.
    fn distance(&self) -> f64;

    /// Position `p(t)` (u) relative to the start; see [`MotionProfile::at`].
    #[inline]
    fn position(&self, t: f64) -> f64 {
        self.at(t).p
    }

    /// Velocity `v(t)` (u/s); see [`MotionProfile::at`].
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
    /// Signed distance (u).
    distance: f64,
    /// Acceleration magnitude used in the ramps (u/s²).
    accel: f64,
    /// Duration of each ramp (s).
    t_acc: f64,
    /// Total duration (s).
    duration: f64,
    /// Peak (cruise) speed, magnitude (u/s).
    v_peak: f64,
}

impl Trapezoid {
    /// The zero-length, zero-duration profile.
    const STILL: Self = Self { distance: 0.0, accel: 0.0, t_acc: 0.0, duration: 0.0, v_peak: 0.0 };

    /// Time-optimal rest-to-rest profile over the signed distance `d` (u)
    /// with limits `v_max` (u/s) and `a_max` (u/s²), both finite and `> 0`.
    ///
    /// Duration: `T = |d|/v_max + v_max/a_max` if `|d| ≥ v_max²/a_max`,
    /// otherwise `T = 2 √(|d|/a_max)` (triangle).
    #[inline]
    pub fn new(d: f64, v_max: f64, a_max: f64) -> Result<Self, ProfileError> {
        let (v, a) = Self::check(v_max, a_max)?;
        let d = check_distance(d)?;
        let inv_a = 1.0 / a;
        let t_min = Self::min_duration_unchecked(d.abs(), v, inv_a);
        Self::optimal_unchecked(d, v, a, inv_a, t_min).finite()
    }

    /// Minimum (time-optimal) duration (s) for distance `d` with the given
    /// limits, without building the profile.
    #[inline]
    pub fn min_duration(d: f64, v_max: f64, a_max: f64) -> Result<f64, ProfileError> {
        let (v, a) = Self::check(v_max, a_max)?;
        let d = check_distance(d)?;
        let t = Self::min_duration_unchecked(d.abs(), v, 1.0 / a);
        if finite(t) { Ok(t) } else { Err(ProfileError::Overflow) }
    }

    /// Rest-to-rest profile over `d` stretched to the given `duration` (s)
    /// (for synchronising axes).
    ///
    /// Family: the ramps keep `a = a_max` and the cruise velocity is lowered to
    /// the smaller root of `v² − a T v + a |d| = 0`,
    /// `v = (a T − √(a² T² − 4 a |d|)) / 2`, evaluated in the cancellation-free
    /// form `v = 2 q / (1 + √(1 − 4 q / (a T)))` with the mean speed
    /// `q = |d| / T`. The cruise lasts `T − 2 v/a`.
    ///
    /// Errors: [`ProfileError::InvalidDuration`] for a NaN, infinite or
    /// negative `duration`; [`ProfileError::DurationTooShort`] if `duration`
    /// is below the minimum by more than [`STRETCH_REL_TOL`] (inside that band
    /// the time-optimal profile is returned). A zero distance gives a profile
    /// that stays still for `duration`.
    #[inline]
    pub fn with_duration(d: f64, v_max: f64, a_max: f64, duration: f64) -> Result<Self, ProfileError> {
        let (v, a) = Self::check(v_max, a_max)?;
        let d = check_distance(d)?;
        let inv_a = 1.0 / a;
        let t_min = Self::min_duration_unchecked(d.abs(), v, inv_a);
        if !finite(t_min) {
            return Err(ProfileError::Overflow);
        }
        match check_stretch(duration, t_min)? {
            Some(t) => Self::stretch_unchecked(d, v, a, inv_a, t, t * t),
            None => Self::optimal_unchecked(d, v, a, inv_a, t_min),
        }
        .finite()
    }

    #[inline]
    fn check(v_max: f64, a_max: f64) -> Result<(f64, f64), ProfileError> {
        Ok((check_limit(Limit::Velocity, v_max)?, check_limit(Limit::Acceleration, a_max)?))
    }

    #[inline]
    fn is_representable(&self) -> bool {
        representable(self.distance, self.duration, self.v_peak, self.t_acc + self.accel)
    }

    #[inline]
    fn finite(self) -> Result<Self, ProfileError> {
        if self.is_representable() { Ok(self) } else { Err(ProfileError::Overflow) }
    }

    /// `true` if the time-optimal profile over `dist = |d|` cruises at `v`
    /// (`|d| ≥ v²/a`, written to avoid overflow of `v²`).
    #[inline]
    fn cruises(dist: f64, v: f64, inv_a: f64) -> bool {
        dist >= v * (v * inv_a)
    }

    /// Minimum duration for `dist = |d|`; `inv_a = 1/a`.
    #[inline]
    fn min_duration_unchecked(dist: f64, v: f64, inv_a: f64) -> f64 {
        if Self::cruises(dist, v, inv_a) { dist / v + v * inv_a } else { 2.0 * sqrt_product(dist, inv_a) }
    }

    /// Time-optimal profile; `t_min` from [`Self::min_duration_unchecked`].
    #[inline]
    fn optimal_unchecked(d: f64, v: f64, a: f64, inv_a: f64, t_min: f64) -> Self {
        // A zero distance takes the triangle branch with t_min = 0: all zero.
        let dist = d.abs();
        let (t_acc, v_peak) = if Self::cruises(dist, v, inv_a) {
            (v * inv_a, v)
        } else {
            let t_acc = 0.5 * t_min;
            (t_acc, (a * t_acc).min(v))
        };
        Self { distance: d, accel: a, t_acc, duration: t_min, v_peak }
    }

    /// Stretched profile; requires `t` finite, `t > T_min` and `t_sq = t²`.
    /// A zero distance gives `v = 0`, `t_acc = 0`: the axis stays still.
    #[inline]
    fn stretch_unchecked(d: f64, v: f64, a: f64, inv_a: f64, t: f64, t_sq: f64) -> Self {
        let dist = d.abs();
        // v = 2|d| / (T + √(T² − 4|d|/a)): no cancellation.
        let disc = t_sq - 4.0 * dist * inv_a;
        let v_c = if finite(disc) {
            2.0 * dist / (t + disc.max(0.0).sqrt())
        } else {
            Self::stretch_speed_scaled(dist, inv_a, t)
        };
        let v_c = v_c.min(v);
        let t_acc = (v_c * inv_a).min(0.5 * t);
        Self { distance: d, accel: a, t_acc, duration: t, v_peak: v_c }
    }

    /// The same root when `T²` or `4|d|/a` overflows: with the mean speed
    /// `q = |d|/T` and `r = 4|d|/(a T²)`, `v = 2q / (1 + √(1 − r))`.
    #[cold]
    #[inline(never)]
    fn stretch_speed_scaled(dist: f64, inv_a: f64, t: f64) -> f64 {
        let inv_t = 1.0 / t;
        let q = dist * inv_t;
        let r = 4.0 * q * (inv_a * inv_t);
        2.0 * q / (1.0 + (1.0 - r).max(0.0).sqrt())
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

    /// Durations (s) of the three phases: acceleration, cruise, deceleration.
    /// The cruise is 0 for a triangular profile.
    #[inline]
    pub fn phase_durations(&self) -> [f64; 3] {
        let cruise = (self.duration - 2.0 * self.t_acc).max(0.0);
        [self.t_acc, cruise, self.t_acc]
    }

    /// Times (s) of the phase boundaries: `[0, t₁, t₂, T]` (start,
    /// end of acceleration, end of cruise, end).
    #[inline]
    pub fn phase_boundaries(&self) -> [f64; 4] {
        let t1 = self.t_acc.min(0.5 * self.duration);
        [0.0, t1, self.duration - t1, self.duration]
    }

    /// Peak (cruise) velocity (u/s), signed like the distance; its magnitude
    /// is at most `v_max`.
    #[inline]
    pub fn peak_velocity(&self) -> f64 {
        sign_of(self.distance) * self.v_peak
    }

    /// Acceleration (u/s²) during the first ramp, signed like the distance
    /// (the deceleration ramp has the opposite sign); 0 for a zero distance.
    #[inline]
    pub fn peak_acceleration(&self) -> f64 {
        if self.t_acc > 0.0 { sign_of(self.distance) * self.accel } else { 0.0 }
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
        let s = sign_of(self.distance);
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
    /// Signed distance (u).
    distance: f64,
    /// Jerk magnitude (u/s³).
    jerk: f64,
    /// Duration of each jerk phase (s).
    t_j: f64,
    /// Duration of each constant-acceleration phase (s).
    t_c: f64,
    /// Total duration (s).
    duration: f64,
    /// Peak acceleration magnitude (u/s²).
    a_peak: f64,
    /// Peak (cruise) speed magnitude (u/s).
    v_peak: f64,
}

impl JerkLimited {
    /// Time-optimal rest-to-rest profile over the signed distance `d` (u)
    /// with limits `v_max` (u/s), `a_max` (u/s²) and `j_max` (u/s³), all
    /// finite and `> 0`. See the type docs for the closed forms.
    #[inline]
    pub fn new(d: f64, v_max: f64, a_max: f64, j_max: f64) -> Result<Self, ProfileError> {
        let (v, a, j) = Self::check(v_max, a_max, j_max)?;
        let d = check_distance(d)?;
        let (v_opt, t_min) = Self::optimal_peak(d.abs(), v, a, j);
        Self::build(d, a, j, v_opt, t_min).finite()
    }

    /// Minimum (time-optimal) duration (s) for distance `d` with the given
    /// limits, without building the profile.
    #[inline]
    pub fn min_duration(d: f64, v_max: f64, a_max: f64, j_max: f64) -> Result<f64, ProfileError> {
        let (v, a, j) = Self::check(v_max, a_max, j_max)?;
        let d = check_distance(d)?;
        let (v_opt, t) = Self::optimal_peak(d.abs(), v, a, j);
        if finite(t + v_opt) { Ok(t) } else { Err(ProfileError::Overflow) }
    }

    /// Rest-to-rest profile over `d` stretched to the given `duration` (s).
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
    #[inline]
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
        if !finite(t_min + v_opt) {
            return Err(ProfileError::Overflow);
        }
        match check_stretch(duration, t_min)? {
            Some(t) => Self::build(d, a, j, Self::stretch_peak(dist, a, j, v_opt, t), t),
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
    fn is_representable(&self) -> bool {
        representable(self.distance, self.duration, self.v_peak, self.t_j + self.t_c + self.a_peak)
    }

    #[inline]
    fn finite(self) -> Result<Self, ProfileError> {
        if self.is_representable() { Ok(self) } else { Err(ProfileError::Overflow) }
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
            if finite(x) {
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

    /// Peak speed of the profile stretched to `t`; requires finite
    /// `t > T_min`, `dist = |d|` and `v_opt` the optimal peak speed.
    ///
    /// Returns NaN if the result overflowed (so that the built profile fails
    /// [`Self::is_representable`]).
    #[inline]
    fn stretch_peak(dist: f64, a: f64, j: f64, v_opt: f64, t: f64) -> f64 {
        if dist == 0.0 {
            return 0.0;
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
            let sqrt_j = j.sqrt();
            let s = (27.0_f64.sqrt() * dist.sqrt() / (sqrt_j * t) / t.sqrt()).min(1.0);
            let sixth = s.asin() / 3.0;
            let u = (2.0 / 3.0) * (t * sixth.sin()) * sqrt_j * (2.0 * PI / 3.0 - sixth).sin();
            u * u
        };
        // v can only be non-finite through overflow (0 through underflow is
        // accepted, see `representable`).
        if (0.0..f64::INFINITY).contains(&v) { v.min(v_opt) } else { f64::NAN }
    }

    /// Builds the profile from the peak speed `v` and the total duration `t`
    /// (the cruise fills `t − 2 T_a(v)`).
    #[inline]
    fn build(d: f64, a: f64, j: f64, v: f64, t: f64) -> Self {
        let (t_j, t_c, a_peak) = accel_phase(v, a, j);
        Self { distance: d, jerk: j, t_j, t_c, duration: t, a_peak, v_peak: v }
    }

    /// Duration of the whole acceleration part, `2 t_j + t_c` (s).
    #[inline]
    fn t_a(&self) -> f64 {
        2.0 * self.t_j + self.t_c
    }

    /// Unsigned state `(p, v, a, j)` of the first half at time `tau ≤ T/2`.
    #[inline]
    fn half(&self, tau: f64) -> (f64, f64, f64, f64) {
        let (j, t_j, a_peak, v_peak) = (self.jerk, self.t_j, self.a_peak, self.v_peak);
        let t_a = self.t_a();
        // The accelerations `j·τ` and `j·w` are clamped to `a_peak`: when the
        // jerk phases are short compared with the duration, the rounding of
        // `τ` (one ulp of `T`) could otherwise push them past `a_max`.
        if tau < t_j {
            (j * tau * tau * tau / 6.0, 0.5 * j * tau * tau, (j * tau).min(a_peak), j)
        } else if tau < t_j + self.t_c {
            // State at the end of phase 1: v1 = j t_j²/2, p1 = v1 t_j/3.
            let v1 = 0.5 * j * t_j * t_j;
            let p1 = v1 * t_j / 3.0;
            let u = tau - t_j;
            (p1 + v1 * u + 0.5 * a_peak * u * u, v1 + a_peak * u, a_peak, 0.0)
        } else {
            // Position at the start of the cruise, by symmetry of the
            // acceleration part: p3 = v_peak t_a / 2.
            let p3 = 0.5 * v_peak * t_a;
            if tau < t_a {
                // Phase 3, written backwards from its end.
                let w = (t_a - tau).min(t_j);
                (p3 - v_peak * w + j * w * w * w / 6.0, v_peak - 0.5 * j * w * w, (j * w).min(a_peak), -j)
            } else {
                (p3 + v_peak * (tau - t_a), v_peak, 0.0, 0.0)
            }
        }
    }

    /// Durations (s) of the seven phases (jerk `+j, 0, −j, 0, −j, 0, +j` for a
    /// positive distance). Phases that do not occur have duration 0.
    #[inline]
    pub fn phase_durations(&self) -> [f64; 7] {
        let cruise = (self.duration - 2.0 * self.t_a()).max(0.0);
        let (tj, tc) = (self.t_j, self.t_c);
        [tj, tc, tj, cruise, tj, tc, tj]
    }

    /// Times (s) of the eight phase boundaries, from `0` to `T`.
    #[inline]
    pub fn phase_boundaries(&self) -> [f64; 8] {
        let big_t = self.duration;
        let t_a = self.t_a().min(0.5 * big_t);
        let t1 = self.t_j.min(t_a);
        let t2 = (self.t_j + self.t_c).min(t_a);
        [0.0, t1, t2, t_a, big_t - t_a, big_t - t2, big_t - t1, big_t]
    }

    /// Jerk (u/s³) of each of the seven phases, signed for this distance.
    #[inline]
    pub fn phase_jerks(&self) -> [f64; 7] {
        let j = sign_of(self.distance) * self.jerk;
        [j, 0.0, -j, 0.0, -j, 0.0, j]
    }

    /// Peak (cruise) velocity (u/s), signed like the distance.
    #[inline]
    pub fn peak_velocity(&self) -> f64 {
        sign_of(self.distance) * self.v_peak
    }

    /// Peak acceleration (u/s²) of the acceleration part, signed like the
    /// distance; its magnitude is at most `a_max`.
    #[inline]
    pub fn peak_acceleration(&self) -> f64 {
        sign_of(self.distance) * self.a_peak
    }

    /// Jerk magnitude (u/s³) used by the jerk phases (`j_max`).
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
        let s = sign_of(self.distance);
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
    /// Maximum velocity (u/s), finite and `> 0`.
    pub v_max: f64,
    /// Maximum acceleration (u/s²), finite and `> 0`.
    pub a_max: f64,
    /// Maximum jerk (u/s³), finite and `> 0`; `None` selects the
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
    /// Time-optimal profile over `d` (u) for the given limits.
    #[inline]
    pub fn new(d: f64, limits: &AxisLimits) -> Result<Self, ProfileError> {
        match limits.j_max {
            None => Trapezoid::new(d, limits.v_max, limits.a_max).map(Self::Trapezoid),
            Some(j) => JerkLimited::new(d, limits.v_max, limits.a_max, j).map(Self::JerkLimited),
        }
    }

    /// Profile over `d` (u) stretched to `duration` (s); see
    /// [`Trapezoid::with_duration`] and [`JerkLimited::with_duration`].
    #[inline]
    pub fn with_duration(d: f64, limits: &AxisLimits, duration: f64) -> Result<Self, ProfileError> {
        match limits.j_max {
            None => Trapezoid::with_duration(d, limits.v_max, limits.a_max, duration).map(Self::Trapezoid),
            Some(j) => {
                JerkLimited::with_duration(d, limits.v_max, limits.a_max, j, duration).map(Self::JerkLimited)
            }
        }
    }

    /// Minimum (time-optimal) duration (s) over `d` for the given limits.
    #[inline]
    pub fn min_duration(d: f64, limits: &AxisLimits) -> Result<f64, ProfileError> {
        match limits.j_max {
            None => Trapezoid::min_duration(d, limits.v_max, limits.a_max),
            Some(j) => JerkLimited::min_duration(d, limits.v_max, limits.a_max, j),
        }
    }

    /// Peak velocity (u/s), signed like the distance.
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
/// still for the whole move. Each axis' profile is identical to
/// `AxisProfile::with_duration(d_i, &limits_i, T)`; an all-trapezoid move
/// takes a branch-free fast path with the same arithmetic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Synchronized<const N: usize> {
    profiles: [AxisProfile; N],
    min_durations: [f64; N],
    duration: f64,
    limiting_axis: Option<usize>,
}

/// Synchronised move of the six machine axes.
pub type Synchronized6 = Synchronized<MACHINE_AXES>;

impl<const N: usize> Synchronized<N> {
    /// Synchronises `N` axes with signed distances `distances` (u) and limits
    /// `limits`. Errors are wrapped in [`ProfileError::Axis`] with the index
    /// of the first failing axis.
    ///
    /// Cost: closed forms only, no allocation on success, no iteration. The
    /// hot path validates with branch-free flags; the error is only worked
    /// out (in a cold path) when something failed.
    #[inline]
    pub fn new(distances: &[f64; N], limits: &[AxisLimits; N]) -> Result<Self, ProfileError> {
        if limits.iter().all(|l| l.j_max.is_none()) {
            Self::new_trapezoids(distances, limits)
        } else {
            Self::new_general(distances, limits)
        }
    }

    /// General path of [`Self::new`]: any mix of trapezoid and jerk-limited
    /// axes, and the fallback of the trapezoid fast path.
    #[inline]
    fn new_general(distances: &[f64; N], limits: &[AxisLimits; N]) -> Result<Self, ProfileError> {
        let mut ok = true;
        for (&d, lim) in distances.iter().zip(limits) {
            ok &= Self::inputs_valid(d, lim);
        }
        if !ok {
            return Err(Self::first_error(distances, limits));
        }
        // Pass 1: minimum durations and one auxiliary value per axis
        // (1/a_max for a trapezoid, the optimal peak speed for a double S).
        let mut min_durations = [0.0; N];
        let mut aux = [0.0; N];
        for i in 0..N {
            let (d, lim) = (distances[i].abs(), &limits[i]);
            let (t, x) = match lim.j_max {
                None => {
                    let inv_a = 1.0 / lim.a_max;
                    (Trapezoid::min_duration_unchecked(d, lim.v_max, inv_a), inv_a)
                }
                Some(j) => {
                    let (v_opt, t) = JerkLimited::optimal_peak(d, lim.v_max, lim.a_max, j);
                    (t, v_opt)
                }
            };
            ok &= finite(t + x);
            (min_durations[i], aux[i]) = (t, x);
        }
        if !ok {
            return Err(Self::first_error(distances, limits));
        }
        let mut duration = 0.0_f64;
        let mut limiting_axis = None;
        for (i, &t) in min_durations.iter().enumerate() {
            if t > duration {
                duration = t;
                limiting_axis = Some(i);
            }
        }
        // Pass 2: build every profile with the common duration. The limiting
        // axis keeps its optimal profile.
        let t_sq = duration * duration;
        let mut profiles = [AxisProfile::Trapezoid(Trapezoid::STILL); N];
        for i in 0..N {
            let (d, lim, t_min, x) = (distances[i], &limits[i], min_durations[i], aux[i]);
            let stretch = duration > t_min;
            profiles[i] = match lim.j_max {
                None => {
                    let p = if stretch {
                        Trapezoid::stretch_unchecked(d, lim.v_max, lim.a_max, x, duration, t_sq)
                    } else {
                        Trapezoid::optimal_unchecked(d, lim.v_max, lim.a_max, x, t_min)
                    };
                    ok &= p.is_representable();
                    AxisProfile::Trapezoid(p)
                }
                Some(j) => {
                    let p = if stretch {
                        let v = JerkLimited::stretch_peak(d.abs(), lim.a_max, j, x, duration);
                        JerkLimited::build(d, lim.a_max, j, v, duration)
                    } else {
                        JerkLimited::build(d, lim.a_max, j, x, t_min)
                    };
                    ok &= p.is_representable();
                    AxisProfile::JerkLimited(p)
                }
            };
        }
        if !ok {
            return Err(Self::first_error(distances, limits));
        }
        Ok(Self { profiles, min_durations, duration, limiting_axis })
    }

    /// Fast path of [`Self::new`] when every axis is a trapezoid: the
    /// arithmetic of [`Trapezoid::min_duration_unchecked`],
    /// [`Trapezoid::optimal_unchecked`] and [`Trapezoid::stretch_unchecked`]
    /// (same formulas, same results) written branch-free over pairs of axes
    /// ([`lanes::F2`]: one SSE2 register on x86-64, so each division and
    /// square root serves two axes), with validity accumulated in lane
    /// masks. On any invalid input, or whenever an intermediate leaves the
    /// normal `f64` range, it defers to the general path, which then handles
    /// the move (and reports the error, if any).
    #[inline]
    fn new_trapezoids(distances: &[f64; N], limits: &[AxisLimits; N]) -> Result<Self, ProfileError> {
        use lanes::F2;
        let (zero, one, two, four) = (F2::splat(0.0), F2::splat(1.0), F2::splat(2.0), F2::splat(4.0));
        let (inf, tiny) = (F2::splat(f64::INFINITY), F2::splat(f64::MIN_POSITIVE));
        // Axes are processed in pairs (i, i + 1), one pair per `F2`; for an
        // odd `N` the last pair repeats the last axis. Pair k lives at index
        // k of the `[F2; N]` arrays (only the first ⌈N/2⌉ are used).
        let pair = |k: usize| (2 * k, (2 * k + 1).min(N.saturating_sub(1)));
        let pairs = N.div_ceil(2);
        let mut ok = lanes::M2::all_true();
        let mut dist = [zero; N];
        let mut inv_a = [zero; N];
        let mut t_v = [zero; N];
        let mut t_min = [zero; N];
        let mut v_max = [zero; N];
        let mut a_max = [zero; N];
        let mut longest = zero;
        for k in 0..pairs {
            let (i, j) = pair(k);
            let d = F2::new(distances[i], distances[j]).abs();
            let v = F2::new(limits[i].v_max, limits[j].v_max);
            let a = F2::new(limits[i].a_max, limits[j].a_max);
            let ia = one.div(a);
            // Limits > 0 (NaN fails) and, the terms being non-negative, all
            // four finite iff their sum is (a sum that overflows merely
            // sends the move to the general path).
            ok = ok.and(zero.lt(v)).and(zero.lt(a)).and(d.add(v).add(a).add(ia).lt(inf));
            let tv = v.mul(ia);
            let q = d.mul(ia);
            let c = v.mul(tv).le(d); // Trapezoid::cruises
            let t = c.select(d.div(v).add(tv), two.mul(q.sqrt()));
            // `sqrt_product` takes its plain branch iff q is normal or |d| = 0
            // (an infinite q gives an infinite t, rejected below through
            // `t_sq`); a non-zero move must take a positive time.
            let still = d.eq(zero);
            ok = ok.and(c.or(tiny.le(q)).or(still)).and(zero.lt(t).or(still));
            longest = t.max(longest);
            (dist[k], inv_a[k], t_v[k], t_min[k], v_max[k], a_max[k]) = (d, ia, tv, t, v, a);
        }
        // Unless `ok` is already false no minimum duration is NaN, so the
        // maximum does not depend on the order of the comparisons.
        let duration = max(longest.hi(), longest.lo());
        let t_sq = duration * duration;
        let half = 0.5 * duration;
        let (big_t, big_t_sq, half_t) = (F2::splat(duration), F2::splat(t_sq), F2::splat(half));
        ok = ok.and(big_t_sq.lt(inf));
        // Every axis ends at `duration`: an axis that is not stretched has
        // `t_min == duration`.
        let mut t_acc = [0.0; N];
        let mut v_peak = [0.0; N];
        for k in 0..pairs {
            let (d, ia, tv, t, v, a) = (dist[k], inv_a[k], t_v[k], t_min[k], v_max[k], a_max[k]);
            // Stretched.
            let disc = big_t_sq.sub(four.mul(d).mul(ia));
            // Never NaN; infinite only as −inf, when `4 |d| / a` overflowed.
            ok = ok.and(F2::splat(f64::NEG_INFINITY).lt(disc));
            let v_s = two.mul(d).div(big_t.add(disc.max(zero).sqrt())).min(v);
            let t_s = v_s.mul(ia).min(half_t);
            // Optimal.
            let t_tri = F2::splat(0.5).mul(t);
            let c = v.mul(tv).le(d);
            let t_o = c.select(tv, t_tri);
            let v_o = c.select(v, a.mul(t_tri).min(v));
            let stretch = t.lt(big_t);
            let (ta, vp) = (stretch.select(t_s, t_o), stretch.select(v_s, v_o));
            let (i, j) = pair(k);
            (t_acc[i], v_peak[i], t_acc[j], v_peak[j]) = (ta.lo(), vp.lo(), ta.hi(), vp.hi());
        }
        if !ok.all() {
            return Self::new_general_cold(distances, limits);
        }
        let min_durations: [f64; N] =
            core::array::from_fn(|i| if i % 2 == 0 { t_min[i / 2].lo() } else { t_min[i / 2].hi() });
        let limiting_axis =
            if duration > 0.0 { min_durations.iter().position(|&t| t == duration) } else { None };
        Ok(Self {
            profiles: core::array::from_fn(|i| {
                AxisProfile::Trapezoid(Trapezoid {
                    distance: distances[i],
                    accel: limits[i].a_max,
                    t_acc: t_acc[i],
                    duration,
                    v_peak: v_peak[i],
                })
            }),
            min_durations,
            duration,
            limiting_axis,
        })
    }

    #[cold]
    #[inline(never)]
    fn new_general_cold(distances: &[f64; N], limits: &[AxisLimits; N]) -> Result<Self, ProfileError> {
        Self::new_general(distances, limits)
    }

    /// Branch-free validity test of one axis' inputs.
    #[inline]
    fn inputs_valid(d: f64, lim: &AxisLimits) -> bool {
        let pos = |x: f64| (x > 0.0) & (x < f64::INFINITY);
        finite(d) & pos(lim.v_max) & pos(lim.a_max) & lim.j_max.is_none_or(pos)
    }

    /// Cold path: the error of the first failing axis.
    #[cold]
    #[inline(never)]
    fn first_error(distances: &[f64; N], limits: &[AxisLimits; N]) -> ProfileError {
        let t = match Self::sequential(distances, limits) {
            Ok(t) => t,
            Err(e) => return e,
        };
        for (i, (&d, lim)) in distances.iter().zip(limits).enumerate() {
            if let Err(e) = AxisProfile::with_duration(d, lim, t) {
                return axis_error(i, e);
            }
        }
        // Not reached when the hot path failed; kept total for safety.
        ProfileError::Overflow
    }

    /// Axis-by-axis validation with the public constructors; returns the
    /// common duration.
    fn sequential(distances: &[f64; N], limits: &[AxisLimits; N]) -> Result<f64, ProfileError> {
        let mut t = 0.0_f64;
        for (i, (&d, lim)) in distances.iter().zip(limits).enumerate() {
            t = t.max(AxisProfile::min_duration(d, lim).map_err(|e| axis_error(i, e))?);
        }
        Ok(t)
    }

    /// States of all axes at time `t` (s) (clamped to `[0, T]`).
    #[inline]
    pub fn at(&self, t: f64) -> [State; N] {
        core::array::from_fn(|i| self.profiles[i].at(t))
    }

    /// Common duration `T` (s) = maximum of the per-axis minimum durations.
    #[inline]
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Per-axis minimum (time-optimal) durations (s).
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

// ---------------------------------------------------------------------------
// Two f64 lanes for the all-trapezoid fast path
// ---------------------------------------------------------------------------

/// Two `f64` lanes ([`F2`]) and lane masks ([`M2`]) for the all-trapezoid
/// fast path of [`Synchronized::new`].
///
/// On x86-64 an `F2` is one SSE2 register and every method one SSE2
/// instruction (`divpd`, `sqrtpd`, `minpd`, `cmpltpd`, ...). SSE2 is part of
/// the x86-64 baseline, so this needs no target flags. Elsewhere the same
/// methods work on two scalars. Either way each operation is the scalar IEEE
/// operation lane by lane (division and square root are correctly rounded
/// in both forms), so results are bit-identical to the scalar formulas;
/// `F2::min(x, y)` / `F2::max(x, y)` are `if x < y { x } else { y }` /
/// `if x > y { x } else { y }` (the `minpd` / `maxpd` semantics, as the
/// crate's scalar `max`). Writing the lanes out (rather than leaving
/// it to the auto-vectoriser) keeps the validity masks in vector registers:
/// left to itself LLVM turns the flag logic back into scalar compares and
/// branches.
mod lanes {
    #[cfg(target_arch = "x86_64")]
    mod imp {
        use core::arch::x86_64::*;

        /// Two `f64` lanes in one SSE2 register.
        #[derive(Clone, Copy)]
        pub(in super::super) struct F2(__m128d);

        /// Lane mask: all ones (true) or all zeros (false), as `cmppd` makes.
        #[derive(Clone, Copy)]
        pub(in super::super) struct M2(__m128d);

        // SAFETY (every `unsafe` block below): the intrinsics only require
        // the `sse2` target feature, which every x86-64 target has; none of
        // them touches memory.
        impl F2 {
            #[inline(always)]
            pub(in super::super) fn new(lo: f64, hi: f64) -> Self {
                Self(unsafe { _mm_set_pd(hi, lo) })
            }
            #[inline(always)]
            pub(in super::super) fn splat(x: f64) -> Self {
                Self(unsafe { _mm_set1_pd(x) })
            }
            #[inline(always)]
            pub(in super::super) fn lo(self) -> f64 {
                unsafe { _mm_cvtsd_f64(self.0) }
            }
            #[inline(always)]
            pub(in super::super) fn hi(self) -> f64 {
                unsafe { _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)) }
            }
            #[inline(always)]
            pub(in super::super) fn add(self, o: Self) -> Self {
                Self(unsafe { _mm_add_pd(self.0, o.0) })
            }
            #[inline(always)]
            pub(in super::super) fn sub(self, o: Self) -> Self {
                Self(unsafe { _mm_sub_pd(self.0, o.0) })
            }
            #[inline(always)]
            pub(in super::super) fn mul(self, o: Self) -> Self {
                Self(unsafe { _mm_mul_pd(self.0, o.0) })
            }
            #[inline(always)]
            pub(in super::super) fn div(self, o: Self) -> Self {
                Self(unsafe { _mm_div_pd(self.0, o.0) })
            }
            #[inline(always)]
            pub(in super::super) fn sqrt(self) -> Self {
                Self(unsafe { _mm_sqrt_pd(self.0) })
            }
            /// `if x < y { x } else { y }` per lane (`minpd`).
            #[inline(always)]
            pub(in super::super) fn min(self, o: Self) -> Self {
                Self(unsafe { _mm_min_pd(self.0, o.0) })
            }
            /// `if x > y { x } else { y }` per lane (`maxpd`).
            #[inline(always)]
            pub(in super::super) fn max(self, o: Self) -> Self {
                Self(unsafe { _mm_max_pd(self.0, o.0) })
            }
            #[inline(always)]
            pub(in super::super) fn abs(self) -> Self {
                Self(unsafe { _mm_andnot_pd(_mm_set1_pd(-0.0), self.0) })
            }
            /// Mask of `self < o` (false for NaN).
            #[inline(always)]
            pub(in super::super) fn lt(self, o: Self) -> M2 {
                M2(unsafe { _mm_cmplt_pd(self.0, o.0) })
            }
            /// Mask of `self <= o` (false for NaN).
            #[inline(always)]
            pub(in super::super) fn le(self, o: Self) -> M2 {
                M2(unsafe { _mm_cmple_pd(self.0, o.0) })
            }
            /// Mask of `self == o` (false for NaN).
            #[inline(always)]
            pub(in super::super) fn eq(self, o: Self) -> M2 {
                M2(unsafe { _mm_cmpeq_pd(self.0, o.0) })
            }
        }

        impl M2 {
            #[inline(always)]
            pub(in super::super) fn all_true() -> Self {
                let zero = F2::splat(0.0);
                zero.eq(zero)
            }
            #[inline(always)]
            pub(in super::super) fn and(self, o: Self) -> Self {
                Self(unsafe { _mm_and_pd(self.0, o.0) })
            }
            #[inline(always)]
            pub(in super::super) fn or(self, o: Self) -> Self {
                Self(unsafe { _mm_or_pd(self.0, o.0) })
            }
            /// `if mask { a } else { b }` per lane.
            #[inline(always)]
            pub(in super::super) fn select(self, a: F2, b: F2) -> F2 {
                F2(unsafe { _mm_or_pd(_mm_and_pd(self.0, a.0), _mm_andnot_pd(self.0, b.0)) })
            }
            /// `true` if both lanes are set.
            #[inline(always)]
            pub(in super::super) fn all(self) -> bool {
                unsafe { _mm_movemask_pd(self.0) == 0b11 }
            }
        }
    }

    #[cfg(not(target_arch = "x86_64"))]
    mod imp {
        /// Two `f64` lanes.
        #[derive(Clone, Copy)]
        pub(in super::super) struct F2([f64; 2]);

        /// Lane mask.
        #[derive(Clone, Copy)]
        pub(in super::super) struct M2([bool; 2]);

        impl F2 {
            #[inline(always)]
            fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
                Self([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
            }
            #[inline(always)]
            fn cmp(self, o: Self, f: impl Fn(f64, f64) -> bool) -> M2 {
                M2([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
            }
            #[inline(always)]
            pub(in super::super) fn new(lo: f64, hi: f64) -> Self {
                Self([lo, hi])
            }
            #[inline(always)]
            pub(in super::super) fn splat(x: f64) -> Self {
                Self([x, x])
            }
            #[inline(always)]
            pub(in super::super) fn lo(self) -> f64 {
                self.0[0]
            }
            #[inline(always)]
            pub(in super::super) fn hi(self) -> f64 {
                self.0[1]
            }
            #[inline(always)]
            pub(in super::super) fn add(self, o: Self) -> Self {
                self.zip(o, |x, y| x + y)
            }
            #[inline(always)]
            pub(in super::super) fn sub(self, o: Self) -> Self {
                self.zip(o, |x, y| x - y)
            }
            #[inline(always)]
            pub(in super::super) fn mul(self, o: Self) -> Self {
                self.zip(o, |x, y| x * y)
            }
            #[inline(always)]
            pub(in super::super) fn div(self, o: Self) -> Self {
                self.zip(o, |x, y| x / y)
            }
            #[inline(always)]
            pub(in super::super) fn sqrt(self) -> Self {
                Self([self.0[0].sqrt(), self.0[1].sqrt()])
            }
            #[inline(always)]
            pub(in super::super) fn min(self, o: Self) -> Self {
                self.zip(o, |x, y| if x < y { x } else { y })
            }
            #[inline(always)]
            pub(in super::super) fn max(self, o: Self) -> Self {
                self.zip(o, |x, y| if x > y { x } else { y })
            }
            #[inline(always)]
            pub(in super::super) fn abs(self) -> Self {
                Self([self.0[0].abs(), self.0[1].abs()])
            }
            #[inline(always)]
            pub(in super::super) fn lt(self, o: Self) -> M2 {
                self.cmp(o, |x, y| x < y)
            }
            #[inline(always)]
            pub(in super::super) fn le(self, o: Self) -> M2 {
                self.cmp(o, |x, y| x <= y)
            }
            #[inline(always)]
            pub(in super::super) fn eq(self, o: Self) -> M2 {
                self.cmp(o, |x, y| x == y)
            }
        }

        impl M2 {
            #[inline(always)]
            pub(in super::super) fn all_true() -> Self {
                Self([true; 2])
            }
            #[inline(always)]
            pub(in super::super) fn and(self, o: Self) -> Self {
                Self([self.0[0] & o.0[0], self.0[1] & o.0[1]])
            }
            #[inline(always)]
            pub(in super::super) fn or(self, o: Self) -> Self {
                Self([self.0[0] | o.0[0], self.0[1] | o.0[1]])
            }
            #[inline(always)]
            pub(in super::super) fn select(self, a: F2, b: F2) -> F2 {
                F2([if self.0[0] { a.0[0] } else { b.0[0] }, if self.0[1] { a.0[1] } else { b.0[1] }])
            }
            #[inline(always)]
            pub(in super::super) fn all(self) -> bool {
                self.0[0] & self.0[1]
            }
        }
    }

    pub(super) use imp::{F2, M2};
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64*: deterministic inputs without a dev-dependency.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }

        /// Mostly ordinary magnitudes, sometimes extreme, zero, subnormal,
        /// negative or non-finite ones.
        fn value(&mut self, signed: bool) -> f64 {
            let r = self.next();
            let u = (r >> 11) as f64 / (1u64 << 53) as f64;
            let x = match r % 128 {
                0..=3 => 0.0,
                4 => 1e-320,
                5 => f64::INFINITY,
                6 => f64::NAN,
                7..=14 => 10f64.powf(u * 640.0 - 320.0),
                _ => 10f64.powf(u * 8.0 - 4.0),
            };
            if (signed || r.is_multiple_of(251)) && (r >> 7) & 1 == 1 { -x } else { x }
        }
    }

    fn fast_matches_general<const N: usize>(rng: &mut Rng) {
        let d: [f64; N] = core::array::from_fn(|_| rng.value(true));
        let lim: [AxisLimits; N] =
            core::array::from_fn(|_| AxisLimits::trapezoid(rng.value(false), rng.value(false)));
        let fast = Synchronized::<N>::new_trapezoids(&d, &lim);
        let general = Synchronized::<N>::new_general(&d, &lim);
        // Debug strings: errors may carry NaN, which never compares equal;
        // `f64` Debug output round-trips, so this is bit-exact otherwise
        // (it even tells 0.0 from -0.0).
        assert_eq!(format!("{fast:?}"), format!("{general:?}"), "d = {d:?}, limits = {lim:?}");
    }

    /// The all-trapezoid fast path (pairs of lanes, the last one repeated
    /// for an odd N) gives exactly the general path's result, errors
    /// included, for every axis count.
    #[test]
    fn trapezoid_fast_path_matches_general_path() {
        let mut rng = Rng(0x5eed_0003);
        for _ in 0..20_000 {
            fast_matches_general::<1>(&mut rng);
            fast_matches_general::<2>(&mut rng);
            fast_matches_general::<3>(&mut rng);
            fast_matches_general::<5>(&mut rng);
            fast_matches_general::<6>(&mut rng);
            fast_matches_general::<7>(&mut rng);
        }
    }
}
