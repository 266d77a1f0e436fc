//! Planning benchmarks: a 10-waypoint linear path of about 10 s sampled at 1 kHz with IK and
//! dynamics at every sample, the planner's own share of it, and the six-axis profiles.
//!
//! Run: `cargo bench --bench plan`. Figures and machine in README.md ("Speed").

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hexaslide::dynamics::DynamicsOptions;
use hexaslide::kinematics::LinkModel;
use hexaslide::model::{PAPER_HOME_Z, Robot};
use hexaslide::planner::geometry::PathGeom;
use hexaslide::planner::plan::{PlanOptions, plan};
use hexaslide::planner::timing::machine::{MachineModel, time_path};
use hexaslide::planner::trajectory::{Move, PathInput, PathLimits, Waypoint, plan_trajectory};
use hexaslide::planner::types::TimingMode;
use hexaslide::planner::{AxisLimits, Synchronized6};

/// Ten waypoints around home, nine linear moves of about 1.1 s each: 9.7 s in all.
fn ten_waypoints(robot: &Robot) -> PathInput {
    let z = PAPER_HOME_Z;
    let pts = [
        [0.0, 0.0, z, 0.0, 0.0, 0.0],
        [0.04, 0.0, z, 0.0, 0.0, 0.02],
        [0.04, 0.04, z + 0.01, 0.02, 0.0, 0.0],
        [0.0, 0.04, z, 0.0, 0.02, 0.0],
        [-0.04, 0.04, z - 0.01, 0.0, 0.0, -0.02],
        [-0.04, 0.0, z, -0.02, 0.0, 0.0],
        [-0.04, -0.04, z + 0.01, 0.0, -0.02, 0.0],
        [0.0, -0.04, z, 0.0, 0.0, 0.02],
        [0.04, -0.04, z - 0.01, 0.02, 0.0, 0.0],
        [0.0, 0.0, z, 0.0, 0.0, 0.0],
    ];
    PathInput {
        waypoints: pts.iter().map(|&pose| Waypoint::new(pose, Move::Linear)).collect(),
        limits: PathLimits::new(
            robot,
            [0.04, 0.04, 0.04, 0.1, 0.1, 0.1],
            [0.5, 0.5, 0.5, 1.0, 1.0, 1.0],
            None,
        ),
        blend_tolerance: 0.0,
    }
}

fn planning(c: &mut Criterion) {
    let robot = Robot::paper();
    let input = ten_waypoints(&robot);
    let tr = plan_trajectory(&robot, &input, &[]).unwrap();
    eprintln!(
        "10-waypoint path: {:.3} s, {} samples at 1 kHz",
        tr.duration(),
        (tr.duration() * 1e3).ceil() + 1.0
    );
    let no_friction = PlanOptions {
        dynamics: DynamicsOptions { friction: false, ..Default::default() },
        timing: TimingMode::Coordinate,
        ..Default::default()
    };
    let friction = PlanOptions { timing: TimingMode::Coordinate, ..Default::default() };
    // Machine timing of the same path with the same coordinate limits as extra constraints:
    // the same duration (the coordinate limits bind), so the same samples.
    let machine = PlanOptions { timing: TimingMode::Machine, ..Default::default() };
    let machine_plan = plan(&robot, &input, &machine).unwrap();
    // The machine's own limits only: a much shorter plan.
    let mut own = input.clone();
    own.limits = PathLimits::machine(&robot);
    let own_plan = plan(&robot, &own, &machine).unwrap();
    let model = MachineModel {
        link_model: LinkModel::Slender,
        dynamics: DynamicsOptions::default(),
        cancel: Default::default(),
    };
    let intervals: usize = own
        .waypoints
        .windows(2)
        .map(|w| {
            time_path(&robot, &PathGeom::line(&w[0].pose, &w[1].pose), &own.limits, &model)
                .unwrap()
                .intervals()
        })
        .sum();
    eprintln!(
        "machine timing: {:.3} s with the coordinate limits ({} samples), {:.3} s at the machine's own limits ({} samples, {intervals} grid intervals)",
        machine_plan.trajectory.duration(),
        machine_plan.samples.len(),
        own_plan.trajectory.duration(),
        own_plan.samples.len()
    );
    let mut g = c.benchmark_group("plan");
    g.sample_size(20);
    g.bench_function("10 waypoints, 1 kHz, IK+dynamics slender, no friction", |b| {
        b.iter(|| plan(&robot, black_box(&input), &no_friction).unwrap().samples.len())
    });
    g.bench_function("10 waypoints, 1 kHz, IK+dynamics slender, friction", |b| {
        b.iter(|| plan(&robot, black_box(&input), &friction).unwrap().samples.len())
    });
    g.bench_function("10 waypoints, 1 kHz, machine timing, slender, friction", |b| {
        b.iter(|| plan(&robot, black_box(&input), &machine).unwrap().samples.len())
    });
    g.bench_function("10 waypoints, machine's own limits, machine timing, slender, friction", |b| {
        b.iter(|| plan(&robot, black_box(&own), &machine).unwrap().samples.len())
    });
    g.bench_function("10 waypoints, machine timing only (time_path of the nine lines), friction", |b| {
        b.iter(|| {
            own.waypoints
                .windows(2)
                .map(|w| {
                    time_path(&robot, &PathGeom::line(&w[0].pose, &w[1].pose), black_box(&own.limits), &model)
                        .unwrap()
                        .duration()
                })
                .sum::<f64>()
        })
    });
    g.bench_function("10 waypoints, planner only: plan_trajectory + state_at at 1 kHz", |b| {
        b.iter(|| {
            let tr = plan_trajectory(&robot, black_box(&input), &[]).unwrap();
            let n = (tr.duration() * 1e3).ceil() as usize;
            let mut acc = 0.0;
            for k in 0..=n {
                acc += tr.state_at(&robot, (k as f64 * 1e-3).min(tr.duration())).unwrap().pose[0];
            }
            acc
        })
    });
    g.finish();
}

fn profiles(c: &mut Criterion) {
    let d = [0.1, -0.05, 0.02, 0.3, -0.2, 0.0];
    let trap = [AxisLimits::trapezoid(0.5, 2.0); 6];
    let jerk = [AxisLimits::jerk_limited(0.5, 2.0, 20.0); 6];
    c.bench_function("profile: six axes synchronised, trapezoid", |b| {
        b.iter(|| Synchronized6::new(black_box(&d), black_box(&trap)).unwrap())
    });
    c.bench_function("profile: six axes synchronised, jerk-limited", |b| {
        b.iter(|| Synchronized6::new(black_box(&d), black_box(&jerk)).unwrap())
    });
}

criterion_group!(benches, planning, profiles);
criterion_main!(benches);
