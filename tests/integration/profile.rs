//! Tests of the 1-D rest-to-rest motion profiles (`hexaslide::planner::profile`).
//!
//! Expected values come from closed forms written out here independently of
//! the implementation (Biagiotti & Melchiorri for the double-S cases) or from
//! properties that any correct profile must have.

use hexaslide::planner::{
    AxisLimits, AxisProfile, JerkLimited, Limit, MotionProfile, ProfileError, State, Synchronized,
    Synchronized6, Trapezoid,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

// ---------------------------------------------------------------------------
// Independent reference formulas
// ---------------------------------------------------------------------------

/// Time-optimal trapezoid duration.
fn trap_t_ref(d: f64, v: f64, a: f64) -> f64 {
    let d = d.abs();
    if d >= v * v / a { d / v + v / a } else { 2.0 * (d / a).sqrt() }
}

/// Acceleration time (0 -> peak -> 0 acceleration) to reach speed `v` from rest.
fn accel_time(v: f64, a: f64, j: f64) -> f64 {
    if v * j < a * a { 2.0 * (v / j).sqrt() } else { a / j + v / a }
}

/// Time-optimal double-S duration, Biagiotti & Melchiorri eqs. (3.19)-(3.26)
/// with q1 - q0 = D and zero boundary velocities/accelerations.
fn jerk_t_ref(d: f64, v: f64, a: f64, j: f64) -> f64 {
    let d = d.abs();
    if d == 0.0 {
        return 0.0;
    }
    // Assume v_max reached: Ta = Td.
    let ta = accel_time(v, a, j);
    let tv = d / v - ta;
    if tv > 0.0 {
        return 2.0 * ta + tv;
    }
    // Tv = 0, assume a_max reached: Tj = a/j, Delta = a^4/j^2 + 4 a d.
    let tj = a / j;
    let delta = a.powi(4) / (j * j) + 4.0 * a * d;
    let ta = (a * a / j + delta.sqrt()) / (2.0 * a);
    if ta >= 2.0 * tj {
        return 2.0 * ta;
    }
    // Neither limit reached: d = 2 j Tj^3, T = 4 Tj.
    4.0 * (d / (2.0 * j)).cbrt()
}

fn rel_close(x: f64, y: f64, rel: f64) -> bool {
    (x - y).abs() <= rel * x.abs().max(y.abs()) + f64::MIN_POSITIVE
}

fn config(cases: u32, seed: u64) -> Config {
    Config { cases, failure_persistence: None, rng_seed: RngSeed::Fixed(seed), ..Config::default() }
}

// ---------------------------------------------------------------------------
// Generic property checker
// ---------------------------------------------------------------------------

struct Spec<'a> {
    d: f64,
    duration: f64,
    v_max: f64,
    a_max: f64,
    j_max: Option<f64>,
    boundaries: &'a [f64],
    samples: usize,
}

