//! The plan's checks are properties of the trajectory, not of its samples: the same at every
//! `sample_period`, their peaks equal to a dense evaluation at 10 kHz written here (IK and
//! inverse dynamics called directly on the analytic trajectory), and judged against the tighter
//! of the robot's and the request's limits, which every move keeps.

#![allow(clippy::needless_range_loop)] // index arithmetic over the six legs

use hexaslide::checks::ViolationKind;
use hexaslide::dynamics::inverse_dynamics;
use hexaslide::kinematics::inverse_kinematics;
use hexaslide::model::{LEGS, PAPER_HOME_Z, Pose, Robot};
use hexaslide::planner::plan::{CheckReport, LimitSource, Plan, PlanOptions, ViolationPolicy, plan};
use hexaslide::planner::profile::Limit;
use hexaslide::planner::trajectory::{Move, PathInput, PathLimits, Waypoint};
use hexaslide::planner::types::{Binding, LimitSource as Source, PieceKind, TimingMode};

const ZH: f64 = PAPER_HOME_Z;

fn at(x: f64, y: f64, z: f64) -> Pose {
    [x, y, z, 0.0, 0.0, 0.0]
}

/// The dense evaluation of a plan's trajectory: every 0.1 ms and the end, IK and ID called
/// here; then, around each leg's largest value of each quantity, every 1 µs between its two
/// neighbours (a speed peaks at a kink where the acceleration switches, which 0.1 ms alone
/// misses by up to a·50 µs: 0.1% of 1 m/s at 20 m/s²).
struct Dense {
    t: Vec<f64>,
    lambda: Vec<[f64; LEGS]>,
    speed: Vec<[f64; LEGS]>,
    force: Vec<[f64; LEGS]>,
}

fn eval(robot: &Robot, p: &Plan, opts: &PlanOptions, t: f64) -> ([f64; LEGS], [f64; LEGS], [f64; LEGS]) {
    let state = p.trajectory.state_at(robot, t).unwrap();
    let kin = inverse_kinematics(robot, &state, opts.link_model).unwrap();
    let dy = inverse_dynamics(robot, &kin, &opts.dynamics).unwrap();
    (kin.lambda(), kin.lambda_dot(), dy.force)
}

fn dense(robot: &Robot, p: &Plan, opts: &PlanOptions) -> Dense {
    let big_t = p.trajectory.duration();
    let n = (big_t / 1e-4).ceil() as usize;
    let mut d = Dense { t: Vec::new(), lambda: Vec::new(), speed: Vec::new(), force: Vec::new() };
    let push = |d: &mut Dense, t: f64| {
        let (l, v, f) = eval(robot, p, opts, t);
        d.t.push(t);
        d.lambda.push(l);
        d.speed.push(v);
        d.force.push(f);
    };
    for k in 0..=n {
        push(&mut d, (k as f64 * 1e-4).min(big_t));
    }
    // Polish: the argmax of |speed|, |force| and both stroke ends per leg.
    let m = robot.limits().stroke_margin;
    let mut centres = Vec::new();
    for leg in 0..LEGS {
        let top = robot.legs()[leg].stroke - m;
        let arg = |f: &dyn Fn(usize) -> f64| (0..=n).max_by(|&a, &b| f(a).total_cmp(&f(b))).unwrap();
        centres.push(arg(&|k| d.speed[k][leg].abs()));
        centres.push(arg(&|k| d.force[k][leg].abs()));
        centres.push(arg(&|k| -(d.lambda[k][leg] - m).min(top - d.lambda[k][leg])));
    }
    for k in centres {
        let (a, b) = (d.t[k.saturating_sub(1)], d.t[(k + 1).min(n)]);
        for j in 0..=200 {
            push(&mut d, a + (b - a) * j as f64 / 200.0);
        }
    }
    d
}

impl Dense {
    fn peak(series: &[[f64; LEGS]], leg: usize) -> f64 {
        series.iter().map(|v| v[leg].abs()).fold(0.0, f64::max)
    }

