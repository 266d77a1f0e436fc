//! Tests of the trajectory layer of the planner (`hexaslide::planner::trajectory`): path
//! geometry and time parametrisation of linear, arc, rapid and blended moves.
//!
//! Expected values are independent of the code under test: closed-form durations computed
//! here from the binding limit, central differences of the returned poses, the circle written
//! out analytically, the blended path rebuilt here from its definition and timed by a
//! fine-grid phase-plane integration written here, slider profiles from the profile module.

#![allow(clippy::needless_range_loop)]
use std::f64::consts::{PI, TAU};
use std::sync::LazyLock;

use hexaslide::kinematics::{
    LinkModel, PoseState, inverse_kinematics, inverse_kinematics_position, jacobian,
};
use hexaslide::model::{PAPER_HOME_Z, Pose, Robot};
use hexaslide::planner::{
    AxisLimits, Limit, LimitSource, Move, PathInput, PathLimits, PhaseKind, PieceKind, Synchronized6,
    Trajectory, TrajectoryError, Waypoint, plan_trajectory,
};

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

static ROBOT: LazyLock<Robot> = LazyLock::new(Robot::paper);

pub(crate) fn robot() -> &'static Robot {
    &ROBOT
}

pub(crate) fn home() -> Pose {
    [0.0, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.0]
}

pub(crate) fn offset(d: [f64; 6]) -> Pose {
    let h = home();
    std::array::from_fn(|k| h[k] + d[k])
}

pub(crate) fn limits() -> PathLimits {
    PathLimits {
        velocity: [0.3, 0.25, 0.2, 0.6, 0.5, 0.8],
        acceleration: [2.0, 1.5, 1.8, 3.0, 2.5, 4.0],
        jerk: None,
        feed: None,
        slider_velocity: 1.5,
        slider_acceleration: 20.0,
        slider_jerk: None,
        slider_force: 400.0,
    }
}

pub(crate) fn wp(pose: Pose, motion: Move) -> Waypoint {
    Waypoint::new(pose, motion)
}

pub(crate) fn input(waypoints: Vec<Waypoint>, limits: PathLimits, blend_tolerance: f64) -> PathInput {
    PathInput { waypoints, limits, blend_tolerance }
}

pub(crate) fn plan(inp: &PathInput) -> Trajectory {
    plan_trajectory(robot(), inp, &[]).expect("plan")
}

pub(crate) fn state(tr: &Trajectory, t: f64) -> PoseState {
    tr.state_at(robot(), t).expect("state")
}

/// `n + 1` evenly spaced times over [0, T].
pub(crate) fn times(tr: &Trajectory, n: usize) -> impl Iterator<Item = f64> + '_ {
    let big_t = tr.duration();
    (0..=n).map(move |i| big_t * i as f64 / n as f64)
}

/// Time-optimal trapezoid duration over distance d.
pub(crate) fn trap_t(d: f64, v: f64, a: f64) -> f64 {
    if d >= v * v / a { d / v + v / a } else { 2.0 * (d / a).sqrt() }
}

/// Time-optimal rest-to-rest double-S duration (Biagiotti & Melchiorri §3.4, zero boundary
/// velocities and accelerations), by cases.
pub(crate) fn jerk_t(d: f64, v: f64, a: f64, j: f64) -> f64 {
    let ta = if v * j >= a * a { a / j + v / a } else { 2.0 * (v / j).sqrt() };
    if d >= v * ta {
        return d / v + ta;
    }
    if d >= 2.0 * a * a * a / (j * j) {
        let vp = 0.5 * (-a * a / j + (a.powi(4) / (j * j) + 4.0 * a * d).sqrt());
        2.0 * (a / j + vp / a)
    } else {
        4.0 * (d / (2.0 * j)).cbrt()
    }
}

/// Path limits of a linear move in the normalised parameter, as the issue defines them.
pub(crate) fn line_limits(delta: &[f64; 6], lim: &PathLimits) -> (f64, f64, Option<f64>) {
    let mut v = f64::INFINITY;
    let mut a = f64::INFINITY;
    let mut j = f64::INFINITY;
    for k in 0..6 {
        if delta[k] != 0.0 {
            v = v.min(lim.velocity[k] / delta[k].abs());
            a = a.min(lim.acceleration[k] / delta[k].abs());
            if let Some(jl) = lim.jerk {
                j = j.min(jl[k] / delta[k].abs());
            }
        }
    }
    let dc = (delta[0].powi(2) + delta[1].powi(2) + delta[2].powi(2)).sqrt();
    if let Some(f) = lim.feed {
        v = v.min(f / dc);
    }
    (v, a, lim.jerk.map(|_| j))
}

pub(crate) fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

/// Every sample within the limits (relative slack `eps`): velocity, acceleration, feed.
pub(crate) fn assert_within_limits(tr: &Trajectory, lim: &PathLimits, n: usize, eps: f64) {
    let mut worst = [0.0_f64; 13];
    for t in times(tr, n) {
        let s = state(tr, t);
        for k in 0..6 {
            worst[k] = worst[k].max(s.velocity[k].abs() / lim.velocity[k]);
            worst[6 + k] = worst[6 + k].max(s.acceleration[k].abs() / lim.acceleration[k]);
        }
        if let Some(f) = lim.feed {
            let sp = (s.velocity[0].powi(2) + s.velocity[1].powi(2) + s.velocity[2].powi(2)).sqrt();
            worst[12] = worst[12].max(sp / f);
        }
    }
    for (i, w) in worst.iter().enumerate() {
        assert!(*w <= 1.0 + eps, "limit {i} (0-5 velocity, 6-11 acceleration, 12 feed) exceeded: ratio {w}");
    }
}

/// Returned velocity and acceleration equal central differences of the returned motion.
fn assert_consistent_derivatives(tr: &Trajectory, n: usize) {
    let big_t = tr.duration();
    let h = 1e-6 * big_t.max(1e-3);
    for i in 1..n {
        let t = big_t * (i as f64 + 0.37) / n as f64;
        if t + h >= big_t {
            continue;
        }
        let (sm, s0, sp) = (state(tr, t - h), state(tr, t), state(tr, t + h));
        for k in 0..6 {
            let v_fd = (sp.pose[k] - sm.pose[k]) / (2.0 * h);
            let scale = s0.velocity[k].abs().max(1e-3);
            assert!(
                (v_fd - s0.velocity[k]).abs() <= 1e-5 * scale + 1e-8,
                "velocity[{k}] at t = {t}: returned {}, central difference {v_fd}",
                s0.velocity[k]
            );
            // The difference quotient of the velocity is its mean acceleration over [t-h, t+h]:
            // between the accelerations at the two ends (the acceleration may jump).
            let a_fd = (sp.velocity[k] - sm.velocity[k]) / (2.0 * h);
            let lo = sm.acceleration[k].min(sp.acceleration[k]).min(s0.acceleration[k]);
            let hi = sm.acceleration[k].max(sp.acceleration[k]).max(s0.acceleration[k]);
            let slack = 1e-4 * hi.abs().max(lo.abs()).max(1e-2);
            assert!(
                a_fd >= lo - slack && a_fd <= hi + slack,
                "acceleration[{k}] at t = {t}: returned {}, central difference {a_fd}",
                s0.acceleration[k]
            );
        }
    }
}

