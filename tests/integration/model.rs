//! The machine model (`src/model/`) and robot files (`src/api/model_file.rs`): the built-in
//! machine against the Appendix A.1 numbers typed in here, every validation error with the path
//! of its field, robot files round-tripping through the real `hexaslide robot` output, and
//! `MassProperties::combined` against a parallel-axis example worked by hand.

use std::process::Command;

use hexaslide::api::{ApiError, RobotFile};
use hexaslide::model::{MassProperties, ModelError, PAPER_HOME_Z, Robot, RobotSpec, paper_spec};
use nalgebra::{Matrix3, Vector3};

const BIN: &str = env!("CARGO_BIN_EXE_hexaslide");

// Appendix A.1, typed in from the paper (columns = legs 1..6).
const A0: [[f64; 3]; 6] = [
    [-0.7380, -0.5531, 0.0000],
    [-0.8480, -0.3625, 0.0000],
    [-0.1100, 0.9157, 0.0000],
    [0.1100, 0.9157, 0.0000],
    [0.8480, -0.3625, 0.0000],
    [0.7380, -0.5531, 0.0000],
];
const A1: [[f64; 3]; 6] = [
    [-0.2130, -0.2500, 0.3500],
    [-0.3230, -0.0594, 0.3500],
    [-0.1100, 0.3095, 0.3500],
    [0.1100, 0.3095, 0.3500],
    [0.3230, -0.0594, 0.3500],
    [0.2130, -0.2500, 0.3500],
];
const CB: [[f64; 3]; 6] = [
    [-0.0515, -0.1567, 0.0000],
    [-0.1615, 0.0337, 0.0000],
    [-0.1100, 0.1229, 0.0000],
    [0.1100, 0.1229, 0.0000],
    [0.1615, 0.0337, 0.0000],
    [0.0515, -0.1567, 0.0000],
];

fn v(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

fn diag(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(a, b, c))
}

// ---------------------------------------------------------------------------------------------
// 1. The built-in machine
// ---------------------------------------------------------------------------------------------

