//! Geometric calibration (issue 22). The synthetic data come from a perturbed machine and the
//! existing IK and FK (the independent path: the true robot's IK gives the encoder readings,
//! its pose gives the instrument's readings; the fit must find the truth again). The residual
//! Jacobian is checked against central finite differences of the residuals.

use hexaslide::api::RobotFile;
use hexaslide::calibration::params::{COUNT, PER_LEG};
use hexaslide::calibration::residual::{rotate_pose, rotation_angle};
use hexaslide::calibration::{
    BallBar, Calibration, CalibrationError, Groups, Measurement, Noise, Observation, Options, Parameters,
    PointObservation, calibrate, residuals,
};
use hexaslide::cancel::Cancel;
use hexaslide::frames::rotation;
use hexaslide::kinematics::{FkOptions, forward_kinematics, inverse_kinematics_position};
use hexaslide::model::{LEGS, PAPER_HOME_Z, Pose, Robot, RobotSpec, paper_spec};
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A standard normal deviate (Box-Muller).
pub(crate) fn gauss(rng: &mut StdRng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// The true machine: every parameter of the paper's machine perturbed by about 0.5 mm, the rail
/// directions by about 0.5 mrad.
pub(crate) fn truth(seed: u64) -> Parameters {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut p = Parameters::nominal(&paper_spec());
    for j in 0..COUNT {
        // 0.5 mm, and 0.5 mrad for the rail directions: the same number.
        p.set(j, p.get(j) + 5e-4 * gauss(&mut rng));
    }
    p
}

/// Random poses about home: C within +-80 mm (x, y) and +-40 mm (z), angles within +-0.12 rad.
pub(crate) fn random_poses(rng: &mut StdRng, n: usize) -> Vec<Pose> {
    let paper = Robot::paper();
    let mut out = Vec::new();
    while out.len() < n {
        let p = [
            rng.random_range(-0.08..0.08),
            rng.random_range(-0.08..0.08),
            PAPER_HOME_Z + rng.random_range(-0.04..0.04),
            rng.random_range(-0.12..0.12),
            rng.random_range(-0.12..0.12),
            rng.random_range(-0.12..0.12),
        ];
        if inverse_kinematics_position(&paper, &p).is_ok() {
            out.push(p);
        }
    }
    out
}

/// Targets on the platform (platform frame).
pub(crate) const TARGETS: [[f64; 3]; 3] = [[0.12, 0.0, 0.0], [-0.06, 0.1, 0.01], [-0.06, -0.1, -0.02]];
/// Ball-bar pivots on the base and their platform balls.
const PIVOTS: [[f64; 3]; 3] = [[0.0, 0.0, 0.5], [0.3, 0.0, 0.6], [-0.15, 0.26, 0.55]];
const BALLS: [[f64; 3]; 2] = [[0.08, 0.03, 0.0], [-0.04, -0.07, 0.0]];

#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Kind {
    Pose,
    Points,
    BallBar,
}