/// The jerk (difference quotient of the returned acceleration) within the limits.
fn assert_jerk_within(tr: &Trajectory, jl: &[f64; 6]) {
    let h = tr.duration() * 1e-6;
    let mut t = 0.5 * h;
    while t + h < tr.duration() {
        let (a0, a1) = (state(tr, t).acceleration, state(tr, t + h).acceleration);
        for k in 0..6 {
            let jk = (a1[k] - a0[k]) / h;
            assert!(jk.abs() <= jl[k] * (1.0 + 1e-6), "jerk[{k}] {jk} > {} at t = {t}", jl[k]);
        }
        t += 397.0 * h;
    }
}

pub(crate) fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

pub(crate) fn sub(a: &Pose, b: &Pose) -> Pose {
    std::array::from_fn(|k| a[k] - b[k])
}

// ---------------------------------------------------------------------------
// Linear moves
// ---------------------------------------------------------------------------

#[test]
fn linear_trapezoid_durations_equal_the_closed_form() {
    let start = home();
    let cases = [
        [0.05, -0.02, 0.03, 0.1, 0.0, -0.05], // long enough to cruise
        [0.002, 0.001, 0.0, 0.0, 0.0, 0.0],   // triangle
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.3],       // orientation only
    ];
    for (c, d) in cases.iter().enumerate() {
        for feed in [None, Some(0.05)] {
            let mut lim = limits();
            lim.feed = feed;
            let end = offset(*d);
            let delta = sub(&end, &start);
            let tr = plan(&input(vec![wp(start, Move::Linear), wp(end, Move::Linear)], lim, 0.0));
            let (v, a, _) = line_limits(&delta, &lim);
            let expected = trap_t(1.0, v, a);
            assert!(
                close(tr.duration(), expected, 1e-12),
                "case {c} feed {feed:?}: duration {} vs closed form {expected}",
                tr.duration()
            );
            assert_eq!(tr.piece_count(), 1);
            assert_eq!(tr.pieces()[0].kind, PieceKind::Linear);
        }
    }
}

#[test]
fn linear_jerk_limited_durations_equal_the_closed_form() {
    let start = home();
    let mut lim = limits();
    lim.jerk = Some([20.0, 15.0, 25.0, 40.0, 30.0, 60.0]);
    for (c, d) in [
        [0.05, -0.02, 0.03, 0.1, 0.0, -0.05],
        [0.003, 0.0, 0.001, 0.0, 0.0, 0.0],
        [0.2, 0.1, 0.0, 0.0, 0.0, 0.0],
    ]
    .iter()
    .enumerate()
    {
        let end = offset(*d);
        let delta = sub(&end, &start);
        let tr = plan(&input(vec![wp(start, Move::Linear), wp(end, Move::Linear)], lim, 0.0));
        let (v, a, j) = line_limits(&delta, &lim);
        let expected = jerk_t(1.0, v, a, j.unwrap());
        assert!(close(tr.duration(), expected, 1e-9), "case {c}: {} vs {expected}", tr.duration());
        assert!(tr.pieces()[0].jerk_limited);
        assert_jerk_within(&tr, &lim.jerk.unwrap());
    }
}

#[test]
fn linear_move_stays_on_its_line_and_all_coordinates_move_together() {
    let start = offset([-0.03, 0.02, -0.01, 0.05, -0.04, 0.1]);
    let end = offset([0.06, -0.05, 0.04, -0.1, 0.08, -0.2]);
    for jerk in [None, Some([20.0; 6])] {
        let mut lim = limits();
        lim.jerk = jerk;
        let tr = plan(&input(vec![wp(start, Move::Linear), wp(end, Move::Linear)], lim, 0.0));
        let delta = sub(&end, &start);
        let dn = norm(&delta);
        let unit: Pose = std::array::from_fn(|k| delta[k] / dn);
        for t in times(&tr, 4000) {
            let s = state(&tr, t);
            let r = sub(&s.pose, &start);
            let along: f64 = (0..6).map(|k| r[k] * unit[k]).sum();
            let perp: Pose = std::array::from_fn(|k| r[k] - along * unit[k]);
            assert!(norm(&perp) <= 1e-14, "off the line by {} at t = {t}", norm(&perp));
            // Same fraction of the move for every coordinate (one path parameter).
            let frac: Vec<f64> = (0..6).map(|k| r[k] / delta[k]).collect();
            for k in 1..6 {
                assert!((frac[k] - frac[0]).abs() <= 1e-12, "coordinates out of step at t = {t}: {frac:?}");
            }
            // Velocity along the line too.
            let vel_along: f64 = (0..6).map(|k| s.velocity[k] * unit[k]).sum();
            let vperp: Pose = std::array::from_fn(|k| s.velocity[k] - vel_along * unit[k]);
            assert!(norm(&vperp) <= 1e-14 * (1.0 + vel_along.abs()));
            assert!(vel_along >= -1e-15, "moving backwards at t = {t}");
        }
        // Every coordinate has started right after 0 and not arrived right before T.
        let big_t = tr.duration();
        let early = state(&tr, 1e-3 * big_t);
        let late = state(&tr, big_t * (1.0 - 1e-3));
        for k in 0..6 {
            assert!((early.pose[k] - start[k]).abs() > 0.0 && (late.pose[k] - end[k]).abs() > 0.0);
        }
        assert_consistent_derivatives(&tr, 300);
        assert_within_limits(&tr, &lim, 5000, 1e-12);
    }
}

#[test]
fn boundary_conditions_rest_at_every_waypoint() {
    let poses = [home(), offset([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]), offset([0.05, 0.04, 0.01, 0.0, 0.1, 0.0])];
    let arc_end = offset([0.05, 0.04, 0.01, 0.0, 0.1, 0.0]);
    let wps = vec![
        wp(poses[0], Move::Linear),
        wp(poses[1], Move::Linear),
        wp(poses[2], Move::Linear),
        wp(
            arc_end,
            Move::Arc { center: [0.05, 0.0, PAPER_HOME_Z + 0.01], normal: [0.0, 0.0, 1.0], turns: 1 },
        ),
        wp(home(), Move::Rapid),
    ];
    let tr = plan(&input(wps.clone(), limits(), 0.0));
    assert_eq!(tr.piece_count(), 4);
    let s0 = state(&tr, 0.0);
    assert_eq!(s0.pose, home());
    for p in tr.pieces() {
        for t in [p.t_start, p.t_end] {
            let s = state(&tr, t);
            let w = if t == p.t_start { p.first_waypoint } else { p.last_waypoint };
            for k in 0..6 {
                assert!(
                    (s.pose[k] - wps[w].pose[k]).abs() <= 1e-12,
                    "piece {} at {t}: pose {:?}",
                    p.index,
                    s.pose
                );
                assert!(s.velocity[k].abs() <= 1e-12 && s.acceleration[k].abs() <= 1e-9);
            }
            // Just inside the piece the motion is slow: continuity of velocity at rest.
        }
        let eps = 1e-7 * p.duration();
        for t in [p.t_start + eps, p.t_end - eps] {
            let s = state(&tr, t);
            assert!(norm(&s.velocity) <= 1e-5, "velocity jumps at a piece boundary: {:?}", s.velocity);
        }
        // Phases cover the piece without gaps.
        assert!((p.phases[0].t_start - p.t_start).abs() <= 1e-12);
        assert!((p.phases.last().unwrap().t_end - p.t_end).abs() <= 1e-9 * p.t_end.max(1.0));
        for w in p.phases.windows(2) {
            assert!((w[0].t_end - w[1].t_start).abs() <= 1e-12);
        }
    }
    // Clamping.
    assert_eq!(state(&tr, -1.0).pose, home());
    assert_eq!(state(&tr, f64::NAN).pose, home());
    assert_eq!(state(&tr, 1e9).pose, home());
}

