//! Per-leg geometry of the robot file: the encoder `zero` (where lambda = 0 lies along the rail)
//! and the optional per-leg `link_length`. Expected values: the closed form "a moved zero shifts
//! lambda by exactly the zero", a bisection on |B - A(lambda)| = l written here, the physical
//! stroke ends that do not move.

use hexaslide::api::RobotFile;
use hexaslide::checks::{ViolationKind, stroke_margins, violations};
use hexaslide::kinematics::{LinkModel, PoseState, inverse_kinematics, inverse_kinematics_position};
use hexaslide::model::{LEGS, PAPER_HOME_Z, Pose, Robot, paper_spec};
use nalgebra::Vector3;

const ZEROS: [f64; LEGS] = [0.01, -0.02, 0.003, 0.0, 0.25, -0.004];

fn poses() -> Vec<Pose> {
    vec![
        [0.0, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.0],
        [0.05, -0.03, PAPER_HOME_Z + 0.02, 0.04, -0.03, 0.1],
        [-0.08, 0.06, PAPER_HOME_Z - 0.03, -0.05, 0.02, -0.2],
    ]
}

fn zeroed() -> Robot {
    let mut spec = paper_spec();
    for (leg, z) in spec.legs.iter_mut().zip(ZEROS) {
        leg.zero = z;
    }
    Robot::new(spec).expect("valid")
}

#[test]
fn a_moved_encoder_zero_shifts_every_slider_position_by_exactly_the_zero() {
    let (paper, moved) = (Robot::paper(), zeroed());
    for pose in poses() {
        let (l0, _) = inverse_kinematics_position(&paper, &pose).unwrap();
        let (lz, _) = inverse_kinematics_position(&moved, &pose).unwrap();
        let k0 = inverse_kinematics(&paper, &PoseState::at_rest(pose), LinkModel::Slender).unwrap();
        let kz = inverse_kinematics(&moved, &PoseState::at_rest(pose), LinkModel::Slender).unwrap();
        for i in 0..LEGS {
            assert!((lz[i] - (l0[i] - ZEROS[i])).abs() < 1e-14, "leg {i}: {} vs {}", lz[i], l0[i] - ZEROS[i]);
            assert!((kz.legs[i].lambda - (l0[i] - ZEROS[i])).abs() < 1e-14);
            // The joint itself does not move: same A, same link direction.
            assert!((kz.legs[i].a - k0.legs[i].a).norm() < 1e-14, "leg {i}: A moved");
            assert!((kz.legs[i].n - k0.legs[i].n).norm() < 1e-14);
        }
        // The stroke keeps its physical ends: the margins to them are unchanged.
        let (m0, mz) = (stroke_margins(&paper, &k0), stroke_margins(&moved, &kz));
        for i in 0..LEGS {
            assert!((m0[i] - mz[i]).abs() < 1e-14, "leg {i}: margin {} vs {}", m0[i], mz[i]);
        }
    }
}

#[test]
fn the_allowed_range_follows_the_zero_and_the_stroke_check_uses_it() {
    let mut spec = paper_spec();
    spec.limits.stroke_margin = 0.01;
    spec.legs[4].zero = 0.25;
    let robot = Robot::new(spec).unwrap();
    let leg = &robot.legs()[4];
    let (lo, hi) = leg.lambda_range(0.01);
    assert!((lo - (0.01 - 0.25)).abs() < 1e-15);
    assert!((hi - (leg.stroke - 0.25 - 0.01)).abs() < 1e-15);
    // Home: lambda of leg 5 is about 0.35 - 0.25 = 0.10 m, inside; a pose that pushes it
    // below A0 + margin breaks the stroke at its physical start, i.e. at lambda = lo.
    let kin = inverse_kinematics(&robot, &PoseState::at_rest(robot.home()), LinkModel::Slender).unwrap();
    assert!(violations(&robot, &kin, None, None).is_empty());
    let paper = Robot::paper();
    let mut z = PAPER_HOME_Z;
    let broken = loop {
        // The rails climb towards the platform: lowering C moves the sliders down.
        z -= 0.005;
        let pose = [0.0, 0.0, z, 0.0, 0.0, 0.0];
        let k0 = inverse_kinematics(&paper, &PoseState::at_rest(pose), LinkModel::Slender).unwrap();
        if k0.legs[4].lambda < 0.01 {
            break pose;
        }
        assert!(z > 0.2, "no pose found");
    };
    let kin = inverse_kinematics(&robot, &PoseState::at_rest(broken), LinkModel::Slender).unwrap();
    let v = violations(&robot, &kin, None, None);
    let s = v.iter().find(|v| v.kind == ViolationKind::Stroke && v.leg == Some(4)).expect("stroke violation");
    assert!((s.limit - lo).abs() < 1e-15, "limit {} vs {lo}", s.limit);
}