#[test]
fn paper_robot_matches_the_appendix() {
    let robot = Robot::paper();
    assert_eq!(robot.name(), "paper");
    let l = 0.9;
    // Strokes from conventions.md: legs 1, 2, 5, 6 have rails of 0.6999961 m, legs 3, 4 of
    // 0.6999846 m (7 digits given).
    let strokes = [0.6999961, 0.6999961, 0.6999846, 0.6999846, 0.6999961, 0.6999961];
    for (i, leg) in robot.legs().iter().enumerate() {
        assert_eq!(leg.rail_start, v(A0[i]), "leg {i}: rail_start");
        assert_eq!(leg.platform_joint, v(CB[i]), "leg {i}: platform_joint");
        assert_eq!(leg.link_length, l, "leg {i}: link length");
        let rail = v(A1[i]) - v(A0[i]);
        assert!((leg.stroke - strokes[i]).abs() < 1e-7, "leg {i}: stroke {} vs {}", leg.stroke, strokes[i]);
        assert!(
            (leg.stroke - rail.norm()).abs() < 1e-15,
            "leg {i}: stroke {} vs |A1 - A0| {}",
            leg.stroke,
            rail.norm()
        );
        assert!((leg.rail_axis.norm() - 1.0).abs() < 1e-15, "leg {i}: rail axis not unit");
        assert!(
            (leg.rail_axis - rail / rail.norm()).amax() < 1e-15,
            "leg {i}: rail axis {:?}",
            leg.rail_axis
        );
        // n at home from Eq. 8, here: C = (0, 0, z_home), R = I.
        let b = Vector3::new(0.0, 0.0, 0.930172230640337) + v(CB[i]);
        let a = rail / rail.norm();
        let d = b - v(A0[i]);
        let k = a.dot(&d).powi(2) - d.dot(&d) + l * l;
        assert!(k > 0.0, "leg {i}: home unreachable by the Appendix data");
        let lambda = a.dot(&d) - k.sqrt();
        let n = (d - lambda * a) / l;
        assert!((leg.home_dir - n).amax() < 1e-14, "leg {i}: home_dir {:?} vs {n:?}", leg.home_dir);
        assert!((leg.home_dir_platform - n).amax() < 1e-14, "leg {i}: home_dir_platform (R = I at home)");
        let alpha = a.cross(&n).normalize();
        assert!(
            (leg.u_axis - alpha).amax() < 1e-14,
            "leg {i}: u_axis {:?} vs unit(a x n_home) {alpha:?}",
            leg.u_axis
        );
        assert_eq!(leg.link_mass, 2.1729, "leg {i}: link mass");
        assert_eq!(leg.slider_mass, 0.9971, "leg {i}: slider mass");
        assert_eq!(leg.link_inertia, diag(0.1402837, 0.1402837, 0.0001087), "leg {i}: link inertia");
    }
    let s = robot.spec();
    for (i, leg) in s.legs.iter().enumerate() {
        assert_eq!(leg.rail_end, v(A1[i]), "leg {i}: rail_end");
        assert_eq!(leg.u_axis, None, "leg {i}: u_axis defaults");
    }
    assert_eq!(s.link.length, 0.9);
    assert_eq!(s.link.mass, 2.1729);
    assert_eq!(s.slider_mass, 0.9971);
    let p = robot.platform();
    assert_eq!(p.mass, 10.7673);
    // GC = (0, 0, -0.007) is G -> C, so C -> G is +0.007.
    assert_eq!(p.cg, Vector3::new(0.0, 0.0, 0.007));
    assert_eq!(p.inertia, diag(0.1181489, 0.1181488, 0.2258968));
    assert_eq!(*robot.gravity(), Vector3::new(0.0, 0.0, 9.81));
    let f = robot.friction();
    assert_eq!(
        [
            f.slider_viscous,
            f.slider_coulomb,
            f.screw_torque,
            f.u_viscous,
            f.u_coulomb,
            f.s_viscous,
            f.s_coulomb
        ],
        [0.001, 0.2, 0.0, 0.001, 0.006, 0.001, 0.006],
        "friction of the Appendix"
    );
    assert!(f.screw_lead > 0.0);
    let lim = robot.limits();
    let deg35 = 35.0 * std::f64::consts::PI / 180.0;
    assert_eq!(lim.stroke_margin, 0.0);
    assert_eq!(lim.slider_speed, 1.5);
    assert_eq!(lim.slider_acceleration, 20.0);
    assert_eq!(lim.slider_jerk, 500.0);
    assert_eq!(lim.force, 400.0);
    assert!((lim.u_angle - deg35).abs() < 1e-15 && (lim.s_angle - deg35).abs() < 1e-15, "joint limits 35°");
    assert_eq!(robot.home(), [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0]);
    assert_eq!(PAPER_HOME_Z, 0.930172230640337);
    let moving = 10.7673 + 6.0 * (2.1729 + 0.9971);
    assert!((robot.moving_mass() - moving).abs() < 1e-12, "moving mass {} vs {moving}", robot.moving_mass());
}

// ---------------------------------------------------------------------------------------------
// 2. Validation
// ---------------------------------------------------------------------------------------------

/// Builds a spec mutated by `f` and returns the validation error (panics if it validates).
fn refuse(what: &str, f: impl FnOnce(&mut RobotSpec)) -> ModelError {
    let mut s = paper_spec();
    f(&mut s);
    match Robot::new(s) {
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.starts_with(e.field()),
                "{what}: message {msg:?} does not start with the field {:?}",
                e.field()
            );
            e
        }
        Ok(_) => panic!("{what}: accepted"),
    }
}

fn assert_field(e: &ModelError, field: &str, what: &str) {
    assert_eq!(e.field(), field, "{what}: error {e:?} names the wrong field");
}

