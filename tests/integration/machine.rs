//! Machine timing (`timing: machine`): time-optimal along the path under the sliders' speed,
//! acceleration and force limits. Expected values come from the inverse dynamics called
//! directly, closed-form bounds, uniform time scaling (bisection on the stretch with the full
//! checks) and a second TOPP method written here (numerical integration of the phase plane on
//! a fine grid, its admissible accelerations found from IK + ID calls, not from rows).

#![allow(clippy::needless_range_loop)] // index arithmetic over the six legs

use hexaslide::dynamics::{DynamicsOptions, inverse_dynamics};
use hexaslide::kinematics::{LinkModel, inverse_kinematics, inverse_kinematics_position};
use hexaslide::model::{LEGS, PAPER_HOME_Z, Pose, Robot};
use hexaslide::planner::blend::build_blended_path;
use hexaslide::planner::geometry::PathGeom;
use hexaslide::planner::path::{ArcPath, ArcSpec};
use hexaslide::planner::plan::{PlanError, PlanOptions, ViolationPolicy, plan, sample_trajectory};
use hexaslide::planner::profile::Limit;
use hexaslide::planner::timing::machine::{MachineModel, path_rows};
use hexaslide::planner::trajectory::{
    LimitSource, Move, PathInput, PathLimits, PhaseKind, TrajectoryError, Waypoint,
};
use hexaslide::planner::types::{DEFAULT_RADIUS_TOLERANCE, TimingMode};
use rand::{Rng, SeedableRng};

const ZH: f64 = PAPER_HOME_Z;

fn at(x: f64, y: f64, z: f64) -> Pose {
    [x, y, z, 0.0, 0.0, 0.0]
}

fn lines(poses: &[Pose], blend: f64) -> PathInput {
    PathInput {
        waypoints: poses.iter().map(|&pose| Waypoint::new(pose, Move::Linear)).collect(),
        limits: PathLimits::machine(&Robot::paper()),
        blend_tolerance: blend,
    }
}

fn machine(friction: bool) -> PlanOptions {
    PlanOptions {
        timing: TimingMode::Machine,
        dynamics: DynamicsOptions { friction, ..DynamicsOptions::default() },
        ..PlanOptions::default()
    }
}

fn arc_input() -> PathInput {
    // A half circle of 60 mm radius about the home axis, tilting 0.1 rad in psi on the way.
    let a = [0.06, 0.0, ZH, 0.0, 0.0, 0.0];
    let b = [-0.06, 0.0, ZH, 0.1, 0.0, 0.0];
    PathInput {
        waypoints: vec![
            Waypoint::new(a, Move::Linear),
            Waypoint {
                pose: b,
                motion: Move::Arc { center: [0.0, 0.0, ZH], normal: [0.0, 0.0, 1.0], turns: 0 },
                ..Default::default()
            },
        ],
        limits: PathLimits::machine(&Robot::paper()),
        blend_tolerance: 0.0,
    }
}

/// The test paths: lines in several directions, a vertical move, an orientation change, an arc
/// and a blended square.
fn test_paths() -> Vec<(&'static str, PathInput)> {
    let mut square = lines(
        &[at(-0.04, -0.04, 0.93), at(0.04, -0.04, 0.93), at(0.04, 0.04, 0.93), at(-0.04, 0.04, 0.93)],
        0.01,
    );
    square.limits.feed = Some(1.0);
    vec![
        ("line x", lines(&[at(0.0, 0.0, ZH), at(0.1, 0.0, ZH)], 0.0)),
        ("line xy", lines(&[at(-0.05, 0.02, ZH), at(0.06, -0.04, ZH + 0.02)], 0.0)),
        ("vertical", lines(&[at(0.0, 0.0, 0.88), at(0.0, 0.0, 1.03)], 0.0)),
        ("tilt", lines(&[at(0.0, 0.0, ZH), [0.0, 0.0, ZH, 0.0, 0.15, 0.2]], 0.0)),
        ("arc", arc_input()),
        ("blended square", square),
    ]
}