/// Checks limits, boundary conditions, continuity and derivatives of a profile.
fn check_profile(at: impl Fn(f64) -> State, s: &Spec<'_>) -> Result<(), TestCaseError> {
    let big_t = s.duration;
    let lim_tol = 1e-9;
    prop_assert!(big_t.is_finite() && big_t >= 0.0, "bad duration {big_t}");

    let check_limits = |t: f64, st: State| -> Result<(), TestCaseError> {
        prop_assert!(
            st.p.is_finite() && st.v.is_finite() && st.a.is_finite() && st.j.is_finite(),
            "non-finite state {st:?} at t = {t}"
        );
        prop_assert!(
            st.v.abs() <= s.v_max * (1.0 + lim_tol),
            "v = {} exceeds v_max = {} at t = {t}",
            st.v,
            s.v_max
        );
        prop_assert!(
            st.a.abs() <= s.a_max * (1.0 + lim_tol),
            "a = {} exceeds a_max = {} at t = {t}",
            st.a,
            s.a_max
        );
        if let Some(j) = s.j_max {
            prop_assert!(st.j.abs() <= j * (1.0 + lim_tol), "j = {} exceeds j_max = {j} at t = {t}", st.j);
        } else {
            prop_assert_eq!(st.j, 0.0);
        }
        // Position stays between start and end (rest-to-rest, monotone).
        let lo = s.d.min(0.0) - 1e-12 * s.d.abs();
        let hi = s.d.max(0.0) + 1e-12 * s.d.abs();
        prop_assert!(st.p >= lo && st.p <= hi, "p = {} outside [0, d] at t = {t}", st.p);
        // Velocity never points backwards.
        prop_assert!(st.v * s.d >= 0.0, "v = {} against d = {} at t = {t}", st.v, s.d);
        Ok(())
    };

    // Boundary conditions.
    let s0 = at(0.0);
    prop_assert_eq!(s0.p, 0.0);
    prop_assert_eq!(s0.v, 0.0);
    prop_assert_eq!(s0.a, 0.0);
    let s1 = at(big_t);
    prop_assert!((s1.p - s.d).abs() <= 1e-12 * s.d.abs(), "p(T) = {} != d = {}", s1.p, s.d);
    prop_assert_eq!(s1.v, 0.0);
    prop_assert_eq!(s1.a, 0.0);
    // Just inside the ends the profile must already be near rest.
    let e = 1e-9 * big_t;
    let near0 = at(e);
    let near1 = at(big_t - e);
    prop_assert!(near0.v.abs() <= s.a_max * e * 1.001 + 1e-12 * s.v_max);
    prop_assert!(near1.v.abs() <= s.a_max * e * 1.001 + 1e-12 * s.v_max);
    prop_assert!((near1.p - s.d).abs() <= s.v_max * e + 1e-12 * s.d.abs());

    // Dense sampling.
    let mut vmax_seen = 0.0_f64;
    let mut amax_seen = 0.0_f64;
    for k in 0..=s.samples {
        let t = big_t * k as f64 / s.samples as f64;
        let st = at(t);
        check_limits(t, st)?;
        vmax_seen = vmax_seen.max(st.v.abs());
        amax_seen = amax_seen.max(st.a.abs());
    }

    // Phase boundaries: limits and continuity.
    let eps = 1e-9 * big_t;
    for &tk in s.boundaries {
        prop_assert!(tk >= 0.0 && tk <= big_t * (1.0 + 1e-15), "boundary {tk} outside [0, T]");
        let (l, m, r) = (at(tk - eps), at(tk), at(tk + eps));
        for (t, st) in [(tk - eps, l), (tk, m), (tk + eps, r)] {
            check_limits(t, st)?;
        }
        let dp = (r.p - l.p).abs();
        prop_assert!(
            dp <= 2.0 * eps * s.v_max * (1.0 + 1e-6) + 1e-12 * s.d.abs(),
            "position jump {dp} at boundary {tk}"
        );
        let dv = (r.v - l.v).abs();
        prop_assert!(
            dv <= 2.0 * eps * s.a_max * (1.0 + 1e-6) + 1e-12 * s.v_max,
            "velocity jump {dv} at boundary {tk}"
        );
        if let Some(j) = s.j_max {
            let da = (r.a - l.a).abs();
            prop_assert!(
                da <= 2.0 * eps * j * (1.0 + 1e-6) + 1e-12 * s.a_max,
                "acceleration jump {da} at boundary {tk}"
            );
        }
    }

    // Numerical derivatives (central differences), away from phase boundaries.
    if big_t > 0.0 {
        let h = 1e-5 * big_t;
        let jbound = s.j_max.unwrap_or(0.0);
        let n = 200;
        for k in 1..n {
            let t = big_t * k as f64 / n as f64;
            if s.boundaries.iter().any(|&tk| (t - tk).abs() < 2.0 * h) {
                continue;
            }
            let (m, l, r) = (at(t), at(t - h), at(t + h));
            let v_num = (r.p - l.p) / (2.0 * h);
            let v_tol = 1e-6 * vmax_seen + jbound * h * h + 1e-9 * s.d.abs() / big_t;
            prop_assert!(
                (v_num - m.v).abs() <= v_tol,
                "dp/dt = {v_num} but v = {} at t = {t} (T = {big_t})",
                m.v
            );
            let a_num = (r.v - l.v) / (2.0 * h);
            let a_tol = 1e-6 * amax_seen + 1e-9 * vmax_seen / big_t;
            prop_assert!(
                (a_num - m.a).abs() <= a_tol,
                "dv/dt = {a_num} but a = {} at t = {t} (T = {big_t})",
                m.a
            );
            if s.j_max.is_some() {
                let j_num = (r.a - l.a) / (2.0 * h);
                prop_assert!(
                    (j_num - m.j).abs() <= 1e-6 * jbound + 1e-9 * amax_seen / big_t,
                    "da/dt = {j_num} but j = {} at t = {t}",
                    m.j
                );
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Strategies
// ---------------------------------------------------------------------------

/// Signed distances: moderate, tiny (down to 1e-12) and exactly zero.
fn distance() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e3..1e3_f64,
        4 => (-12.0..3.0_f64, any::<bool>())
            .prop_map(|(e, neg)| if neg { -(10f64.powf(e)) } else { 10f64.powf(e) }),
        1 => Just(0.0),
    ]
}

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.log10()..hi.log10()).prop_map(|e| 10f64.powf(e))
}

fn limits3() -> impl Strategy<Value = (f64, f64, f64)> {
    (log_uniform(1e-2, 1e2), log_uniform(1e-2, 1e2), log_uniform(1e-1, 1e3))
}

// ---------------------------------------------------------------------------
// Closed-form durations
// ---------------------------------------------------------------------------

#[test]
fn trapezoid_cruise_closed_form() {
    // d = 10 >= v^2/a = 4: T = d/v + v/a = 5 + 2.
    let p = Trapezoid::new(10.0, 2.0, 1.0).unwrap();
    assert!((p.duration() - 7.0).abs() < 1e-12);
    let ph = p.phase_durations();
    assert!((ph[0] - 2.0).abs() < 1e-12 && (ph[1] - 3.0).abs() < 1e-12);
    assert!((ph[2] - 2.0).abs() < 1e-12);
    assert_eq!(p.peak_velocity(), 2.0);
    assert!(p.has_cruise());
    // Mid-cruise: p(3.5) = 5 by symmetry, v = 2; p(1) = a t^2/2 = 0.5.
    let m = p.at(3.5);
    assert!((m.p - 5.0).abs() < 1e-12 && (m.v - 2.0).abs() < 1e-12 && m.a == 0.0);
    let q = p.at(1.0);
    assert!((q.p - 0.5).abs() < 1e-12 && (q.v - 1.0).abs() < 1e-12 && q.a == 1.0);
    let r = p.at(6.0);
    assert!((r.p - 9.5).abs() < 1e-12 && (r.v - 1.0).abs() < 1e-12 && r.a == -1.0);
}

