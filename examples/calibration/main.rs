//! The README's calibration example (issue 22) and the Goals, measured.
//!
//! The machine "as built" is the paper machine with every geometric parameter perturbed by
//! about 0.5 mm (the rail directions by about 0.5 mrad); its tracker and encoder readings are
//! simulated through the existing inverse kinematics (the true machine's IK gives the encoder
//! readings, the pose the tracker's), with seeded Gaussian noise of 10 µm and 20 µrad on the
//! tracker and 1 µm on the encoders (the defaults of `noise`).
//!
//! - `cargo run --release --example calibration -- data` rewrites the data set next to this
//!   file: `as-built.toml` (the true machine, for checking only), `poses-request.json` (the
//!   `calibration-poses` request of the 50 fitted poses) and `request.json` (the `calibrate`
//!   request: the 50 chosen poses' readings and 30 random held-out ones).
//! - `cargo run --release --example calibration -- goals` prints the Goals numbers over five
//!   machines (seeds): held-out error before and after against the noise floor, the fraction
//!   of identifiable parameters within 3 reported standard deviations, and the condition
//!   number of the chosen poses against random ones.

use std::path::Path;

use hexaslide::api::calibration::{CalibrateRequest, MeasurementIn};
use hexaslide::api::calibration_poses::{PosesRequest, calibration_poses};
use hexaslide::api::{RobotFile, Robots};
use hexaslide::calibration::params::COUNT;
use hexaslide::calibration::poses::{Region, within_limits};
use hexaslide::calibration::residual::rotate_pose;
use hexaslide::calibration::{Measurement, Noise, Observation, Options, Parameters, calibrate};
use hexaslide::cancel::Cancel;
use hexaslide::kinematics::{FkOptions, forward_kinematics, inverse_kinematics_position};
use hexaslide::model::{Pose, Robot, RobotSpec, paper_spec};
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The data set's machine.
const DATA_SEED: u64 = 22;
/// Fitted and held-out poses.
const FIT: usize = 50;
const HELD_OUT: usize = 30;