/// The decomposition τ = A s̈ + B ṡ² + C and λ̈ = λ' s̈ + λ'' ṡ² against the inverse dynamics
/// and kinematics called on the pose state of random (s, ṡ, s̈), friction off, on a line, an
/// arc and a blended chain, both link models.
#[test]
fn force_decomposition_matches_the_inverse_dynamics() {
    let robot = Robot::paper();
    // A helix: the end 10 mm above the start's plane, 20 µm off its radius.
    let arc = ArcPath::new(&ArcSpec {
        start: [0.06, 0.0, ZH, 0.0, 0.0, 0.0],
        end: [-0.06002, 0.0, ZH + 0.01, 0.1, -0.05, 0.2],
        center: [0.0, 0.0, ZH],
        normal: [0.0, 0.0, 1.0],
        turns: 0,
        radius_tolerance: DEFAULT_RADIUS_TOLERANCE,
    })
    .unwrap();
    let geoms = [
        PathGeom::line(&at(-0.05, 0.03, ZH - 0.02), &[0.07, -0.02, ZH + 0.03, 0.1, -0.2, 0.15]),
        PathGeom::Arc(arc),
        PathGeom::Blended(build_blended_path(
            &[at(-0.04, -0.04, 0.93), at(0.04, -0.04, 0.93), at(0.04, 0.04, 0.95)],
            &[0.0, 0.01, 0.0],
            &[None, None],
        )),
    ];
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    let mut worst = 0.0_f64;
    for link_model in [LinkModel::Slender, LinkModel::Exact] {
        let dynamics = DynamicsOptions { friction: false, ..DynamicsOptions::default() };
        let model = MachineModel { link_model, dynamics, cancel: Default::default() };
        for geom in &geoms {
            for _ in 0..40 {
                let seg = rng.random_range(0..geom.segment_count());
                let (s0, s1) = geom.segment_range(seg);
                let s = s0 + (s1 - s0) * rng.random::<f64>();
                let sd = rng.random_range(-3.0..3.0) / geom.length();
                let sdd = rng.random_range(-50.0..50.0) / geom.length();
                let rows = path_rows(&robot, geom, seg, s, &model).unwrap();
                let st = geom.state(seg, s, sd, sdd);
                let kin = inverse_kinematics(&robot, &st, link_model).unwrap();
                let tau = inverse_dynamics(&robot, &kin, &dynamics).unwrap().force;
                let scale = tau.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
                for i in 0..LEGS {
                    let f = rows.a[i] * sdd + rows.b[i] * sd * sd + rows.c[i];
                    worst = worst.max((f - tau[i]).abs() / scale);
                    let ld = rows.lambda1[i] * sdd + rows.lambda2[i] * sd * sd;
                    let l = kin.legs[i].lambda_ddot;
                    assert!((ld - l).abs() <= 1e-9 * (1.0 + l.abs()), "lambda ddot {ld} vs {l}");
                    let v = rows.lambda1[i] * sd;
                    assert!((v - kin.legs[i].lambda_dot).abs() <= 1e-9 * (1.0 + v.abs()));
                }
            }
        }
    }
    assert!(worst <= 1e-9, "relative force error {worst:e}");
}

/// Rest-to-rest time of a double integrator over distance d with |v| ≤ v, |a| ≤ a.
fn trapezoid_time(d: f64, v: f64, a: f64) -> f64 {
    if d * a <= v * v { 2.0 * (d / a).sqrt() } else { d / v + v / a }
}

/// Least time to cover `d` from rest with no condition on the end speed.
fn free_end_time(d: f64, v: f64, a: f64) -> f64 {
    if 2.0 * d * a <= v * v { (2.0 * d / a).sqrt() } else { d / v + v / (2.0 * a) }
}

