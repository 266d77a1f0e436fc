//! Blended chains whose moves have different feeds (issue 28, item 2): each line at its own
//! feed, a blend at the smaller of its two moves' feeds, one blended piece never slower than
//! the same waypoints with exact stops, under both timings; and a requested jerk limit that a
//! piece does not keep is named by a `not_jerk_limited` warning, never silent.
//!
//! Expected values are independent of the planner: which feed caps a sample comes from the
//! programmed polyline (distance of the tool point to each programmed line), the tool speed
//! from the analytic trajectory's velocity, the exact-stop reference from a plan with
//! `blend_tolerance` 0 (and, for coordinate timing, the closed-form trapezoids of its lines),
//! jerks from central differences of accelerations.

#![allow(clippy::needless_range_loop)] // index arithmetic over legs and coordinates

use hexaslide::dynamics::DynamicsOptions;
use hexaslide::kinematics::{LinkModel, inverse_kinematics};
use hexaslide::model::{LEGS, PAPER_HOME_Z, Pose, Robot};
use hexaslide::planner::plan::{PlanOptions, plan as plan_full};
use hexaslide::planner::trajectory::{Move, PieceKind, Trajectory, Waypoint};
use hexaslide::planner::types::{PathInput, PathLimits, TimingMode};

use super::trajectory::{close, input, limits, line_limits, trap_t};

fn at(x: f64, y: f64, z: f64) -> Pose {
    [x, y, PAPER_HOME_Z + z, 0.0, 0.0, 0.0]
}

/// Linear moves through `poses`, move `i` (to `poses[i + 1]`) at `feeds[i]`.
fn moves(poses: &[Pose], feeds: &[f64]) -> Vec<Waypoint> {
    let mut out = vec![Waypoint::new(poses[0], Move::Linear)];
    for (p, &f) in poses[1..].iter().zip(feeds) {
        let mut w = Waypoint::new(*p, Move::Linear);
        w.feed = Some(f);
        out.push(w);
    }
    out
}

/// The cases: a 40 mm square after a 2 mm plunge at 0.01 m/s (base z points down: the
/// plunge toward the work is +z), sides at 0.05 m/s; and the square with one slower side.
fn cases() -> Vec<(&'static str, Vec<Pose>, Vec<f64>)> {
    let square = |z: f64| [at(0.04, 0.0, z), at(0.04, 0.04, z), at(0.0, 0.04, z), at(0.0, 0.0, z)];
    let mut plunge = vec![at(0.0, 0.0, -0.002), at(0.0, 0.0, 0.0)];
    plunge.extend(square(0.0));
    let mut slow_side = vec![at(0.0, 0.0, 0.0)];
    slow_side.extend(square(0.0));
    vec![
        ("plunge", plunge, vec![0.01, 0.05, 0.05, 0.05, 0.05]),
        ("slow side", slow_side, vec![0.05, 0.02, 0.05, 0.05]),
    ]
}

fn options(timing: TimingMode) -> PlanOptions {
    PlanOptions {
        timing,
        dynamics: DynamicsOptions { friction: true, ..DynamicsOptions::default() },
        ..PlanOptions::default()
    }
}

fn plan_with(robot: &Robot, inp: &PathInput, timing: TimingMode) -> Trajectory {
    plan_full(robot, inp, &options(timing)).unwrap_or_else(|e| panic!("{timing:?}: {e}")).trajectory
}

/// Distance of the point `c` to the segment `a`–`b` (tool point only) and the arc length of its
/// projection from `a`.
fn to_segment(c: &[f64], a: &Pose, b: &Pose) -> (f64, f64) {
    let d: [f64; 3] = core::array::from_fn(|k| b[k] - a[k]);
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let t = ((0..3).map(|k| (c[k] - a[k]) * d[k]).sum::<f64>() / len).clamp(0.0, len);
    let off = (0..3).map(|k| (c[k] - a[k] - t * d[k] / len).powi(2)).sum::<f64>().sqrt();
    (off, t)
}

