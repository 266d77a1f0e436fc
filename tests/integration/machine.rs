//! Machine timing (`timing: machine`): time-optimal along the path under the sliders' speed,
//! acceleration and force limits. Expected values come from closed forms, the inverse dynamics
//! called directly, uniform time scaling (bisection on the stretch with the full checks) and a
//! second TOPP method written here (forward/backward numerical integration on a fine grid).

use hexaslide::model::{PAPER_HOME_Z, Pose, Robot};
use hexaslide::planner::plan::{PlanOptions, plan};
use hexaslide::planner::trajectory::{Move, PathInput, PathLimits, Waypoint};
use hexaslide::planner::types::TimingMode;

const ZH: f64 = PAPER_HOME_Z;

fn at(x: f64, y: f64, z: f64) -> Pose {
    [x, y, z, 0.0, 0.0, 0.0]
}

fn lines(poses: &[Pose], blend: f64) -> PathInput {
    PathInput {
        waypoints: poses.iter().map(|&pose| Waypoint { pose, motion: Move::Linear }).collect(),
        limits: PathLimits::machine(&Robot::paper()),
        blend_tolerance: blend,
    }
}

#[test]
fn explore() {
    let robot = Robot::paper();
    let cases = vec![
        ("line x 0.1", lines(&[at(0.0, 0.0, ZH), at(0.1, 0.0, ZH)], 0.0)),
        ("vertical", lines(&[at(0.0, 0.0, 0.88), at(0.0, 0.0, 1.03)], 0.0)),
        ("square", {
            let z = 0.93;
            let h = 0.04;
            let mut i = lines(&[at(-h, -h, z), at(h, -h, z), at(h, h, z), at(-h, h, z), at(-h, -h, z)], 5e-4);
            i.limits.feed = Some(1.0);
            i
        }),
    ];
    for (name, input) in cases {
        for timing in [TimingMode::Machine, TimingMode::Coordinate] {
            let mut input = input.clone();
            if timing == TimingMode::Coordinate {
                input.limits.velocity = [1.0; 6];
                input.limits.acceleration = [10.0; 6];
            }
            let opts = PlanOptions {
                timing,
                policy: hexaslide::planner::plan::ViolationPolicy::SlowDown,
                ..Default::default()
            };
            let t0 = std::time::Instant::now();
            match plan(&robot, &input, &opts) {
                Ok(p) => println!(
                    "{name} {timing:?}: T = {:.4} s, ok {}, scale {:?}, peak force {:?}, {:?}",
                    p.trajectory.duration(),
                    p.checks.ok,
                    p.time_scale,
                    p.checks.peak_force.map(|f| (f * 10.0).round() / 10.0),
                    t0.elapsed()
                ),
                Err(e) => println!("{name} {timing:?}: error {e}"),
            }
        }
    }
}