    fn margin(&self, robot: &Robot, leg: usize) -> f64 {
        let m = robot.limits().stroke_margin;
        let top = robot.legs()[leg].stroke - m;
        self.lambda.iter().map(|l| (l[leg] - m).min(top - l[leg])).fold(f64::INFINITY, f64::min)
    }

    /// The legs whose force goes beyond `limit` somewhere in the dense evaluation.
    fn legs_over(&self, limit: f64) -> Vec<usize> {
        (0..LEGS).filter(|&l| Dense::peak(&self.force, l) > limit).collect()
    }
}

/// `a` within `rel` of `b` (relative to |b|, at least `floor` absolute).
fn close(a: f64, b: f64, rel: f64, floor: f64) -> bool {
    (a - b).abs() <= (rel * b.abs()).max(floor)
}

/// The reported peaks against the dense evaluation: never below it (it samples the same
/// trajectory), above it by at most what 0.1 ms of sampling can miss (0.1%).
fn assert_peaks_match(name: &str, robot: &Robot, checks: &CheckReport, d: &Dense) {
    for leg in 0..LEGS {
        let (speed, force) = (Dense::peak(&d.speed, leg), Dense::peak(&d.force, leg));
        let margin = d.margin(robot, leg);
        let (rs, rf, rm) =
            (checks.peak_slider_speed[leg], checks.peak_force[leg], checks.min_stroke_margin[leg]);
        assert!(
            rs >= speed * (1.0 - 1e-6) && close(rs, speed, 1e-3, 1e-9),
            "{name} leg {}: speed {rs} vs {speed}",
            leg + 1
        );
        assert!(
            rf >= force * (1.0 - 1e-6) && close(rf, force, 1e-3, 1e-6),
            "{name} leg {}: force {rf} vs {force}",
            leg + 1
        );
        assert!(
            rm <= margin + 1e-9 && close(rm, margin, 1e-3, 1e-7),
            "{name} leg {}: margin {rm} vs {margin}",
            leg + 1
        );
    }
}

fn coordinate(period: f64) -> PlanOptions {
    PlanOptions { timing: TimingMode::Coordinate, sample_period: period, ..PlanOptions::default() }
}

/// The burst: a 200 mm line timed at 40 m/s² on every coordinate; the accelerations
/// last a few ms, so at 10 ms the samples miss the force bursts.
fn burst_line(robot: &Robot, acceleration: f64) -> PathInput {
    PathInput {
        waypoints: vec![
            Waypoint::new(at(-0.1, 0.0, ZH), Move::Linear),
            Waypoint::new(at(0.1, 0.0, ZH), Move::Linear),
        ],
        limits: PathLimits::new(robot, [1.0; 6], [acceleration; 6], None),
        blend_tolerance: 0.0,
    }
}

/// A path of every move kind: a line, an arc, a blended chain and a rapid move.
fn mixed(robot: &Robot, limits: PathLimits) -> PathInput {
    let arc = Waypoint {
        pose: at(-0.05, 0.0, ZH),
        motion: Move::Arc { center: [0.0, 0.0, ZH], normal: [0.0, 0.0, 1.0], turns: 0 },
        ..Default::default()
    };
    let _ = robot;
    PathInput {
        waypoints: vec![
            Waypoint::new(at(0.0, 0.0, ZH), Move::Linear),
            Waypoint::new(at(0.05, 0.0, ZH), Move::Linear),
            arc,
            Waypoint::new(at(-0.05, 0.05, ZH), Move::Linear),
            Waypoint::new(at(0.0, 0.05, ZH + 0.02), Move::Linear),
            Waypoint::new(at(0.03, 0.0, ZH), Move::Linear),
            Waypoint::new(at(0.0, -0.06, ZH - 0.03), Move::Rapid),
        ],
        limits,
        blend_tolerance: 0.002,
    }
}