#[test]
fn non_finite_numbers_are_refused_with_their_path() {
    for (leg, j) in [(0, 0), (2, 1), (5, 2)] {
        let e = refuse("NaN rail_start", |s| s.legs[leg].rail_start[j] = f64::NAN);
        assert!(matches!(e, ModelError::NotFinite { .. }), "{e:?}");
        assert_field(&e, &format!("legs[{leg}].rail_start[{j}]"), "NaN rail_start");
        let e = refuse("inf rail_end", |s| s.legs[leg].rail_end[j] = f64::INFINITY);
        assert!(matches!(e, ModelError::NotFinite { .. }), "{e:?}");
        assert_field(&e, &format!("legs[{leg}].rail_end[{j}]"), "inf rail_end");
        let e = refuse("NaN platform_joint", |s| s.legs[leg].platform_joint[j] = f64::NAN);
        assert_field(&e, &format!("legs[{leg}].platform_joint[{j}]"), "NaN platform_joint");
        let mut axis = Vector3::new(0.3, 0.4, 0.5);
        axis[j] = f64::NAN;
        let e = refuse("NaN u_axis", |s| s.legs[leg].u_axis = Some(axis));
        assert!(matches!(e, ModelError::NotFinite { .. }), "{e:?}");
        assert_field(&e, &format!("legs[{leg}].u_axis[{j}]"), "NaN u_axis");
    }
    let e = refuse("NaN link length", |s| s.link.length = f64::NAN);
    assert!(matches!(e, ModelError::NotFinite { .. }), "{e:?}");
    assert_field(&e, "link.length", "NaN link length");
    let e = refuse("NaN link inertia", |s| s.link.inertia[(0, 1)] = f64::NAN);
    assert_field(&e, "link.inertia[0][1]", "NaN link inertia");
    let e = refuse("inf platform cg", |s| s.platform.cg[2] = f64::NEG_INFINITY);
    assert_field(&e, "platform.cg[2]", "inf platform cg");
    let e = refuse("NaN gravity", |s| s.gravity[2] = f64::NAN);
    assert_field(&e, "gravity[2]", "NaN gravity");
    let e = refuse("NaN home", |s| s.home[4] = f64::NAN);
    assert_field(&e, "home[4]", "NaN home");
    let e = refuse("NaN friction", |s| s.friction.u_coulomb = f64::NAN);
    assert_field(&e, "friction.u_coulomb", "NaN friction");
    let e = refuse("NaN limit", |s| s.limits.force = f64::NAN);
    assert_field(&e, "limits.force", "NaN limit");
}

#[test]
fn zero_length_rail_is_refused() {
    let e = refuse("zero rail", |s| s.legs[4].rail_end = s.legs[4].rail_start);
    assert!(matches!(e, ModelError::Invalid { .. }), "{e:?}");
    assert_field(&e, "legs[4].rail_end", "zero rail");
    assert!(e.to_string().contains("zero length"), "{e}");
}

#[test]
fn masses_and_lengths_must_be_positive() {
    for (what, value) in [("zero", 0.0), ("negative", -1.0)] {
        let e = refuse(what, |s| s.link.mass = value);
        assert!(matches!(e, ModelError::NotPositive { .. }), "{what} link mass: {e:?}");
        assert_field(&e, "link.mass", "link mass");
        let e = refuse(what, |s| s.link.length = value);
        assert!(matches!(e, ModelError::NotPositive { .. }), "{what} link length: {e:?}");
        assert_field(&e, "link.length", "link length");
        let e = refuse(what, |s| s.slider_mass = value);
        assert!(matches!(e, ModelError::NotPositive { .. }), "{what} slider mass: {e:?}");
        assert_field(&e, "slider_mass", "slider mass");
        let e = refuse(what, |s| s.platform.mass = value);
        assert_field(&e, "platform.mass", "platform mass");
    }
    let e = refuse("empty name", |s| s.name = "  ".into());
    assert_field(&e, "name", "empty name");
}

#[test]
fn inertias_must_be_symmetric_and_positive_semidefinite() {
    let mut asym = diag(0.1, 0.1, 0.01);
    asym[(0, 1)] = 0.02;
    let e = refuse("asymmetric link inertia", |s| s.link.inertia = asym);
    match &e {
        ModelError::NotSymmetric { asymmetry, .. } => assert!((asymmetry - 0.02).abs() < 1e-15, "{e}"),
        other => panic!("asymmetric link inertia: {other:?}"),
    }
    assert_field(&e, "link.inertia", "asymmetric link inertia");
    let e = refuse("asymmetric platform inertia", |s| s.platform.inertia = asym);
    assert_field(&e, "platform.inertia", "asymmetric platform inertia");
    // Positive diagonal, but [[1, 2, 0], [2, 1, 0], [0, 0, 1]] has eigenvalues 3, 1 and -1.
    let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    for (field, set) in [
        (
            "link.inertia",
            Box::new(|s: &mut RobotSpec| s.link.inertia = indefinite) as Box<dyn Fn(&mut RobotSpec)>,
        ),
        ("platform.inertia", Box::new(|s: &mut RobotSpec| s.platform.inertia = indefinite)),
    ] {
        let e = refuse("indefinite inertia", set);
        match &e {
            ModelError::NotPositiveSemiDefinite { min_eigenvalue, .. } => {
                assert!(
                    (min_eigenvalue + 1.0).abs() < 1e-12,
                    "smallest eigenvalue {min_eigenvalue}, expected -1"
                )
            }
            other => panic!("indefinite {field}: {other:?}"),
        }
        assert_field(&e, field, "indefinite inertia");
    }
    // Semi-definite (a zero moment) is fine: a thin rod.
    let mut s = paper_spec();
    s.link.inertia = diag(0.14, 0.14, 0.0);
    assert!(Robot::new(s).is_ok(), "a zero principal moment is positive semi-definite");
    // A symmetric, positive definite full matrix is fine.
    let mut s = paper_spec();
    s.platform.inertia = Matrix3::new(0.2, 0.05, 0.0, 0.05, 0.2, 0.01, 0.0, 0.01, 0.3);
    assert!(Robot::new(s).is_ok(), "full symmetric positive definite inertia");
}