#[test]
fn trapezoid_triangle_closed_form() {
    // d = 1 < v^2/a = 4: T = 2 sqrt(d/a) = 2, peak v = sqrt(a d) = 1.
    let p = Trapezoid::new(1.0, 2.0, 1.0).unwrap();
    assert!((p.duration() - 2.0).abs() < 1e-12);
    assert!((p.peak_velocity() - 1.0).abs() < 1e-12);
    assert!(!p.has_cruise());
    assert_eq!(p.phase_durations()[1], 0.0);
    let m = p.at(1.0);
    assert!((m.p - 0.5).abs() < 1e-12 && (m.v - 1.0).abs() < 1e-12);
}

#[test]
fn trapezoid_negative_distance_is_mirrored() {
    let p = Trapezoid::new(-10.0, 2.0, 1.0).unwrap();
    let q = Trapezoid::new(10.0, 2.0, 1.0).unwrap();
    assert_eq!(p.duration(), q.duration());
    assert_eq!(p.peak_velocity(), -2.0);
    for k in 0..=70 {
        let t = 0.1 * k as f64;
        let (a, b) = (p.at(t), q.at(t));
        assert!((a.p + b.p).abs() < 1e-12 && (a.v + b.v).abs() < 1e-12 && a.a == -b.a);
    }
    assert_eq!(p.at(7.0).p, -10.0);
}

#[test]
fn jerk_both_limits_reached_closed_form() {
    // V J = 8 >= A^2 = 1, D = 10 >= V (A/J + V/A) = 4.5: T = D/V + V/A + A/J.
    let (d, v, a, j) = (10.0, 2.0, 1.0, 4.0);
    let p = JerkLimited::new(d, v, a, j).unwrap();
    let expected = d / v + v / a + a / j;
    assert!((p.duration() - expected).abs() < 1e-12, "{}", p.duration());
    assert!((expected - 7.25).abs() < 1e-15);
    let ph = p.phase_durations();
    let want = [0.25, 1.75, 0.25, 2.75, 0.25, 1.75, 0.25];
    for (x, y) in ph.iter().zip(want) {
        assert!((x - y).abs() < 1e-12, "{ph:?}");
    }
    assert!((p.peak_velocity() - 2.0).abs() < 1e-15);
    assert!((p.peak_acceleration() - 1.0).abs() < 1e-15);
    // Mid-point is in the cruise: p = D/2, v = V.
    let m = p.at(expected / 2.0);
    assert!((m.p - 5.0).abs() < 1e-12 && (m.v - 2.0).abs() < 1e-12 && m.a == 0.0);
    // End of phase 1: a = J t, v = J t^2/2, p = J t^3/6 at t = 0.25.
    let s = p.at(0.25);
    assert!((s.a - 1.0).abs() < 1e-12);
    assert!((s.v - 0.125).abs() < 1e-12);
    assert!((s.p - 4.0 * 0.25_f64.powi(3) / 6.0).abs() < 1e-12);
}

#[test]
fn jerk_velocity_not_reached_closed_form() {
    // D = 3 < V (A/J + V/A) = 4.5, D >= 2 A^3/J^2 = 0.125: A reached, V not.
    // Ta = (A^2/J + sqrt(A^4/J^2 + 4 A D)) / (2 A), T = 2 Ta.
    let (d, v, a, j) = (3.0, 2.0, 1.0, 4.0);
    let ta = (0.25 + (0.0625_f64 + 12.0).sqrt()) / 2.0;
    let p = JerkLimited::new(d, v, a, j).unwrap();
    assert!((p.duration() - 2.0 * ta).abs() < 1e-12, "{}", p.duration());
    assert_eq!(p.phase_durations()[3], 0.0);
    assert!((p.peak_acceleration() - a).abs() < 1e-15);
    // Peak velocity is A (Ta - A/J).
    assert!((p.peak_velocity() - a * (ta - a / j)).abs() < 1e-12);
    assert!(p.peak_velocity() < v);
}

#[test]
fn jerk_acceleration_not_reached_closed_form() {
    // V J = 4 < A^2 = 16: Tj = sqrt(V/J) = 0.5, Ta = 1; D = 5 >= V Ta: T = D/V + Ta = 6.
    let p = JerkLimited::new(5.0, 1.0, 4.0, 4.0).unwrap();
    assert!((p.duration() - 6.0).abs() < 1e-12, "{}", p.duration());
    let ph = p.phase_durations();
    assert!((ph[0] - 0.5).abs() < 1e-12 && ph[1] == 0.0 && (ph[3] - 4.0).abs() < 1e-12);
    assert!((p.peak_acceleration() - 2.0).abs() < 1e-12); // J Tj < A
    assert!((p.peak_velocity() - 1.0).abs() < 1e-15);
}

#[test]
fn jerk_neither_limit_reached_closed_form() {
    // D = 0.01 < 2 A^3/J^2 = 0.125: Tj = cbrt(D/(2J)), T = 4 Tj.
    let (d, v, a, j) = (-0.01, 2.0, 1.0, 4.0);
    let tj = (0.01_f64 / 8.0).cbrt();
    let p = JerkLimited::new(d, v, a, j).unwrap();
    assert!((p.duration() - 4.0 * tj).abs() < 1e-12, "{}", p.duration());
    let ph = p.phase_durations();
    assert!(ph[1] == 0.0 && ph[3] == 0.0 && (ph[0] - tj).abs() < 1e-12);
    assert!((p.peak_velocity() + j * tj * tj).abs() < 1e-12);
    assert!((p.peak_acceleration() + j * tj).abs() < 1e-12);
    assert_eq!(p.at(p.duration()).p, d);
    // Phase jerks for a negative distance start with -J.
    assert_eq!(p.phase_jerks()[0], -4.0);
}