/// Checks the tool speed |dC/dt| of `tr` every `period` against the programmed feeds: a sample
/// on programmed line `i` (within 1e-9 m of it) at most `feeds[i]`, a sample off the lines (on
/// a blend) at most the smaller feed of the corner nearest; on the middle of each line (at
/// least `min(5 mm, 30%)` of it from both ends) at least 99.5% of its feed.
fn check_feeds(name: &str, robot: &Robot, tr: &Trajectory, poses: &[Pose], feeds: &[f64], period: f64) {
    let m = feeds.len();
    let mut middle = vec![0_usize; m];
    let n = (tr.duration() / period).ceil() as usize;
    for s in 0..=n {
        let t = (s as f64 * period).min(tr.duration());
        let st = tr.state_at(robot, t).unwrap();
        let v = &st.velocity;
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let near: Vec<(f64, f64)> = (0..m).map(|i| to_segment(&st.pose, &poses[i], &poses[i + 1])).collect();
        let (i, &(off, along)) =
            near.iter().enumerate().min_by(|a, b| a.1.0.total_cmp(&b.1.0)).expect("a segment");
        let cap = if off <= 1e-9 {
            feeds[i]
        } else {
            // The nearest interior corner.
            let c = (1..m)
                .min_by(|&a, &b| {
                    let d = |c: usize| (0..3).map(|k| (st.pose[k] - poses[c][k]).powi(2)).sum::<f64>();
                    d(a).total_cmp(&d(b))
                })
                .expect("a corner");
            feeds[c - 1].min(feeds[c])
        };
        assert!(speed <= cap * (1.0 + 1e-6), "{name}: t {t}: tool speed {speed} above the feed {cap}");
        let len = to_segment(&poses[i + 1], &poses[i], &poses[i + 1]).1;
        let margin = (0.005_f64).min(0.3 * len);
        if off <= 1e-9 && along >= margin && along <= len - margin {
            middle[i] += 1;
            assert!(
                speed >= cap * (1.0 - 5e-3),
                "{name}: t {t}: tool speed {speed} on the middle of move {} below its feed {cap}",
                i + 1
            );
        }
    }
    assert!(middle.iter().all(|&c| c >= 20), "{name}: samples on the middles {middle:?}");
}

#[test]
fn a_blended_chain_keeps_each_moves_feed_under_both_timings() {
    let robot = Robot::paper();
    for timing in [TimingMode::Coordinate, TimingMode::Machine] {
        // Machine timing with the coordinate accelerations as extra limits: at the paper
        // machine's own slider acceleration an exact stop costs about 2 ms, less than the
        // slow side's blends lose by running at the smaller feed over their whole arc (about
        // 15 ms each), so that chain would rightly be planned with exact stops.
        let lim = match timing {
            TimingMode::Coordinate => limits(),
            TimingMode::Machine => PathLimits {
                velocity: limits().velocity,
                acceleration: limits().acceleration,
                ..PathLimits::machine(&robot)
            },
        };
        for (case, poses, feeds) in cases() {
            let name = format!("{case}, {timing:?}");
            let wps = moves(&poses, &feeds);
            let tr = plan_with(&robot, &input(wps.clone(), lim, 0.0005), timing);
            let kinds: Vec<_> =
                tr.pieces().iter().map(|p| (p.kind, p.first_waypoint, p.last_waypoint)).collect();
            assert_eq!(kinds, vec![(PieceKind::Blended, 0, poses.len() - 1)], "{name}");
            check_feeds(&name, &robot, &tr, &poses, &feeds, 2e-4);
            // Never slower than the same waypoints with exact stops.
            let exact = plan_with(&robot, &input(wps, lim, 0.0), timing);
            assert!(exact.pieces().iter().all(|p| p.kind == PieceKind::Linear), "{name}");
            assert!(
                tr.duration() <= exact.duration(),
                "{name}: blended {} vs exact stops {}",
                tr.duration(),
                exact.duration()
            );
            if timing == TimingMode::Coordinate {
                // The exact stops are the closed-form trapezoids of the lines at their feeds.
                let closed: f64 = poses
                    .windows(2)
                    .zip(&feeds)
                    .map(|(w, &f)| {
                        let delta: Pose = core::array::from_fn(|k| w[1][k] - w[0][k]);
                        let (v, a, _) = line_limits(&delta, &PathLimits { feed: Some(f), ..lim });
                        trap_t(1.0, v, a)
                    })
                    .sum();
                assert!(close(exact.duration(), closed, 1e-12), "{name}: {} vs {closed}", exact.duration());
            }
        }
    }
}

/// Largest |d/dt| of `f` by central differences at step `h` over `[t0, t1]`.
fn peak_rate<const N: usize>(t0: f64, t1: f64, h: f64, f: impl Fn(f64) -> [f64; N]) -> [f64; N] {
    let n = ((t1 - t0) / h) as usize;
    let mut worst = [0.0_f64; N];
    for k in 1..n {
        let t = t0 + k as f64 * h;
        let (a0, a1) = (f(t - h), f(t + h));
        for i in 0..N {
            worst[i] = worst[i].max(((a1[i] - a0[i]) / (2.0 * h)).abs());
        }
    }
    worst
}