#[test]
fn trajectories_can_be_shared_between_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Trajectory>();
    send_sync::<TrajectoryError>();
    // Concurrent queries (the cell hint of blended pieces is an atomic) agree with serial ones.
    let wps: Vec<Waypoint> = zigzag().iter().map(|p| wp(*p, Move::Linear)).collect();
    let tr = plan(&input(wps, limits(), 0.01));
    let serial: Vec<PoseState> = times(&tr, 400).map(|t| state(&tr, t)).collect();
    std::thread::scope(|s| {
        for k in 0..3 {
            let (tr, serial) = (&tr, &serial);
            s.spawn(move || {
                for (i, t) in times(tr, 400).enumerate().skip(k).step_by(3) {
                    assert_eq!(state(tr, t), serial[i]);
                }
            });
        }
    });
}

#[test]
fn binding_limits_are_reported() {
    // x moves furthest relative to its limits: x binds velocity and acceleration.
    let end = offset([0.2, 0.01, 0.0, 0.0, 0.0, 0.0]);
    let tr = plan(&input(vec![wp(home(), Move::Linear), wp(end, Move::Linear)], limits(), 0.0));
    let ph = &tr.pieces()[0].phases;
    let kinds: Vec<PhaseKind> = ph.iter().map(|p| p.kind).collect();
    assert_eq!(kinds, [PhaseKind::Accelerate, PhaseKind::Cruise, PhaseKind::Decelerate]);
    let b = ph[1].binding.unwrap();
    assert_eq!((b.source, b.limit), (LimitSource::Coordinate(0), Limit::Velocity));
    let b = ph[0].binding.unwrap();
    assert_eq!((b.source, b.limit), (LimitSource::Coordinate(0), Limit::Acceleration));
    // A tight feed binds the cruise.
    let mut lim = limits();
    lim.feed = Some(0.01);
    let tr = plan(&input(vec![wp(home(), Move::Linear), wp(end, Move::Linear)], lim, 0.0));
    assert_eq!(tr.pieces()[0].phases[1].binding.unwrap().source, LimitSource::Feed);
}

// ---------------------------------------------------------------------------
// Arcs
// ---------------------------------------------------------------------------

/// Unwrapped angle of the tool point about the axis z through (cx, cy).
pub(crate) fn polar_angle(p: &Pose, cx: f64, cy: f64) -> f64 {
    (p[1] - cy).atan2(p[0] - cx)
}