#[test]
fn reference_formulas_agree_with_table() {
    // Sanity of the B&M transcription against the hand-derived cases above.
    assert!((jerk_t_ref(10.0, 2.0, 1.0, 4.0) - 7.25).abs() < 1e-12);
    assert!((jerk_t_ref(5.0, 1.0, 4.0, 4.0) - 6.0).abs() < 1e-12);
    assert!((trap_t_ref(10.0, 2.0, 1.0) - 7.0).abs() < 1e-12);
    assert!((trap_t_ref(1.0, 2.0, 1.0) - 2.0).abs() < 1e-12);
}

#[test]
fn zero_distance_profiles_stay_still() {
    let p = Trapezoid::new(0.0, 1.0, 1.0).unwrap();
    assert_eq!(p.duration(), 0.0);
    assert_eq!(p.at(0.0), State::default());
    assert_eq!(p.at(1.0), State::default());
    let q = JerkLimited::new(0.0, 1.0, 1.0, 1.0).unwrap();
    assert_eq!(q.duration(), 0.0);
    assert_eq!(q.at(0.5), State::default());
    let ps = Trapezoid::with_duration(0.0, 1.0, 1.0, 3.0).unwrap();
    let qs = JerkLimited::with_duration(-0.0, 1.0, 1.0, 1.0, 3.0).unwrap();
    assert_eq!(ps.duration(), 3.0);
    assert_eq!(qs.duration(), 3.0);
    for k in 0..=30 {
        let t = 0.1 * k as f64;
        for st in [ps.at(t), qs.at(t)] {
            assert!(st.p == 0.0 && st.v == 0.0 && st.a == 0.0 && st.j == 0.0, "{st:?}");
        }
    }
}

#[test]
fn tiny_distances_are_finite_and_exact_at_the_end() {
    for d in [1e-300, -1e-300, 5e-324, 1e-15] {
        let p = Trapezoid::new(d, 1.0, 1.0).unwrap();
        let q = JerkLimited::new(d, 1.0, 1.0, 1.0).unwrap();
        assert!(p.duration() > 0.0 && q.duration() > 0.0);
        assert_eq!(p.at(p.duration()).p, d);
        assert_eq!(q.at(q.duration()).p, d);
        for k in 0..=100 {
            for st in [p.at(p.duration() * k as f64 / 100.0), q.at(q.duration() * k as f64 / 100.0)] {
                assert!(st.p.is_finite() && st.v.is_finite() && st.a.is_finite());
                assert!(st.p.abs() <= d.abs() && st.v * d >= 0.0);
            }
        }
    }
}

#[test]
fn synchronisation_with_tiny_and_huge_distances() {
    // 1e-320 / a_max is subnormal: exercises the general fallback of the
    // all-trapezoid path; the result must still be exact at the end.
    let d = [1e-320, 1.0, -1e-320, 0.0, 1e6, 1e-12];
    let s = Synchronized6::new(&d, &[AxisLimits::trapezoid(1.0, 10.0); 6]).unwrap();
    assert_eq!(s.limiting_axis(), Some(4));
    assert!((s.duration() - (1e6 + 0.1)).abs() < 1e-6);
    let end = s.at(s.duration());
    for k in 0..6 {
        assert_eq!(end[k].p, d[k]);
        assert_eq!(s.profiles()[k].duration(), s.duration());
        for i in 0..=100 {
            let st = s.at(s.duration() * i as f64 / 100.0)[k];
            assert!(st.p.is_finite() && st.v.is_finite() && st.v.abs() <= 1.0);
            assert!(st.p.abs() <= d[k].abs() && st.v * d[k] >= 0.0);
        }
    }
}

#[test]
fn path_parameter_progress_is_monotone_from_zero_to_one() {
    let length = 0.37;
    let limits = AxisLimits::jerk_limited(0.5, 2.0, 30.0);
    let s = AxisProfile::new(length, &limits).unwrap();
    assert_eq!(s.distance(), length);
    assert_eq!(s.progress(0.0), 0.0);
    assert_eq!(s.progress(s.duration()), 1.0);
    let mut last = 0.0;
    for k in 0..=1000 {
        let t = s.duration() * k as f64 / 1000.0;
        let lambda = s.progress(t);
        assert!(lambda >= last && lambda <= 1.0);
        assert!((lambda * length - s.position(t)).abs() < 1e-15);
        last = lambda;
    }
    // By symmetry, half of the path is covered at half time.
    assert!((s.progress(s.duration() / 2.0) - 0.5).abs() < 1e-12);
}

#[test]
fn queries_outside_the_time_range_are_clamped_and_never_nan() {
    let p = JerkLimited::new(2.0, 1.0, 1.0, 1.0).unwrap();
    let q = Trapezoid::new(2.0, 1.0, 1.0).unwrap();
    assert_eq!(p.at(f64::NAN), State::rest(0.0));
    assert_eq!(q.at(f64::NAN), State::rest(0.0));
    assert_eq!(p.at(-5.0), State::rest(0.0));
    assert_eq!(p.at(f64::NEG_INFINITY), State::rest(0.0));
    assert_eq!(p.at(f64::INFINITY), State::rest(2.0));
    assert_eq!(q.at(1e9), State::rest(2.0));
}

// ---------------------------------------------------------------------------
// Stretching
// ---------------------------------------------------------------------------

