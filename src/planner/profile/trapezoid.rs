//! The velocity- and acceleration-limited rest-to-rest profile (bang-coast-bang, a triangle when
//! `v_max` is not reached).

use super::*;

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
    pub(super) distance: f64,
    /// Acceleration magnitude used in the ramps (u/s²).
    pub(super) accel: f64,
    /// Duration of each ramp (s).
    pub(super) t_acc: f64,
    /// Total duration (s).
    pub(super) duration: f64,
    /// Peak (cruise) speed, magnitude (u/s).
    pub(super) v_peak: f64,
}

impl Trapezoid {
    /// The zero-length, zero-duration profile.
    pub(super) const STILL: Self = Self { distance: 0.0, accel: 0.0, t_acc: 0.0, duration: 0.0, v_peak: 0.0 };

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
    pub(super) fn is_representable(&self) -> bool {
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
    pub(super) fn min_duration_unchecked(dist: f64, v: f64, inv_a: f64) -> f64 {
        if Self::cruises(dist, v, inv_a) { dist / v + v * inv_a } else { 2.0 * sqrt_product(dist, inv_a) }
    }

    /// Time-optimal profile; `t_min` from [`Self::min_duration_unchecked`].
    #[inline]
    pub(super) fn optimal_unchecked(d: f64, v: f64, a: f64, inv_a: f64, t_min: f64) -> Self {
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
    pub(super) fn stretch_unchecked(d: f64, v: f64, a: f64, inv_a: f64, t: f64, t_sq: f64) -> Self {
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