/// The same violations (kind and leg), worst values and peaks at 10, 1 and 0.1 ms: the checks
/// are made on the trajectory's own grid. The violations are those of the dense evaluation.
#[test]
fn checks_are_the_same_at_every_sample_period() {
    let robot = Robot::paper();
    let input = burst_line(&robot, 40.0);
    let plans: Vec<Plan> =
        [0.01, 0.001, 0.0001].iter().map(|&p| plan(&robot, &input, &coordinate(p)).unwrap()).collect();
    let reference = &plans[2].checks;
    assert!(!reference.ok);
    for p in &plans {
        let c = &p.checks;
        let key = |c: &CheckReport| c.violations.iter().map(|v| (v.kind, v.leg)).collect::<Vec<_>>();
        assert_eq!(key(c), key(reference), "period {}", p.samples[1].t);
        for (v, r) in c.violations.iter().zip(&reference.violations) {
            assert!(close(v.worst_value, r.worst_value, 1e-3, 1e-9), "{v:?} vs {r:?}");
            assert!((v.first_time - r.first_time).abs() <= 1e-6, "{v:?} vs {r:?}");
        }
        for leg in 0..LEGS {
            assert!(close(c.peak_force[leg], reference.peak_force[leg], 1e-3, 1e-6));
            assert!(close(c.peak_slider_speed[leg], reference.peak_slider_speed[leg], 1e-3, 1e-9));
            assert!(close(c.min_stroke_margin[leg], reference.min_stroke_margin[leg], 1e-3, 1e-7));
        }
    }
    // Against the dense evaluation: the same legs over the force limit, the same peaks.
    let opts = coordinate(0.01);
    let d = dense(&robot, &plans[0], &opts);
    let limit = robot.limits().force;
    let reported: Vec<usize> = reference
        .violations
        .iter()
        .filter(|v| v.kind == ViolationKind::Force)
        .map(|v| v.leg.unwrap())
        .collect();
    assert_eq!(reported, d.legs_over(limit), "legs over {limit} N");
    assert!(reported.len() >= 2, "the burst breaks the force limit on several legs: {reported:?}");
    assert_peaks_match("burst line", &robot, &plans[0].checks, &d);
}

/// Peaks against the dense evaluation on a path of every kind of move, far from and near the
/// limits, under both timings.
#[test]
fn peaks_are_the_trajectorys_against_a_dense_10_khz_evaluation() {
    let robot = Robot::paper();
    let slow = PathLimits::new(&robot, [0.1, 0.1, 0.1, 0.5, 0.5, 0.5], [1.0, 1.0, 1.0, 5.0, 5.0, 5.0], None);
    for (name, input, opts) in [
        ("coordinate, slow", mixed(&robot, slow), coordinate(0.01)),
        (
            "machine",
            mixed(&robot, PathLimits::machine(&robot)),
            PlanOptions { sample_period: 0.01, ..Default::default() },
        ),
    ] {
        let p = plan(&robot, &input, &opts).unwrap();
        let d = dense(&robot, &p, &opts);
        assert_peaks_match(name, &robot, &p.checks, &d);
    }
}

/// A force limit that only the trajectory between two samples breaks: set between the largest
/// sampled force and the dense peak of the leg that peaks highest (above every other leg's
/// dense peak), it is reported once, on that leg, at the dense peak's value, while every sample
/// keeps it. The coarsest of 10, 20 and 50 ms at which the burst line allows such a limit.
#[test]
fn a_violation_between_two_samples_is_reported() {
    let robot = Robot::paper();
    // 12 m/s²: within every robot limit at the samples.
    let input = burst_line(&robot, 12.0);
    let found = [0.01, 0.02, 0.05].iter().find_map(|&period| {
        let opts = coordinate(period);
        let p = plan(&robot, &input, &opts).unwrap();
        let d = dense(&robot, &p, &opts);
        let peaks: Vec<f64> = (0..LEGS).map(|l| Dense::peak(&d.force, l)).collect();
        let leg = (0..LEGS).max_by(|&a, &b| peaks[a].total_cmp(&peaks[b])).unwrap();
        let sampled = p.samples.iter().map(|s| s.force[leg].abs()).fold(0.0, f64::max);
        let second = (0..LEGS).filter(|&l| l != leg).map(|l| peaks[l]).fold(0.0, f64::max);
        let lower = sampled
            .max(second)
            .max(p.samples.iter().flat_map(|s| s.force.iter().map(|f| f.abs())).fold(0.0, f64::max));
        (lower < peaks[leg]).then(|| (opts, leg, 0.5 * (lower + peaks[leg]), peaks[leg]))
    });
    let (opts, leg, limit, peak) = found.expect("the burst peaks between samples at some period");
    let mut tight = input.clone();
    tight.limits.slider_force = limit;
    let p = plan(&robot, &tight, &opts).unwrap();
    let forces: Vec<_> = p.checks.violations.iter().filter(|v| v.kind == ViolationKind::Force).collect();
    assert_eq!(forces.len(), 1, "{:?}", p.checks.violations);
    let v = forces[0];
    assert_eq!((v.leg, v.limit, v.limit_source), (Some(leg), limit, LimitSource::Request));
    assert!(close(v.worst_value.abs(), peak, 1e-3, 1e-6), "{v:?} vs the dense peak {peak}");
    // Every sample keeps the limit: only the trajectory between them breaks it.
    assert!(p.samples.iter().all(|s| s.force.iter().all(|f| f.abs() < limit)));
}