/// A lower bound of any timing. With exact stops, each slider must travel at least
/// |λ(end) − λ(start)| of every move, at rest at both ends, under its speed and acceleration
/// limits. A blended chain passes through the start, the middle of every programmed line (a
/// blend takes at most half of a line) and the end, at rest only at the ends: slider i needs at
/// least the free-end time of its first leg, |Δλ|/v on every middle leg and the free-end time
/// of the last (time reversed).
fn slider_lower_bound(robot: &Robot, input: &PathInput) -> f64 {
    let l = robot.limits();
    let (v, a) = (l.slider_speed, l.slider_acceleration);
    let lam = |p: &Pose| inverse_kinematics_position(robot, p).unwrap().0;
    let wps = &input.waypoints;
    if input.blend_tolerance > 0.0 {
        let mut pts = vec![wps[0].pose];
        for w in wps.windows(2) {
            pts.push(core::array::from_fn(|k| 0.5 * (w[0].pose[k] + w[1].pose[k])));
        }
        pts.push(wps[wps.len() - 1].pose);
        let lams: Vec<[f64; LEGS]> = pts.iter().map(lam).collect();
        let m = lams.len() - 1;
        return (0..LEGS)
            .map(|i| {
                let d = |k: usize| (lams[k + 1][i] - lams[k][i]).abs();
                free_end_time(d(0), v, a)
                    + (1..m - 1).map(|k| d(k) / v).sum::<f64>()
                    + free_end_time(d(m - 1), v, a)
            })
            .fold(0.0, f64::max);
    }
    let mut t = 0.0;
    for w in wps.windows(2) {
        let (la, lb) = (lam(&w[0].pose), lam(&w[1].pose));
        t += (0..LEGS).map(|i| trapezoid_time((lb[i] - la[i]).abs(), v, a)).fold(0.0, f64::max);
    }
    t
}

/// Uniform scaling of the same path: the coordinate-timed path (generous Cartesian limits)
/// stretched by slow_down until the checks pass. For a single piece its time-optimal timing
/// stretched by one factor is a valid timing of the path, so machine timing may not be slower
/// (beyond its margin).
fn uniform_scaling(robot: &Robot, input: &PathInput, friction: bool) -> f64 {
    let mut input = input.clone();
    input.limits.velocity = [20.0; 6];
    input.limits.acceleration = [400.0; 6];
    let opts = PlanOptions {
        timing: TimingMode::Coordinate,
        policy: ViolationPolicy::SlowDown,
        ..machine(friction)
    };
    plan(robot, &input, &opts).unwrap().trajectory.duration()
}

#[test]
fn machine_timing_is_between_the_lower_bound_and_uniform_scaling_and_keeps_every_limit() {
    let robot = Robot::paper();
    for (name, input) in test_paths() {
        for friction in [false, true] {
            let p = plan(&robot, &input, &machine(friction)).unwrap_or_else(|e| panic!("{name}: {e}"));
            let t = p.trajectory.duration();
            assert!(p.checks.ok, "{name}: {:?}", p.checks.violations);
            if !friction {
                // Without friction the rows are exact: the rounds always settle (with friction
                // a round may be refused and the fallback stretch used; see the README).
                assert!(p.time_scale.iter().all(|&k| k == 1.0), "{name}: stretched {:?}", p.time_scale);
            }
            let lower = slider_lower_bound(&robot, &input);
            assert!(t >= lower, "{name}: {t} below the slider bound {lower}");
            if input.blend_tolerance == 0.0 {
                let uniform = uniform_scaling(&robot, &input, friction);
                assert!(
                    t <= uniform * (1.0 + 3e-3),
                    "{name} (friction {friction}): {t} s > uniform scaling {uniform} s"
                );
            }
            // Dense re-evaluation with the full model: ten times the plan's rate, refined around
            // every peak. Between the plan's samples a limit may be exceeded by at most 0.5%
            // (a Coulomb force jumps where a slider reverses).
            let dense = PlanOptions { sample_period: 1e-4, ..machine(friction) };
            let (_, checks) = sample_trajectory(&robot, &p.trajectory, &dense).unwrap();
            for v in &checks.violations {
                assert!(v.worst_value.abs() <= 1.005 * v.limit.abs(), "{name}: dense {v:?}");
            }
        }
    }
}

