//! `N` axes that start and stop together, each stretched to the slowest one's duration, with a
//! two-lane fast path for all-trapezoid moves.

use super::*;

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
    pub(super) fn new_general(distances: &[f64; N], limits: &[AxisLimits; N]) -> Result<Self, ProfileError> {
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
    pub(super) fn new_trapezoids(
        distances: &[f64; N],
        limits: &[AxisLimits; N],
    ) -> Result<Self, ProfileError> {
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