/// A request force limit below the robot's (150 N of 400 N) is kept by rapid, linear, arc and
/// blended moves under machine timing (the dense evaluation stays within it), and under
/// coordinate timing the rapid move keeps it (stretched) while the other moves are judged by it.
#[test]
fn a_request_force_limit_is_kept_by_every_move_and_judged_by_the_checks() {
    let robot = Robot::paper();
    let limit = 150.0;
    let mut lim = PathLimits::machine(&robot);
    lim.slider_force = limit;
    let input = mixed(&robot, lim);
    let opts = PlanOptions { sample_period: 0.01, ..Default::default() };
    let p = plan(&robot, &input, &opts).unwrap();
    assert!(p.checks.ok, "{:?}", p.checks.violations);
    let kinds: Vec<PieceKind> = p.trajectory.pieces().iter().map(|pc| pc.kind).collect();
    for k in [PieceKind::Linear, PieceKind::Arc, PieceKind::Blended, PieceKind::Rapid] {
        assert!(kinds.contains(&k), "{k:?} missing from {kinds:?}");
    }
    let d = dense(&robot, &p, &opts);
    for leg in 0..LEGS {
        assert!(
            Dense::peak(&d.force, leg) <= limit * (1.0 + 1e-6),
            "leg {}: {}",
            leg + 1,
            Dense::peak(&d.force, leg)
        );
    }
    // Without the request's limit the same path needs more than 150 N (the limit binds).
    let free = plan(&robot, &mixed(&robot, PathLimits::machine(&robot)), &opts).unwrap();
    assert!(free.checks.peak_force.iter().any(|&f| f > limit * 1.05), "{:?}", free.checks.peak_force);

    // Coordinate timing, fast coordinate limits: the rapid move is stretched to keep 150 N,
    // the other moves' violations are judged against 150 N and say so.
    let mut lim = PathLimits::new(&robot, [1.0; 6], [40.0; 6], None);
    lim.slider_force = limit;
    let input = mixed(&robot, lim);
    let opts = PlanOptions { policy: ViolationPolicy::Report, ..coordinate(0.01) };
    let p = plan(&robot, &input, &opts).unwrap();
    let rapid = p.trajectory.pieces().iter().position(|pc| pc.kind == PieceKind::Rapid).unwrap();
    let piece = &p.trajectory.pieces()[rapid];
    assert!(piece.time_scale > 1.0, "the rapid move is stretched for force: {}", piece.time_scale);
    let d = dense(&robot, &p, &opts);
    for (k, t) in d.t.iter().enumerate() {
        if *t > piece.t_start && *t < piece.t_end {
            for leg in 0..LEGS {
                assert!(
                    d.force[k][leg].abs() <= limit * (1.0 + 1e-6),
                    "rapid, leg {}: {}",
                    leg + 1,
                    d.force[k][leg]
                );
            }
        }
    }
    let forces: Vec<_> = p.checks.violations.iter().filter(|v| v.kind == ViolationKind::Force).collect();
    assert!(!forces.is_empty());
    for v in forces {
        assert_eq!((v.limit, v.limit_source), (limit, LimitSource::Request));
        assert_ne!(p.trajectory.piece_at(v.worst_time), rapid);
    }
    assert_eq!(
        (0..LEGS).filter(|&l| Dense::peak(&d.force, l) > limit).collect::<Vec<_>>(),
        {
            let mut legs: Vec<usize> = p
                .checks
                .violations
                .iter()
                .filter(|v| v.kind == ViolationKind::Force)
                .map(|v| v.leg.unwrap())
                .collect();
            legs.sort();
            legs
        },
        "the legs over 150 N"
    );
    // The stretched rapid move names the limit its stretch runs at: a slider's force in the
    // phase where the dense evaluation reaches 150 N on that leg; a phase that names none keeps
    // every slider's speed and force at least 1% inside their limits.
    let speed_limit = robot.limits().slider_speed;
    let mut force_bound = false;
    for ph in &piece.phases {
        let inside: Vec<usize> =
            (0..d.t.len()).filter(|&k| d.t[k] >= ph.t_start && d.t[k] <= ph.t_end).collect();
        let peak = |series: &[[f64; LEGS]], leg: usize| {
            inside.iter().map(|&k| series[k][leg].abs()).fold(0.0, f64::max)
        };
        match ph.binding {
            Some(Binding { source: Source::Slider(leg), limit: Limit::Force }) => {
                force_bound = true;
                assert!(
                    peak(&d.force, leg) >= 0.99 * limit,
                    "{ph:?}: leg {} peaks at {}",
                    leg + 1,
                    peak(&d.force, leg)
                );
            }
            Some(b) => panic!("a phase of the rapid move stretched for force is bound by {b:?}"),
            None => {
                for leg in 0..LEGS {
                    assert!(
                        peak(&d.force, leg) < 0.995 * limit,
                        "{ph:?} leg {}: {}",
                        leg + 1,
                        peak(&d.force, leg)
                    );
                    assert!(peak(&d.speed, leg) < 0.995 * speed_limit, "{ph:?} leg {}", leg + 1);
                }
            }
        }
    }
    assert!(force_bound, "no phase of the stretched rapid move names the force: {:?}", piece.phases);
}