#[test]
fn trapezoid_stretch_closed_form() {
    // d = 10, v = 2, a = 1, T = 10 (> 7): v_c = (aT - sqrt(a^2T^2 - 4ad))/2 = (10 - sqrt(60))/2.
    let p = Trapezoid::with_duration(10.0, 2.0, 1.0, 10.0).unwrap();
    let vc = (10.0 - 60.0_f64.sqrt()) / 2.0;
    assert_eq!(p.duration(), 10.0);
    assert!((p.peak_velocity() - vc).abs() < 1e-12);
    assert!((p.phase_durations()[0] - vc).abs() < 1e-12);
    assert_eq!(p.at(10.0).p, 10.0);
    // Stretching to exactly T_min gives the time-optimal profile.
    let o = Trapezoid::new(10.0, 2.0, 1.0).unwrap();
    let s = Trapezoid::with_duration(10.0, 2.0, 1.0, o.duration()).unwrap();
    assert!((s.peak_velocity() - 2.0).abs() < 1e-12);
}

#[test]
fn stretch_shorter_than_minimum_is_an_error() {
    let t = Trapezoid::new(3.0, 1.0, 2.0).unwrap().duration();
    match Trapezoid::with_duration(3.0, 1.0, 2.0, 0.99 * t) {
        Err(ProfileError::DurationTooShort { requested, minimum }) => {
            assert_eq!(requested, 0.99 * t);
            assert!((minimum - trap_t_ref(3.0, 1.0, 2.0)).abs() < 1e-12);
        }
        other => panic!("unexpected {other:?}"),
    }
    let tj = JerkLimited::new(3.0, 1.0, 2.0, 5.0).unwrap().duration();
    assert!(matches!(
        JerkLimited::with_duration(3.0, 1.0, 2.0, 5.0, 0.99 * tj),
        Err(ProfileError::DurationTooShort { .. })
    ));
    assert!(matches!(
        JerkLimited::with_duration(3.0, 1.0, 2.0, 5.0, 0.0),
        Err(ProfileError::DurationTooShort { .. })
    ));
}

