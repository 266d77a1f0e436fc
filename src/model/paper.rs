//! The machine of the paper's Appendix A.1, built in as the robot named "paper".

use nalgebra::{Matrix3, Vector3};

use super::{FrictionSpec, LegSpec, LimitsSpec, LinkSpec, MassProperties, RobotSpec};

/// Height of the home pose: C = (0, 0, z_home), zero angles, chosen so that the mean of the six
/// lambda_i is half the stroke (0.35 m). From `../shared/conventions.md`; a test re-derives it.
pub const PAPER_HOME_Z: f64 = 0.930172230640337;

/// Columns of the Appendix's matrices, legs 1..6.
const A0: [[f64; 3]; 6] = [
    [-0.7380, -0.5531, 0.0],
    [-0.8480, -0.3625, 0.0],
    [-0.1100, 0.9157, 0.0],
    [0.1100, 0.9157, 0.0],
    [0.8480, -0.3625, 0.0],
    [0.7380, -0.5531, 0.0],
];
const A1: [[f64; 3]; 6] = [
    [-0.2130, -0.2500, 0.35],
    [-0.3230, -0.0594, 0.35],
    [-0.1100, 0.3095, 0.35],
    [0.1100, 0.3095, 0.35],
    [0.3230, -0.0594, 0.35],
    [0.2130, -0.2500, 0.35],
];
const CB: [[f64; 3]; 6] = [
    [-0.0515, -0.1567, 0.0],
    [-0.1615, 0.0337, 0.0],
    [-0.1100, 0.1229, 0.0],
    [0.1100, 0.1229, 0.0],
    [0.1615, 0.0337, 0.0],
    [0.0515, -0.1567, 0.0],
];

/// The Appendix A.1 machine with the limits of `../shared/conventions.md` (our defaults: the
/// paper gives none).
pub fn paper_spec() -> RobotSpec {
    let v = |p: [f64; 3]| Vector3::new(p[0], p[1], p[2]);
    let legs = std::array::from_fn(|i| LegSpec {
        rail_start: v(A0[i]),
        rail_end: v(A1[i]),
        zero: 0.0,
        link_length: None,
        platform_joint: v(CB[i]),
        u_axis: None,
    });
    RobotSpec {
        name: "paper".into(),
        legs,
        link: LinkSpec {
            length: 0.9,
            mass: 2.1729,
            inertia: Matrix3::from_diagonal(&Vector3::new(0.1402837, 0.1402837, 0.0001087)),
        },
        slider_mass: 0.9971,
        platform: MassProperties {
            mass: 10.7673,
            cg: Vector3::new(0.0, 0.0, 0.007),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.1181489, 0.1181488, 0.2258968)),
        },
        tool: None,
        gravity: Vector3::new(0.0, 0.0, 9.81),
        friction: FrictionSpec {
            slider_viscous: 0.001,
            slider_coulomb: 0.2,
            screw_torque: 0.0,
            screw_lead: 0.01,
            u_viscous: 0.001,
            u_coulomb: 0.006,
            s_viscous: 0.001,
            s_coulomb: 0.006,
        },
        limits: LimitsSpec {
            stroke_margin: 0.0,
            slider_speed: 1.5,
            slider_acceleration: 20.0,
            slider_jerk: 500.0,
            force: 400.0,
            u_angle: 35f64.to_radians(),
            s_angle: 35f64.to_radians(),
            max_condition: 1.0e3,
        },
        drives: Default::default(),
        home: [0.0, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.0],
    }
}