/// Every phase sits on a limit: the named limit is reached (within 1.5%: the margin and the
/// grid) somewhere in the phase, and only the final approach to rest may have no binding.
#[test]
fn every_phase_sits_on_its_binding_limit() {
    let robot = Robot::paper();
    let l = robot.limits().clone();
    for (name, input) in test_paths() {
        let p = plan(&robot, &input, &machine(true)).unwrap();
        let dense = PlanOptions { sample_period: 1e-4, ..machine(true) };
        let (samples, _) = sample_trajectory(&robot, &p.trajectory, &dense).unwrap();
        for piece in p.trajectory.pieces().iter().filter(|pc| pc.time_scale == 1.0) {
            let n = piece.phases.len();
            for (k, ph) in piece.phases.iter().enumerate() {
                let Some(b) = ph.binding else {
                    assert!(
                        k + 1 == n && ph.kind == PhaseKind::Decelerate,
                        "{name}: phase {k} without a binding"
                    );
                    continue;
                };
                let inside: Vec<_> =
                    samples.iter().filter(|s| s.t >= ph.t_start - 2e-4 && s.t <= ph.t_end + 2e-4).collect();
                let reached = match (b.source, b.limit) {
                    (LimitSource::Slider(i), Limit::Force) => {
                        inside.iter().map(|s| s.force[i].abs()).fold(0.0, f64::max) / l.force
                    }
                    (LimitSource::Slider(i), Limit::Acceleration) => {
                        inside.iter().map(|s| s.slider_acceleration[i].abs()).fold(0.0, f64::max)
                            / l.slider_acceleration
                    }
                    (LimitSource::Slider(i), Limit::Velocity) => {
                        inside.iter().map(|s| s.slider_velocity[i].abs()).fold(0.0, f64::max) / l.slider_speed
                    }
                    (LimitSource::Feed, _) => {
                        inside
                            .iter()
                            .map(|s| s.state.velocity[..3].iter().map(|v| v * v).sum::<f64>().sqrt())
                            .fold(0.0, f64::max)
                            / input.limits.feed.unwrap()
                    }
                    other => panic!("{name}: unexpected binding {other:?}"),
                };
                assert!(
                    reached >= 0.985,
                    "{name}: phase {k} [{}, {}] of {:?}",
                    ph.t_start,
                    ph.t_end,
                    piece.phases
                );
                assert!(
                    reached >= 0.985,
                    "{name}: phase {k} {:?} bound by {b:?} reaches only {reached}",
                    ph.kind
                );
            }
        }
    }
}