#[test]
fn the_40_rpm_circle_cruises_at_the_feed_for_the_closed_form_duration() {
    let r = 0.1;
    let w = 40.0 * TAU / 60.0;
    let feed = r * w;
    let start = offset([r, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut lim = limits();
    lim.velocity = [1.0; 6];
    lim.acceleration = [10.0; 6];
    lim.feed = Some(feed);
    let wps = vec![
        wp(start, Move::Linear),
        wp(start, Move::Arc { center: [0.0, 0.0, PAPER_HOME_Z], normal: [0.0, 0.0, 1.0], turns: 2 }),
    ];
    let tr = plan(&input(wps, lim, 0.0));
    assert_eq!(tr.pieces()[0].kind, PieceKind::Arc);
    // Tangential acceleration: x and y see the tangential and the centripetal term in
    // quadrature, r √(θ̈² + θ̇⁴) ≤ a, so a_t = √(a² − (v²/r)²).
    let a_t = (10.0_f64.powi(2) - (feed * feed / r).powi(2)).sqrt();
    let length = 2.0 * TAU * r;
    let expected = length / feed + feed / a_t;
    assert!(close(tr.duration(), expected, 1e-9), "duration {} vs {expected}", tr.duration());
    // Cruise: the analytic circle at 40 rpm.
    let ph = &tr.pieces()[0].phases;
    let cruise = ph.iter().find(|p| p.kind == PhaseKind::Cruise).expect("a cruise phase");
    assert_eq!(cruise.binding.unwrap().source, LimitSource::Feed);
    let t0 = cruise.t_start;
    let th0 = polar_angle(&state(&tr, t0).pose, 0.0, 0.0);
    let mut n = 0;
    let mut t = t0;
    while t <= cruise.t_end {
        let s = state(&tr, t);
        let th = th0 + w * (t - t0);
        let c = [r * th.cos(), r * th.sin(), PAPER_HOME_Z, 0.0, 0.0, 0.0];
        let v = [-r * w * th.sin(), r * w * th.cos(), 0.0, 0.0, 0.0, 0.0];
        let a = [-r * w * w * th.cos(), -r * w * w * th.sin(), 0.0, 0.0, 0.0, 0.0];
        for k in 0..6 {
            assert!((s.pose[k] - c[k]).abs() <= 1e-9, "pose[{k}] at t = {t}: {} vs {}", s.pose[k], c[k]);
            assert!((s.velocity[k] - v[k]).abs() <= 1e-9);
            assert!((s.acceleration[k] - a[k]).abs() <= 1e-8);
        }
        let speed = norm(&s.velocity[..3]);
        assert!((speed - feed).abs() <= 1e-12 * feed, "cruise speed {speed} vs feed {feed}");
        t += 0.005;
        n += 1;
    }
    assert!(n > 500);
    assert_within_limits(&tr, &lim, 20_000, 1e-12);
}

#[test]
fn arcs_stay_on_their_circle_with_linear_orientation() {
    // A tilted plane, an arc of 250° plus one turn, orientation changing.
    let c = [0.01, -0.02, PAPER_HOME_Z + 0.005];
    let n_raw = [0.2, -0.3, 1.0];
    let nn = norm(&n_raw);
    let n = [n_raw[0] / nn, n_raw[1] / nn, n_raw[2] / nn];
    // In-plane basis.
    let e1 = {
        let t = [1.0 - n[0] * n[0], -n[0] * n[1], -n[0] * n[2]];
        let tn = norm(&t);
        [t[0] / tn, t[1] / tn, t[2] / tn]
    };
    let e2 = [n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2], n[0] * e1[1] - n[1] * e1[0]];
    let r = 0.06;
    let th_end = 250.0_f64.to_radians();
    let point =
        |th: f64| -> [f64; 3] { std::array::from_fn(|k| c[k] + r * (th.cos() * e1[k] + th.sin() * e2[k])) };
    let ps = point(0.0);
    let pe = point(th_end);
    let start = [ps[0], ps[1], ps[2], 0.02, -0.01, 0.0];
    let end = [pe[0], pe[1], pe[2], -0.05, 0.04, 0.3];
    for jerk in [None, Some([30.0; 6])] {
        let mut lim = limits();
        lim.jerk = jerk;
        lim.feed = Some(0.2);
        let wps = vec![wp(start, Move::Linear), wp(end, Move::Arc { center: c, normal: n_raw, turns: 1 })];
        let tr = plan(&input(wps, lim, 0.0));
        let total = th_end + TAU;
        let mut prev = 0.0_f64;
        let mut unwrapped = 0.0_f64;
        for t in times(&tr, 6000) {
            let s = state(&tr, t);
            let d: [f64; 3] = std::array::from_fn(|k| s.pose[k] - c[k]);
            let h = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
            assert!(h.abs() <= 1e-12, "off the plane by {h}");
            assert!((norm(&d) - r).abs() <= 1e-9, "radius {} vs {r}", norm(&d));
            let th = (d[0] * e2[0] + d[1] * e2[1] + d[2] * e2[2])
                .atan2(d[0] * e1[0] + d[1] * e1[1] + d[2] * e1[2]);
            let mut dth = th - prev;
            if dth < -PI {
                dth += TAU;
            }
            if dth > PI {
                dth -= TAU;
            }
            assert!(dth >= -1e-12, "turning backwards");
            unwrapped += dth;
            prev = th;
            let f = unwrapped / total;
            for k in 3..6 {
                let o = start[k] + f * (end[k] - start[k]);
                assert!(
                    (s.pose[k] - o).abs() <= 1e-9,
                    "orientation[{k}] not linear in the angle: {} vs {o}",
                    s.pose[k]
                );
            }
        }
        assert!((unwrapped - total).abs() <= 1e-9, "turned {unwrapped}, expected {total}");
        assert_within_limits(&tr, &lim, 20_000, 1e-9);
        if let Some(jl) = jerk {
            assert_jerk_within(&tr, &jl);
        }
        assert_consistent_derivatives(&tr, 300);
    }
}

// ---------------------------------------------------------------------------
// Blends
// ---------------------------------------------------------------------------

fn zigzag() -> Vec<Pose> {
    vec![
        offset([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        offset([0.08, 0.0, 0.0, 0.0, 0.0, 0.05]),
        offset([0.1, 0.06, 0.01, 0.02, 0.0, 0.05]),
        offset([0.03, 0.09, 0.0, 0.0, 0.0, -0.1]),
        offset([0.031, 0.0905, 0.0, 0.0, 0.0, -0.1]), // a short segment
        offset([-0.05, 0.02, -0.02, 0.0, -0.03, 0.0]),
        offset([-0.02, -0.06, 0.0, 0.0, 0.0, 0.0]),
    ]
}

/// The blended path rebuilt from its definition: lines, and at each corner an arc tangent to
/// both lines whose ends are at ℓ = min(L₁/2, L₂/2, δ) from the corner.
pub(crate) enum RefSeg {
    Line { p0: Pose, dir: Pose, len: f64 },
    Arc { c: Pose, x: Pose, y: Pose, r: f64, angle: f64 },
}

pub(crate) fn reference_path(poses: &[Pose], tol: f64) -> Vec<RefSeg> {
    let m = poses.len() - 1;
    let dirs: Vec<(Pose, f64)> = (0..m)
        .map(|i| {
            let d = sub(&poses[i + 1], &poses[i]);
            let l = norm(&d);
            (std::array::from_fn(|k| d[k] / l), l)
        })
        .collect();
    let mut ell = vec![0.0; m + 1];
    let mut angle = vec![0.0; m + 1];
    for c in 1..m {
        let cs: f64 = (0..6).map(|k| dirs[c - 1].0[k] * dirs[c].0[k]).sum();
        angle[c] = cs.clamp(-1.0, 1.0).acos();
        // The tolerance is the arc middle's distance from the polyline, r (1 − cos(α/2)):
        // the largest radius it allows, and the tangent length r tan(α/2) of that radius.
        let half = angle[c] / 2.0;
        let r_tol = tol / (1.0 - half.cos());
        let ell_tol = if tol > 0.0 { r_tol * half.tan() } else { 0.0 };
        ell[c] = (dirs[c - 1].1 / 2.0).min(dirs[c].1 / 2.0).min(ell_tol);
    }
    let mut out = Vec::new();
    for i in 0..m {
        let (dir, l) = dirs[i];
        let len = l - ell[i] - ell[i + 1];
        let p0 = std::array::from_fn(|k| poses[i][k] + ell[i] * dir[k]);
        if len > 0.0 {
            out.push(RefSeg::Line { p0, dir, len });
        }
        let c = i + 1;
        if c < m && angle[c] > 1e-9 {
            // The arc's centre lies on the bisector, at r / cos(α/2) from the corner.
            let a = angle[c];
            let r = ell[c] / (a / 2.0).tan();
            let bis: Pose = std::array::from_fn(|k| dirs[c].0[k] - dir[k]);
            let bn = norm(&bis);
            let centre: Pose = std::array::from_fn(|k| poses[c][k] + bis[k] / bn * r / (a / 2.0).cos());
            let s: Pose = std::array::from_fn(|k| poses[c][k] - ell[c] * dir[k]);
            let x: Pose = std::array::from_fn(|k| (s[k] - centre[k]) / r);
            out.push(RefSeg::Arc { c: centre, x, y: dir, r, angle: a });
        }
    }
    out
}

fn ref_len(s: &RefSeg) -> f64 {
    match s {
        RefSeg::Line { len, .. } => *len,
        RefSeg::Arc { r, angle, .. } => r * angle,
    }
}

/// (q', q'') at arc length sigma into a segment.
fn ref_local(s: &RefSeg, sigma: f64) -> (Pose, Pose) {
    match s {
        RefSeg::Line { dir, .. } => (*dir, [0.0; 6]),
        RefSeg::Arc { x, y, r, .. } => {
            let (sn, cs) = (sigma / r).sin_cos();
            (
                std::array::from_fn(|k| -sn * x[k] + cs * y[k]),
                std::array::from_fn(|k| -(cs * x[k] + sn * y[k]) / r),
            )
        }
    }
}

pub(crate) fn dist_to_ref(segs: &[RefSeg], p: &Pose) -> f64 {
    let mut best = f64::INFINITY;
    for s in segs {
        let d = match s {
            RefSeg::Line { p0, dir, len } => {
                let w = sub(p, p0);
                let t = (0..6).map(|k| w[k] * dir[k]).sum::<f64>().clamp(0.0, *len);
                norm(&std::array::from_fn::<f64, 6, _>(|k| w[k] - t * dir[k]))
            }
            RefSeg::Arc { c, x, y, r, angle } => {
                let w = sub(p, c);
                let (wx, wy) =
                    ((0..6).map(|k| w[k] * x[k]).sum::<f64>(), (0..6).map(|k| w[k] * y[k]).sum::<f64>());
                let phi = wy.atan2(wx).clamp(0.0, *angle);
                let q: Pose = std::array::from_fn(|k| c[k] + r * (phi.cos() * x[k] + phi.sin() * y[k]));
                norm(&sub(p, &q))
            }
        };
        best = best.min(d);
    }
    best
}

/// Time-optimal duration of the reference path by forward/backward integration in the phase
/// plane (x = ṡ²) on a fine grid with the constraints imposed pointwise.
pub(crate) fn reference_duration(segs: &[RefSeg], lim: &PathLimits, line_pts: usize, arc_pts: usize) -> f64 {
    // Grid: (segment, sigma) points, with the segment ends duplicated so that each point has
    // well-defined local geometry.
    let mut pts: Vec<(Pose, Pose)> = Vec::new();
    let mut ds: Vec<f64> = Vec::new(); // ds[i]: from point i to i+1
    for s in segs {
        let n = match s {
            RefSeg::Line { .. } => line_pts,
            RefSeg::Arc { .. } => arc_pts,
        };
        let l = ref_len(s);
        for i in 0..=n {
            if !pts.is_empty() && i == 0 {
                // Junction: same position; keep the previous point's geometry and this one's
                // as two points a zero distance apart.
                ds.push(0.0);
            } else if i > 0 {
                ds.push(l / n as f64);
            }
            pts.push(ref_local(s, l * i as f64 / n as f64));
        }
    }
    let bounds = |g: &Pose, c: &Pose, x: f64| -> (f64, f64) {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..6 {
            if g[k].abs() < 1e-14 {
                continue;
            }
            let (a, b) = ((-lim.acceleration[k] - c[k] * x) / g[k], (lim.acceleration[k] - c[k] * x) / g[k]);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
        (lo, hi)
    };
    let mvc = |g: &Pose, c: &Pose| -> f64 {
        let mut cap = f64::INFINITY;
        for k in 0..6 {
            if g[k] != 0.0 {
                cap = cap.min((lim.velocity[k] / g[k]).powi(2));
            }
            if g[k].abs() < 1e-14 && c[k] != 0.0 {
                cap = cap.min(lim.acceleration[k] / c[k].abs());
            }
        }
        if let Some(f) = lim.feed {
            cap = cap.min(f * f / (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]));
        }
        // Largest x with a non-empty u interval, by bisection.
        let (mut lo, mut hi) = (0.0, cap);
        let (l, h) = bounds(g, c, hi);
        if l <= h {
            return cap;
        }
        for _ in 0..64 {
            let mid = 0.5 * (lo + hi);
            let (l, h) = bounds(g, c, mid);
            if l <= h { lo = mid } else { hi = mid }
        }
        lo
    };
    let n = pts.len();
    let caps: Vec<f64> = pts.iter().map(|(g, c)| mvc(g, c)).collect();
    let mut beta = vec![0.0; n];
    for i in (0..n - 1).rev() {
        let (lo, _) = bounds(&pts[i + 1].0, &pts[i + 1].1, beta[i + 1]);
        beta[i] = caps[i].min(beta[i + 1] - 2.0 * ds[i] * lo);
    }
    let mut x = vec![0.0; n];
    for i in 0..n - 1 {
        let (_, hi) = bounds(&pts[i].0, &pts[i].1, x[i]);
        x[i + 1] = beta[i + 1].min(x[i] + 2.0 * ds[i] * hi).max(0.0);
    }
    (0..n - 1).map(|i| if ds[i] > 0.0 { 2.0 * ds[i] / (x[i].sqrt() + x[i + 1].sqrt()) } else { 0.0 }).sum()
}

#[test]
fn blends_stay_within_tolerance_are_faster_than_exact_stop_and_near_time_optimal() {
    let poses = zigzag();
    for (tol, feed) in [(0.01, None), (0.004, Some(0.12)), (0.03, None)] {
        let mut lim = limits();
        lim.feed = feed;
        let wps: Vec<Waypoint> = poses.iter().map(|p| wp(*p, Move::Linear)).collect();
        let tr = plan(&input(wps.clone(), lim, tol));
        assert_eq!(tr.piece_count(), 1, "one blended piece");
        assert_eq!(tr.pieces()[0].kind, PieceKind::Blended);
        let exact = plan(&input(wps, lim, 0.0));
        assert_eq!(exact.piece_count(), poses.len() - 1);
        assert!(
            tr.duration() < exact.duration(),
            "blended {} vs exact stop {}",
            tr.duration(),
            exact.duration()
        );
        // Geometry: on the reference path; never farther than δ from the polyline.
        let segs = reference_path(&poses, tol);
        let polyline: Vec<RefSeg> = reference_path(&poses, 0.0);
        for t in times(&tr, 20_000) {
            let p = state(&tr, t).pose;
            let d = dist_to_ref(&segs, &p);
            assert!(d <= 1e-9, "t = {t}: {d} from the blended path");
            let dp = dist_to_ref(&polyline, &p);
            assert!(dp <= tol * (1.0 + 1e-9), "t = {t}: {dp} from the polyline (tolerance {tol})");
        }
        assert_within_limits(&tr, &lim, 40_000, 1e-9);
        assert_consistent_derivatives(&tr, 400);
        // Near time-optimal: against the fine-grid reference.
        let t_ref = reference_duration(&segs, &lim, 2000, 6000);
        let t = tr.duration();
        assert!(t <= t_ref * 1.005, "tol {tol}: duration {t} vs time-optimal reference {t_ref}");
        assert!(t >= t_ref * 0.999, "tol {tol}: duration {t} below the time-optimal reference {t_ref}");
    }
}

#[test]
fn paths_made_mostly_of_blend_arcs_are_near_time_optimal() {
    // Short segments and a large tolerance: the path is almost all blend arcs, orientation
    // turning too; and near-reversals (170°) with small blends.
    let round: Vec<Pose> = (0..13)
        .map(|i| {
            let a = i as f64 * 0.5;
            offset([
                0.05 * a.cos(),
                0.05 * a.sin(),
                0.002 * i as f64,
                0.01 * a.sin(),
                0.0,
                0.03 * (i % 2) as f64,
            ])
        })
        .collect();
    let sharp: Vec<Pose> = (0..8)
        .map(|i| offset([0.03 * (i % 2) as f64, 0.004 * i as f64, 0.0, 0.0, 0.01 * (i % 2) as f64, 0.0]))
        .collect();
    for (name, poses, tol, feed) in [
        ("round", &round, 0.05, None),
        ("round", &round, 0.05, Some(0.05)),
        ("sharp", &sharp, 0.01, Some(0.1)),
    ] {
        let mut lim = limits();
        lim.feed = feed;
        let wps: Vec<Waypoint> = poses.iter().map(|p| wp(*p, Move::Linear)).collect();
        let tr = plan(&input(wps, lim, tol));
        assert_eq!(tr.pieces()[0].kind, PieceKind::Blended, "{name}");
        let t_ref = reference_duration(&reference_path(poses, tol), &lim, 500, 3000);
        let t = tr.duration();
        assert!(t <= t_ref * 1.005, "{name} tol {tol}: duration {t} vs time-optimal reference {t_ref}");
        assert!(
            t >= t_ref * 0.999,
            "{name} tol {tol}: duration {t} below the time-optimal reference {t_ref}"
        );
        assert_within_limits(&tr, &lim, 20_000, 1e-9);
    }
}

#[test]
fn tiny_blends_at_sharp_corners_fall_back_to_exact_stops_when_those_are_faster() {
    // At 165° corners a blend within 50 µm of the polyline (starting about 0.6 mm from the
    // corner) is a tiny-radius arc crawled through at √(a r): exact stops are faster, and the
    // planner takes them (never slower than G61).
    let sharp: Vec<Pose> = (0..8)
        .map(|i| offset([0.03 * (i % 2) as f64, 0.004 * i as f64, 0.0, 0.0, 0.01 * (i % 2) as f64, 0.0]))
        .collect();
    let wps: Vec<Waypoint> = sharp.iter().map(|p| wp(*p, Move::Linear)).collect();
    let tr = plan(&input(wps.clone(), limits(), 5e-5));
    let exact = plan(&input(wps, limits(), 0.0));
    let t_blend = reference_duration(&reference_path(&sharp, 5e-5), &limits(), 200, 2000);
    assert!(
        exact.duration() < t_blend,
        "the premise: exact stop {} vs blended optimum {t_blend}",
        exact.duration()
    );
    assert_eq!(tr.piece_count(), exact.piece_count());
    assert!(close(tr.duration(), exact.duration(), 1e-12));
}

#[test]
fn blended_chains_with_jerk_limits_are_marked_not_jerk_limited() {
    // Blended chains are timed under velocity and acceleration only (jerk not enforced):
    // the piece says so.
    let poses = zigzag();
    let mut lim = limits();
    lim.jerk = Some([20.0; 6]);
    let wps: Vec<Waypoint> = poses.iter().map(|p| wp(*p, Move::Linear)).collect();
    let tr = plan(&input(wps.clone(), lim, 0.01));
    assert_eq!(tr.pieces()[0].kind, PieceKind::Blended);
    assert!(!tr.pieces()[0].jerk_limited);
    let exact = plan(&input(wps, lim, 0.0));
    assert!(exact.pieces().iter().all(|p| p.jerk_limited));
    assert!(tr.duration() <= exact.duration());
}

#[test]
fn a_reversal_splits_the_blended_chain_with_an_exact_stop() {
    let a = home();
    let b = offset([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let c = offset([0.01, 0.0, 0.0, 0.0, 0.0, 0.0]); // straight back
    let d = offset([0.01, 0.05, 0.0, 0.0, 0.0, 0.0]);
    let wps = vec![wp(a, Move::Linear), wp(b, Move::Linear), wp(c, Move::Linear), wp(d, Move::Linear)];
    let tr = plan(&input(wps, limits(), 0.005));
    let ranges: Vec<(usize, usize)> =
        tr.pieces().iter().map(|p| (p.first_waypoint, p.last_waypoint)).collect();
    assert_eq!(ranges, [(0, 1), (1, 3)]);
    let at_b = state(&tr, tr.pieces()[0].t_end);
    assert_eq!(at_b.pose, b);
    assert_eq!(at_b.velocity, [0.0; 6]);
}

// ---------------------------------------------------------------------------
// Rapid moves
// ---------------------------------------------------------------------------

#[test]
fn rapid_sliders_follow_their_synchronised_profiles() {
    let start = offset([0.02, -0.01, 0.0, 0.0, 0.0, 0.0]);
    let end = offset([-0.05, 0.08, 0.04, 0.1, -0.05, 0.2]);
    for jerk in [None, Some(500.0)] {
        let mut lim = limits();
        lim.slider_jerk = jerk;
        let tr = plan(&input(vec![wp(start, Move::Linear), wp(end, Move::Rapid)], lim, 0.0));
        assert_eq!(tr.pieces()[0].kind, PieceKind::Rapid);
        let (l0, _) = inverse_kinematics_position(robot(), &start).unwrap();
        let (l1, _) = inverse_kinematics_position(robot(), &end).unwrap();
        let d: [f64; 6] = std::array::from_fn(|i| l1[i] - l0[i]);
        let axis = AxisLimits { v_max: 1.5, a_max: 20.0, j_max: jerk };
        let sync = Synchronized6::new(&d, &[axis; 6]).unwrap();
        assert!(close(tr.duration(), sync.duration(), 1e-12), "{} vs {}", tr.duration(), sync.duration());
        for t in times(&tr, 500) {
            let s = state(&tr, t);
            let (lam, _) = inverse_kinematics_position(robot(), &s.pose).unwrap();
            let st = sync.at(t);
            let j = jacobian(robot(), &s.pose).unwrap();
            let kin = inverse_kinematics(robot(), &s, LinkModel::Slender).unwrap();
            for i in 0..6 {
                assert!(
                    (lam[i] - (l0[i] + st[i].p)).abs() <= 1e-9,
                    "slider {i} at t = {t}: {} vs {}",
                    lam[i],
                    l0[i] + st[i].p
                );
                let ld: f64 = (0..6).map(|c| j[(i, c)] * s.velocity[c]).sum();
                assert!(
                    (ld - st[i].v).abs() <= 1e-9,
                    "slider {i} velocity at t = {t}: J Xdot = {ld}, profile {}",
                    st[i].v
                );
                assert!(
                    (kin.legs[i].lambda_ddot - st[i].a).abs() <= 1e-7,
                    "slider {i} acceleration at t = {t}: {} vs {}",
                    kin.legs[i].lambda_ddot,
                    st[i].a
                );
            }
        }
        // All six start and end together.
        let big_t = tr.duration();
        let (e, _) = inverse_kinematics_position(robot(), &state(&tr, 1e-3 * big_t).pose).unwrap();
        let (l, _) = inverse_kinematics_position(robot(), &state(&tr, (1.0 - 1e-3) * big_t).pose).unwrap();
        for i in 0..6 {
            assert!(
                (e[i] - l0[i]).abs() > 1e-12 && (l[i] - l1[i]).abs() > 1e-12,
                "slider {i} not moving at the ends"
            );
        }
        assert_consistent_derivatives(&tr, 100);
        let b = tr.pieces()[0].phases[0].binding.unwrap();
        assert!(matches!(b.source, LimitSource::Slider(_)));
    }
}

#[test]
fn rapid_to_an_unreachable_pose_is_an_error() {
    let end = offset([0.0, 0.0, 2.0, 0.0, 0.0, 0.0]);
    let err = plan_trajectory(
        robot(),
        &input(vec![wp(home(), Move::Linear), wp(end, Move::Rapid)], limits(), 0.0),
        &[],
    )
    .unwrap_err();
    assert!(matches!(err, TrajectoryError::Unreachable { .. }), "{err}");
    assert_eq!(err.field(), "waypoints[1].pose");
}

// ---------------------------------------------------------------------------
// Time scaling
// ---------------------------------------------------------------------------

fn peak_speed(tr: &Trajectory, piece: usize) -> [f64; 6] {
    let p = &tr.pieces()[piece];
    let mut peak = [0.0_f64; 6];
    for i in 0..=2000 {
        let t = p.t_start + p.duration() * i as f64 / 2000.0;
        let s = state(tr, t);
        for (pk, v) in peak.iter_mut().zip(s.velocity) {
            *pk = pk.max(v.abs());
        }
    }
    peak
}

#[test]
fn time_scale_stretches_one_piece_exactly() {
    let poses = zigzag();
    let mut wps: Vec<Waypoint> = poses[..4].iter().map(|p| wp(*p, Move::Linear)).collect();
    wps.push(wp(poses[0], Move::Rapid));
    wps.push(wp(offset([0.02, 0.0, 0.0, 0.0, 0.0, 0.0]), Move::Linear));
    let inp = input(wps, limits(), 0.01);
    let base = plan(&inp);
    assert_eq!(base.piece_count(), 3, "blended chain, rapid, line");
    for piece in 0..3 {
        let k = 2.5;
        let mut scale = vec![1.0; 3];
        scale[piece] = k;
        let tr = plan_trajectory(robot(), &inp, &scale).unwrap();
        for i in 0..3 {
            let (d0, d1) = (base.pieces()[i].duration(), tr.pieces()[i].duration());
            let f = if i == piece { k } else { 1.0 };
            assert!(close(d1, f * d0, 1e-12), "piece {i}: {d1} vs {f} x {d0}");
        }
        assert_eq!(tr.pieces()[piece].time_scale, k);
        let (p0, p1) = (peak_speed(&base, piece), peak_speed(&tr, piece));
        for c in 0..6 {
            assert!(
                (p1[c] - p0[c] / k).abs() <= 1e-3 * p0[c] + 1e-12,
                "coordinate {c}: peak {} vs {} / {k}",
                p1[c],
                p0[c]
            );
        }
        // Same path: the pose at the same fraction of the piece.
        for f in [0.1, 0.37, 0.8] {
            let a = state(&base, base.pieces()[piece].t_start + f * base.pieces()[piece].duration());
            let b = state(&tr, tr.pieces()[piece].t_start + f * tr.pieces()[piece].duration());
            for c in 0..6 {
                assert!((a.pose[c] - b.pose[c]).abs() <= 1e-9);
                assert!((a.velocity[c] - k * b.velocity[c]).abs() <= 1e-9);
            }
        }
    }
}

#[test]
fn rescaling_a_plan_equals_planning_with_the_scale() {
    let poses = zigzag();
    let mut wps: Vec<Waypoint> = poses[..4].iter().map(|p| wp(*p, Move::Linear)).collect();
    wps.push(wp(poses[0], Move::Rapid));
    let inp = input(wps, limits(), 0.01);
    let base = plan(&inp);
    let scale = [1.7, 3.0];
    let direct = plan_trajectory(robot(), &inp, &scale).unwrap();
    let rescaled = base.with_time_scale(&scale).unwrap();
    assert_eq!(direct.pieces(), rescaled.pieces());
    for t in times(&direct, 200) {
        assert_eq!(state(&direct, t), state(&rescaled, t));
    }
    assert_eq!(base.with_time_scale(&[]).unwrap().duration(), base.duration());
    assert!(base.with_time_scale(&[1.0]).is_err());
}

#[test]
fn bad_time_scales_are_refused() {
    let inp = input(
        vec![wp(home(), Move::Linear), wp(offset([0.01, 0.0, 0.0, 0.0, 0.0, 0.0]), Move::Linear)],
        limits(),
        0.0,
    );
    let e = plan_trajectory(robot(), &inp, &[1.0, 1.0]).unwrap_err();
    assert!(matches!(e, TrajectoryError::TimeScaleCount { expected: 1, got: 2, .. }), "{e}");
    for bad in [0.5, 0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = plan_trajectory(robot(), &inp, &[bad]).unwrap_err();
        assert_eq!(e.field(), "time_scale[0]", "{e}");
    }
}

// ---------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------

fn err(inp: &PathInput) -> TrajectoryError {
    plan_trajectory(robot(), inp, &[]).expect_err("must be refused")
}

#[test]
fn bad_inputs_name_their_field() {
    let a = home();
    let b = offset([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let two = |lim: PathLimits| input(vec![wp(a, Move::Linear), wp(b, Move::Linear)], lim, 0.0);
    // Too few waypoints.
    let e = err(&input(vec![wp(a, Move::Linear)], limits(), 0.0));
    assert!(matches!(e, TrajectoryError::TooFewWaypoints { count: 1, .. }), "{e}");
    assert_eq!(e.field(), "waypoints");
    assert_eq!(err(&input(vec![], limits(), 0.0)).field(), "waypoints");
    // Nothing but coincident waypoints (coincident ones among others are dropped: see
    // `coincident_waypoints_are_dropped_with_a_warning`).
    let e = err(&input(vec![wp(a, Move::Linear), wp(a, Move::Rapid)], limits(), 0.0));
    assert!(matches!(e, TrajectoryError::NoMotion { .. }), "{e}");
    assert_eq!(e.field(), "waypoints");
    // Limits.
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut lim = limits();
        lim.velocity[2] = bad;
        let e = err(&two(lim));
        assert!(matches!(e, TrajectoryError::InvalidLimit { .. }), "{e}");
        assert_eq!(e.field(), "limits.velocity[2]");
        let mut lim = limits();
        lim.acceleration[5] = bad;
        assert_eq!(err(&two(lim)).field(), "limits.acceleration[5]");
        let mut lim = limits();
        lim.jerk = Some([1.0, 1.0, 1.0, bad, 1.0, 1.0]);
        assert_eq!(err(&two(lim)).field(), "limits.jerk[3]");
        let mut lim = limits();
        lim.feed = Some(bad);
        assert_eq!(err(&two(lim)).field(), "limits.feed");
        let mut lim = limits();
        lim.slider_velocity = bad;
        assert_eq!(
            err(&input(vec![wp(a, Move::Linear), wp(b, Move::Rapid)], lim, 0.0)).field(),
            "slider_limits.velocity"
        );
    }
    // Non-finite and absurd numbers.
    let mut p = b;
    p[3] = f64::NAN;
    let e = err(&input(vec![wp(a, Move::Linear), wp(p, Move::Linear)], limits(), 0.0));
    assert!(matches!(e, TrajectoryError::NotFinite { .. }), "{e}");
    assert_eq!(e.field(), "waypoints[1].pose[3]");
    p[3] = 1e300;
    let e = err(&input(vec![wp(a, Move::Linear), wp(p, Move::Linear)], limits(), 0.0));
    assert!(matches!(e, TrajectoryError::OutOfRange { .. }), "{e}");
    let mut lim = limits();
    lim.acceleration[1] = 1e300;
    let e = err(&two(lim));
    assert!(matches!(e, TrajectoryError::OutOfRange { .. }), "{e}");
    assert_eq!(e.field(), "limits.acceleration[1]");
    let e = err(&input(vec![wp(a, Move::Linear), wp(b, Move::Linear)], limits(), -0.1));
    assert_eq!(e.field(), "blend_tolerance");
    assert_eq!(
        err(&input(vec![wp(a, Move::Linear), wp(b, Move::Linear)], limits(), f64::NAN)).field(),
        "blend_tolerance"
    );
}

#[test]
fn bad_arcs_are_refused() {
    let z = PAPER_HOME_Z;
    let a = offset([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let arc = |end: Pose, center: [f64; 3], normal: [f64; 3], turns: u32| {
        input(vec![wp(a, Move::Linear), wp(end, Move::Arc { center, normal, turns })], limits(), 0.0)
    };
    let on = offset([0.0, 0.1, 0.0, 0.0, 0.0, 0.0]);
    // Fine.
    plan(&arc(on, [0.0, 0.0, z], [0.0, 0.0, 1.0], 0));
    // The centre anywhere on the axis.
    plan(&arc(on, [0.0, 0.0, z + 0.3], [0.0, 0.0, -2.0], 0));
    // LinuxCNC's radius rule with the default t = 2 × 0.01 mm × √2 = 28.3 µm on a 100 mm
    // radius: e ≤ t accepted; t < e ≤ 100 t accepted while e ≤ 0.1% of the radius (100 µm);
    // beyond, refused. An accepted arc ends exactly on its end waypoint.
    for (e_r, ok) in [(2.8e-5, true), (9.9e-5, true), (1.01e-4, false), (-1.01e-4, false), (-9.9e-5, true)] {
        let end = offset([0.0, 0.1 + e_r, 0.0, 0.0, 0.0, 0.0]);
        let inp = arc(end, [0.0, 0.0, z], [0.0, 0.0, 1.0], 0);
        if ok {
            let tr = plan(&inp);
            let before = state(&tr, tr.duration() * (1.0 - 1e-9)).pose;
            assert!(norm(&sub(&before, &end)) <= 1e-9, "{e_r}");
        } else {
            let e = err(&inp);
            assert!(matches!(e, TrajectoryError::InvalidArc { .. }), "{e}");
            assert_eq!(e.field(), "waypoints[1]");
        }
    }
    // A waypoint's own tolerance t: with t = 0.1 µm, 20 µm is more than 100 t (refused; the
    // default accepts it); with t = 1 mm, 0.5 mm is at most t (accepted; the default refuses
    // it: more than 0.1% of the radius).
    let mut inp = arc(offset([0.0, 0.1 + 2e-5, 0.0, 0.0, 0.0, 0.0]), [0.0, 0.0, z], [0.0, 0.0, 1.0], 0);
    plan(&inp);
    inp.waypoints[1].radius_tolerance = Some(1e-7);
    assert!(matches!(err(&inp), TrajectoryError::InvalidArc { .. }));
    let mut inp = arc(offset([0.0, 0.1005, 0.0, 0.0, 0.0, 0.0]), [0.0, 0.0, z], [0.0, 0.0, 1.0], 0);
    assert!(matches!(err(&inp), TrajectoryError::InvalidArc { .. }));
    inp.waypoints[1].radius_tolerance = Some(1e-3);
    plan(&inp);
    // Out of the start's plane: a helix (see `helical_arcs_rise_linearly_with_the_angle`).
    plan(&arc(offset([0.0, 0.1, 0.01, 0.0, 0.0, 0.0]), [0.0, 0.0, z], [0.0, 0.0, 1.0], 0));
    // Zero normal, NaN normal, start on the axis.
    assert_eq!(err(&arc(on, [0.0, 0.0, z], [0.0, 0.0, 0.0], 0)).field(), "waypoints[1]");
    assert_eq!(err(&arc(on, [0.0, 0.0, z], [0.0, f64::NAN, 1.0], 0)).field(), "waypoints[1].normal[1]");
    assert_eq!(err(&arc(on, [0.1, 0.0, z], [0.0, 0.0, 1.0], 0)).field(), "waypoints[1]");
    // Start = end with no turn: a zero-length move, dropped, leaving nothing to plan.
    let e = err(&arc(a, [0.0, 0.0, z], [0.0, 0.0, 1.0], 0));
    assert!(matches!(e, TrajectoryError::NoMotion { .. }), "{e}");
}

#[test]
fn random_inputs_never_panic_or_give_nan() {
    // A seeded sweep over wild but finite inputs: each plan either fails with an error or gives
    // a finite trajectory whose states are finite.
    let mut seed = 42_u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut ok = 0;
    for _ in 0..300 {
        let scale = 10f64.powf(rnd() * 12.0 - 9.0);
        let n = 2 + (rnd() * 4.0) as usize;
        let mut wps = Vec::new();
        for i in 0..n {
            let p =
                offset(std::array::from_fn(|_| (rnd() - 0.5) * 0.1 * if rnd() < 0.2 { 0.0 } else { 1.0 }));
            let motion = match (rnd() * 4.0) as usize {
                0 => Move::Rapid,
                1 if i > 0 => {
                    Move::Arc { center: [0.0, 0.0, PAPER_HOME_Z], normal: [0.0, 0.0, 1.0], turns: 1 }
                }
                _ => Move::Linear,
            };
            wps.push(wp(p, motion));
        }
        let mut lim = limits();
        for k in 0..6 {
            lim.velocity[k] = scale * (0.1 + rnd());
            lim.acceleration[k] = 10f64.powf(rnd() * 20.0 - 10.0);
        }
        if rnd() < 0.5 {
            lim.jerk = Some(std::array::from_fn(|_| 10f64.powf(rnd() * 20.0 - 8.0)));
        }
        if rnd() < 0.3 {
            lim.feed = Some(10f64.powf(rnd() * 10.0 - 5.0));
        }
        let tol = if rnd() < 0.5 { 0.0 } else { 10f64.powf(rnd() * 8.0 - 7.0) };
        match plan_trajectory(robot(), &input(wps, lim, tol), &[]) {
            Err(e) => assert!(!e.field().is_empty()),
            Ok(tr) => {
                ok += 1;
                assert!(tr.duration().is_finite() && tr.duration() >= 0.0);
                for i in 0..=50 {
                    let t = tr.duration() * i as f64 / 50.0;
                    if let Ok(s) = tr.state_at(robot(), t) {
                        assert!(
                            s.pose.iter().chain(&s.velocity).chain(&s.acceleration).all(|x| x.is_finite()),
                            "{s:?}"
                        );
                    }
                }
            }
        }
    }
    assert!(ok > 50, "only {ok} plans succeeded");
}

/// Ten waypoints, about 10 s: planning plus 10,000 `state_at` calls. Run with
/// `cargo test --release --test integration trajectory::planning_speed -- --ignored --nocapture`.
#[test]
#[ignore]
fn planning_speed() {
    let mut wps = Vec::new();
    for i in 0..10 {
        let a = i as f64 * 0.9;
        wps.push(wp(
            offset([
                0.08 * a.cos(),
                0.08 * a.sin(),
                0.01 * (i % 3) as f64,
                0.02 * a.sin(),
                0.0,
                0.05 * a.cos(),
            ]),
            Move::Linear,
        ));
    }
    let mut lim = limits();
    lim.velocity = [0.05, 0.05, 0.05, 0.2, 0.2, 0.2];
    lim.acceleration = [0.5, 0.5, 0.5, 1.0, 1.0, 1.0];
    let rapid: Vec<Waypoint> = wps
        .iter()
        .enumerate()
        .map(|(i, w)| wp(w.pose, if i % 3 == 1 { Move::Rapid } else { Move::Linear }))
        .collect();
    for (name, wps, tol) in [
        ("linear, exact stops", &wps, 0.0),
        ("linear, blended", &wps, 0.005),
        ("every third move rapid", &rapid, 0.0),
    ] {
        let inp = input(wps.clone(), lim, tol);
        let n = 200;
        let clock = std::time::Instant::now();
        let mut tr = plan(&inp);
        for _ in 1..n {
            tr = std::hint::black_box(plan(&inp));
        }
        let t_plan = clock.elapsed() / n;
        let clock = std::time::Instant::now();
        let mut acc = 0.0;
        for _ in 0..n {
            let big_t = tr.duration();
            for i in 0..10_000 {
                acc += state(&tr, big_t * i as f64 / 9_999.0).pose[0];
            }
        }
        let t_eval = clock.elapsed() / n;
        std::hint::black_box(acc);
        eprintln!(
            "{name} (tolerance {tol}): duration {:.3} s, plan {t_plan:?}, 10k state_at {t_eval:?}",
            tr.duration()
        );
    }
}