/// The smaller root of |B - (O + lambda a)| = l, by bisection between the foot of the
/// perpendicular from B (where the distance is smallest) and far down the rail.
fn lambda_by_bisection(o: Vector3<f64>, a: Vector3<f64>, b: Vector3<f64>, l: f64) -> f64 {
    let f = |t: f64| (b - (o + t * a)).norm() - l;
    let (mut lo, mut hi) = (a.dot(&(b - o)) - 10.0, a.dot(&(b - o)));
    assert!(f(lo) > 0.0 && f(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn a_per_leg_link_length_replaces_the_common_one_for_that_leg_only() {
    let mut spec = paper_spec();
    spec.legs[2].link_length = Some(0.9012);
    spec.legs[2].zero = 0.004;
    let robot = Robot::new(spec.clone()).unwrap();
    let paper = Robot::paper();
    for pose in poses() {
        let (l, _) = inverse_kinematics_position(&robot, &pose).unwrap();
        let (l0, _) = inverse_kinematics_position(&paper, &pose).unwrap();
        let r = hexaslide::frames::rotation(pose[3], pose[4], pose[5]);
        let b = Vector3::new(pose[0], pose[1], pose[2]) + r * spec.legs[2].platform_joint;
        let a0 = spec.legs[2].rail_start;
        let a = (spec.legs[2].rail_end - a0).normalize();
        let want = lambda_by_bisection(a0 + 0.004 * a, a, b, 0.9012);
        assert!((l[2] - want).abs() < 1e-12, "leg 3: {} vs {want}", l[2]);
        for i in [0, 1, 3, 4, 5] {
            assert_eq!(l[i], l0[i], "leg {i} changed");
        }
    }
    let mut bad = paper_spec();
    bad.legs[3].link_length = Some(-0.9);
    let e = Robot::new(bad).unwrap_err();
    assert_eq!(e.field(), "legs[3].link_length");
}

#[test]
fn zero_and_link_length_round_trip_through_toml_json_and_grpc() {
    let mut spec = paper_spec();
    spec.name = "calibrated".into();
    for (i, leg) in spec.legs.iter_mut().enumerate() {
        leg.zero = ZEROS[i];
        leg.link_length = (i % 2 == 0).then_some(0.9 + 1e-4 * i as f64);
    }
    let robot = Robot::new(spec.clone()).unwrap();
    let file = RobotFile::from_spec(&spec);
    let toml_text = toml::to_string(&file).unwrap();
    assert!(toml_text.contains("zero = 0.25") && toml_text.contains("link_length = 0.9004"), "{toml_text}");
    let back_toml = RobotFile::from_toml_str(&toml_text).unwrap().to_robot().unwrap();
    let back_json =
        RobotFile::from_json_str(&serde_json::to_string(&file).unwrap()).unwrap().to_robot().unwrap();
    let pb = hexaslide::service::convert::robot_out(&file);
    let back_pb = hexaslide::service::convert::robot_file(&pb, "robot").unwrap().to_robot().unwrap();
    for back in [&back_toml, &back_json, &back_pb] {
        assert_eq!(back.spec(), robot.spec());
        for pose in poses() {
            assert_eq!(
                inverse_kinematics_position(back, &pose).unwrap().0,
                inverse_kinematics_position(&robot, &pose).unwrap().0
            );
        }
    }
    // Defaults: absent fields are the paper's, and are not written.
    let plain = toml::to_string(&RobotFile::from_spec(&paper_spec())).unwrap();
    assert!(!plain.contains("zero") && !plain.contains("link_length"), "{plain}");
    let e = RobotFile::from_json_str(
        &serde_json::to_string(&RobotFile::from_spec(&paper_spec())).unwrap().replacen(
            "\"platform_joint\"",
            "\"link_length\":0,\"platform_joint\"",
            1,
        ),
    )
    .unwrap()
    .to_robot()
    .unwrap_err();
    assert_eq!(e.field, "legs[0].link_length", "{e:?}");
}