/// A second TOPP method: forward/backward integration of the phase plane on a fine grid with
/// constraints at the grid points (collocation), the admissible s̈ at (s, ṡ²) computed from two
/// calls of IK + ID (friction off: τ and λ̈ are affine in s̈ at fixed ṡ), the controllable
/// speeds by bisection. Its duration and machine timing's agree within 1%.
fn numerical_topp(robot: &Robot, geom: &PathGeom, limits: &PathLimits, n: usize) -> f64 {
    let l = robot.limits();
    let opts = DynamicsOptions { friction: false, ..DynamicsOptions::default() };
    let len = geom.length();
    let seg_of = |s: f64| (0..geom.segment_count()).find(|&g| s <= geom.segment_range(g).1).unwrap_or(0);
    // u interval at (s, x): (lo, hi); None if empty.
    let admissible = |s: f64, x: f64| -> Option<(f64, f64)> {
        let seg = seg_of(s);
        let sd = x.max(0.0).sqrt();
        let eval = |u: f64| {
            let st = geom.state(seg, s, sd, u);
            let kin = inverse_kinematics(robot, &st, LinkModel::Slender).unwrap();
            let d = inverse_dynamics(robot, &kin, &opts).unwrap();
            (kin.lambda_ddot(), d.force, kin.lambda_dot())
        };
        let (l0, f0, v0) = eval(0.0);
        let (l1, f1, _) = eval(1.0);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut band = |c0: f64, c1: f64, lim: f64| {
            let k = c1 - c0;
            if k.abs() < 1e-12 {
                if c0.abs() > lim {
                    lo = f64::INFINITY;
                }
                return;
            }
            let (a, b) = ((-lim - c0) / k, (lim - c0) / k);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        };
        for i in 0..LEGS {
            if v0[i].abs() > l.slider_speed {
                return None;
            }
            band(l0[i], l1[i], l.slider_acceleration);
            band(f0[i], f1[i], l.force);
        }
        let _ = limits;
        (lo <= hi).then_some((lo, hi))
    };
    let grid: Vec<f64> = (0..=n).map(|k| len * k as f64 / n as f64).collect();
    let d = len / n as f64;
    let mut beta = vec![0.0; n + 1];
    for k in (0..n).rev() {
        // Largest x at s_k with a u admissible there that brakes to <= beta[k+1].
        let ok = |x: f64| admissible(grid[k], x).is_some_and(|(lo, _)| x + 2.0 * d * lo <= beta[k + 1]);
        let (mut a, mut b) = (0.0, 1.0);
        while ok(b) && b < 1e6 {
            b *= 2.0;
        }
        for _ in 0..50 {
            let m = 0.5 * (a + b);
            if ok(m) { a = m } else { b = m }
        }
        beta[k] = a;
    }
    let mut x = 0.0;
    let mut t = 0.0;
    for k in 0..n {
        let (_, hi) = admissible(grid[k], x).expect("admissible");
        let xn = (x + 2.0 * d * hi).min(beta[k + 1]).max(0.0);
        t += 2.0 * d / (x.sqrt() + xn.sqrt());
        x = xn;
    }
    t
}

#[test]
fn a_second_topp_method_agrees_within_one_percent() {
    let robot = Robot::paper();
    let cases = [
        ("line xy", PathGeom::line(&at(-0.05, 0.02, ZH), &at(0.06, -0.04, ZH + 0.02))),
        ("vertical", PathGeom::line(&at(0.0, 0.0, 0.88), &at(0.0, 0.0, 1.03))),
    ];
    for (name, geom) in cases {
        let end = geom.end_pose();
        let input = lines(&[geom.start_pose(), end], 0.0);
        let t = plan(&robot, &input, &machine(false)).unwrap().trajectory.duration();
        let reference = numerical_topp(&robot, &geom, &input.limits, 1500);
        assert!((t - reference).abs() <= 0.01 * reference, "{name}: machine {t} s, numerical {reference} s");
    }
}

#[test]
fn bad_machine_limits_name_their_field() {
    let robot = Robot::paper();
    let base = lines(&[at(0.0, 0.0, ZH), at(0.05, 0.0, ZH)], 0.0);
    let field = |input: &PathInput| match plan(&robot, input, &machine(true)) {
        Err(PlanError::Trajectory(e)) => e.field().to_string(),
        other => panic!("expected a trajectory error, got {other:?}"),
    };
    for v in [0.0, -1.0, f64::NAN] {
        let mut i = base.clone();
        i.limits.slider_force = v;
        assert_eq!(field(&i), "slider_limits.force");
        let mut i = base.clone();
        i.limits.slider_velocity = v;
        assert_eq!(field(&i), "slider_limits.velocity");
        let mut i = base.clone();
        i.limits.slider_acceleration = v;
        assert_eq!(field(&i), "slider_limits.acceleration");
        let mut i = base.clone();
        i.limits.feed = Some(v);
        assert_eq!(field(&i), "limits.feed");
        let mut i = base.clone();
        i.limits.velocity[2] = v;
        assert_eq!(field(&i), "limits.velocity[2]");
    }
    // Pose-coordinate jerk limits are refused, not ignored; a bad slider jerk limit is named.
    let mut i = base.clone();
    i.limits.jerk = Some([500.0; 6]);
    assert_eq!(field(&i), "limits.jerk");
    for v in [0.0, -1.0, f64::NAN] {
        let mut i = base.clone();
        i.limits.slider_jerk = Some(v);
        assert_eq!(field(&i), "slider_limits.jerk");
    }
    // A force limit below what gravity alone needs at the start (about 40 N at home).
    let mut i = base.clone();
    i.limits.slider_force = 20.0;
    match plan(&robot, &i, &machine(true)) {
        Err(PlanError::Trajectory(e @ TrajectoryError::Infeasible { .. })) => {
            assert_eq!(e.field(), "waypoints[1]");
            assert!(e.to_string().contains("holding this pose at rest"), "{e}");
        }
        other => panic!("expected infeasible, got {other:?}"),
    }
}

