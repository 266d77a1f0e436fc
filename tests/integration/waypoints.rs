//! Per-waypoint options of the planner (issue 9, items 9 and 10): feed, corner tolerance and
//! dwell per waypoint, coincident waypoints dropped with a warning, helical arcs, the corner
//! tolerance as the largest distance from the programmed polyline.
//!
//! Expected values come from closed forms computed here (trapezoid durations, the helix written
//! out, the blend's deviation r (1 − cos(α/2)) from its radius), and from plans of equivalent
//! inputs without the option (a dwell adds exactly its time; a dropped waypoint changes
//! nothing else).

use std::f64::consts::PI;

use hexaslide::model::{Pose, Robot};
use hexaslide::planner::plan::{PlanOptions, plan as plan_full};
use hexaslide::planner::trajectory::{Move, PhaseKind, PieceKind, TrajectoryError, plan_trajectory};
use hexaslide::planner::types::{PathLimits, TimingMode};

use super::trajectory::{
    close, dist_to_ref, home, input, limits, line_limits, norm, offset, plan, reference_path, robot, state,
    sub, times, trap_t, wp,
};

/// Duration of a coordinate-timed line from `a` to `b` under `lim` (closed form).
fn line_time(a: &Pose, b: &Pose, lim: &PathLimits) -> f64 {
    let delta: Pose = core::array::from_fn(|k| b[k] - a[k]);
    let (v, acc, _) = line_limits(&delta, lim);
    trap_t(1.0, v, acc)
}