#[test]
fn friction_must_not_be_negative() {
    type Setter = fn(&mut RobotSpec, f64);
    let fields: [(&str, Setter); 7] = [
        ("slider_viscous", |s, x| s.friction.slider_viscous = x),
        ("slider_coulomb", |s, x| s.friction.slider_coulomb = x),
        ("screw_torque", |s, x| s.friction.screw_torque = x),
        ("u_viscous", |s, x| s.friction.u_viscous = x),
        ("u_coulomb", |s, x| s.friction.u_coulomb = x),
        ("s_viscous", |s, x| s.friction.s_viscous = x),
        ("s_coulomb", |s, x| s.friction.s_coulomb = x),
    ];
    for (name, set) in fields {
        let e = refuse(name, |s| set(s, -0.001));
        assert!(matches!(e, ModelError::Negative { .. }), "{name}: {e:?}");
        assert_field(&e, &format!("friction.{name}"), name);
        let mut s = paper_spec();
        set(&mut s, 0.0);
        assert!(Robot::new(s).is_ok(), "friction.{name} = 0 must be accepted");
    }
    let e = refuse("screw lead", |s| s.friction.screw_lead = 0.0);
    assert_field(&e, "friction.screw_lead", "zero screw lead");
}

#[test]
fn limits_must_be_positive_and_consistent() {
    type Setter = fn(&mut RobotSpec, f64);
    let fields: [(&str, Setter); 7] = [
        ("slider_speed", |s, x| s.limits.slider_speed = x),
        ("slider_acceleration", |s, x| s.limits.slider_acceleration = x),
        ("slider_jerk", |s, x| s.limits.slider_jerk = x),
        ("force", |s, x| s.limits.force = x),
        ("u_angle", |s, x| s.limits.u_angle = x),
        ("s_angle", |s, x| s.limits.s_angle = x),
        ("max_condition", |s, x| s.limits.max_condition = x),
    ];
    for (name, set) in fields {
        for value in [0.0, -1.0] {
            let e = refuse(name, |s| set(s, value));
            assert_field(&e, &format!("limits.{name}"), &format!("{name} = {value}"));
        }
    }
    let e = refuse("negative margin", |s| s.limits.stroke_margin = -0.01);
    assert!(matches!(e, ModelError::Negative { .. }), "{e:?}");
    assert_field(&e, "limits.stroke_margin", "negative margin");
    // Twice the margin must leave some of the shortest stroke (0.6999846 m).
    let e = refuse("margin too large", |s| s.limits.stroke_margin = 0.35);
    assert!(matches!(e, ModelError::Invalid { .. }), "{e:?}");
    assert_field(&e, "limits.stroke_margin", "margin too large");
    let mut s = paper_spec();
    s.limits.stroke_margin = 0.3499;
    assert!(Robot::new(s).is_ok(), "a margin of 0.3499 m leaves 0.0002 m of every stroke");
}

#[test]
fn home_must_be_reachable() {
    let e = refuse("home z = 3", |s| s.home[2] = 3.0);
    assert!(matches!(e, ModelError::Invalid { .. }), "{e:?}");
    assert_field(&e, "home", "home z = 3");
    assert!(
        e.to_string().contains("leg 1 "),
        "message should name the first leg (1..6) that cannot reach: {e}"
    );
}

