//! Machine timing with joint friction on (the default): the linearise-solve-verify rounds
//! settle on ordinary paths (lines, a tilt, arcs, a blended chain, with and without a payload),
//! so the planner's slow-down fallback never stretches them: the duration is the timing's
//! own, the same whatever the sample period, and the limits hold on the trajectory between
//! samples too (a dense re-evaluation at 10 kHz with the full model, refined around every
//! peak by the checks).

use hexaslide::dynamics::DynamicsOptions;
use hexaslide::kinematics::LinkModel;
use hexaslide::model::{MassProperties, PAPER_HOME_Z, Pose, Robot};
use hexaslide::planner::plan::{PlanOptions, plan, sample_trajectory};
use hexaslide::planner::trajectory::{Move, PathInput, PathLimits, Waypoint};
use hexaslide::planner::types::TimingMode;
use nalgebra::{Matrix3, Vector3};

const ZH: f64 = PAPER_HOME_Z;

fn at(x: f64, y: f64, z: f64) -> Pose {
    [x, y, z, 0.0, 0.0, 0.0]
}

fn input(robot: &Robot, waypoints: Vec<Waypoint>, blend: f64) -> PathInput {
    PathInput { waypoints, limits: PathLimits::machine(robot), blend_tolerance: blend }
}

fn lines(robot: &Robot, poses: &[Pose], blend: f64) -> PathInput {
    input(robot, poses.iter().map(|&p| Waypoint::new(p, Move::Linear)).collect(), blend)
}

fn arc(robot: &Robot, start: Pose, end: Pose, normal: [f64; 3], turns: u32) -> PathInput {
    let wp = Waypoint {
        pose: end,
        motion: Move::Arc { center: [0.0, 0.0, ZH], normal, turns },
        ..Default::default()
    };
    input(robot, vec![Waypoint::new(start, Move::Linear), wp], 0.0)
}

/// The paper machine with a 5 kg payload at C.
fn with_payload() -> Robot {
    let payload =
        MassProperties { mass: 5.0, cg: Vector3::zeros(), inertia: Matrix3::from_diagonal_element(0.01) };
    Robot::paper().with_payload(&payload).unwrap()
}

/// The paths on which the rounds did not settle before (the fallback stretched the paper
/// circle by 4.6% and the blended square by 0.3%) and ordinary ones beside them; no feed, so
/// the machine's own limits bind.
fn paths() -> Vec<(&'static str, Robot, PathInput)> {
    let paper = Robot::paper();
    let loaded = with_payload();
    let r = 0.1;
    let circle = |robot: &Robot| arc(robot, at(r, 0.0, ZH), at(r, 0.0, ZH), [0.0, 0.0, 1.0], 1);
    let h = 0.04;
    let square = lines(
        &paper,
        &[at(-h, -h, 0.93), at(h, -h, 0.93), at(h, h, 0.93), at(-h, h, 0.93), at(-h, -h, 0.93)],
        5e-4,
    );
    vec![
        ("paper circle", paper.clone(), circle(&paper)),
        ("paper circle, 5 kg", loaded.clone(), circle(&loaded)),
        ("vertical line", paper.clone(), lines(&paper, &[at(0.0, 0.0, 0.88), at(0.0, 0.0, 0.98)], 0.0)),
        ("horizontal line", paper.clone(), lines(&paper, &[at(-0.05, 0.0, ZH), at(0.05, 0.0, ZH)], 0.0)),
        (
            "horizontal line, 5 kg",
            loaded.clone(),
            lines(&loaded, &[at(-0.05, 0.0, ZH), at(0.05, 0.0, ZH)], 0.0),
        ),
        ("tilt", paper.clone(), lines(&paper, &[at(0.0, 0.0, ZH), [0.0, 0.0, ZH, 0.0, 0.15, 0.2]], 0.0)),
        ("blended square", paper.clone(), square),
        (
            "vertical half circle",
            paper.clone(),
            arc(&paper, at(0.06, 0.0, ZH), at(-0.06, 0.0, ZH), [0.0, 1.0, 0.0], 0),
        ),
    ]
}

fn machine(sample_period: f64) -> PlanOptions {
    PlanOptions {
        timing: TimingMode::Machine,
        link_model: LinkModel::Slender,
        dynamics: DynamicsOptions { friction: true, ..DynamicsOptions::default() },
        sample_period,
        ..PlanOptions::default()
    }
}

#[test]
fn machine_timing_with_friction_settles_without_a_stretch() {
    for (name, robot, input) in paths() {
        let mut durations = Vec::new();
        for period in [1e-3, 5e-4, 2.5e-4] {
            let p = plan(&robot, &input, &machine(period)).unwrap_or_else(|e| panic!("{name}: {e}"));
            println!("{name}: {period} s: {} s, stretch {:?}", p.trajectory.duration(), p.time_scale);
            assert!(p.checks.ok, "{name}: {:?}", p.checks.violations);
            assert!(
                p.time_scale.iter().all(|&k| k == 1.0),
                "{name} at {period} s: stretched {:?}",
                p.time_scale
            );
            durations.push(p.trajectory.duration());
            if period == 1e-3 {
                // Dense re-evaluation at 10 kHz with the full model (the checks refine around
                // every sampled peak): the README's excess between samples.
                let (_, dense) = sample_trajectory(&robot, &p.trajectory, &machine(1e-4)).unwrap();
                for v in &dense.violations {
                    assert!(v.worst_value.abs() <= 1.005 * v.limit.abs(), "{name}: dense {v:?}");
                }
            }
        }
        for d in &durations[1..] {
            assert!((d - durations[0]).abs() <= 1e-9 * durations[0], "{name}: durations {durations:?}");
        }
    }
}