/// The slider accelerations of `tr` at `t`.
fn slider_acc(robot: &Robot, tr: &Trajectory, t: f64) -> [f64; LEGS] {
    let st = tr.state_at(robot, t).unwrap();
    inverse_kinematics(robot, &st, LinkModel::Slender).unwrap().lambda_ddot()
}

#[test]
fn a_jerk_limit_a_piece_does_not_keep_is_a_warning_naming_it() {
    let robot = Robot::paper();
    let (_, poses, feeds) = cases().remove(0);
    let mut lim = limits();
    let jerk = [40.0, 30.0, 36.0, 60.0, 50.0, 80.0];
    lim.jerk = Some(jerk);
    // The plunge ends in an exact stop (a linear piece, jerk-limited), the square is blended,
    // then a rapid move back up.
    let mut wps = moves(&poses, &feeds);
    wps[1].blend_tolerance = Some(0.0);
    wps.push(Waypoint::new(at(0.02, 0.02, -0.01), Move::Rapid));
    let last = wps.len() - 1;
    let warnings = |inp: &PathInput| {
        let p = plan_full(&robot, inp, &options(TimingMode::Coordinate)).unwrap();
        let w: Vec<_> =
            p.trajectory.warnings().iter().map(|w| (w.code, w.field.clone(), w.message.clone())).collect();
        (p.trajectory, w)
    };
    let (tr, w) = warnings(&input(wps.clone(), lim, 0.0005));
    let kinds: Vec<_> = tr.pieces().iter().map(|p| (p.kind, p.jerk_limited)).collect();
    assert_eq!(
        kinds,
        vec![(PieceKind::Linear, true), (PieceKind::Blended, false), (PieceKind::Rapid, false)]
    );
    assert_eq!(w.len(), 2, "{w:?}");
    assert_eq!((w[0].0, w[0].1.as_str()), ("not_jerk_limited", "waypoints[5]"));
    assert!(w[0].2.contains("waypoints[1..5]") && w[0].2.contains("blend_tolerance 0"), "{}", w[0].2);
    assert!(w[0].2.contains("slider_limits.jerk"), "{}", w[0].2);
    assert_eq!((w[1].0, w[1].1.as_str()), ("not_jerk_limited", format!("waypoints[{last}]").as_str()));
    assert!(w[1].2.contains("slider_limits.jerk"), "{}", w[1].2);
    // The jerk-limited line keeps the coordinate jerk limits (central differences of the pose
    // accelerations over its piece).
    let line = &tr.pieces()[0];
    let worst = peak_rate(line.t_start, line.t_end, 1e-5, |t| tr.state_at(&robot, t).unwrap().acceleration);
    assert!((0..6).all(|c| worst[c] <= jerk[c] * (1.0 + 1e-3)), "pose jerk {worst:?} over {jerk:?}");
    assert!(worst[2] >= 0.9 * jerk[2], "the plunge never comes near its jerk limit: {worst:?}");

    // With a slider jerk limit the rapid move is jerk-limited: only the blended chain warns,
    // and the rapid's slider jerk is kept.
    let slider_jerk = 200.0;
    let mut with_slider = lim;
    with_slider.slider_jerk = Some(slider_jerk);
    let (tr, w) = warnings(&input(wps.clone(), with_slider, 0.0005));
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].1, "waypoints[5]");
    let rapid = tr.pieces()[2].clone();
    assert!(rapid.kind == PieceKind::Rapid && rapid.jerk_limited);
    let worst = peak_rate(rapid.t_start, rapid.t_end, 1e-4, |t| slider_acc(&robot, &tr, t))
        .into_iter()
        .fold(0.0, f64::max);
    assert!(worst <= slider_jerk * (1.0 + 2e-3), "rapid slider jerk {worst} over {slider_jerk}");
    assert!(worst >= 0.5 * slider_jerk, "the rapid never comes near its slider jerk limit ({worst})");

    // Exact stops everywhere: every piece jerk-limited, no warning; no jerk limit: no warning.
    let (tr, w) = warnings(&input(wps[..=5].to_vec(), lim, 0.0));
    assert!(w.is_empty(), "{w:?}");
    assert!(tr.pieces().iter().all(|p| p.jerk_limited && p.kind == PieceKind::Linear));
    let (_, w) = warnings(&input(wps.clone(), limits(), 0.0005));
    assert!(w.is_empty(), "{w:?}");
}