/// The slider jerk d³λ/dt³ of a plan written here: central differences (1 µs) of the slider
/// accelerations from IK every 0.1 ms inside each phase (2 µs clear of its ends, where the
/// jerk of a profile steps).
fn dense_jerk(robot: &Robot, p: &Plan, opts: &PlanOptions) -> [f64; LEGS] {
    let acc = |t: f64| {
        let state = p.trajectory.state_at(robot, t).unwrap();
        inverse_kinematics(robot, &state, opts.link_model).unwrap().lambda_ddot()
    };
    let h = 1e-6;
    let mut peak = [0.0_f64; LEGS];
    for piece in p.trajectory.pieces() {
        for ph in &piece.phases {
            let (a, b) = (ph.t_start + 2.0 * h, ph.t_end - 2.0 * h);
            if b <= a {
                continue;
            }
            let n = ((b - a) / 1e-4).ceil() as usize;
            for k in 0..=n {
                let t = a + (b - a) * k as f64 / n as f64;
                let (lo, hi) = (acc(t - h), acc(t + h));
                for leg in 0..LEGS {
                    peak[leg] = peak[leg].max(((hi[leg] - lo[leg]) / (2.0 * h)).abs());
                }
            }
        }
    }
    peak
}

/// With a slider jerk limit the checks judge the slider jerk of every jerk-limited piece: a
/// coordinate-timed jerk-limited line whose slider jerk (from the dense differences written
/// here) is 1.4x a requested `slider_limits.jerk` is reported as a `slider_jerk` violation at
/// that peak, from the request; `slow_down` stretches it until the dense jerk keeps the limit,
/// and names the slider jerk as the binding of the phases that run at it.
#[test]
fn a_slider_jerk_limit_is_checked_on_jerk_limited_pieces() {
    let robot = Robot::paper();
    let mut input = burst_line(&robot, 2.0);
    input.limits.jerk = Some([40.0; 6]);
    input.limits.slider_jerk = None;
    let opts = coordinate(0.01);
    let free = plan(&robot, &input, &opts).unwrap();
    assert!(free.trajectory.pieces().iter().all(|pc| pc.jerk_limited));
    assert!(free.checks.violations.iter().all(|v| v.kind != ViolationKind::SliderJerk));
    let peaks = dense_jerk(&robot, &free, &opts);
    let leg = (0..LEGS).max_by(|&a, &b| peaks[a].total_cmp(&peaks[b])).unwrap();
    let limit = peaks[leg] / 1.4;
    input.limits.slider_jerk = Some(limit);
    let p = plan(&robot, &input, &PlanOptions { policy: ViolationPolicy::Report, ..opts.clone() }).unwrap();
    let jerks: Vec<_> = p.checks.violations.iter().filter(|v| v.kind == ViolationKind::SliderJerk).collect();
    let legs: Vec<usize> = jerks.iter().map(|v| v.leg.unwrap()).collect();
    let over: Vec<usize> = (0..LEGS).filter(|&l| peaks[l] > limit).collect();
    assert_eq!(legs, over, "{jerks:?}");
    let worst = jerks.iter().find(|v| v.leg == Some(leg)).unwrap();
    assert_eq!((worst.limit, worst.limit_source), (limit, LimitSource::Request));
    assert!(close(worst.worst_value.abs(), peaks[leg], 1e-3, 1e-6), "{worst:?} vs the dense {}", peaks[leg]);

    let opts = PlanOptions { policy: ViolationPolicy::SlowDown, ..opts };
    let slow = plan(&robot, &input, &opts).unwrap();
    assert!(slow.checks.ok, "{:?}", slow.checks.violations);
    let piece = &slow.trajectory.pieces()[0];
    assert!(piece.time_scale > 1.0);
    let after = dense_jerk(&robot, &slow, &opts);
    assert!(after.iter().all(|&j| j <= limit * (1.0 + 1e-3)), "{after:?} over {limit}");
    assert!(after[leg] >= limit * 0.99, "the stretch is the least: {} of {limit}", after[leg]);
    assert!(
        piece
            .phases
            .iter()
            .any(|ph| matches!(ph.binding, Some(Binding { source: Source::Slider(_), limit: Limit::Jerk }))),
        "{:?}",
        piece.phases
    );
}

