//! The calibration figure of issue 22: 200 tracker poses, all 54 parameters, fitted from the
//! nominal paper machine to a machine perturbed by about 0.5 mm (0.5 mrad for the rail
//! directions), with the default noise (10 µm, 20 µrad, 1 µm on the encoders); and the
//! README example's size, 50 poses with 30 held out.
//!
//! Run: `cargo bench --bench calibration`. Figures and machine in README.md ("Calibration").

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hexaslide::calibration::params::COUNT;
use hexaslide::calibration::residual::rotate_pose;
use hexaslide::calibration::{Measurement, Noise, Observation, Options, Parameters, calibrate};
use hexaslide::cancel::Cancel;
use hexaslide::kinematics::inverse_kinematics_position;
use hexaslide::model::{PAPER_HOME_Z, Pose, Robot, paper_spec};
use nalgebra::Vector3;

/// SplitMix64 uniforms and Box-Muller normals: deterministic data without a dependency.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let u1 = self.unit().max(1e-300);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// `n` noisy tracker-pose measurements of a perturbed machine about home.
fn data(rng: &mut Rng, truth: &Robot, n: usize) -> Vec<Measurement> {
    let half = [0.08, 0.08, 0.04, 0.12, 0.12, 0.12];
    let sd = Noise::default();
    let mut out = Vec::new();
    while out.len() < n {
        let mut x: Pose = std::array::from_fn(|k| (2.0 * rng.unit() - 1.0) * half[k]);
        x[2] += PAPER_HOME_Z;
        let Ok((lambda, _)) = inverse_kinematics_position(truth, &x) else { continue };
        if inverse_kinematics_position(&Robot::paper(), &x).is_err() {
            continue;
        }
        let slider_position = std::array::from_fn(|k| lambda[k] + sd.slider * rng.gauss());
        for v in x.iter_mut().take(3) {
            *v += sd.position * rng.gauss();
        }
        let rv = Vector3::new(rng.gauss(), rng.gauss(), rng.gauss()) * sd.orientation;
        out.push(Measurement { slider_position, observation: Observation::Pose(rotate_pose(&x, &rv)) });
    }
    out
}

fn benches(c: &mut Criterion) {
    let mut rng = Rng(22);
    let mut p = Parameters::nominal(&paper_spec());
    for j in 0..COUNT {
        p.set(j, p.get(j) + 5e-4 * rng.gauss());
    }
    let truth = Robot::new(p.spec()).unwrap();
    let nominal = paper_spec();
    let opts = Options::default();
    let ms200 = data(&mut rng, &truth, 200);
    let ms50 = data(&mut rng, &truth, 50);
    let held30 = data(&mut rng, &truth, 30);
    c.bench_function("calibrate, 200 tracker poses, 54 parameters", |b| {
        b.iter(|| calibrate(&nominal, black_box(&ms200), &[], &opts, &Cancel::default()).unwrap())
    });
    c.bench_function("calibrate, 50 tracker poses + 30 held out, 54 parameters", |b| {
        b.iter(|| calibrate(&nominal, black_box(&ms50), &held30, &opts, &Cancel::default()).unwrap())
    });
}

criterion_group! {
    name = calibration;
    config = Criterion::default().sample_size(20);
    targets = benches
}
criterion_main!(calibration);
