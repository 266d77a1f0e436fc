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

mod jerk;
mod sync;
mod trapezoid;

pub use jerk::JerkLimited;
pub use sync::{Synchronized, Synchronized6};
pub use trapezoid::Trapezoid;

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