proptest! {
    #![proptest_config(config(1000, 0x5eed_0001))]

    /// Optimal and stretched trapezoids: limits, boundary conditions,
    /// continuity, derivatives, closed-form durations.
    #[test]
    fn trapezoid_properties(
        d in distance(),
        (v, a, _j) in limits3(),
        stretch in prop_oneof![Just(1.0), 1.0..3.0_f64],
    ) {
        let opt = Trapezoid::new(d, v, a).unwrap();
        let t_ref = trap_t_ref(d, v, a);
        prop_assert!(rel_close(opt.duration(), t_ref, 1e-12), "{} vs {t_ref}", opt.duration());
        prop_assert!(rel_close(Trapezoid::min_duration(d, v, a).unwrap(), t_ref, 1e-12));
        // Time optimality: the peak speed is min(v_max, sqrt(a |d|)).
        prop_assert!(rel_close(opt.peak_velocity().abs(), v.min((a * d.abs()).sqrt()), 1e-12));
        // ... and 1 % less time is impossible.
        if d != 0.0 {
            let short = Trapezoid::with_duration(d, v, a, 0.99 * opt.duration());
            let is_too_short = matches!(short, Err(ProfileError::DurationTooShort { .. }));
            prop_assert!(is_too_short);
        }

        let big_t = t_ref * stretch;
        let p = Trapezoid::with_duration(d, v, a, big_t).unwrap();
        if stretch > 1.0 {
            prop_assert_eq!(p.duration(), big_t);
            if d != 0.0 {
                // Same a_max, lower cruise velocity: smaller root of v^2 - aTv + a|d| = 0.
                let disc = (a * big_t).powi(2) - 4.0 * a * d.abs();
                let vc = (a * big_t - disc.max(0.0).sqrt()) / 2.0;
                let vc_alt = 2.0 * a * d.abs() / (a * big_t + disc.max(0.0).sqrt());
                prop_assert!(rel_close(p.peak_velocity().abs(), vc_alt, 1e-9));
                // (the naive formula cancels: allow its rounding, ~ulp(a T))
                prop_assert!((p.peak_velocity().abs() - vc).abs() <= 1e-9 * vc_alt + 1e-14 * a * big_t);
            }
        }
        for prof in [opt, p] {
            let b = prof.phase_boundaries();
            check_profile(|t| prof.at(t), &Spec {
                d, duration: prof.duration(), v_max: v, a_max: a, j_max: None,
                boundaries: &b, samples: 2000,
            })?;
        }
    }

    /// Optimal and stretched double-S profiles: limits, boundary conditions,
    /// continuity of p, v, a, derivatives, B&M durations.
    #[test]
    fn jerk_limited_properties(
        d in distance(),
        (v, a, j) in limits3(),
        stretch in prop_oneof![Just(1.0), 1.0..3.0_f64],
    ) {
        let opt = JerkLimited::new(d, v, a, j).unwrap();
        let t_ref = jerk_t_ref(d, v, a, j);
        prop_assert!(rel_close(opt.duration(), t_ref, 1e-10), "{} vs {t_ref}", opt.duration());
        prop_assert!(rel_close(JerkLimited::min_duration(d, v, a, j).unwrap(), t_ref, 1e-10));
        if d != 0.0 {
            let short = JerkLimited::with_duration(d, v, a, j, 0.99 * opt.duration());
            let is_too_short = matches!(short, Err(ProfileError::DurationTooShort { .. }));
            prop_assert!(is_too_short);
        }

        let big_t = t_ref * stretch;
        let p = JerkLimited::with_duration(d, v, a, j, big_t).unwrap();
        if stretch > 1.0 {
            prop_assert_eq!(p.duration(), big_t);
            if d != 0.0 {
                // The cruise speed of the stretched profile satisfies
                // T = |d|/v + Ta(v) with the same a_max and j_max.
                let vp = p.peak_velocity().abs();
                prop_assert!(vp > 0.0 && vp <= v * (1.0 + 1e-12));
                let t_of_v = d.abs() / vp + accel_time(vp, a, j);
                prop_assert!(rel_close(t_of_v, big_t, 1e-9), "T(v) = {t_of_v} vs {big_t}");
            }
        }
        for prof in [opt, p] {
            let b = prof.phase_boundaries();
            let sum: f64 = prof.phase_durations().iter().sum();
            prop_assert!(rel_close(sum, prof.duration(), 1e-12));
            prop_assert!(b.windows(2).all(|w| w[0] <= w[1]), "{b:?}");
            check_profile(|t| prof.at(t), &Spec {
                d, duration: prof.duration(), v_max: v, a_max: a, j_max: Some(j),
                boundaries: &b, samples: 2000,
            })?;
        }
    }

    /// The time-optimal double S saturates the expected limit in each phase
    /// type: jerk phases at j_max, constant-acceleration phases at a_max,
    /// cruise at v_max; which phases exist follows the B&M case conditions.
    #[test]
    fn jerk_limited_saturates_limits(
        d in distance().prop_map(|d| if d == 0.0 { 1.0 } else { d }),
        (v, a, j) in limits3(),
    ) {
        let dist = d.abs();
        let p = JerkLimited::new(d, v, a, j).unwrap();
        let ph = p.phase_durations();
        let b = p.phase_boundaries();
        let big_t = p.duration();
        let mid = |k: usize| p.at(0.5 * (b[k] + b[k + 1]));
        for k in [0, 2, 4, 6] {
            prop_assert!(ph[k] > 0.0);
            prop_assert!(rel_close(mid(k).j.abs(), j, 1e-12));
        }
        if ph[1] > 1e-9 * big_t {
            prop_assert!(rel_close(mid(1).a.abs(), a, 1e-9));
            prop_assert!(rel_close(mid(5).a.abs(), a, 1e-9));
        }
        if ph[3] > 1e-9 * big_t {
            prop_assert!(rel_close(mid(3).v.abs(), v, 1e-9));
        } else {
            prop_assert!(p.peak_velocity().abs() <= v);
        }
        // Which limits the optimal profile must reach (away from the case borders).
        let v_ratio = dist / (v * accel_time(v, a, j));
        if v_ratio > 1.0 + 1e-6 {
            prop_assert!(ph[3] > 0.0, "cruise expected: {ph:?}");
            prop_assert_eq!(p.peak_velocity().abs(), v);
            if v * j > a * a * (1.0 + 1e-6) {
                prop_assert!(ph[1] > 0.0);
            } else if v * j < a * a * (1.0 - 1e-6) {
                prop_assert_eq!(ph[1], 0.0);
            }
        } else if v_ratio < 1.0 - 1e-6 {
            prop_assert_eq!(ph[3], 0.0);
            let a_ratio = dist / (2.0 * a.powi(3) / (j * j));
            if a_ratio > 1.0 + 1e-6 {
                prop_assert!(ph[1] > 0.0, "constant acceleration expected: {ph:?}");
                prop_assert!(rel_close(p.peak_acceleration().abs(), a, 1e-12));
            } else if a_ratio < 1.0 - 1e-6 {
                prop_assert_eq!(ph[1], 0.0);
                prop_assert!(p.peak_acceleration().abs() < a);
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Synchronisation
// ---------------------------------------------------------------------------

fn axis_limits() -> impl Strategy<Value = AxisLimits> {
    (limits3(), any::<bool>()).prop_map(|((v, a, j), jerk)| {
        if jerk { AxisLimits::jerk_limited(v, a, j) } else { AxisLimits::trapezoid(v, a) }
    })
}

fn axis_distance() -> impl Strategy<Value = f64> {
    prop_oneof![3 => distance(), 1 => Just(0.0)]
}

#[test]
fn synchronisation_closed_form() {
    // Axis 1 is the slowest: trapezoid over 10 with v = 2, a = 1 takes 7 s.
    let d = [1.0, 10.0, 0.0, -3.0, 0.5, 2.0];
    let lim = [
        AxisLimits::trapezoid(2.0, 1.0),
        AxisLimits::trapezoid(2.0, 1.0),
        AxisLimits::trapezoid(2.0, 1.0),
        AxisLimits::jerk_limited(2.0, 1.0, 4.0),
        AxisLimits::jerk_limited(2.0, 1.0, 4.0),
        AxisLimits::jerk_limited(2.0, 1.0, 4.0),
    ];
    let s = Synchronized6::new(&d, &lim).unwrap();
    assert!((s.duration() - 7.0).abs() < 1e-12);
    assert_eq!(s.limiting_axis(), Some(1));
    assert!((s.min_durations()[0] - 2.0).abs() < 1e-12);
    assert_eq!(s.min_durations()[2], 0.0);
    for (k, prof) in s.profiles().iter().enumerate() {
        assert_eq!(prof.duration(), s.duration(), "axis {k}");
    }
    let end = s.at(7.0);
    for k in 0..6 {
        assert_eq!(end[k].p, d[k]);
        assert_eq!(end[k].v, 0.0);
    }
    // The trapezoid on axis 0 is stretched with a = 1: v_c = (7 - sqrt(45)) / 2.
    let vc = (7.0 - 45.0_f64.sqrt()) / 2.0;
    assert!((s.profiles()[0].peak_velocity() - vc).abs() < 1e-12);
}

#[test]
fn synchronisation_all_zero_distances() {
    let s = Synchronized6::new(&[0.0; 6], &[AxisLimits::trapezoid(1.0, 1.0); 6]).unwrap();
    assert_eq!(s.duration(), 0.0);
    assert_eq!(s.limiting_axis(), None);
    assert!(s.at(0.0).iter().all(|st| *st == State::default()));
}

#[test]
fn synchronisation_generic_axis_count() {
    let s = Synchronized::<2>::new(&[1.0, -1.0], &[AxisLimits::trapezoid(1.0, 1.0); 2]).unwrap();
    assert_eq!(s.limiting_axis(), Some(0));
    assert!((s.duration() - 2.0).abs() < 1e-12);
}

proptest! {
    #![proptest_config(config(500, 0x5eed_0002))]

    /// All axes finish together at T = max of the individual minimum times,
    /// each stays within its limits and reaches its distance.
    #[test]
    fn synchronisation_properties(
        d in prop::array::uniform6(axis_distance()),
        lim in prop::array::uniform6(axis_limits()),
        all_trapezoid in any::<bool>(),
    ) {
        // Half of the cases use six trapezoid axes (the all-trapezoid path).
        let lim = if all_trapezoid { lim.map(|l| AxisLimits { j_max: None, ..l }) } else { lim };
        let s = Synchronized6::new(&d, &lim).unwrap();
        let mins: Vec<f64> = (0..6)
            .map(|k| match lim[k].j_max {
                None => trap_t_ref(d[k], lim[k].v_max, lim[k].a_max),
                Some(j) => jerk_t_ref(d[k], lim[k].v_max, lim[k].a_max, j),
            })
            .collect();
        let t_max = mins.iter().cloned().fold(0.0, f64::max);
        prop_assert!(rel_close(s.duration(), t_max, 1e-10), "{} vs {t_max}", s.duration());
        for k in 0..6 {
            prop_assert!(rel_close(s.min_durations()[k], mins[k], 1e-10));
            let own = AxisProfile::new(d[k], &lim[k]).unwrap().duration();
            prop_assert!(own <= s.duration());
        }
        match s.limiting_axis() {
            Some(k) => {
                prop_assert_eq!(s.min_durations()[k], s.duration());
                prop_assert!(d[k] != 0.0);
            }
            None => prop_assert!(d.iter().all(|&x| x == 0.0)),
        }
        let big_t = s.duration();
        let start = s.at(0.0);
        let end = s.at(big_t);
        for k in 0..6 {
            let prof = s.profiles()[k];
            prop_assert_eq!(prof.duration(), big_t);
            // Identical to stretching the axis on its own to T.
            prop_assert_eq!(prof, AxisProfile::with_duration(d[k], &lim[k], big_t).unwrap());
            prop_assert_eq!(start[k].p, 0.0);
            prop_assert!((end[k].p - d[k]).abs() <= 1e-12 * d[k].abs());
            let boundaries: Vec<f64> = match prof {
                AxisProfile::Trapezoid(p) => p.phase_boundaries().to_vec(),
                AxisProfile::JerkLimited(p) => p.phase_boundaries().to_vec(),
            };
            check_profile(|t| prof.at(t), &Spec {
                d: d[k], duration: big_t, v_max: lim[k].v_max, a_max: lim[k].a_max,
                j_max: lim[k].j_max, boundaries: &boundaries, samples: 300,
            })?;
            if d[k] == 0.0 {
                for i in 0..=50 {
                    let st = prof.at(big_t * i as f64 / 50.0);
                    prop_assert!(st.p == 0.0 && st.v == 0.0 && st.a == 0.0);
                }
            }
        }
        // Mid-move the axes are all in motion (none finished early).
        if big_t > 0.0 {
            let near_end = s.at(0.999 * big_t);
            for k in 0..6 {
                if d[k] != 0.0 {
                    prop_assert!(near_end[k].v != 0.0, "axis {k} stopped early");
                }
            }
        }
    }

    /// Finite but extreme inputs give either a finite, consistent profile or
    /// `ProfileError::Overflow`; never NaN, never a panic.
    #[test]
    fn extreme_inputs_never_produce_nan(
        de in -300.0..300.0_f64,
        ve in -150.0..150.0_f64,
        ae in -150.0..150.0_f64,
        je in -150.0..150.0_f64,
        stretch in 1.0..2.0_f64,
    ) {
        let (d, v, a, j) = (10f64.powf(de), 10f64.powf(ve), 10f64.powf(ae), 10f64.powf(je));
        // Finite, within the limits, between start and end.
        let tol = 1.0 + 1e-9;
        let check = |st: State| st.p.is_finite() && st.v.is_finite() && st.a.is_finite()
            && st.j.is_finite() && st.v.abs() <= v * tol && st.a.abs() <= a * tol
            && st.j.abs() <= j * tol && st.p >= 0.0 && st.p <= d;
        match Trapezoid::new(d, v, a) {
            Ok(p) => {
                prop_assert!(p.duration().is_finite());
                for k in 0..=20 {
                    prop_assert!(check(p.at(p.duration() * k as f64 / 20.0)));
                }
                prop_assert_eq!(p.at(p.duration()).p, d);
                match Trapezoid::with_duration(d, v, a, p.duration() * stretch) {
                    Ok(q) => for k in 0..=20 {
                        prop_assert!(check(q.at(q.duration() * k as f64 / 20.0)));
                    },
                    Err(e) if !(p.duration() * stretch).is_finite() => {
                        let is_invalid = matches!(e, ProfileError::InvalidDuration { .. });
                        prop_assert!(is_invalid);
                    }
                    Err(e) => prop_assert_eq!(e, ProfileError::Overflow),
                }
            }
            Err(e) => prop_assert_eq!(e, ProfileError::Overflow),
        }
        match JerkLimited::new(d, v, a, j) {
            Ok(p) => {
                prop_assert!(p.duration().is_finite());
                for k in 0..=20 {
                    prop_assert!(check(p.at(p.duration() * k as f64 / 20.0)));
                }
                prop_assert_eq!(p.at(p.duration()).p, d);
                match JerkLimited::with_duration(d, v, a, j, p.duration() * stretch) {
                    Ok(q) => for k in 0..=20 {
                        prop_assert!(check(q.at(q.duration() * k as f64 / 20.0)));
                    },
                    Err(e) if !(p.duration() * stretch).is_finite() => {
                        let is_invalid = matches!(e, ProfileError::InvalidDuration { .. });
                        prop_assert!(is_invalid);
                    }
                    Err(e) => prop_assert_eq!(e, ProfileError::Overflow),
                }
            }
            Err(e) => prop_assert_eq!(e, ProfileError::Overflow),
        }
    }
}

// ---------------------------------------------------------------------------
// Bad inputs
// ---------------------------------------------------------------------------

const BAD_LIMITS: [f64; 6] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, -1.0];

fn is_invalid_limit<T: std::fmt::Debug>(r: Result<T, ProfileError>, want: Limit, bad: f64) -> bool {
    match r {
        Err(ProfileError::InvalidLimit { limit, value }) => {
            limit == want && (value == bad || (value.is_nan() && bad.is_nan()))
        }
        other => {
            eprintln!("unexpected {other:?}");
            false
        }
    }
}

#[test]
fn bad_limits_name_the_limit_and_value() {
    use Limit::{Acceleration, Jerk, Velocity};
    for bad in BAD_LIMITS {
        assert!(is_invalid_limit(Trapezoid::new(1.0, bad, 1.0), Velocity, bad));
        assert!(is_invalid_limit(Trapezoid::new(1.0, 1.0, bad), Acceleration, bad));
        assert!(is_invalid_limit(Trapezoid::min_duration(1.0, bad, 1.0), Velocity, bad));
        assert!(is_invalid_limit(Trapezoid::with_duration(1.0, 1.0, bad, 5.0), Acceleration, bad));
        assert!(is_invalid_limit(JerkLimited::new(1.0, bad, 1.0, 1.0), Velocity, bad));
        assert!(is_invalid_limit(JerkLimited::new(1.0, 1.0, bad, 1.0), Acceleration, bad));
        assert!(is_invalid_limit(JerkLimited::new(1.0, 1.0, 1.0, bad), Jerk, bad));
        assert!(is_invalid_limit(JerkLimited::min_duration(1.0, 1.0, 1.0, bad), Jerk, bad));
        assert!(is_invalid_limit(JerkLimited::with_duration(1.0, 1.0, 1.0, bad, 9.0), Jerk, bad));
        assert!(is_invalid_limit(AxisProfile::new(1.0, &AxisLimits::jerk_limited(1.0, 1.0, bad)), Jerk, bad));
        // Zero distance does not excuse bad limits.
        assert!(is_invalid_limit(Trapezoid::new(0.0, bad, 1.0), Velocity, bad));
    }
    let msg = Trapezoid::new(1.0, -2.0, 1.0).unwrap_err().to_string();
    assert!(msg.contains("v_max") && msg.contains("-2"), "{msg}");
}

#[test]
fn non_finite_distance_is_rejected() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for r in [
            Trapezoid::new(bad, 1.0, 1.0).map(|_| ()),
            JerkLimited::new(bad, 1.0, 1.0, 1.0).map(|_| ()),
            Trapezoid::with_duration(bad, 1.0, 1.0, 10.0).map(|_| ()),
            JerkLimited::min_duration(bad, 1.0, 1.0, 1.0).map(|_| ()),
        ] {
            match r {
                Err(ProfileError::NonFiniteDistance { value }) => {
                    assert!(value.is_nan() == bad.is_nan() && (bad.is_nan() || value == bad));
                }
                other => panic!("unexpected {other:?} for {bad}"),
            }
        }
    }
}

#[test]
fn invalid_durations_are_rejected() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0] {
        assert!(matches!(
            Trapezoid::with_duration(1.0, 1.0, 1.0, bad),
            Err(ProfileError::InvalidDuration { .. })
        ));
        assert!(matches!(
            JerkLimited::with_duration(1.0, 1.0, 1.0, 1.0, bad),
            Err(ProfileError::InvalidDuration { .. })
        ));
        assert!(matches!(
            Trapezoid::with_duration(0.0, 1.0, 1.0, bad),
            Err(ProfileError::InvalidDuration { .. })
        ));
    }
}

#[test]
fn synchronisation_reports_the_failing_axis() {
    let mut lim = [AxisLimits::trapezoid(1.0, 1.0); 6];
    lim[3] = AxisLimits::jerk_limited(1.0, 1.0, f64::NAN);
    match Synchronized6::new(&[1.0; 6], &lim) {
        Err(ProfileError::Axis { axis, source }) => {
            assert_eq!(axis, 3);
            assert!(matches!(*source, ProfileError::InvalidLimit { limit: Limit::Jerk, .. }));
        }
        other => panic!("unexpected {other:?}"),
    }
    let mut d = [1.0; 6];
    d[5] = f64::INFINITY;
    match Synchronized6::new(&d, &[AxisLimits::trapezoid(1.0, 1.0); 6]) {
        Err(ProfileError::Axis { axis: 5, source }) => {
            assert!(matches!(*source, ProfileError::NonFiniteDistance { .. }));
        }
        other => panic!("unexpected {other:?}"),
    }
}