/// Speed of the tool point C at `t`.
fn tool_speed(tr: &hexaslide::planner::trajectory::Trajectory, t: f64) -> f64 {
    let v = state(tr, t).velocity;
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn coincident_waypoints_are_dropped_with_a_warning_and_their_dwell_kept() {
    let (a, b, c) =
        (home(), offset([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]), offset([0.05, 0.04, 0.0, 0.0, 0.0, 0.1]));
    let mut dup = wp(b, Move::Rapid);
    dup.dwell = 0.25;
    let inp = input(vec![wp(a, Move::Linear), wp(b, Move::Linear), dup, wp(c, Move::Linear)], limits(), 0.0);
    let tr = plan(&inp);
    let w = tr.warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!((w[0].code, w[0].field.as_str()), ("duplicate_waypoint", "waypoints[2]"));
    assert!(w[0].message.contains("waypoints[1]") && w[0].message.contains("0.25"), "{}", w[0].message);
    // The pieces name the input's waypoints: line 0 -> 1, the dwell at 1, line 1 -> 3.
    let p = tr.pieces();
    let layout: Vec<_> = p.iter().map(|p| (p.kind, p.first_waypoint, p.last_waypoint)).collect();
    assert_eq!(layout, vec![(PieceKind::Linear, 0, 1), (PieceKind::Dwell, 1, 1), (PieceKind::Linear, 1, 3)]);
    let lim = limits();
    let expect = line_time(&a, &b, &lim) + 0.25 + line_time(&b, &c, &lim);
    assert!(close(tr.duration(), expect, 1e-12), "{} vs {expect}", tr.duration());
    // A chain of coincident waypoints collapses onto the first.
    let inp = input(
        vec![wp(a, Move::Linear), wp(a, Move::Linear), wp(a, Move::Rapid), wp(b, Move::Linear)],
        lim,
        0.0,
    );
    let tr = plan(&inp);
    assert_eq!(tr.warnings().len(), 2);
    assert!(tr.warnings().iter().all(|w| w.message.contains("waypoints[0]")));
    assert!(close(tr.duration(), line_time(&a, &b, &lim), 1e-12));
}

#[test]
fn a_dwell_rests_at_its_waypoint_and_ends_a_blended_chain() {
    let poses = [
        home(),
        offset([0.04, 0.0, 0.0, 0.0, 0.0, 0.0]),
        offset([0.04, 0.04, 0.0, 0.0, 0.0, 0.0]),
        offset([0.0, 0.04, 0.0, 0.0, 0.0, 0.0]),
        offset([0.0, 0.08, 0.01, 0.0, 0.0, 0.0]),
    ];
    let lim = limits();
    let mut wps: Vec<_> = poses.iter().map(|p| wp(*p, Move::Linear)).collect();
    wps[0].dwell = 0.1;
    wps[2].dwell = 0.5;
    let tr = plan(&input(wps.clone(), lim, 0.002));
    let kinds: Vec<_> = tr.pieces().iter().map(|p| (p.kind, p.first_waypoint, p.last_waypoint)).collect();
    assert_eq!(
        kinds,
        vec![
            (PieceKind::Dwell, 0, 0),
            (PieceKind::Blended, 0, 2),
            (PieceKind::Dwell, 2, 2),
            (PieceKind::Blended, 2, 4)
        ]
    );
    // At rest at the waypoint for the whole dwell, one "dwell" phase without a binding.
    let d = &tr.pieces()[2];
    assert!(close(d.duration(), 0.5, 1e-12));
    assert_eq!(d.phases.len(), 1);
    assert_eq!((d.phases[0].kind, d.phases[0].binding), (PhaseKind::Dwell, None));
    for i in 0..=10 {
        let s = state(&tr, d.t_start + 0.05 * i as f64);
        assert_eq!(s.pose, poses[2]);
        assert!(s.velocity.iter().chain(&s.acceleration).all(|&x| x == 0.0));
    }
    // The same path with exact stops where the dwells are, plus the dwell times.
    let first = plan(&input(wps[0..=2].iter().map(|w| wp(w.pose, Move::Linear)).collect(), lim, 0.002));
    let second = plan(&input(wps[2..].iter().map(|w| wp(w.pose, Move::Linear)).collect(), lim, 0.002));
    let expect = 0.1 + first.duration() + 0.5 + second.duration();
    assert!(close(tr.duration(), expect, 1e-12), "{} vs {expect}", tr.duration());
    // A dwell is never stretched: time_scale of its piece is ignored.
    let scaled = tr.with_time_scale(&[3.0, 1.0, 3.0, 1.0]).unwrap();
    assert!(close(scaled.pieces()[2].duration(), 0.5, 1e-12));
    assert!(close(scaled.pieces()[0].duration(), 0.1, 1e-12));
    // A dwell alone is a plan.
    let mut only = wp(poses[0], Move::Linear);
    only.dwell = 1.5;
    let tr = plan(&input(vec![wp(poses[0], Move::Linear), only], lim, 0.0));
    assert!(close(tr.duration(), 1.5, 1e-12));
    assert_eq!(tr.warnings().len(), 1);
}

#[test]
fn a_waypoint_feed_caps_its_own_move_under_both_timings() {
    let (a, b, c) = (home(), offset([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]), offset([0.1, 0.1, 0.0, 0.0, 0.0, 0.0]));
    let mut lim = limits();
    lim.feed = Some(0.15);
    let mut slow = wp(c, Move::Linear);
    slow.feed = Some(0.02);
    let inp = input(vec![wp(a, Move::Linear), wp(b, Move::Linear), slow], lim, 0.0);
    let tr = plan(&inp);
    // Coordinate timing: closed forms, the first move at the path's feed, the second at its own.
    let second = PathLimits { feed: Some(0.02), ..lim };
    let expect = line_time(&a, &b, &lim) + line_time(&b, &c, &second);
    assert!(close(tr.duration(), expect, 1e-12), "{} vs {expect}", tr.duration());
    let split = tr.pieces()[0].t_end;
    let peak = |tr: &hexaslide::planner::trajectory::Trajectory, from: f64, to: f64| {
        times(tr, 4000).filter(|&t| t > from && t < to).map(|t| tool_speed(tr, t)).fold(0.0, f64::max)
    };
    assert!(close(peak(&tr, 0.0, split), 0.15, 1e-3));
    assert!(close(peak(&tr, split, tr.duration()), 0.02, 1e-3));
    // Machine timing: the feed bounds C's speed on its move only.
    let robot = Robot::paper();
    let mut inp_m = inp.clone();
    inp_m.limits = PathLimits { feed: Some(0.15), ..PathLimits::machine(&robot) };
    let opts = PlanOptions { timing: TimingMode::Machine, ..PlanOptions::default() };
    let p = plan_full(&robot, &inp_m, &opts).unwrap();
    assert!(p.checks.ok);
    let tr = &p.trajectory;
    let split = tr.pieces()[0].t_end;
    assert!(peak(tr, 0.0, split) <= 0.15 * (1.0 + 1e-6) && peak(tr, 0.0, split) > 0.14);
    let second = peak(tr, split, tr.duration());
    assert!(second <= 0.02 * (1.0 + 1e-6) && second > 0.0199, "{second}");
    // In a blended chain, each move's lines keep its feed and a blend takes the smaller (with
    // 0.02 m/s the blend is slower than the exact stop, which is then planned: take 0.1).
    let mut inp_b = inp.clone();
    inp_b.blend_tolerance = 0.001;
    inp_b.waypoints[2].feed = Some(0.1);
    let tr = plan(&inp_b);
    assert_eq!(tr.piece_count(), 1);
    for t in times(&tr, 20_000) {
        let s = state(&tr, t);
        let cap = if s.pose[1] > 1e-9 { 0.1 } else { 0.15 };
        assert!(tool_speed(&tr, t) <= cap * (1.0 + 1e-9), "t {t}: {} above {cap}", tool_speed(&tr, t));
    }
}

#[test]
fn a_waypoint_corner_tolerance_overrides_the_paths() {
    let poses = [
        home(),
        offset([0.04, 0.0, 0.0, 0.0, 0.0, 0.0]),
        offset([0.04, 0.04, 0.0, 0.0, 0.0, 0.0]),
        offset([0.0, 0.04, 0.0, 0.0, 0.0, 0.0]),
    ];
    let kinds = |path_tol: f64, own: Option<(usize, f64)>| {
        let mut wps: Vec<_> = poses.iter().map(|p| wp(*p, Move::Linear)).collect();
        if let Some((i, t)) = own {
            wps[i].blend_tolerance = Some(t);
        }
        plan(&input(wps, limits(), path_tol))
            .pieces()
            .iter()
            .map(|p| (p.kind, p.first_waypoint, p.last_waypoint))
            .collect::<Vec<_>>()
    };
    use PieceKind::{Blended, Linear};
    assert_eq!(kinds(0.0, Some((2, 0.001))), vec![(Linear, 0, 1), (Blended, 1, 3)]);
    assert_eq!(kinds(0.001, Some((1, 0.0))), vec![(Linear, 0, 1), (Blended, 1, 3)]);
    assert_eq!(kinds(0.001, None), vec![(Blended, 0, 3)]);
    // Each corner within its own tolerance of the polyline.
    let mut wps: Vec<_> = poses.iter().map(|p| wp(*p, Move::Linear)).collect();
    wps[2].blend_tolerance = Some(0.0005);
    let tr = plan(&input(wps, limits(), 0.002));
    let polyline = reference_path(&poses, 0.0);
    let mut worst = [0.0_f64; 2];
    for t in times(&tr, 40_000) {
        let p = state(&tr, t).pose;
        let near = if norm(&sub(&p, &poses[1])) < norm(&sub(&p, &poses[2])) { 0 } else { 1 };
        worst[near] = worst[near].max(dist_to_ref(&polyline, &p));
    }
    // The deviation reaches the tolerance at each corner (the blends are as large as allowed;
    // sampling misses the very top by up to 1e-3), and never exceeds it.
    assert!(worst[0] <= 0.002 * (1.0 + 1e-9) && worst[0] >= 0.002 * (1.0 - 1e-3), "{worst:?}");
    assert!(worst[1] <= 0.0005 * (1.0 + 1e-9) && worst[1] >= 0.0005 * (1.0 - 1e-3), "{worst:?}");
}

#[test]
fn the_corner_tolerance_is_the_largest_distance_from_the_polyline() {
    // Corners of 30°, 90° and 150° with long lines: the blend of radius r deviates from the
    // polyline by r (1 − cos(α/2)) = δ at its middle, and leaves the lines at r tan(α/2) from
    // the corner.
    for deg in [30.0_f64, 90.0, 150.0] {
        let alpha = deg.to_radians();
        let tol = 0.001;
        let (a, b) = (home(), offset([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]));
        let c = offset([0.1 + 0.1 * alpha.cos(), 0.1 * alpha.sin(), 0.0, 0.0, 0.0, 0.0]);
        let tr =
            plan(&input(vec![wp(a, Move::Linear), wp(b, Move::Linear), wp(c, Move::Linear)], limits(), tol));
        let polyline = reference_path(&[a, b, c], 0.0);
        let (mut worst, mut farthest_off, mut nearest) = (0.0_f64, 0.0_f64, f64::INFINITY);
        for t in times(&tr, 200_000) {
            let p = state(&tr, t).pose;
            let d = dist_to_ref(&polyline, &p);
            let from_corner = norm(&sub(&p, &b));
            worst = worst.max(d);
            nearest = nearest.min(from_corner);
            if d > 1e-10 {
                farthest_off = farthest_off.max(from_corner);
            }
        }
        let r = tol / (1.0 - (alpha / 2.0).cos());
        let ell = r * (alpha / 2.0).tan();
        assert!(
            worst <= tol * (1.0 + 1e-9) && worst >= tol * (1.0 - 2e-4),
            "{deg}°: largest deviation {worst}"
        );
        // The blend leaves the lines at ℓ from the corner: within the arc length √(2 r 1e-10)
        // over which it stays within the 1e-10 threshold of the line.
        let slack = 2.0 * (2.0 * r * 1e-10).sqrt();
        assert!((farthest_off - ell).abs() <= slack, "{deg}°: {farthest_off} vs {ell}");
        // The corner point itself is cut by r (1/cos(α/2) − 1), more than δ.
        let cut = r * (1.0 / (alpha / 2.0).cos() - 1.0);
        assert!(close(nearest, cut, 1e-6), "{deg}°: {nearest} from the corner vs {cut}");
    }
}

#[test]
fn helical_arcs_rise_linearly_with_the_turning_angle() {
    // Three quarters of a turn of radius 50 mm about the home axis, rising 12 mm, tilting.
    let z0 = home()[2];
    let a = offset([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let b = offset([0.0, -0.05, 0.012, 0.0, 0.05, 0.0]);
    let arc = Move::Arc { center: [0.0, 0.0, z0], normal: [0.0, 0.0, 1.0], turns: 0 };
    let tr = plan(&input(vec![wp(a, Move::Linear), wp(b, arc)], limits(), 0.0));
    let sweep = 1.5 * PI;
    let mut last = -1.0;
    for t in times(&tr, 2000) {
        let p = state(&tr, t).pose;
        let radius = (p[0] * p[0] + p[1] * p[1]).sqrt();
        assert!((radius - 0.05).abs() <= 1e-12, "t {t}: radius {radius}");
        let mut th = p[1].atan2(p[0]);
        if th < -1e-9 {
            th += 2.0 * PI;
        }
        let th = th.min(sweep);
        assert!(th >= last - 1e-12, "the angle goes backwards");
        last = th;
        let frac = th / sweep;
        assert!((p[2] - (z0 + 0.012 * frac)).abs() <= 1e-11, "t {t}: z {} at {frac}", p[2]);
        assert!((p[4] - 0.05 * frac).abs() <= 1e-11);
    }
    let end = state(&tr, tr.duration()).pose;
    assert!(norm(&sub(&end, &b)) <= 1e-15);
    // A full helical turn: start and end over each other, one turn.
    let up = offset([0.05, 0.0, 0.01, 0.0, 0.0, 0.0]);
    let full = Move::Arc { center: [0.0, 0.0, z0], normal: [0.0, 0.0, 1.0], turns: 1 };
    let tr = plan(&input(vec![wp(a, Move::Linear), wp(up, full)], limits(), 0.0));
    let half = state(&tr, tr.duration() / 2.0).pose;
    assert!((half[0] + 0.05).abs() < 1e-9 && (half[2] - (z0 + 0.005)).abs() < 1e-9, "{half:?}");
    // Without turns it is refused: no angle to sweep.
    let none = Move::Arc { center: [0.0, 0.0, z0], normal: [0.0, 0.0, 1.0], turns: 0 };
    let e = plan_trajectory(robot(), &input(vec![wp(a, Move::Linear), wp(up, none)], limits(), 0.0), &[])
        .unwrap_err();
    assert!(matches!(e, TrajectoryError::InvalidArc { .. }), "{e}");
}

#[test]
fn misplaced_or_bad_waypoint_options_name_their_field() {
    let (a, b) = (home(), offset([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]));
    let err = |first: hexaslide::planner::trajectory::Waypoint,
               second: hexaslide::planner::trajectory::Waypoint| {
        plan_trajectory(robot(), &input(vec![first, second], limits(), 0.0), &[])
            .unwrap_err()
            .field()
            .to_string()
    };
    let with = |m: Move, f: &dyn Fn(&mut hexaslide::planner::trajectory::Waypoint)| {
        let mut w = wp(b, m);
        f(&mut w);
        w
    };
    let lin = wp(a, Move::Linear);
    assert_eq!(err(lin, with(Move::Linear, &|w| w.feed = Some(0.0))), "waypoints[1].feed");
    assert_eq!(err(lin, with(Move::Linear, &|w| w.feed = Some(f64::NAN))), "waypoints[1].feed");
    assert_eq!(err(lin, with(Move::Rapid, &|w| w.feed = Some(0.1))), "waypoints[1].feed");
    let mut first = lin;
    first.feed = Some(0.1);
    assert_eq!(err(first, wp(b, Move::Linear)), "waypoints[0].feed");
    assert_eq!(err(lin, with(Move::Linear, &|w| w.dwell = -1.0)), "waypoints[1].dwell");
    assert_eq!(err(lin, with(Move::Linear, &|w| w.dwell = f64::INFINITY)), "waypoints[1].dwell");
    assert_eq!(err(lin, with(Move::Linear, &|w| w.dwell = 2e6)), "waypoints[1].dwell");
    assert_eq!(
        err(lin, with(Move::Linear, &|w| w.blend_tolerance = Some(-1e-3))),
        "waypoints[1].blend_tolerance"
    );
    assert_eq!(
        err(
            lin,
            with(Move::Linear, &|w| {
                w.dwell = 1.0;
                w.blend_tolerance = Some(1e-3);
            })
        ),
        "waypoints[1].blend_tolerance"
    );
    assert_eq!(
        err(lin, with(Move::Linear, &|w| w.radius_tolerance = Some(1e-3))),
        "waypoints[1].radius_tolerance"
    );
    let arc = Move::Arc { center: [0.0, 0.0, home()[2]], normal: [0.0, 0.0, 1.0], turns: 0 };
    assert_eq!(err(lin, with(arc, &|w| w.radius_tolerance = Some(0.0))), "waypoints[1].radius_tolerance");
}