/// What time cannot fix is refused with the place: a move that leaves a slider's stroke (or
/// bends a joint too far on the way there).
#[test]
fn what_time_cannot_fix_is_refused_with_its_time() {
    let robot = Robot::paper();
    // The first pose along +x that the legs reach but with a slider outside its allowed stroke.
    let l = robot.limits();
    let outside = (1..200)
        .map(|k| at(0.005 * k as f64, 0.0, ZH))
        .find(|p| {
            inverse_kinematics_position(&robot, p).is_ok_and(|(lam, _)| {
                (0..LEGS)
                    .any(|i| lam[i] < l.stroke_margin || lam[i] > robot.legs()[i].stroke - l.stroke_margin)
            })
        })
        .expect("a reachable pose outside the stroke");
    let input = lines(&[at(0.0, 0.0, ZH), outside], 0.0);
    match plan(&robot, &input, &machine(true)) {
        // The end waypoint itself is beyond the stroke: refused as that, naming it, before any
        // force verdict of the timing.
        Err(PlanError::WaypointBeyondLimits { index, reason }) => {
            assert_eq!(index, 1);
            assert!(reason.starts_with("beyond the stroke of leg "), "{reason}");
        }
        Err(PlanError::Unfixable { reason, violations, .. }) => {
            assert!(
                reason.contains("time does not change the path") && reason.contains(" at t = "),
                "{reason}"
            );
            assert!(!violations.is_empty());
        }
        Err(e) => assert!(e.to_string().contains("workspace") || e.to_string().contains("reach"), "{e}"),
        Ok(p) => panic!("planned a move out of the stroke: {:?}", p.checks.violations),
    }
}

/// slow_down on two mirror pieces (up, then down) that break the same limits: both are
/// stretched (before, only the piece with the first or the worst instance was).
#[test]
fn slow_down_stretches_every_piece_that_breaks_a_limit() {
    let robot = Robot::paper();
    let a = at(0.0, 0.0, 0.880172230640337);
    let b = at(0.0, 0.0, 1.030172230640337);
    let mut input = lines(&[a, b, a], 0.0);
    input.limits = PathLimits::new(
        &robot,
        [5.0, 5.0, 5.0, 20.0, 20.0, 20.0],
        [50.0, 50.0, 50.0, 500.0, 500.0, 500.0],
        None,
    );
    let opts = PlanOptions {
        timing: TimingMode::Coordinate,
        policy: ViolationPolicy::SlowDown,
        ..PlanOptions::default()
    };
    let p = plan(&robot, &input, &opts).unwrap();
    assert!(p.checks.ok);
    assert!(p.time_scale.iter().all(|&k| k > 1.0), "{:?}", p.time_scale);
}