/// A standard normal deviate (Box-Muller).
fn gauss(rng: &mut StdRng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// The machine as built: every parameter of the paper machine moved by 0.5 mm (or 0.5 mrad)
/// times a standard normal deviate.
fn as_built(seed: u64) -> Parameters {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut p = Parameters::nominal(&paper_spec());
    for j in 0..COUNT {
        p.set(j, p.get(j) + 5e-4 * gauss(&mut rng));
    }
    p
}

/// The `calibration-poses` request of the fitted poses.
fn poses_request(seed: u64) -> String {
    format!("{{\"count\": {FIT}, \"kind\": \"pose\", \"seed\": {seed}}}\n")
}

/// `n` random poses of the default region that both the nominal and the true machine reach
/// within every limit.
fn random_poses(rng: &mut StdRng, truth: &Robot, n: usize) -> Vec<Pose> {
    let nominal = Robot::paper();
    let region = Region::about(&nominal.home());
    let mut out = Vec::new();
    while out.len() < n {
        let p: Pose = std::array::from_fn(|k| rng.random_range(region.min[k]..region.max[k]));
        if within_limits(&nominal, &p) && within_limits(truth, &p) {
            out.push(p);
        }
    }
    out
}

/// The true machine's readings at `poses`, with the noise `sd`.
fn measure(truth: &Robot, poses: &[Pose], sd: &Noise, rng: &mut StdRng) -> Vec<Measurement> {
    poses
        .iter()
        .map(|x| {
            let (lambda, _) = inverse_kinematics_position(truth, x).expect("the true machine reaches");
            let slider_position = std::array::from_fn(|k| lambda[k] + sd.slider * gauss(rng));
            let mut p = *x;
            for v in p.iter_mut().take(3) {
                *v += sd.position * gauss(rng);
            }
            let rv = Vector3::new(gauss(rng), gauss(rng), gauss(rng)) * sd.orientation;
            Measurement { slider_position, observation: Observation::Pose(rotate_pose(&p, &rv)) }
        })
        .collect()
}

/// Rounded to a nanometre (or nanoradian): far below the noise, and a readable file.
fn nm(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

fn wire(ms: &[Measurement]) -> Vec<MeasurementIn> {
    ms.iter()
        .map(|m| {
            let Observation::Pose(p) = &m.observation else { unreachable!("poses only") };
            MeasurementIn {
                slider_position: m.slider_position.map(nm),
                pose: Some(p.map(nm)),
                points: None,
                ball_bar: None,
            }
        })
        .collect()
}

/// The RMS of the true machine's own position error on noisy held-out readings: FK of the
/// noisy encoder readings against the noisy tracker poses (the noise floor).
fn noise_floor(truth: &Robot, held: &[Measurement]) -> f64 {
    let e2: f64 = held
        .iter()
        .map(|m| {
            let x = forward_kinematics(truth, &m.slider_position, &FkOptions::default()).expect("FK").pose;
            let Observation::Pose(p) = &m.observation else { unreachable!("poses only") };
            (Vector3::new(x[0], x[1], x[2]) - Vector3::new(p[0], p[1], p[2])).norm_squared()
        })
        .sum();
    (e2 / held.len() as f64).sqrt()
}

/// One machine: its data set (fit and held-out readings) and the selection's conditions.
struct Case {
    params: Parameters,
    truth: RobotSpec,
    fit: Vec<Measurement>,
    held: Vec<Measurement>,
    condition: f64,
    random_condition: f64,
}

fn case(seed: u64) -> Case {
    let params = as_built(seed);
    let truth = params.spec();
    let robot = Robot::new(truth.clone()).expect("the true machine is valid");
    let req: PosesRequest = serde_json::from_str(&poses_request(seed)).expect("request");
    let sel = calibration_poses(&Robots::builtin(), &req, &Cancel::default()).expect("poses");
    let mut rng = StdRng::seed_from_u64(seed + 1000);
    let sd = Noise::default();
    let fit = measure(&robot, &sel.poses, &sd, &mut rng);
    let held_poses = random_poses(&mut rng, &robot, HELD_OUT);
    let held = measure(&robot, &held_poses, &sd, &mut rng);
    Case { params, truth, fit, held, condition: sel.condition, random_condition: sel.random_condition }
}

fn data(dir: &Path) -> anyhow::Result<()> {
    let c = case(DATA_SEED);
    let mut spec = c.truth.clone();
    spec.name = "paper-as-built".into();
    std::fs::write(dir.join("as-built.toml"), RobotFile::from_spec(&spec).to_toml_with_units()?)?;
    std::fs::write(dir.join("poses-request.json"), poses_request(DATA_SEED))?;
    let req = CalibrateRequest {
        robot: Default::default(),
        measurements: wire(&c.fit),
        noise: Default::default(),
        validation: wire(&c.held),
        parameters: None,
        name: None,
        max_iterations: None,
    };
    let mut v = serde_json::to_value(&req)?;
    let o = v.as_object_mut().expect("an object");
    o.retain(|_, x| !x.is_null() && x.as_object().is_none_or(|m| !m.is_empty()));
    // One measurement a line: a file to read, and short diffs.
    let list = |key: &str| -> anyhow::Result<String> {
        let lines: Vec<String> =
            o[key].as_array().expect("a list").iter().map(serde_json::to_string).collect::<Result<_, _>>()?;
        Ok(format!("  \"{key}\": [\n    {}\n  ]", lines.join(",\n    ")))
    };
    let text = format!(
        "{{\n  \"robot\": {},\n{},\n{}\n}}\n",
        serde_json::to_string(&o["robot"])?,
        list("measurements")?,
        list("validation")?
    );
    std::fs::write(dir.join("request.json"), text)?;
    println!(
        "wrote {}: {} fitted poses (condition {:.1}; {:.1} for random poses), {} held out",
        dir.display(),
        c.fit.len(),
        c.condition,
        c.random_condition,
        c.held.len()
    );
    Ok(())
}

fn goals() {
    println!(
        "seed | held-out position RMS before | after | noise floor | after/floor | within 3 sigma | condition chosen | random"
    );
    let (mut inside, mut total, mut worst_ratio) = (0usize, 0usize, 0.0f64);
    for seed in 1..=5 {
        let c = case(seed);
        let cal = calibrate(&paper_spec(), &c.fit, &c.held, &Options::default(), &Cancel::default())
            .expect("calibrates");
        let (mut i, mut t) = (0, 0);
        for (j, p) in cal.parameters.iter().enumerate() {
            if let Some(s) = p.std {
                t += 1;
                if (p.calibrated - c.params.get(j)).abs() <= 3.0 * s {
                    i += 1;
                }
            }
        }
        inside += i;
        total += t;
        let truth = Robot::new(c.truth.clone()).expect("valid");
        let floor = noise_floor(&truth, &c.held);
        let before = cal.validation_before.expect("validation").position.expect("poses").rms;
        let after = cal.validation_after.expect("validation").position.expect("poses").rms;
        worst_ratio = worst_ratio.max(after / floor);
        println!(
            "{seed} | {:.3} mm | {:.2} µm | {:.2} µm | {:.3} | {i} of {t} | {:.1} | {:.1}",
            before * 1e3,
            after * 1e6,
            floor * 1e6,
            after / floor,
            c.condition,
            c.random_condition
        );
    }
    println!(
        "all: after/floor at most {worst_ratio:.3}; {inside} of {total} identifiable parameters ({:.1}%) within 3 sigma",
        100.0 * inside as f64 / total as f64
    );
}

fn main() -> anyhow::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/calibration");
    match std::env::args().nth(1).as_deref() {
        Some("data") => data(&dir),
        Some("goals") => {
            goals();
            Ok(())
        }
        _ => anyhow::bail!("usage: cargo run --release --example calibration -- data | goals"),
    }
}
