//! The seven-phase jerk-limited ("double S") rest-to-rest profile, after Biagiotti & Melchiorri,
//! *Trajectory Planning for Automatic Machines and Robots*, §3.4.

use super::*;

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
    pub(super) fn is_representable(&self) -> bool {
        representable(self.distance, self.duration, self.v_peak, self.t_j + self.t_c + self.a_peak)
    }

    #[inline]
    fn finite(self) -> Result<Self, ProfileError> {
        if self.is_representable() { Ok(self) } else { Err(ProfileError::Overflow) }
    }

    /// Time-optimal peak speed and duration for `dist = |d|`.
    #[inline]
    pub(super) fn optimal_peak(dist: f64, v: f64, a: f64, j: f64) -> (f64, f64) {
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
    pub(super) fn stretch_peak(dist: f64, a: f64, j: f64, v_opt: f64, t: f64) -> f64 {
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
    pub(super) fn build(d: f64, a: f64, j: f64, v: f64, t: f64) -> Self {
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
