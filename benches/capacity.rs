//! The capacity figures (issue 14): the datasheet at home with a 5 kg payload, a 1 mm slice
//! grid of 201 x 201 points, and a 5 mm box grid over the paper machine's reachable region at
//! zero orientation on both cores (the summary alone, as `"points": false` computes it; the
//! per-point reachability map; and every measure).
//!
//! Run: `cargo bench --bench capacity`. Figures and machine in README.md ("Capacity").

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hexaslide::capacity::workspace::Grid;
use hexaslide::capacity::{
    Axis, CapacityOptions, Detail, datasheet, workspace, workspace_summary, workspace_with,
};
use hexaslide::model::{MassProperties, PAPER_HOME_Z, Robot};
use nalgebra::{Matrix3, Vector3};

fn payload() -> MassProperties {
    MassProperties { mass: 5.0, cg: Vector3::new(0.0, 0.0, 0.05), inertia: Matrix3::zeros() }
}

/// The box that holds the reachable region of the paper machine at zero orientation (from the
/// datasheet's travel ranges at home, rounded out to 5 mm).
pub fn reachable_box() -> Grid {
    Grid::Positions {
        x: Axis { min: -0.515, max: 0.515, step: 0.005 },
        y: Axis { min: -0.505, max: 0.58, step: 0.005 },
        z: Axis { min: PAPER_HOME_Z - 0.505, max: PAPER_HOME_Z + 0.305, step: 0.005 },
        orientation: [0.0; 3],
    }
}

fn benches(c: &mut Criterion) {
    let robot = Robot::paper();
    let home = robot.home();
    let opts = CapacityOptions::default();
    let p = payload();
    c.bench_function("datasheet, home, 5 kg payload", |b| {
        b.iter(|| datasheet(&robot, Some(&p), black_box(&home), &opts).unwrap())
    });
    let loaded = robot.with_payload(&p).unwrap();
    // The T1 condition number at a pose near home: nalgebra's SVD (as `condition_number`), and
    // the 1-norm bound that decides most points of a reachability map.
    let t1: [[f64; 6]; 6] = {
        let near = [0.05, -0.03, PAPER_HOME_Z + 0.02, 0.02, 0.01, -0.03];
        let (_, n) = hexaslide::kinematics::inverse_kinematics_position(&loaded, &near).unwrap();
        let r = hexaslide::frames::rotation(near[3], near[4], near[5]);
        let c = Vector3::new(near[0], near[1], near[2]);
        let g = c + r * loaded.platform().cg;
        let gb = std::array::from_fn(|i| c + r * loaded.legs()[i].platform_joint - g);
        hexaslide::kinematics::forward::t1_matrix(&n, &gb)
    };
    c.bench_function("t1 condition, svd", |b| {
        b.iter(|| hexaslide::capacity::condition_number(black_box(&t1)))
    });
    c.bench_function("t1 condition within 1000, lu bound", |b| {
        b.iter(|| hexaslide::capacity::condition_within(black_box(&t1), 1000.0))
    });
    let a = Axis { min: -0.1, max: 0.1, step: 0.001 };
    let slice = Grid::Positions { x: a, y: a, z: Axis::single(PAPER_HOME_Z), orientation: [0.0; 3] };
    for threads in [1, 2] {
        c.bench_function(&format!("slice 201 x 201 at 1 mm, {threads} thread(s)"), |b| {
            b.iter(|| workspace(&loaded, black_box(&slice), &home, &opts, threads))
        });
    }
    let boxed = reachable_box();
    let mut group = c.benchmark_group("box");
    group.sample_size(10);
    group.bench_function(format!("box at 5 mm ({} points), reachability, 2 threads", boxed.len()), |b| {
        b.iter(|| workspace_with(&loaded, black_box(&boxed), &home, &opts, 2, Detail::Reachability))
    });
    group.bench_function(format!("box at 5 mm ({} points), summary only, 2 threads", boxed.len()), |b| {
        b.iter(|| workspace_summary(&loaded, black_box(&boxed), &home, 2))
    });
    group.bench_function(format!("box at 5 mm ({} points), every measure, 2 threads", boxed.len()), |b| {
        b.iter(|| workspace(&loaded, black_box(&boxed), &home, &opts, 2))
    });
    group.finish();
}

criterion_group!(capacity, benches);
criterion_main!(capacity);