/// Measurements of `truth` at `poses`, with the noise `noise` (or none).
pub(crate) fn simulate(
    truth: &RobotSpec,
    poses: &[Pose],
    kind: impl Fn(usize) -> Kind,
    noise: Option<(&Noise, &mut StdRng)>,
) -> Vec<Measurement> {
    let robot = Robot::new(truth.clone()).expect("true robot valid");
    let mut noise = noise;
    let sd = noise_of(&noise);
    let mut n = |s: f64| -> f64 {
        match &mut noise {
            Some((_, rng)) => s * gauss(rng),
            None => 0.0,
        }
    };
    poses
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let (lambda, _) = inverse_kinematics_position(&robot, x).expect("true robot reaches");
            let slider_position = std::array::from_fn(|k| lambda[k] + n(sd.slider));
            let r = rotation(x[3], x[4], x[5]);
            let c = Vector3::new(x[0], x[1], x[2]);
            let observation = match kind(i) {
                Kind::Pose => {
                    let mut p = *x;
                    for v in p.iter_mut().take(3) {
                        *v += n(sd.position);
                    }
                    let rv = Vector3::new(n(sd.orientation), n(sd.orientation), n(sd.orientation));
                    Observation::Pose(rotate_pose(&p, &rv))
                }
                Kind::Points => Observation::Points(
                    TARGETS
                        .iter()
                        .map(|t| {
                            let t = Vector3::from(*t);
                            let e = Vector3::new(n(sd.position), n(sd.position), n(sd.position));
                            PointObservation { target: t, position: c + r * t + e }
                        })
                        .collect(),
                ),
                Kind::BallBar => {
                    let base = Vector3::from(PIVOTS[i % PIVOTS.len()]);
                    let platform = Vector3::from(BALLS[(i / PIVOTS.len()) % BALLS.len()]);
                    let length = (c + r * platform - base).norm() + n(sd.length);
                    Observation::BallBar(BallBar { base, platform, length })
                }
            };
            Measurement { slider_position, observation }
        })
        .collect()
}

fn noise_of(n: &Option<(&Noise, &mut StdRng)>) -> Noise {
    match n {
        Some((sd, _)) => **sd,
        None => Noise { position: 0.0, orientation: 0.0, length: 0.0, slider: 0.0 },
    }
}

fn fit(ms: &[Measurement], validation: &[Measurement]) -> Calibration {
    calibrate(&paper_spec(), ms, validation, &Options::default(), &Cancel::default()).expect("calibrates")
}

/// Largest |calibrated - truth| over the parameters.
fn worst(c: &Calibration, truth: &Parameters) -> (f64, String) {
    c.parameters
        .iter()
        .enumerate()
        .map(|(j, p)| ((p.calibrated - truth.get(j)).abs(), p.name.clone()))
        .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
}

// ---------------------------------------------------------------------------------------------
// The Jacobian
// ---------------------------------------------------------------------------------------------

#[test]
fn the_residual_jacobian_matches_central_finite_differences_for_every_kind() {
    let truth = truth(1);
    let mut rng = StdRng::seed_from_u64(2);
    let poses = random_poses(&mut rng, 6);
    let kinds = [Kind::Pose, Kind::Points, Kind::BallBar];
    let ms = simulate(&truth.spec(), &poses, |i| kinds[i % 3], None);
    // Linearise away from both the truth and the nominal (residuals non-zero).
    let mut at = Parameters::nominal(&paper_spec());
    for j in 0..COUNT {
        at.set(j, at.get(j) + 3e-4 * ((j as f64) * 0.7).sin());
    }
    let (r, j) = residuals(&at, &ms).unwrap();
    assert!(r.amax() > 1e-5, "residuals should not vanish here");
    let h = 1e-6;
    let mut worst = 0.0_f64;
    for p in 0..COUNT {
        let (mut plus, mut minus) = (at.clone(), at.clone());
        plus.set(p, at.get(p) + h);
        minus.set(p, at.get(p) - h);
        let fd = (residuals(&plus, &ms).unwrap().0 - residuals(&minus, &ms).unwrap().0) / (2.0 * h);
        for row in 0..r.len() {
            let e = (fd[row] - j[(row, p)]).abs();
            assert!(
                e < 1e-6 * (1.0 + j[(row, p)].abs()),
                "row {row}, parameter {}: analytic {} vs finite differences {}",
                hexaslide::calibration::params::name(p),
                j[(row, p)],
                fd[row]
            );
            worst = worst.max(e);
        }
    }
    assert!(worst > 0.0);
}