#[test]
fn universal_joint_axis_must_be_usable() {
    let e = refuse("zero u_axis", |s| s.legs[1].u_axis = Some(Vector3::zeros()));
    assert!(matches!(e, ModelError::Invalid { .. }), "{e:?}");
    assert_field(&e, "legs[1].u_axis", "zero u_axis");
    // Along the link at home (n computed from the robot's own home direction, checked above
    // against Eq. 8).
    let n = Robot::paper().legs()[3].home_dir;
    let e = refuse("u_axis along the link", |s| s.legs[3].u_axis = Some(-2.0 * n));
    assert_field(&e, "legs[3].u_axis", "u_axis along the link");
    // A given axis is normalised.
    let mut s = paper_spec();
    let alpha = Robot::paper().legs()[2].u_axis;
    s.legs[2].u_axis = Some(5.0 * alpha);
    let r = Robot::new(s).expect("scaled axis valid");
    assert!((r.legs()[2].u_axis - alpha).amax() < 1e-15, "u_axis not normalised: {:?}", r.legs()[2].u_axis);
}

#[test]
fn payload_is_validated_and_combined() {
    let robot = Robot::paper();
    let bad = MassProperties { mass: -1.0, cg: Vector3::zeros(), inertia: diag(1.0, 1.0, 1.0) };
    let e = robot.with_payload(&bad).expect_err("negative payload mass");
    assert_field(&e, "payload.mass", "negative payload mass");
    let mut asym = diag(0.01, 0.01, 0.01);
    asym[(2, 0)] = 0.005;
    let e = robot
        .with_payload(&MassProperties { mass: 1.0, cg: Vector3::zeros(), inertia: asym })
        .expect_err("asymmetric payload inertia");
    assert_field(&e, "payload.inertia", "asymmetric payload inertia");
    // Zero mass is allowed and changes nothing.
    let none = MassProperties { mass: 0.0, cg: Vector3::zeros(), inertia: Matrix3::zeros() };
    let same = robot.with_payload(&none).expect("zero payload");
    let (a, b) = (same.platform(), robot.platform());
    assert!(
        a.mass == b.mass && (a.cg - b.cg).amax() < 1e-17 && (a.inertia - b.inertia).amax() < 1e-17,
        "a zero payload changed the platform: {a:?} vs {b:?}"
    );
    // A 2 kg point-ish payload 0.057 m below... worked by hand: m = 12.7673,
    // z_G = (10.7673 * 0.007 - 2 * 0.05) / 12.7673.
    let pl =
        MassProperties { mass: 2.0, cg: Vector3::new(0.0, 0.0, -0.05), inertia: diag(0.01, 0.01, 0.005) };
    let r = robot.with_payload(&pl).expect("payload");
    let m = 12.7673;
    let zg = (10.7673 * 0.007 - 2.0 * 0.05) / m;
    let (d1, d2) = (0.007 - zg, -0.05 - zg);
    let ixx = 0.1181489 + 0.01 + 10.7673 * d1 * d1 + 2.0 * d2 * d2;
    let iyy = 0.1181488 + 0.01 + 10.7673 * d1 * d1 + 2.0 * d2 * d2;
    let izz = 0.2258968 + 0.005;
    let p = r.platform();
    assert!((p.mass - m).abs() < 1e-12, "payload mass {}", p.mass);
    assert!((p.cg - Vector3::new(0.0, 0.0, zg)).amax() < 1e-15, "payload cg {:?} vs z {zg}", p.cg);
    assert!(
        (p.inertia - diag(ixx, iyy, izz)).amax() < 1e-14,
        "payload inertia {} vs diag({ixx}, {iyy}, {izz})",
        p.inertia
    );
    assert!((r.moving_mass() - robot.moving_mass() - 2.0).abs() < 1e-12);
}