/// The square pocket of the README: 80 mm at z = 0.93, 0.5 mm corner tolerance, feed 1 m/s,
/// generous Cartesian limits. Coordinate timing breaks the machine's limits, slow_down
/// stretches whole pieces, machine timing slows down only where a limit binds: it is the
/// fastest plan that keeps every limit.
#[test]
fn square_pocket_machine_timing_beats_slow_down() {
    let robot = Robot::paper();
    let (h, z) = (0.04, 0.93);
    let mut input = lines(&[at(-h, -h, z), at(h, -h, z), at(h, h, z), at(-h, h, z), at(-h, -h, z)], 5e-4);
    input.limits.feed = Some(1.0);
    input.limits.velocity = [2.0, 2.0, 2.0, 10.0, 10.0, 10.0];
    input.limits.acceleration = [50.0, 50.0, 50.0, 500.0, 500.0, 500.0];
    let coordinate = PlanOptions { timing: TimingMode::Coordinate, ..machine(true) };
    let report = plan(&robot, &input, &coordinate).unwrap();
    let slow =
        plan(&robot, &input, &PlanOptions { policy: ViolationPolicy::SlowDown, ..coordinate }).unwrap();
    let mut own = input.clone();
    own.limits = PathLimits { feed: Some(1.0), ..PathLimits::machine(&robot) };
    let fast = plan(&robot, &own, &machine(true)).unwrap();
    let (tc, ts, tm) = (report.trajectory.duration(), slow.trajectory.duration(), fast.trajectory.duration());
    println!(
        "square pocket: coordinate {tc:.3} s (ok {}), slow_down {ts:.3} s, machine {tm:.3} s",
        report.checks.ok
    );
    assert!(!report.checks.ok, "the generous Cartesian limits should break the machine's");
    assert!(slow.checks.ok && fast.checks.ok);
    assert!(tm < ts, "machine {tm} s not faster than slow_down {ts} s");
}

/// A translation along the rail of legs 2 and 3 (parallel rails) moves those two sliders by
/// exactly the translation: λ₂, λ₃ are linear in the path parameter. With slider limits low
/// enough that only they bind (checked on the plan: every other slider stays below 99% of the
/// speed and acceleration limits, every force below 99% of its limit), the time-optimal timing
/// is the rest-to-rest trapezoid of λ₂ under the limits machine timing solves with (lowered
/// by its documented margin): d/v + v/a. Friction off and on (it only changes the forces).
#[test]
fn one_binding_slider_on_a_line_is_its_closed_form_trapezoid() {
    use hexaslide::planner::timing::machine::MARGIN;
    let robot = Robot::paper();
    let rail = |i: usize| robot.legs()[i].rail_axis;
    let a2 = rail(2);
    assert!((a2 - rail(3)).norm() < 1e-6, "the premise: rails 2 and 3 are parallel");
    let d = 0.12;
    let start = [0.0, 0.0, ZH, 0.0, 0.0, 0.0];
    let end = [d * a2[0], d * a2[1], ZH + d * a2[2], 0.0, 0.0, 0.0];
    let (v, a) = (0.2, 1.0);
    for friction in [false, true] {
        let mut input = lines(&[start, end], 0.0);
        input.limits.slider_velocity = v;
        input.limits.slider_acceleration = a;
        let p = plan(&robot, &input, &machine(friction)).unwrap();
        assert!(p.checks.ok && p.time_scale == vec![1.0]);
        // The premise: only sliders 2 and 3 come near a limit.
        let (mut other_v, mut other_a, mut force) = (0.0_f64, 0.0_f64, 0.0_f64);
        for s in &p.samples {
            for i in [0, 1, 4, 5] {
                other_v = other_v.max(s.slider_velocity[i].abs() / v);
                other_a = other_a.max(s.slider_acceleration[i].abs() / a);
            }
            force = force.max(s.force.iter().fold(0.0_f64, |m, f| m.max(f.abs())) / robot.limits().force);
        }
        assert!(other_v < 0.99 && other_a < 0.99 && force < 0.99, "{other_v} {other_a} {force}");
        // λ₂ moves by exactly d (the rail direction).
        let l0 = inverse_kinematics_position(&robot, &start).unwrap().0;
        let l1 = inverse_kinematics_position(&robot, &end).unwrap().0;
        assert!(((l1[2] - l0[2]).abs() - d).abs() < 1e-9 && ((l1[3] - l0[3]).abs() - d).abs() < 1e-9);
        let (vm, am) = (v * (1.0 - MARGIN), a * (1.0 - MARGIN));
        let expect = trapezoid_time(d, vm, am);
        let t = p.trajectory.duration();
        assert!(
            (t - expect).abs() <= 1e-6 * expect,
            "friction {friction}: {t} s vs the closed form {expect} s"
        );
    }
}

