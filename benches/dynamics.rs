//! Per-sample cost of IK plus inverse dynamics, and of the paper's 3 s trajectory.
//!
//! Run: `cargo bench --bench dynamics`. Figures and machine in README.md ("Speed").

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hexaslide::dynamics::{Dynamics, DynamicsOptions, force_contributions, inverse_dynamics};
use hexaslide::kinematics::{Kinematics, LinkModel, PoseState, inverse_kinematics};
use hexaslide::model::Robot;
use hexaslide::trajectories::circle;

/// IK and inverse dynamics in place, as the planner's sampling loop does.
fn sample(
    robot: &Robot,
    kin: &mut Kinematics,
    dynamics: &mut Dynamics,
    state: &PoseState,
    model: LinkModel,
    opts: &DynamicsOptions,
) -> [f64; 6] {
    kin.update(robot, state, model).unwrap();
    dynamics.update(robot, kin, opts).unwrap();
    dynamics.force
}

fn per_sample(c: &mut Criterion) {
    let robot = Robot::paper();
    let state = circle(&robot, 0.1, 40.0, 0.37);
    let no_friction = DynamicsOptions { friction: false, ..Default::default() };
    let friction = DynamicsOptions::default();
    let mut kin = inverse_kinematics(&robot, &state, LinkModel::Slender).unwrap();
    let mut d = Dynamics::default();
    c.bench_function("ik+id slender, no friction", |b| {
        b.iter(|| sample(&robot, &mut kin, &mut d, black_box(&state), LinkModel::Slender, &no_friction))
    });
    c.bench_function("ik+id exact, friction", |b| {
        b.iter(|| sample(&robot, &mut kin, &mut d, black_box(&state), LinkModel::Exact, &friction))
    });
    c.bench_function("ik+id slender, no friction, by value", |b| {
        b.iter(|| {
            let kin = inverse_kinematics(&robot, black_box(&state), LinkModel::Slender).unwrap();
            inverse_dynamics(&robot, &kin, &no_friction).unwrap().force
        })
    });
    c.bench_function("ik only, slender", |b| {
        b.iter(|| inverse_kinematics(&robot, black_box(&state), LinkModel::Slender).unwrap())
    });
    c.bench_function("ik+id+contributions exact, friction", |b| {
        b.iter(|| {
            let kin = inverse_kinematics(&robot, black_box(&state), LinkModel::Exact).unwrap();
            let d = inverse_dynamics(&robot, &kin, &friction).unwrap();
            force_contributions(&robot, &kin, &friction, &d).unwrap()
        })
    });
}

fn trajectory(c: &mut Criterion) {
    let robot = Robot::paper();
    let states: Vec<PoseState> = (0..=600).map(|k| circle(&robot, 0.1, 40.0, k as f64 * 0.005)).collect();
    let no_friction = DynamicsOptions { friction: false, ..Default::default() };
    let friction = DynamicsOptions::default();
    let mut kin = inverse_kinematics(&robot, &states[0], LinkModel::Slender).unwrap();
    let mut d = Dynamics::default();
    for (name, model, opts) in [
        ("paper circle 601 samples, slender, no friction", LinkModel::Slender, &no_friction),
        ("paper circle 601 samples, slender, friction", LinkModel::Slender, &friction),
        ("paper circle 601 samples, exact, friction", LinkModel::Exact, &friction),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for s in black_box(&states) {
                    acc += sample(&robot, &mut kin, &mut d, s, model, opts)[0];
                }
                acc
            })
        });
    }
}

criterion_group!(benches, per_sample, trajectory);
criterion_main!(benches);