#[test]
fn combined_mass_properties_follow_the_parallel_axis_theorem() {
    // Body 1: 2 kg at (1, 0, 0), diag(0.1, 0.2, 0.3). Body 2: 3 kg at (0, 2, 0),
    // diag(0.4, 0.5, 0.6). Total 5 kg at (0.4, 1.2, 0). Offsets r1 = (0.6, -1.2, 0),
    // r2 = (-0.4, 0.8, 0). Point-mass parts about G:
    //   Ixx = 2*1.44 + 3*0.64 = 4.8, Iyy = 2*0.36 + 3*0.16 = 1.2, Izz = 2*1.8 + 3*0.8 = 6.0,
    //   Ixy = -(2*0.6*(-1.2) + 3*(-0.4)*0.8) = 2.4, Ixz = Iyz = 0.
    // Plus the own inertias: diag(0.5, 0.7, 0.9).
    let b1 = MassProperties { mass: 2.0, cg: Vector3::new(1.0, 0.0, 0.0), inertia: diag(0.1, 0.2, 0.3) };
    let b2 = MassProperties { mass: 3.0, cg: Vector3::new(0.0, 2.0, 0.0), inertia: diag(0.4, 0.5, 0.6) };
    let expected = Matrix3::new(5.3, 2.4, 0.0, 2.4, 1.9, 0.0, 0.0, 0.0, 6.9);
    for (order, c) in [("b1 + b2", b1.combined(&b2)), ("b2 + b1", b2.combined(&b1))] {
        assert!((c.mass - 5.0).abs() < 1e-15, "{order}: mass {}", c.mass);
        assert!((c.cg - Vector3::new(0.4, 1.2, 0.0)).amax() < 1e-15, "{order}: cg {:?}", c.cg);
        assert!(
            (c.inertia - expected).amax() < 1e-13,
            "{order}: inertia\n{}\nexpected\n{expected}",
            c.inertia
        );
    }
    // A third body off the plane exercises the z terms: 1 kg at (0, 0, 1) with no inertia of
    // its own, added to the 5 kg body above: G' = (2/6, 1, 1/6); by hand, about G',
    // Izz gains 5*((0.4-1/3)² + (1.2-1)²) + 1*((1/3)² + 1²) and so on; compare with the
    // three point masses summed directly.
    let b3 = MassProperties { mass: 1.0, cg: Vector3::new(0.0, 0.0, 1.0), inertia: Matrix3::zeros() };
    let c = b1.combined(&b2).combined(&b3);
    let g = Vector3::new(2.0 / 6.0, 1.0, 1.0 / 6.0);
    let mut direct = diag(0.5, 0.7, 0.9);
    for (m, p) in [
        (2.0, Vector3::new(1.0, 0.0, 0.0)),
        (3.0, Vector3::new(0.0, 2.0, 0.0)),
        (1.0, Vector3::new(0.0, 0.0, 1.0)),
    ] {
        let r: Vector3<f64> = p - g;
        direct += m * Matrix3::new(
            r.y * r.y + r.z * r.z,
            -r.x * r.y,
            -r.x * r.z,
            -r.x * r.y,
            r.x * r.x + r.z * r.z,
            -r.y * r.z,
            -r.x * r.z,
            -r.y * r.z,
            r.x * r.x + r.y * r.y,
        );
    }
    assert!((c.cg - g).amax() < 1e-15, "three bodies: cg {:?}", c.cg);
    assert!((c.inertia - direct).amax() < 1e-13, "three bodies: inertia\n{}\nexpected\n{direct}", c.inertia);
}

// ---------------------------------------------------------------------------------------------
// 3. Robot files
// ---------------------------------------------------------------------------------------------