/// With a slider jerk limit machine timing gives jerk-limited pieces: the slider jerk, from
/// central differences of the slider accelerations (inverse kinematics of the returned states
/// every 0.1 ms), stays within the limit; every other limit holds (the plan's checks); the
/// plan is no faster than without the jerk limit, nor faster than each slider's rest-to-rest
/// double-S over its travel (exact stops); a phase names a slider's jerk limit.
#[test]
fn a_slider_jerk_limit_is_kept_by_machine_timing() {
    let robot = Robot::paper();
    let jerk = 60.0;
    let (mut any_binds, mut largest) = (false, 0.0_f64);
    for (name, input) in test_paths() {
        let mut with_jerk = input.clone();
        with_jerk.limits.slider_jerk = Some(jerk);
        let p = plan(&robot, &with_jerk, &machine(true)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(p.checks.ok, "{name}: {:?}", p.checks.violations);
        let tr = &p.trajectory;
        assert!(tr.pieces().iter().all(|p| p.jerk_limited), "{name}");
        let free = plan(&robot, &input, &machine(true)).unwrap().trajectory.duration();
        assert!(
            tr.duration() >= free * (1.0 - 1e-9),
            "{name}: {} faster than without jerk {free}",
            tr.duration()
        );
        if input.blend_tolerance == 0.0 {
            let l = robot.limits();
            let mut lower = 0.0;
            for w in input.waypoints.windows(2) {
                let a = inverse_kinematics_position(&robot, &w[0].pose).unwrap().0;
                let b = inverse_kinematics_position(&robot, &w[1].pose).unwrap().0;
                lower += (0..LEGS)
                    .map(|i| {
                        super::trajectory::jerk_t(
                            (b[i] - a[i]).abs(),
                            l.slider_speed,
                            l.slider_acceleration,
                            jerk,
                        )
                    })
                    .fold(0.0, f64::max);
            }
            assert!(tr.duration() >= lower, "{name}: {} below the double-S bound {lower}", tr.duration());
        }
        any_binds |= tr.pieces().iter().flat_map(|p| &p.phases).any(|ph| {
            matches!(ph.binding, Some(b) if b.limit == Limit::Jerk && matches!(b.source, LimitSource::Slider(_)))
        });
        let acc = |t: f64| {
            let st = tr.state_at(&robot, t).unwrap();
            inverse_kinematics(&robot, &st, LinkModel::Slender).unwrap().lambda_ddot()
        };
        let (h, n) = (1e-4, (tr.duration() / 1e-4) as usize);
        let mut worst = 0.0_f64;
        for k in 1..n {
            let t = k as f64 * h;
            let (a0, a1) = (acc(t - h), acc(t + h));
            for i in 0..LEGS {
                worst = worst.max(((a1[i] - a0[i]) / (2.0 * h)).abs());
            }
        }
        assert!(worst <= jerk * (1.0 + 2e-3), "{name}: slider jerk {worst} over the limit {jerk}");
        largest = largest.max(worst);
    }
    // The limit binds somewhere (on some paths other limits bind first).
    assert!(any_binds, "no phase bound by a slider's jerk");
    assert!(largest >= 0.7 * jerk, "the jerk limit never comes near ({largest})");
}