/// A slider jerk limit under coordinate timing without `limits.jerk` bounds the rapid moves
/// only: the other moves (acceleration-limited profiles) are named in one warning, with their
/// count, never silently left unbounded; with `limits.jerk` they are jerk-limited and checked.
#[test]
fn a_slider_jerk_limit_that_moves_cannot_keep_is_named() {
    let robot = Robot::paper();
    let mut input = mixed(&robot, PathLimits::new(&robot, [0.1; 6], [1.0; 6], None));
    input.blend_tolerance = 0.0;
    input.limits.slider_jerk = Some(200.0);
    let p = plan(&robot, &input, &coordinate(0.01)).unwrap();
    let pieces = p.trajectory.pieces();
    let free: Vec<_> = pieces
        .iter()
        .filter(|pc| !pc.jerk_limited && !matches!(pc.kind, PieceKind::Rapid | PieceKind::Dwell))
        .collect();
    assert!(free.len() >= 2, "{pieces:?}");
    let w: Vec<_> = p.trajectory.warnings().iter().filter(|w| w.code == "not_jerk_limited").collect();
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].field, format!("waypoints[{}]", free[0].last_waypoint));
    assert!(w[0].message.contains(&format!("{} other move(s)", free.len())), "{}", w[0].message);
    assert!(pieces.iter().filter(|pc| pc.kind == PieceKind::Rapid).all(|pc| pc.jerk_limited));

    input.limits.jerk = Some([50.0; 6]);
    let p =
        plan(&robot, &input, &PlanOptions { policy: ViolationPolicy::Report, ..coordinate(0.01) }).unwrap();
    assert!(p.trajectory.pieces().iter().filter(|pc| pc.kind != PieceKind::Dwell).all(|pc| pc.jerk_limited));
    assert!(
        p.trajectory.warnings().iter().all(|w| w.code != "not_jerk_limited"),
        "{:?}",
        p.trajectory.warnings()
    );
}