#[test]
fn the_zero_moves_every_pose_residual_by_exactly_one_metre_per_metre() {
    // Closed form: lambda is measured from A0 + zero a, so d lambda / d zero = -1.
    let mut rng = StdRng::seed_from_u64(3);
    let poses = random_poses(&mut rng, 3);
    let ms = simulate(&paper_spec(), &poses, |_| Kind::Pose, None);
    let (_, j) = residuals(&Parameters::nominal(&paper_spec()), &ms).unwrap();
    for row in 0..j.nrows() {
        let leg = row % LEGS;
        assert!((j[(row, leg * PER_LEG + 4)] - 1.0).abs() < 1e-12);
    }
}

// ---------------------------------------------------------------------------------------------
// Recovery
// ---------------------------------------------------------------------------------------------

#[test]
fn noise_free_poses_recover_a_known_perturbation_to_a_nanometre() {
    let truth = truth(10);
    let mut rng = StdRng::seed_from_u64(11);
    let ms = simulate(&truth.spec(), &random_poses(&mut rng, 30), |_| Kind::Pose, None);
    let held = simulate(&truth.spec(), &random_poses(&mut rng, 10), |_| Kind::Pose, None);
    let c = fit(&ms, &held);
    assert_eq!(c.rank, COUNT, "every parameter identifiable from poses");
    assert!(c.unidentifiable.is_empty());
    let (w, name) = worst(&c, &truth);
    assert!(w < 1e-9, "{name} off by {w:e}");
    // Before: about a millimetre; after: nothing.
    let before = c.validation_before.as_ref().unwrap().position.unwrap();
    let after = c.validation_after.as_ref().unwrap().position.unwrap();
    assert!(before.max > 2e-4, "nominal error {:e}", before.max);
    assert!(after.max < 1e-9, "calibrated error {:e}", after.max);
    // The calibrated machine's IK is the truth's.
    let (rt, rc) = (Robot::new(truth.spec()).unwrap(), Robot::new(c.spec.clone()).unwrap());
    for p in random_poses(&mut rng, 5) {
        let (a, b) = (
            inverse_kinematics_position(&rt, &p).unwrap().0,
            inverse_kinematics_position(&rc, &p).unwrap().0,
        );
        for k in 0..LEGS {
            assert!((a[k] - b[k]).abs() < 1e-9);
        }
    }
}

#[test]
fn a_hand_perturbed_robot_file_is_recovered_in_what_the_ik_sees() {
    // The truth written directly as a robot file: rails moved in 3D (also along themselves),
    // rail ends turned, zeros, joints and link lengths changed. The parameterisation holds
    // the same machine (a move along the rail is a change of zero): the fitted IK must agree.
    let mut spec = paper_spec();
    for (i, leg) in spec.legs.iter_mut().enumerate() {
        let s = (i as f64 + 1.0) * 1e-4;
        leg.rail_start += Vector3::new(s, -0.7 * s, 0.4 * s);
        leg.rail_end += Vector3::new(-0.5 * s, 0.9 * s, 0.2 * s);
        leg.zero = 3e-4 - 1e-4 * i as f64;
        leg.platform_joint += Vector3::new(0.3 * s, 0.2 * s, -0.6 * s);
        leg.link_length = Some(0.9 + 0.5 * s);
    }
    let mut rng = StdRng::seed_from_u64(12);
    let ms = simulate(&spec, &random_poses(&mut rng, 30), |_| Kind::Pose, None);
    let c = fit(&ms, &[]);
    let (rt, rc) = (Robot::new(spec.clone()).unwrap(), Robot::new(c.spec.clone()).unwrap());
    for p in random_poses(&mut rng, 10) {
        let (a, b) = (
            inverse_kinematics_position(&rt, &p).unwrap().0,
            inverse_kinematics_position(&rc, &p).unwrap().0,
        );
        for k in 0..LEGS {
            assert!((a[k] - b[k]).abs() < 1e-9, "leg {k}: {} vs {}", a[k], b[k]);
        }
    }
    for i in 0..LEGS {
        assert!((c.spec.legs[i].platform_joint - spec.legs[i].platform_joint).norm() < 1e-9);
        let l = c.spec.legs[i].link_length.unwrap_or(c.spec.link.length);
        assert!((l - spec.legs[i].link_length.unwrap()).abs() < 1e-9);
        // Rail direction recovered; the stroke keeps its nominal physical length.
        let (a_true, a_fit) = (
            (spec.legs[i].rail_end - spec.legs[i].rail_start).normalize(),
            (c.spec.legs[i].rail_end - c.spec.legs[i].rail_start).normalize(),
        );
        assert!((a_true - a_fit).norm() < 1e-9);
        let nominal = &paper_spec().legs[i];
        let stroke = (c.spec.legs[i].rail_end - c.spec.legs[i].rail_start).norm();
        assert!((stroke - (nominal.rail_end - nominal.rail_start).norm()).abs() < 1e-12);
    }
}