/// Under machine timing with a slider jerk limit a blended chain is jerk-limited (one set of
/// bounds for the whole piece): its feeds are still kept move by move, and the slider jerk
/// holds; no warning.
#[test]
fn machine_jerk_timing_keeps_each_moves_feed() {
    let robot = Robot::paper();
    let jerk = 200.0;
    // A gentle corner too: there a blend would be fast enough to beat the exact stops if the
    // moves' feeds were ignored.
    let gentle = (
        "gentle corner",
        vec![at(0.0, 0.0, 0.0), at(0.04, 0.0, 0.0), at(0.08, 0.015, 0.0)],
        vec![0.01, 0.05],
    );
    for (case, poses, feeds) in cases().into_iter().chain([gentle]) {
        let mut lim = PathLimits::machine(&robot);
        lim.slider_jerk = Some(jerk);
        let p = plan_full(&robot, &input(moves(&poses, &feeds), lim, 0.0005), &options(TimingMode::Machine))
            .unwrap_or_else(|e| panic!("{case}: {e}"));
        let tr = &p.trajectory;
        assert!(p.checks.ok, "{case}: {:?}", p.checks.violations);
        assert!(tr.warnings().is_empty(), "{case}: {:?}", tr.warnings());
        assert!(tr.pieces().iter().all(|p| p.jerk_limited), "{case}");
        // Every sample within its move's feed (a blend: the smaller of its two).
        let m = feeds.len();
        let n = (tr.duration() / 2e-4) as usize;
        for s in 0..=n {
            let t = s as f64 * 2e-4;
            let st = tr.state_at(&robot, t).unwrap();
            let v = &st.velocity;
            let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let near: Vec<(f64, f64)> =
                (0..m).map(|i| to_segment(&st.pose, &poses[i], &poses[i + 1])).collect();
            let i = (0..m).min_by(|&a, &b| near[a].0.total_cmp(&near[b].0)).unwrap();
            let cap = if near[i].0 <= 1e-9 {
                feeds[i]
            } else {
                let j = if i + 1 < m && (i == 0 || near[i + 1].0 <= near[i - 1].0) { i + 1 } else { i - 1 };
                feeds[i].min(feeds[j])
            };
            assert!(speed <= cap * (1.0 + 1e-6), "{case}: t {t}: tool speed {speed} above the feed {cap}");
        }
        let worst = peak_rate(0.0, tr.duration(), 1e-4, |t| slider_acc(&robot, tr, t));
        assert!(worst.iter().all(|&j| j <= jerk * (1.0 + 2e-3)), "{case}: slider jerk {worst:?} over {jerk}");
    }
}

/// The phase table says what the profile does: a feed move from rest under machine timing (the
/// pocket program's plunge: 5 mm/s, reached within a millisecond or two) starts with an
/// `accelerate` phase that ends where the tool is at its feed, then cruises at it; never a
/// `cruise` from rest. Speeds from the analytic trajectory's velocity.
#[test]
fn a_feed_move_from_rest_starts_with_its_acceleration_phase() {
    use hexaslide::planner::trajectory::PhaseKind;
    let robot = Robot::paper();
    let feed = 0.005;
    let input = PathInput {
        waypoints: moves(&[at(0.0, 0.0, 0.0), at(0.0, 0.0, 0.006), at(0.02, 0.0, 0.006)], &[feed, 0.01]),
        limits: PathLimits::machine(&robot),
        blend_tolerance: 1e-5,
    };
    let opts = PlanOptions { timing: TimingMode::Machine, ..PlanOptions::default() };
    let p = plan_full(&robot, &input, &opts).unwrap();
    let piece = &p.trajectory.pieces()[0];
    let speed = |t: f64| {
        let v = p.trajectory.state_at(&robot, t).unwrap().velocity;
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    };
    let first = piece.phases[0];
    assert_eq!(first.kind, PhaseKind::Accelerate, "{:?}", piece.phases);
    assert!(first.t_end - first.t_start < 0.01, "{first:?}");
    let cruise = piece.phases.iter().find(|ph| ph.kind == PhaseKind::Cruise).expect("a cruise");
    assert!(cruise.t_start >= first.t_end - 1e-12);
    assert!(speed(cruise.t_start) >= 0.95 * feed, "{} at {}", speed(cruise.t_start), cruise.t_start);
    let mid = 0.5 * (cruise.t_start + cruise.t_end);
    assert!((speed(mid) - feed).abs() <= 0.01 * feed, "{} at {mid}", speed(mid));
}