fn robot_cli(args: &[&str]) -> String {
    let out = Command::new(BIN).args(args).output().expect("run hexaslide");
    assert!(out.status.success(), "hexaslide {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("utf-8")
}

#[test]
fn printed_robot_files_parse_back_to_the_paper_robot() {
    let paper = Robot::paper();
    let toml_text = robot_cli(&["robot"]);
    let from_toml =
        RobotFile::from_toml_str(&toml_text).expect("TOML parses").to_robot().expect("TOML valid");
    assert_eq!(from_toml, paper, "`hexaslide robot` (TOML) does not round-trip");
    let toml_explicit = robot_cli(&["robot", "paper", "--format", "toml"]);
    assert_eq!(toml_explicit, toml_text, "--format toml differs from the default");
    let json_text = robot_cli(&["robot", "--format", "json"]);
    let from_json =
        RobotFile::from_json_str(&json_text).expect("JSON parses").to_robot().expect("JSON valid");
    assert_eq!(from_json, paper, "`hexaslide robot --format json` does not round-trip");
    // And through the library's own serialisation.
    let file = RobotFile::from_spec(paper.spec());
    let t = toml::to_string(&file).expect("toml");
    assert_eq!(RobotFile::from_toml_str(&t).expect("parse").to_robot().expect("valid"), paper);
    let j = serde_json::to_string(&file).expect("json");
    assert_eq!(RobotFile::from_json_str(&j).expect("parse").to_robot().expect("valid"), paper);
    // A spec with a given u_axis and a full inertia matrix round-trips too.
    let mut spec = paper_spec();
    spec.name = "custom".into();
    spec.legs[0].u_axis = Some(paper.legs()[0].u_axis);
    spec.platform.inertia = Matrix3::new(0.2, 0.05, 0.0, 0.05, 0.2, 0.01, 0.0, 0.01, 0.3);
    let custom = Robot::new(spec).expect("valid");
    let t = toml::to_string(&RobotFile::from_spec(custom.spec())).expect("toml");
    assert_eq!(RobotFile::from_toml_str(&t).expect("parse").to_robot().expect("valid"), custom);
}

fn paper_table() -> toml::Table {
    toml::to_string(&RobotFile::from_spec(&paper_spec()))
        .expect("toml")
        .parse::<toml::Table>()
        .expect("table")
}

fn load_toml(text: &str) -> Result<Robot, ApiError> {
    RobotFile::from_toml_str(text).and_then(|f| f.to_robot())
}

#[test]
fn wrong_leg_count_is_refused_naming_legs() {
    for count in [5usize, 7, 0] {
        let mut t = paper_table();
        let legs = t["legs"].as_array_mut().expect("legs array");
        if count < 6 {
            legs.truncate(count);
        } else {
            let extra = legs[0].clone();
            legs.push(extra);
        }
        let text = toml::to_string(&t).expect("toml");
        let e = load_toml(&text).expect_err("wrong leg count accepted");
        assert_eq!(e.field, "legs", "{count} legs: error {e:?}");
        assert!(e.message.contains('6'), "{count} legs: message {:?} should say six", e.message);
        // JSON likewise.
        let mut j = serde_json::to_value(RobotFile::from_spec(&paper_spec())).expect("json");
        let arr = j["legs"].as_array_mut().expect("legs");
        arr.truncate(count.min(6));
        if count > 6 {
            let extra = arr[0].clone();
            arr.push(extra);
        }
        let e = RobotFile::from_json_str(&j.to_string())
            .and_then(|f| f.to_robot())
            .expect_err("JSON wrong leg count");
        assert_eq!(e.field, "legs", "JSON {count} legs: {e:?}");
    }
}

/// An edit of a robot file's TOML table.
type EditToml = fn(&mut toml::Table);

#[test]
fn unknown_fields_are_refused_naming_them() {
    let cases: [(&str, EditToml); 4] = [
        ("colour", |t| {
            t.insert("colour".into(), toml::Value::String("red".into()));
        }),
        ("density", |t| {
            t["link"].as_table_mut().unwrap().insert("density".into(), toml::Value::Float(7800.0));
        }),
        ("rail_middle", |t| {
            t["legs"].as_array_mut().unwrap()[2]
                .as_table_mut()
                .unwrap()
                .insert("rail_middle".into(), toml::Value::Float(0.0));
        }),
        ("slider_damping", |t| {
            t["friction"].as_table_mut().unwrap().insert("slider_damping".into(), toml::Value::Float(0.0));
        }),
    ];
    for (name, edit) in cases {
        let mut t = paper_table();
        edit(&mut t);
        let e = load_toml(&toml::to_string(&t).expect("toml")).expect_err("unknown field accepted");
        assert!(
            e.field.contains(name) || e.message.contains(name),
            "unknown field {name}: error {e:?} does not name it"
        );
        assert!(e.message.contains("unknown field"), "unknown field {name}: {e:?}");
    }
    // An unknown leg field names the leg.
    let mut t = paper_table();
    t["legs"].as_array_mut().unwrap()[2]
        .as_table_mut()
        .unwrap()
        .insert("rail_middle".into(), toml::Value::Float(0.0));
    let e = load_toml(&toml::to_string(&t).unwrap()).unwrap_err();
    assert!(e.field.starts_with("legs[2]"), "unknown leg field: {e:?}");
}

#[test]
fn non_finite_numbers_in_a_robot_file_name_the_field() {
    let text = toml::to_string(&RobotFile::from_spec(&paper_spec())).expect("toml");
    let cases = [
        ("[link]\nlength = 0.9\nmass = 2.1729", "[link]\nlength = 0.9\nmass = nan", "link.mass"),
        ("[slider]\nmass = 0.9971", "[slider]\nmass = nan", "slider.mass"),
        ("[platform]\nmass = 10.7673", "[platform]\nmass = -inf", "platform.mass"),
        ("[link]\nlength = 0.9", "[link]\nlength = inf", "link.length"),
    ];
    for (from, to, field) in cases {
        assert!(text.contains(from), "the printed robot file no longer contains {from:?}");
        let e = load_toml(&text.replacen(from, to, 1)).expect_err("non-finite accepted");
        assert_eq!(e.field, field, "{to:?}: error {e:?}");
        assert!(e.message.contains("finite"), "{to:?}: message {:?}", e.message);
    }
    // Validation errors keep their paths through the file (slider_mass is spelt slider.mass).
    let e = load_toml(&text.replacen("[slider]\nmass = 0.9971", "[slider]\nmass = 0.0", 1)).unwrap_err();
    assert_eq!(e.field, "slider.mass", "{e:?}");
    let e = load_toml(&text.replacen(
        "[link]\nlength = 0.9\nmass = 2.1729",
        "[link]\nlength = 0.9\nmass = -2.0",
        1,
    ))
    .unwrap_err();
    assert_eq!(e.field, "link.mass", "{e:?}");
}

#[test]
fn absent_friction_and_limits_take_their_defaults() {
    let mut t = paper_table();
    assert!(t.remove("friction").is_some() && t.remove("limits").is_some());
    let r = load_toml(&toml::to_string(&t).expect("toml")).expect("valid without friction and limits");
    let f = r.friction();
    assert_eq!(
        [
            f.slider_viscous,
            f.slider_coulomb,
            f.screw_torque,
            f.u_viscous,
            f.u_coulomb,
            f.s_viscous,
            f.s_coulomb
        ],
        [0.0; 7],
        "absent friction must be zero"
    );
    assert_eq!(f.screw_lead, 0.01, "default screw lead (README)");
    // The limits of conventions.md.
    let lim = r.limits();
    let deg35 = 35.0 * std::f64::consts::PI / 180.0;
    assert_eq!(
        [
            lim.stroke_margin,
            lim.slider_speed,
            lim.slider_acceleration,
            lim.slider_jerk,
            lim.force,
            lim.max_condition
        ],
        [0.0, 1.5, 20.0, 500.0, 400.0, 1000.0]
    );
    assert!((lim.u_angle - deg35).abs() < 1e-15 && (lim.s_angle - deg35).abs() < 1e-15);
    // A partial section: given fields kept, the others defaulted.
    let mut t = paper_table();
    let mut fr = toml::Table::new();
    fr.insert("u_coulomb".into(), toml::Value::Float(0.004));
    t.insert("friction".into(), toml::Value::Table(fr));
    let mut li = toml::Table::new();
    li.insert("force".into(), toml::Value::Float(250.0));
    t.insert("limits".into(), toml::Value::Table(li));
    let r = load_toml(&toml::to_string(&t).expect("toml")).expect("valid");
    assert_eq!(r.friction().u_coulomb, 0.004);
    assert_eq!(r.friction().slider_coulomb, 0.0);
    assert_eq!(r.limits().force, 250.0);
    assert_eq!(r.limits().slider_speed, 1.5);
}

#[test]
fn readme_robot_file_agrees_with_the_paper_robot() {
    // The README's robot-file block (what `hexaslide robot` is said to print; it shows one of
    // the six legs) must agree, value for value, with the real output, so the README stays true.
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).expect("README.md");
    let marker = "`hexaslide robot` prints the built-in one:";
    let rest = &text[text.find(marker).expect("README robot-file section") + marker.len()..];
    let body = &rest[rest.find("```toml\n").expect("a ```toml block") + "```toml\n".len()..];
    let block = &body[..body.find("\n```").expect("closed block")];
    let readme: toml::Table = block.parse().unwrap_or_else(|e| panic!("README robot file is not TOML: {e}"));
    let printed: toml::Table = robot_cli(&["robot"]).parse().expect("printed robot file is TOML");
    assert_eq!(
        readme.keys().collect::<Vec<_>>(),
        printed.keys().collect::<Vec<_>>(),
        "README robot file sections differ from `hexaslide robot`"
    );
    for (key, value) in &readme {
        match (key.as_str(), value) {
            ("legs", toml::Value::Array(legs)) => {
                let real = printed["legs"].as_array().expect("legs");
                for (i, leg) in legs.iter().enumerate() {
                    assert_eq!(leg, &real[i], "README legs[{i}] differs from `hexaslide robot`");
                }
            }
            _ => assert_eq!(value, &printed[key], "README `{key}` differs from `hexaslide robot`"),
        }
    }
}