#[test]
fn target_points_alone_recover_the_perturbation() {
    let truth = truth(20);
    let mut rng = StdRng::seed_from_u64(21);
    let ms = simulate(&truth.spec(), &random_poses(&mut rng, 30), |_| Kind::Points, None);
    let c = fit(&ms, &[]);
    assert_eq!(c.rank, COUNT);
    let (w, name) = worst(&c, &truth);
    assert!(w < 1e-9, "{name} off by {w:e}");
    assert!(c.fit_before.point.unwrap().max > 1e-4);
    assert!(c.fit_after.point.unwrap().max < 1e-9);
    assert!(c.fit_after.position.is_none() && c.fit_after.ball_bar.is_none());
}

#[test]
fn mixed_poses_points_and_ball_bars_recover_the_perturbation() {
    let truth = truth(30);
    let mut rng = StdRng::seed_from_u64(31);
    let kinds = [Kind::Pose, Kind::Points, Kind::BallBar];
    let ms = simulate(&truth.spec(), &random_poses(&mut rng, 45), |i| kinds[i % 3], None);
    let c = fit(&ms, &[]);
    assert_eq!(c.rank, COUNT);
    let (w, name) = worst(&c, &truth);
    assert!(w < 1e-9, "{name} off by {w:e}");
    for s in [c.fit_after.position, c.fit_after.point, c.fit_after.ball_bar] {
        assert!(s.unwrap().max < 1e-9);
    }
}

#[test]
fn ball_bars_alone_are_reported_rank_deficient_with_the_combinations_kept_nominal() {
    let truth = truth(40);
    let mut rng = StdRng::seed_from_u64(41);
    // One pivot, one ball: the bar cannot see rotations of the base about the pivot, nor of the
    // platform about its ball.
    let poses = random_poses(&mut rng, 120);
    let robot = Robot::new(truth.spec()).unwrap();
    let (base, ball) = (Vector3::new(0.0, 0.0, 0.5), Vector3::new(0.08, 0.03, 0.0));
    let ms: Vec<Measurement> = poses
        .iter()
        .map(|x| {
            let (lambda, _) = inverse_kinematics_position(&robot, x).unwrap();
            let c = Vector3::new(x[0], x[1], x[2]);
            let length = (c + rotation(x[3], x[4], x[5]) * ball - base).norm();
            Measurement {
                slider_position: lambda,
                observation: Observation::BallBar(BallBar { base, platform: ball, length }),
            }
        })
        .collect();
    let c = fit(&ms, &[]);
    assert!(c.rank < COUNT, "rank {}", c.rank);
    assert_eq!(c.unidentifiable.len(), COUNT - c.rank);
    assert!(c.parameters.iter().any(|p| !p.identifiable && p.std.is_none()));
    // The lengths are fitted all the same.
    assert!(c.fit_after.ball_bar.unwrap().max < 1e-8, "{:?}", c.fit_after.ball_bar);
    // Each reported combination is a direction the residuals do not see (to first order): an
    // independent check through the residuals.
    let at = Parameters::nominal(&paper_spec());
    let mut cal = at.clone();
    for (j, p) in c.parameters.iter().enumerate() {
        cal.set(j, p.calibrated);
    }
    let (r0, _) = residuals(&cal, &ms).unwrap();
    for comb in &c.unidentifiable {
        let mut moved = cal.clone();
        for (name, w) in &comb.terms {
            let j = (0..COUNT).find(|&j| &hexaslide::calibration::params::name(j) == name).unwrap();
            moved.set(j, cal.get(j) + 1e-5 * w);
        }
        let (r1, _) = residuals(&moved, &ms).unwrap();
        assert!(
            (r1 - &r0).amax() < 1e-8,
            "a 10 µm step along an unidentifiable combination moved a residual"
        );
    }
}

#[test]
fn poses_that_only_translate_cannot_tell_a_platform_joint_from_a_rail_point() {
    // With R = 1 throughout, lambda depends on CB' - A0 - zero a only: 3 combinations per leg.
    let truth = truth(50);
    let mut rng = StdRng::seed_from_u64(51);
    let poses: Vec<Pose> =
        random_poses(&mut rng, 30).into_iter().map(|p| [p[0], p[1], p[2], 0.0, 0.0, 0.0]).collect();
    let c = fit(&simulate(&truth.spec(), &poses, |_| Kind::Pose, None), &[]);
    assert_eq!(c.rank, COUNT - 3 * LEGS);
    assert_eq!(c.unidentifiable.len(), 3 * LEGS);
    for p in &c.parameters {
        let joint_or_point =
            p.name.contains("platform_joint") || p.name.contains("rail_point") || p.name.ends_with("zero");
        assert_eq!(p.identifiable, !joint_or_point, "{}", p.name);
    }
    // The unseen combinations keep the nominal: the platform joints moved only as much as the
    // minimum-norm gauge needs, far less than the true 0.5 mm perturbation... and the fit is
    // still exact in what the poses can see.
    assert!(c.fit_after.position.unwrap().max < 1e-9);
}

#[test]
fn noisy_poses_give_parameters_within_three_sigma_and_reach_the_noise_floor() {
    let noise = Noise::default();
    let (mut inside, mut total) = (0, 0);
    for seed in [100, 200, 300] {
        let truth = truth(seed);
        let mut rng = StdRng::seed_from_u64(seed + 1);
        let poses = random_poses(&mut rng, 50);
        let held_poses = random_poses(&mut rng, 30);
        let ms = simulate(&truth.spec(), &poses, |_| Kind::Pose, Some((&noise, &mut rng)));
        let held = simulate(&truth.spec(), &held_poses, |_| Kind::Pose, Some((&noise, &mut rng)));
        let c = fit(&ms, &held);
        for (j, p) in c.parameters.iter().enumerate() {
            if let Some(s) = p.std {
                total += 1;
                if (p.calibrated - truth.get(j)).abs() <= 3.0 * s {
                    inside += 1;
                }
            }
        }
        // The noise floor: the true machine's own held-out pose error on the same noisy data.
        let rt = Robot::new(truth.spec()).unwrap();
        let floor = {
            let e: Vec<f64> = held
                .iter()
                .map(|m| {
                    let x = forward_kinematics(&rt, &m.slider_position, &FkOptions::default()).unwrap().pose;
                    let Observation::Pose(p) = &m.observation else { unreachable!() };
                    (Vector3::new(x[0], x[1], x[2]) - Vector3::new(p[0], p[1], p[2])).norm()
                })
                .collect();
            (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
        };
        let after = c.validation_after.unwrap().position.unwrap().rms;
        let before = c.validation_before.unwrap().position.unwrap().rms;
        assert!(after <= 1.2 * floor, "seed {seed}: held-out {after:e} vs noise floor {floor:e}");
        assert!(before > 20.0 * floor, "seed {seed}: before {before:e}");
        // The weighted residual is at the noise level.
        assert!((0.7..1.3).contains(&c.weighted_rms.1), "weighted RMS {}", c.weighted_rms.1);
    }
    assert!(total >= 3 * COUNT - 3);
    assert!(inside as f64 >= 0.95 * total as f64, "{inside} of {total} within 3 sigma");
}

#[test]
fn the_calibrated_file_round_trips_through_toml_and_json_with_the_same_ik() {
    let truth = truth(60);
    let mut rng = StdRng::seed_from_u64(61);
    let c = fit(&simulate(&truth.spec(), &random_poses(&mut rng, 20), |_| Kind::Pose, None), &[]);
    let file = RobotFile::from_spec(&c.spec);
    let robot = Robot::new(c.spec.clone()).unwrap();
    let from_toml = RobotFile::from_toml_str(&toml::to_string(&file).unwrap()).unwrap().to_robot().unwrap();
    let from_json =
        RobotFile::from_json_str(&serde_json::to_string(&file).unwrap()).unwrap().to_robot().unwrap();
    for back in [from_toml, from_json] {
        assert_eq!(back.spec(), robot.spec());
        for p in random_poses(&mut rng, 5) {
            assert_eq!(
                inverse_kinematics_position(&back, &p).unwrap().0,
                inverse_kinematics_position(&robot, &p).unwrap().0
            );
        }
    }
}

#[test]
fn only_the_chosen_groups_move() {
    let truth = truth(70);
    let mut rng = StdRng::seed_from_u64(71);
    let ms = simulate(&truth.spec(), &random_poses(&mut rng, 20), |_| Kind::Pose, None);
    let opts = Options {
        groups: Groups { rails: false, platform_joints: false, ..Groups::default() },
        ..Options::default()
    };
    let c = calibrate(&paper_spec(), &ms, &[], &opts, &Cancel::default()).unwrap();
    for p in &c.parameters {
        let fitted = p.name.ends_with("zero") || p.name.ends_with("link_length");
        assert_eq!(p.fitted, fitted, "{}", p.name);
        if !fitted {
            assert_eq!(p.calibrated, p.nominal, "{}", p.name);
        }
    }
    assert_eq!(c.rank, 2 * LEGS);
}

// ---------------------------------------------------------------------------------------------
// Bad inputs
// ---------------------------------------------------------------------------------------------

fn err(ms: &[Measurement], validation: &[Measurement], opts: &Options) -> CalibrationError {
    calibrate(&paper_spec(), ms, validation, opts, &Cancel::default()).unwrap_err()
}

#[test]
fn bad_inputs_are_refused_naming_their_field() {
    let mut rng = StdRng::seed_from_u64(80);
    let poses = random_poses(&mut rng, 12);
    let good = simulate(&paper_spec(), &poses, |i| if i % 2 == 0 { Kind::Pose } else { Kind::Points }, None);
    let o = Options::default();
    // Too few equations: 8 poses give 48 < 54.
    let e = err(
        &good
            .iter()
            .filter(|m| matches!(m.observation, Observation::Pose(_)))
            .take(4)
            .cloned()
            .collect::<Vec<_>>(),
        &[],
        &o,
    );
    assert!(matches!(e, CalibrationError::TooFewEquations { equations: 24, parameters: 54 }), "{e}");
    assert_eq!(e.field(), "measurements");
    let mut bad = good.clone();
    bad[2].slider_position[3] = f64::NAN;
    assert_eq!(err(&bad, &[], &o).field(), "measurements[2].slider_position[3]");
    let mut bad = good.clone();
    bad[0].observation = Observation::Pose([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]);
    let e = err(&bad, &[], &o);
    assert!(matches!(e, CalibrationError::Unreachable { .. }), "{e}");
    assert_eq!(e.field(), "measurements[0].pose");
    let mut bad = good.clone();
    if let Observation::Points(p) = &mut bad[1].observation {
        p[0].position.x += 0.2;
    }
    let e = err(&bad, &[], &o);
    assert!(matches!(e, CalibrationError::Implausible { .. }), "{e}");
    assert_eq!(e.field(), "measurements[1].points[0].position");
    let mut bad = good.clone();
    if let Observation::Points(p) = &mut bad[3].observation {
        p[1].target = Vector3::new(40.0, 0.0, 0.0);
    }
    assert_eq!(err(&bad, &[], &o).field(), "measurements[3].points[1].target");
    let mut bad = good.clone();
    bad[4].slider_position[1] += 0.08;
    assert_eq!(err(&bad, &[], &o).field(), "measurements[4].slider_position[1]");
    // The validation set is checked the same way.
    let mut held = good[..2].to_vec();
    held[1].slider_position[0] = f64::INFINITY;
    assert_eq!(err(&good, &held, &o).field(), "validation[1].slider_position[0]");
    let o2 = Options { noise: Noise { slider: -1.0, ..Noise::default() }, ..o };
    assert_eq!(err(&good, &[], &o2).field(), "noise.slider");
    let bar = Measurement {
        slider_position: good[0].slider_position,
        observation: Observation::BallBar(BallBar {
            base: Vector3::zeros(),
            platform: Vector3::zeros(),
            length: -1.0,
        }),
    };
    let mut bad = good.clone();
    bad.push(bar);
    assert_eq!(err(&bad, &[], &o).field(), "measurements[12].ball_bar.length");
}

#[test]
fn a_fit_out_of_iterations_says_so_with_its_last_residual() {
    let truth = truth(90);
    let mut rng = StdRng::seed_from_u64(91);
    let ms = simulate(&truth.spec(), &random_poses(&mut rng, 20), |_| Kind::Pose, None);
    let o = Options { max_iterations: 1, ..Options::default() };
    let e = err(&ms, &[], &o);
    let CalibrationError::NotConverged { iterations, rms, .. } = e else { panic!("{e}") };
    assert_eq!(iterations, 1);
    assert!(rms.is_finite() && rms > 0.0);
    assert!(e_text(&ms, &o).contains("did not converge"));
}

fn e_text(ms: &[Measurement], o: &Options) -> String {
    err(ms, &[], o).to_string()
}

#[test]
fn a_cancelled_token_stops_the_fit() {
    let truth = truth(95);
    let mut rng = StdRng::seed_from_u64(96);
    let ms = simulate(&truth.spec(), &random_poses(&mut rng, 20), |_| Kind::Pose, None);
    let cancel = Cancel::new(None);
    cancel.cancel();
    let e = calibrate(&paper_spec(), &ms, &[], &Options::default(), &cancel).unwrap_err();
    assert!(matches!(e, CalibrationError::Cancelled(_)), "{e}");
}

#[test]
fn the_orientation_error_is_the_rotation_angle_and_never_nan() {
    // Against nalgebra's axis-angle constructor, down to angles where acos loses every digit.
    for a in [0.0, 1e-14, 1e-12, 1e-9, 1e-6, 0.1, 1.0, 3.0] {
        let m = nalgebra::Rotation3::from_scaled_axis(Vector3::new(0.3, -0.5, 0.8).normalize() * a);
        let got = rotation_angle(m.matrix());
        assert!((got - a).abs() <= 1e-15 + 1e-12 * a, "{a:e}: {got:e}");
    }
    // A noise-free fit: every orientation error is finite (tiny), their RMS too.
    let truth = truth(70);
    let mut rng = StdRng::seed_from_u64(71);
    let ms = simulate(&truth.spec(), &random_poses(&mut rng, 30), |_| Kind::Pose, None);
    let o = fit(&ms, &[]).fit_after.orientation.unwrap();
    assert!(o.rms.is_finite() && o.rms < 1e-8 && o.max < 1e-8, "{o:?}");
}
