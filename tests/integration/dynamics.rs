//! Inverse dynamics (Section 3) checked against independent computations: the energy balance
//! of the whole moving system, a second formulation (virtual power / Kane with numerical
//! partial velocities), the statics of the whole machine, symmetry, linearity, and the
//! equivalence of wrenches and payloads.
//!
//! Every reference quantity here is computed in this file from positions only: slider
//! positions from `inverse_kinematics_position`, everything else (link frames of Eq. 13,
//! velocities, angular velocities from Rdot Rᵀ, accelerations) by finite differences of those
//! positions. The mass data are read from the robot's spec (the input), never from a derived
//! quantity of the code under test.

// Per-leg loops index several parallel six-element arrays at once; an index is the clearest form.
#![allow(clippy::needless_range_loop)]

use hexaslide::dynamics::{
    Dynamics, DynamicsError, DynamicsOptions, FrictionMethod, Wrench, force_contributions, inverse_dynamics,
};
use hexaslide::kinematics::platform::rotation;
use hexaslide::kinematics::{
    Kinematics, LinkModel, PoseState, inverse_kinematics, inverse_kinematics_position,
};
use hexaslide::model::{MassProperties, Robot, paper_spec};
use hexaslide::trajectories::{PAPER_CONSTANT_ACCELERATION, circle, constant_acceleration};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use std::f64::consts::PI;

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;
type Pose = [f64; 6];

const LEGS: usize = 6;

// ---------------------------------------------------------------------------------------------
// Finite-difference stencils (fourth order) on the five samples at offsets -2h..2h.
// ---------------------------------------------------------------------------------------------

fn d1<T>(f: &[T; 5], h: f64) -> T
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    (f[0] - f[4] + (f[3] - f[1]) * 8.0) * (1.0 / (12.0 * h))
}

fn d2<T>(f: &[T; 5], h: f64) -> T
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    ((f[1] + f[3]) * 16.0 - (f[0] + f[4]) - f[2] * 30.0) * (1.0 / (12.0 * h * h))
}

/// The vector of the antisymmetric part of `s`: s = w^x + symmetric  =>  w.
fn vee(s: &M3) -> V3 {
    V3::new(0.5 * (s[(2, 1)] - s[(1, 2)]), 0.5 * (s[(0, 2)] - s[(2, 0)]), 0.5 * (s[(1, 0)] - s[(0, 1)]))
}

// ---------------------------------------------------------------------------------------------
// The machine as the test sees it: mass data from the spec, geometry from positions only.
// ---------------------------------------------------------------------------------------------

/// Mass data of the moving bodies, read from the spec. `platform` may hold several rigidly
/// attached bodies (platform plus payload), each about its own CG in the platform frame.
struct Model {
    slider_mass: f64,
    link_mass: f64,
    link_inertia: M3,
    link_length: f64,
    gravity: V3,
    platform: Vec<MassProperties>,
    rail_start: [V3; LEGS],
    rail_axis: [V3; LEGS],
    stroke: [f64; LEGS],
    platform_joint: [V3; LEGS],
    /// alpha_i, the universal joint's fixed axis (a model parameter of the robot).
    u_axis: [V3; LEGS],
}

impl Model {
    fn of(robot: &Robot, extra: &[MassProperties]) -> Self {
        let spec = robot.spec();
        // For a robot built with `with_payload` the spec holds the combined body: the tests with
        // payloads pass the bare robot here and the payload as a separate body.
        let mut platform = vec![spec.platform.clone()];
        platform.extend(extra.iter().cloned());
        Model {
            slider_mass: spec.slider_mass,
            link_mass: spec.link.mass,
            link_inertia: spec.link.inertia,
            link_length: spec.link.length,
            gravity: spec.gravity,
            platform,
            rail_start: std::array::from_fn(|i| spec.legs[i].rail_start),
            rail_axis: std::array::from_fn(|i| {
                let d = spec.legs[i].rail_end - spec.legs[i].rail_start;
                d / d.norm()
            }),
            stroke: std::array::from_fn(|i| (spec.legs[i].rail_end - spec.legs[i].rail_start).norm()),
            platform_joint: std::array::from_fn(|i| spec.legs[i].platform_joint),
            u_axis: std::array::from_fn(|i| robot.legs()[i].u_axis),
        }
    }

    fn moving_mass(&self) -> f64 {
        self.platform.iter().map(|b| b.mass).sum::<f64>() + LEGS as f64 * (self.slider_mass + self.link_mass)
    }
}

/// A rigid body at one instant of the configuration: mass, inertia about its CG in its own
/// frame, CG position and orientation (base frame).
#[derive(Clone, Copy)]
struct Body {
    mass: f64,
    inertia: M3,
    pos: V3,
    rot: M3,
}

/// Positions of everything at one pose.
#[derive(Clone)]
struct Config {
    lambda: [f64; LEGS],
    c: V3,
    r: M3,
    /// Sliders (point masses at A_i), links (CG at P_i, frame of Eq. 13), platform bodies.
    bodies: Vec<Body>,
}

fn config(robot: &Robot, model: &Model, pose: &Pose) -> Config {
    let (lambda, _) = inverse_kinematics_position(robot, pose)
        .unwrap_or_else(|e| panic!("inverse_kinematics_position failed at pose {pose:?}: {e}"));
    let r = rotation(pose[3], pose[4], pose[5]);
    let c = V3::new(pose[0], pose[1], pose[2]);
    let l = model.link_length;
    let mut bodies = Vec::with_capacity(2 * LEGS + model.platform.len());
    let mut links = Vec::with_capacity(LEGS);
    for i in 0..LEGS {
        let a = model.rail_start[i] + lambda[i] * model.rail_axis[i];
        let b = c + r * model.platform_joint[i];
        let len = (b - a).norm();
        assert!(
            (len - l).abs() < 1e-9,
            "leg {i} at pose {pose:?}: |B - A| = {len} m but the link is {l} m long"
        );
        let n = (b - a) / l;
        // Eq. 13: y = unit(n x alpha), x = y x n, z = n.
        let u = n.cross(&model.u_axis[i]);
        let y = u / u.norm();
        let x = y.cross(&n);
        bodies.push(Body { mass: model.slider_mass, inertia: M3::zeros(), pos: a, rot: M3::identity() });
        links.push(Body {
            mass: model.link_mass,
            inertia: model.link_inertia,
            pos: a + 0.5 * l * n,
            rot: M3::from_columns(&[x, y, n]),
        });
    }
    bodies.extend(links);
    for p in &model.platform {
        bodies.push(Body { mass: p.mass, inertia: p.inertia, pos: c + r * p.cg, rot: r });
    }
    Config { lambda, c, r, bodies }
}

/// Index of the first link body in [`Config::bodies`] (sliders first, links, then the
/// platform bodies).
const LINK0: usize = LEGS;

/// Motion of one body at one instant, by finite differences in time.
#[derive(Clone, Copy)]
struct BodyMotion {
    mass: f64,
    /// Inertia about the CG in the base frame, R I' Rᵀ.
    inertia: M3,
    pos: V3,
    vel: V3,
    acc: V3,
    /// Angular velocity from omega^x = Rdot Rᵀ.
    w: V3,
    /// Angular acceleration from the antisymmetric part of Rddot Rᵀ.
    wd: V3,
    rot: M3,
}

/// Everything at time t, from the configurations at t-2h..t+2h.
struct Snapshot {
    lambda_dot: [f64; LEGS],
    c_dot: V3,
    /// Platform angular velocity.
    w: V3,
    bodies: Vec<BodyMotion>,
}

fn snapshot(cfg: &[Config; 5], h: f64) -> Snapshot {
    let nb = cfg[2].bodies.len();
    let bodies = (0..nb)
        .map(|b| {
            let pos: [V3; 5] = std::array::from_fn(|k| cfg[k].bodies[b].pos);
            let rot: [M3; 5] = std::array::from_fn(|k| cfg[k].bodies[b].rot);
            let r0 = rot[2];
            let body = &cfg[2].bodies[b];
            BodyMotion {
                mass: body.mass,
                inertia: r0 * body.inertia * r0.transpose(),
                pos: pos[2],
                vel: d1(&pos, h),
                acc: d2(&pos, h),
                w: vee(&(d1(&rot, h) * r0.transpose())),
                wd: vee(&(d2(&rot, h) * r0.transpose())),
                rot: r0,
            }
        })
        .collect();
    let r: [M3; 5] = std::array::from_fn(|k| cfg[k].r);
    let c: [V3; 5] = std::array::from_fn(|k| cfg[k].c);
    Snapshot {
        lambda_dot: std::array::from_fn(|i| d1(&std::array::from_fn(|k| cfg[k].lambda[i]), h)),
        c_dot: d1(&c, h),
        w: vee(&(d1(&r, h) * r[2].transpose())),
        bodies,
    }
}

/// Kinetic plus potential energy (weight m g, so the potential is -m g·r).
fn energy(s: &Snapshot, g: &V3) -> f64 {
    s.bodies
        .iter()
        .map(|b| {
            0.5 * b.mass * b.vel.norm_squared() - b.mass * g.dot(&b.pos) + 0.5 * b.w.dot(&(b.inertia * b.w))
        })
        .sum()
}

/// Energy of the links' spin about their own axes, 1/2 I'zz sigma², sigma = n·omega_l.
fn spin_energy(s: &Snapshot, model: &Model) -> f64 {
    (0..LEGS)
        .map(|i| {
            let b = &s.bodies[LINK0 + i];
            let sigma = b.rot.column(2).dot(&b.w);
            0.5 * model.link_inertia[(2, 2)] * sigma * sigma
        })
        .sum()
}

// ---------------------------------------------------------------------------------------------
// Test motions.
// ---------------------------------------------------------------------------------------------

/// A smooth 6-DOF path around `home`: X_k = home_k + A_k sin(2 pi f_k t + phase_k), with its
/// exact derivatives.
struct SinePath {
    home: Pose,
    amp: [f64; 6],
    freq: [f64; 6],
    phase: [f64; 6],
}

impl SinePath {
    fn fast(robot: &Robot) -> Self {
        SinePath {
            home: robot.home(),
            amp: [0.05, 0.04, 0.03, 0.1, 0.08, 0.1],
            freq: [1.0, 1.3, 1.7, 1.1, 1.9, 1.5],
            phase: [0.3, 1.1, 2.0, 0.7, 2.9, 4.1],
        }
    }

    fn pose(&self, t: f64) -> Pose {
        std::array::from_fn(|k| {
            self.home[k] + self.amp[k] * (2.0 * PI * self.freq[k] * t + self.phase[k]).sin()
        })
    }

    fn state(&self, t: f64) -> PoseState {
        let mut s = PoseState::at_rest(self.pose(t));
        for k in 0..6 {
            let w = 2.0 * PI * self.freq[k];
            let (sn, cs) = (w * t + self.phase[k]).sin_cos();
            s.velocity[k] = self.amp[k] * w * cs;
            s.acceleration[k] = -self.amp[k] * w * w * sn;
        }
        s
    }
}

/// Configurations at t + k h, k = -m..=m.
fn configs_around(
    robot: &Robot,
    model: &Model,
    path: &dyn Fn(f64) -> Pose,
    t: f64,
    h: f64,
    m: i32,
) -> Vec<Config> {
    (-m..=m).map(|k| config(robot, model, &path(t + k as f64 * h))).collect()
}

fn five(v: &[Config], center: usize) -> [Config; 5] {
    std::array::from_fn(|k| v[center + k - 2].clone())
}

fn opts(friction: bool) -> DynamicsOptions {
    DynamicsOptions { friction, ..DynamicsOptions::default() }
}

fn solve(robot: &Robot, state: &PoseState, model: LinkModel, o: &DynamicsOptions) -> (Kinematics, Dynamics) {
    let kin = inverse_kinematics(robot, state, model)
        .unwrap_or_else(|e| panic!("inverse_kinematics failed at {state:?}: {e}"));
    let dynamics = inverse_dynamics(robot, &kin, o)
        .unwrap_or_else(|e| panic!("inverse_dynamics failed at {state:?}: {e}"));
    (kin, dynamics)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

// ---------------------------------------------------------------------------------------------
// 1. Energy balance without friction.
// ---------------------------------------------------------------------------------------------

/// Step of every finite difference (s for time, m or rad for pose coordinates). The stencils
/// are fourth order: with this step the energy residual of a correct model is ~1e-10 of the
/// power scale on the path below (2e-3 gives ~1e-8), far under the tolerances.
const H: f64 = 5e-4;

/// One energy-balance sample: (input power, dE/dt, d/dt spin energy, power scale).
struct EnergySample {
    t: f64,
    input: f64,
    de_dt: f64,
    dspin_dt: f64,
    scale: f64,
    dyn_: Dynamics,
    kin: Kinematics,
}

fn energy_sample(
    robot: &Robot,
    model: &Model,
    path: &SinePath,
    t: f64,
    link_model: LinkModel,
    o: &DynamicsOptions,
) -> EnergySample {
    let cfg = configs_around(robot, model, &|t| path.pose(t), t, H, 4);
    let snaps: Vec<Snapshot> = (2..=6).map(|c| snapshot(&five(&cfg, c), H)).collect();
    let e: [f64; 5] = std::array::from_fn(|k| energy(&snaps[k], &model.gravity));
    let spin: [f64; 5] = std::array::from_fn(|k| spin_energy(&snaps[k], model));
    let now = &snaps[2];
    let (kin, dyn_) = solve(robot, &path.state(t), link_model, o);
    let actuator: f64 = (0..LEGS).map(|i| dyn_.force[i] * now.lambda_dot[i]).sum();
    let external = o.wrench.force.dot(&now.c_dot) + o.wrench.moment.dot(&now.w);
    let de_dt = d1(&e, H);
    let scale = (0..LEGS).map(|i| (dyn_.force[i] * now.lambda_dot[i]).abs()).sum::<f64>()
        + external.abs()
        + de_dt.abs();
    EnergySample { t, input: actuator + external, de_dt, dspin_dt: d1(&spin, H), scale, dyn_, kin }
}

fn energy_case(
    name: &str,
    robot: &Robot,
    model: &Model,
    link_model: LinkModel,
    wrench: Wrench,
) -> (Vec<EnergySample>, f64) {
    let path = SinePath::fast(robot);
    let o = DynamicsOptions { wrench, ..opts(false) };
    let samples: Vec<EnergySample> = (0..40)
        .map(|k| energy_sample(robot, model, &path, 0.05 * k as f64 + 0.013, link_model, &o))
        .collect();
    let scale = samples.iter().fold(0.0_f64, |m, s| m.max(s.scale));
    assert!(scale > 10.0, "{name}: the path is too gentle to test anything (power scale {scale} W)");
    (samples, scale)
}

/// Relative tolerance of the energy balance (of the largest power on the path).
const ENERGY_TOL: f64 = 1e-9;

fn assert_balanced(name: &str, samples: &[EnergySample], scale: f64, spin_neglected: bool) {
    for s in samples {
        // The slender model is the exact one for a link without spin inertia: its forces balance
        // the energy without 1/2 I'zz sigma², so its residual is exactly -d/dt of that.
        let expected = if spin_neglected { -s.dspin_dt } else { 0.0 };
        let residual = s.input - s.de_dt;
        assert!(
            (residual - expected).abs() <= ENERGY_TOL * scale,
            "{name}, t = {:.4} s: input power {:.9} W, dE/dt {:.9} W: residual {:.3e} W, expected {:.3e} W \
             (spin-energy rate {:.3e} W), tolerance {:.3e} W",
            s.t,
            s.input,
            s.de_dt,
            residual,
            expected,
            s.dspin_dt,
            ENERGY_TOL * scale
        );
    }
}

#[test]
fn energy_balance_exact_model_without_friction() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    let (samples, scale) = energy_case("exact", &robot, &model, LinkModel::Exact, Wrench::default());
    assert_balanced("exact model", &samples, scale, false);
}

#[test]
fn energy_balance_slender_model_misses_only_the_link_spin() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    let (samples, scale) = energy_case("slender", &robot, &model, LinkModel::Slender, Wrench::default());
    assert_balanced("slender model", &samples, scale, true);
    for s in &samples {
        let residual = s.input - s.de_dt;
        assert!(
            residual.abs() < 1e-4 * scale,
            "slender model, t = {:.4} s: residual {residual:.3e} W is not small against the power scale {scale:.3e} W",
            s.t
        );
    }
}

/// A machine whose links have a large spin inertia, so that the exact and slender models differ
/// visibly in the energy balance.
fn spinning_link_robot(izz: f64) -> Robot {
    let mut spec = paper_spec();
    spec.link.inertia[(2, 2)] = izz;
    Robot::new(spec).expect("valid spec")
}

/// A machine whose link inertia is not axisymmetric (and not diagonal) in the frame of Eq. 13,
/// so that the dynamics needs the link frame itself.
fn asymmetric_link_robot() -> Robot {
    let mut spec = paper_spec();
    spec.link.inertia = Matrix3::new(0.14, 0.004, 0.002, 0.004, 0.11, -0.003, 0.002, -0.003, 0.02);
    Robot::new(spec).expect("valid spec")
}

#[test]
fn energy_balance_with_an_asymmetric_link_inertia() {
    let robot = asymmetric_link_robot();
    let model = Model::of(&robot, &[]);
    let (samples, scale) =
        energy_case("exact, asymmetric link", &robot, &model, LinkModel::Exact, Wrench::default());
    assert_balanced("exact model, asymmetric link inertia", &samples, scale, false);
}

#[test]
fn energy_balance_with_a_large_link_spin_inertia_separates_the_models() {
    let robot = spinning_link_robot(0.05);
    let model = Model::of(&robot, &[]);
    let (exact, scale) = energy_case("exact, Izz 0.05", &robot, &model, LinkModel::Exact, Wrench::default());
    assert_balanced("exact model, I'zz = 0.05 kg m²", &exact, scale, false);
    let (slender, scale) =
        energy_case("slender, Izz 0.05", &robot, &model, LinkModel::Slender, Wrench::default());
    assert_balanced("slender model, I'zz = 0.05 kg m²", &slender, scale, true);
    let spin = slender.iter().fold(0.0_f64, |m, s| m.max(s.dspin_dt.abs()));
    assert!(
        spin > 1e3 * ENERGY_TOL * scale,
        "the spin-energy rate ({spin:.3e} W) is too small to tell the models apart"
    );
}

#[test]
fn energy_balance_with_a_constant_wrench() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    let wrench = Wrench { force: V3::new(30.0, -20.0, 50.0), moment: V3::new(-4.0, 6.0, 3.0) };
    let (samples, scale) = energy_case("exact + wrench", &robot, &model, LinkModel::Exact, wrench);
    assert_balanced("exact model with wrench", &samples, scale, false);
}

/// A payload with an off-centre CG and a full (non-diagonal) inertia.
fn payload() -> MassProperties {
    MassProperties {
        mass: 3.5,
        cg: V3::new(0.04, -0.03, 0.06),
        inertia: Matrix3::new(0.02, 0.003, -0.002, 0.003, 0.015, 0.001, -0.002, 0.001, 0.01),
    }
}

#[test]
fn energy_balance_with_a_payload() {
    let bare = Robot::paper();
    let robot = bare.with_payload(&payload()).expect("valid payload");
    // The payload is a second rigid body on the platform in the test's energy (not the combined
    // mass properties).
    let model = Model::of(&bare, &[payload()]);
    let (samples, scale) =
        energy_case("exact + payload", &robot, &model, LinkModel::Exact, Wrench::default());
    assert_balanced("exact model with payload", &samples, scale, false);
    let (samples, scale) =
        energy_case("slender + payload", &robot, &model, LinkModel::Slender, Wrench::default());
    assert_balanced("slender model with payload", &samples, scale, true);
}

// ---------------------------------------------------------------------------------------------
// 2. Energy balance with friction: the missing power is what friction dissipates.
// ---------------------------------------------------------------------------------------------

/// Power of the friction terms reported by the dynamics, per source (slider, U joint, S joint),
/// from the reported slider speeds and link/platform angular velocities.
fn friction_power(kin: &Kinematics, d: &Dynamics) -> [f64; 3] {
    let f = &d.friction;
    let mut p = [0.0; 3];
    for i in 0..LEGS {
        let leg = &kin.legs[i];
        p[0] += f.slider[i] * leg.lambda_dot;
        p[1] += f.u_joint[i].dot(&leg.omega);
        p[2] += f.s_joint[i].dot(&(leg.omega - kin.platform.omega));
    }
    p
}

fn friction_energy_case(name: &str, robot: &Robot, model: &Model, wrench: Wrench) {
    let path = SinePath::fast(robot);
    let o = DynamicsOptions { wrench, ..opts(true) };
    let samples: Vec<EnergySample> = (0..40)
        .map(|k| energy_sample(robot, model, &path, 0.05 * k as f64 + 0.013, LinkModel::Exact, &o))
        .collect();
    let scale = samples.iter().fold(0.0_f64, |m, s| m.max(s.scale));
    let mut most = 0.0_f64;
    for s in &samples {
        let p = friction_power(&s.kin, &s.dyn_);
        let dissipated = -(p[0] + p[1] + p[2]);
        let lost = s.input - s.de_dt;
        assert!(
            (lost - dissipated).abs() <= ENERGY_TOL * scale,
            "{name}, t = {:.4} s: input power - dE/dt = {lost:.9} W but the reported friction dissipates \
             {dissipated:.9} W (slider {:.3e}, U {:.3e}, S {:.3e}); difference {:.3e} W, tolerance {:.3e} W",
            s.t,
            -p[0],
            -p[1],
            -p[2],
            lost - dissipated,
            ENERGY_TOL * scale
        );
        for (k, what) in ["linear guides", "universal joints", "spherical joints"].iter().enumerate() {
            assert!(
                p[k] <= 1e-12,
                "{name}, t = {:.4} s: the friction of the {what} does positive work ({:.3e} W): it drives the motion",
                s.t,
                p[k]
            );
        }
        most = most.max(dissipated);
    }
    assert!(
        most > 1e3 * ENERGY_TOL * scale,
        "{name}: friction dissipates almost nothing ({most:.3e} W): the test cannot see it"
    );
}

#[test]
fn energy_balance_with_friction_equals_the_dissipated_power() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    friction_energy_case("paper machine, friction on", &robot, &model, Wrench::default());
}

#[test]
fn energy_balance_with_friction_wrench_payload_and_screw_torque() {
    let mut spec = paper_spec();
    spec.friction.screw_torque = 0.02;
    let bare = Robot::new(spec).expect("valid spec");
    let robot = bare.with_payload(&payload()).expect("valid payload");
    let model = Model::of(&bare, &[payload()]);
    let wrench = Wrench { force: V3::new(-25.0, 15.0, 40.0), moment: V3::new(3.0, -2.0, 5.0) };
    friction_energy_case("friction + screw torque + wrench + payload", &robot, &model, wrench);
}

// ---------------------------------------------------------------------------------------------
// 3. A second formulation: virtual power (Kane) with numerical partial velocities.
// ---------------------------------------------------------------------------------------------

/// Actuator forces by virtual power, with q = X: J^T tau = Q, J_ij = d lambda_i / d X_j, and
/// Q_j = Σ_bodies [m (a - g)·v_j + (I omegadot + omega x I omega)·omega_j] - f·C_j - M·omega_j,
/// where v_j and omega_j are the partial velocities (derivatives of positions and orientations
/// with respect to X_j) and the accelerations come from second differences along the path.
fn kane_forces(
    robot: &Robot,
    model: &Model,
    path: &dyn Fn(f64) -> Pose,
    t: f64,
    wrench: &Wrench,
) -> [f64; LEGS] {
    let now = snapshot(&five(&configs_around(robot, model, path, t, H, 2), 2), H);
    let x = path(t);
    let g = model.gravity;
    let mut jac = Matrix6::zeros();
    let mut q = Vector6::zeros();
    for j in 0..6 {
        let cfg: [Config; 5] = std::array::from_fn(|k| {
            let mut p = x;
            p[j] += (k as f64 - 2.0) * H;
            config(robot, model, &p)
        });
        for i in 0..LEGS {
            jac[(i, j)] = d1(&std::array::from_fn(|k| cfg[k].lambda[i]), H);
        }
        let mut qj = 0.0;
        for (b, m) in now.bodies.iter().enumerate() {
            let v_j = d1(&std::array::from_fn(|k| cfg[k].bodies[b].pos), H);
            let w_j =
                vee(&(d1(&std::array::from_fn(|k| cfg[k].bodies[b].rot), H)
                    * cfg[2].bodies[b].rot.transpose()));
            let momentum_rate = m.inertia * m.wd + m.w.cross(&(m.inertia * m.w));
            qj += m.mass * (m.acc - g).dot(&v_j) + momentum_rate.dot(&w_j);
        }
        let c_j = d1(&std::array::from_fn(|k| cfg[k].c), H);
        let w_j = vee(&(d1(&std::array::from_fn(|k| cfg[k].r), H) * cfg[2].r.transpose()));
        q[j] = qj - wrench.force.dot(&c_j) - wrench.moment.dot(&w_j);
    }
    let tau = jac.transpose().lu().solve(&q).expect("J is regular on the test path");
    std::array::from_fn(|i| tau[i])
}

fn compare_with_kane(
    name: &str,
    robot: &Robot,
    model: &Model,
    link_model: LinkModel,
    wrench: Wrench,
    tol: f64,
) -> f64 {
    let path = SinePath::fast(robot);
    let o = DynamicsOptions { wrench, ..opts(false) };
    let mut worst = 0.0_f64;
    for k in 0..8 {
        let t = 0.237 * k as f64 + 0.05;
        let expected = kane_forces(robot, model, &|t| path.pose(t), t, &wrench);
        let (_, d) = solve(robot, &path.state(t), link_model, &o);
        for i in 0..LEGS {
            let diff = d.force[i] - expected[i];
            worst = worst.max(diff.abs());
            assert!(
                diff.abs() <= tol,
                "{name}, t = {t:.3} s, leg {i}: Newton-Euler tau = {:.9} N, virtual power gives {:.9} N \
                 (difference {diff:.3e} N, tolerance {tol:.1e} N)",
                d.force[i],
                expected[i]
            );
        }
    }
    worst
}

/// Agreement expected from the finite differences (observed ~1e-8 N).
const KANE_TOL: f64 = 1e-6;

#[test]
fn newton_euler_agrees_with_virtual_power_exact_model() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    compare_with_kane("exact model", &robot, &model, LinkModel::Exact, Wrench::default(), KANE_TOL);
}

#[test]
fn newton_euler_agrees_with_virtual_power_with_wrench_and_payload() {
    let bare = Robot::paper();
    let robot = bare.with_payload(&payload()).expect("valid payload");
    let model = Model::of(&bare, &[payload()]);
    let wrench = Wrench { force: V3::new(30.0, -20.0, 50.0), moment: V3::new(-4.0, 6.0, 3.0) };
    compare_with_kane("exact model, wrench + payload", &robot, &model, LinkModel::Exact, wrench, KANE_TOL);
}

#[test]
fn newton_euler_agrees_with_virtual_power_slender_model() {
    // The slender model neglects the link spin (I'zz = 1.087e-4 kg m²): ~7e-6 N here.
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    compare_with_kane("slender model", &robot, &model, LinkModel::Slender, Wrench::default(), 1e-4);
}

#[test]
fn newton_euler_agrees_with_virtual_power_asymmetric_link_inertia() {
    let robot = asymmetric_link_robot();
    let model = Model::of(&robot, &[]);
    compare_with_kane(
        "exact model, asymmetric link",
        &robot,
        &model,
        LinkModel::Exact,
        Wrench::default(),
        KANE_TOL,
    );
}

#[test]
fn newton_euler_agrees_with_virtual_power_large_spin_inertia() {
    let robot = spinning_link_robot(0.05);
    let model = Model::of(&robot, &[]);
    compare_with_kane(
        "exact model, I'zz 0.05",
        &robot,
        &model,
        LinkModel::Exact,
        Wrench::default(),
        KANE_TOL,
    );
    // The reference does see the spin: the slender model is visibly off for this machine.
    let worst = compare_with_kane(
        "slender model, I'zz 0.05",
        &robot,
        &model,
        LinkModel::Slender,
        Wrench::default(),
        1.0,
    );
    assert!(
        worst > 100.0 * KANE_TOL,
        "slender model with I'zz = 0.05 kg m² agrees with the exact reference to {worst:.3e} N: the spin is not felt"
    );
}

// ---------------------------------------------------------------------------------------------
// 4. Statics of the whole machine at rest.
// ---------------------------------------------------------------------------------------------

/// The legs onto which `transform` maps each leg (rail start, rail end and platform joint all
/// mapped within `tol`).
fn leg_map(model: &Model, robot: &Robot, transform: &dyn Fn(&V3) -> V3, tol: f64) -> [usize; LEGS] {
    let spec = robot.spec();
    std::array::from_fn(|i| {
        let li = &spec.legs[i];
        let hits: Vec<usize> = (0..LEGS)
            .filter(|&j| {
                let lj = &spec.legs[j];
                (transform(&li.rail_start) - lj.rail_start).norm() < tol
                    && (transform(&li.rail_end) - lj.rail_end).norm() < tol
                    && (transform(&model.platform_joint[i]) - model.platform_joint[j]).norm() < tol
            })
            .collect();
        assert_eq!(hits.len(), 1, "leg {i} maps onto legs {hits:?} (tolerance {tol} m)");
        hits[0]
    })
}

fn rot_z(angle: f64) -> M3 {
    rotation(0.0, 0.0, angle)
}

/// Seeded random poses around home (±4 cm, ±0.08 rad).
fn random_poses(robot: &Robot, count: usize, seed: u64) -> Vec<Pose> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let home = robot.home();
    (0..count)
        .map(|_| {
            std::array::from_fn(|k| {
                let span = if k < 3 { 0.04 } else { 0.08 };
                home[k] + rng.random_range(-span..span)
            })
        })
        .collect()
}

/// Force and moment (about the base origin) that the outside exerts on the whole moving
/// system at rest: actuators and guides on the sliders (tau a + N at A, plus the guide's moment
/// that holds the slider against the universal joint's constraint moment, M_A c), gravity on
/// every body, and the wrench (force at C plus the free moment). Must vanish.
fn static_imbalance(model: &Model, cfg: &Config, d: &Dynamics, w: &Wrench) -> (V3, V3) {
    let g = model.gravity;
    let mut force = w.force;
    let mut moment = cfg.c.cross(&w.force) + w.moment;
    for i in 0..LEGS {
        let a = cfg.bodies[i].pos;
        let rail = d.force[i] * model.rail_axis[i] + d.normal[i];
        force += rail;
        moment += a.cross(&rail) + d.u_moment[i];
    }
    for b in &cfg.bodies {
        force += b.mass * g;
        moment += b.pos.cross(&(b.mass * g));
    }
    (force, moment)
}

#[test]
fn statics_at_rest_whole_machine_balance_and_no_friction() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    assert!(
        (robot.moving_mass() - model.moving_mass()).abs() < 1e-12,
        "moving mass {} kg, the spec's bodies add up to {} kg",
        robot.moving_mass(),
        model.moving_mass()
    );
    let weight = model.moving_mass() * model.gravity.norm();
    let wrenches =
        [Wrench::default(), Wrench { force: V3::new(20.0, -35.0, 60.0), moment: V3::new(4.0, -3.0, 2.5) }];
    let mut poses = vec![robot.home()];
    poses.extend(random_poses(&robot, 6, 11));
    for pose in &poses {
        let cfg = config(&robot, &model, pose);
        for w in &wrenches {
            for link_model in [LinkModel::Exact, LinkModel::Slender] {
                let state = PoseState::at_rest(*pose);
                let (_, on) =
                    solve(&robot, &state, link_model, &DynamicsOptions { wrench: *w, ..opts(true) });
                let (_, off) =
                    solve(&robot, &state, link_model, &DynamicsOptions { wrench: *w, ..opts(false) });
                let f = &on.friction;
                for i in 0..LEGS {
                    assert!(
                        f.slider[i] == 0.0 && f.u_joint[i] == V3::zeros() && f.s_joint[i] == V3::zeros(),
                        "{link_model:?}, pose {pose:?}, leg {i}: friction at rest is not zero: f_s = {}, f_u = {:?}, f_p = {:?}",
                        f.slider[i],
                        f.u_joint[i],
                        f.s_joint[i]
                    );
                    assert!(
                        (on.force[i] - off.force[i]).abs() <= 1e-12 * (1.0 + off.force[i].abs()),
                        "{link_model:?}, pose {pose:?}, leg {i}: at rest tau with friction {} N, without {} N",
                        on.force[i],
                        off.force[i]
                    );
                }
                let (force, moment) = static_imbalance(&model, &cfg, &on, w);
                assert!(
                    force.norm() <= 1e-9 * weight,
                    "{link_model:?}, pose {pose:?}, wrench {w:?}: the outside forces on the moving system add up to \
                     {force:?} N, not zero (weight {weight} N)"
                );
                assert!(
                    moment.norm() <= 1e-9 * weight,
                    "{link_model:?}, pose {pose:?}, wrench {w:?}: the outside moments about O add up to {moment:?} N m, \
                     not zero"
                );
            }
        }
    }
}

/// Tolerance of the paper machine's 3-fold symmetry: its data are rounded to 0.1 mm, which
/// leaves the force pattern of the ideal machine off by ~0.03 N.
const ROUNDED_SYMMETRY_TOL: f64 = 0.06;

fn assert_pattern(name: &str, force: &[f64; LEGS], map: &[usize; LEGS], tol: f64, holds: bool) {
    let worst = (0..LEGS).map(|i| (force[i] - force[map[i]]).abs()).fold(0.0_f64, f64::max);
    if holds {
        for i in 0..LEGS {
            assert!(
                (force[i] - force[map[i]]).abs() <= tol,
                "{name}: tau[{i}] = {} N but its image leg {} has {} N (tolerance {tol} N); forces {force:?}",
                force[i],
                map[i],
                force[map[i]]
            );
        }
    } else {
        assert!(
            worst > 20.0 * tol,
            "{name}: the forces {force:?} keep the symmetry {map:?} (largest difference {worst:.3e} N) though the pose breaks it"
        );
    }
}

#[test]
fn statics_at_home_forty_newtons_and_the_machine_symmetries() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    let r120 = rot_z(2.0 * PI / 3.0);
    let three = leg_map(&model, &robot, &|v| r120 * v, 2e-4);
    let mirror = leg_map(&model, &robot, &|v| V3::new(-v.x, v.y, v.z), 1e-12);
    assert_eq!(mirror, [5, 4, 3, 2, 1, 0], "mirror x -> -x should swap legs 1<->6, 2<->5, 3<->4");
    for i in 0..LEGS {
        assert!(
            three[i] != i && three[three[three[i]]] == i,
            "120° map {three:?} is not a 3-cycle at leg {i}"
        );
    }
    for link_model in [LinkModel::Exact, LinkModel::Slender] {
        let (_, home) = solve(&robot, &PoseState::at_rest(robot.home()), link_model, &opts(true));
        for (i, f) in home.force.iter().enumerate() {
            assert!(
                (f + 40.2).abs() < 0.05,
                "{link_model:?}: at rest at home leg {i} needs {f} N, expected about -40.2 N"
            );
        }
        assert_pattern("home, 120°", &home.force, &three, ROUNDED_SYMMETRY_TOL, true);
        assert_pattern("home, mirror", &home.force, &mirror, 1e-9, true);
        // Turned about z: still 3-fold symmetric, no longer mirror symmetric.
        for phi in [0.15, -0.1] {
            let mut pose = robot.home();
            pose[5] = phi;
            pose[2] += 0.02;
            let (_, d) = solve(&robot, &PoseState::at_rest(pose), link_model, &opts(true));
            assert_pattern(&format!("phi = {phi}, 120°"), &d.force, &three, ROUNDED_SYMMETRY_TOL, true);
            assert_pattern(&format!("phi = {phi}, mirror"), &d.force, &mirror, ROUNDED_SYMMETRY_TOL, false);
        }
    }
}

#[test]
fn statics_of_an_exactly_three_fold_machine() {
    // Legs 1 and 2 of the paper machine, turned by 120° and 240° about z for the others.
    let mut spec = paper_spec();
    let base = [spec.legs[0].clone(), spec.legs[1].clone()];
    let robot0 = Robot::paper();
    let model0 = Model::of(&robot0, &[]);
    let r120 = rot_z(2.0 * PI / 3.0);
    let three = leg_map(&model0, &robot0, &|v| r120 * v, 2e-4);
    for (src, leg) in base.iter().enumerate() {
        let mut i = src;
        let mut turn = M3::identity();
        for _ in 0..2 {
            i = three[i];
            turn = r120 * turn;
            spec.legs[i].rail_start = turn * leg.rail_start;
            spec.legs[i].rail_end = turn * leg.rail_end;
            spec.legs[i].platform_joint = turn * leg.platform_joint;
        }
    }
    let robot = Robot::new(spec).expect("valid spec");
    let model = Model::of(&robot, &[]);
    assert_eq!(leg_map(&model, &robot, &|v| r120 * v, 1e-12), three);
    for phi in [0.0, 0.15] {
        let mut pose = robot.home();
        pose[5] = phi;
        let (_, d) = solve(&robot, &PoseState::at_rest(pose), LinkModel::Exact, &opts(true));
        assert_pattern(&format!("exactly 3-fold machine, phi = {phi}"), &d.force, &three, 1e-9, true);
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Force contributions.
// ---------------------------------------------------------------------------------------------

/// Samples of the 60 rpm circle and of the sine path.
fn motion_samples(robot: &Robot) -> Vec<PoseState> {
    let path = SinePath::fast(robot);
    let mut v: Vec<PoseState> = (0..10).map(|k| circle(robot, 0.1, 60.0, 0.1 * k as f64 + 0.02)).collect();
    v.extend((0..10).map(|k| path.state(0.19 * k as f64 + 0.04)));
    v
}

#[test]
fn contributions_add_up_and_match_their_sources() {
    let robot = Robot::paper();
    let mut spec = paper_spec();
    spec.platform.mass *= 2.0;
    spec.platform.inertia *= 2.0;
    let heavy = Robot::new(spec).expect("valid spec");
    for state in motion_samples(&robot) {
        for link_model in [LinkModel::Exact, LinkModel::Slender] {
            let at = format!("{link_model:?}, state {state:?}");
            for friction in [true, false] {
                let o = opts(friction);
                let (kin, d) = solve(&robot, &state, link_model, &o);
                let c = force_contributions(&robot, &kin, &o, &d).expect("contributions");
                let total = c.total();
                for i in 0..LEGS {
                    let sum = c.slider_inertia[i]
                        + c.link_inertia[i]
                        + c.platform[i]
                        + c.gravity[i]
                        + c.wrench[i]
                        + c.slider_friction[i]
                        + c.u_friction[i]
                        + c.s_friction[i];
                    assert!(
                        (sum - d.force[i]).abs() <= 1e-9 * (1.0 + d.force[i].abs())
                            && (total[i] - d.force[i]).abs() <= 1e-9 * (1.0 + d.force[i].abs()),
                        "{at}, friction {friction}, leg {i}: parts add up to {sum} N (total() {}), tau = {} N",
                        total[i],
                        d.force[i]
                    );
                    if !friction {
                        assert!(
                            c.slider_friction[i] == 0.0 && c.u_friction[i] == 0.0 && c.s_friction[i] == 0.0,
                            "{at}, friction off, leg {i}: friction parts {} {} {} N are not zero",
                            c.slider_friction[i],
                            c.u_friction[i],
                            c.s_friction[i]
                        );
                    }
                    // m_s lambdaddot: exactly from the reported lambdaddot, and to FD accuracy
                    // from the test's own second difference of lambda.
                    let ms = robot.spec().slider_mass;
                    assert!(
                        (c.slider_inertia[i] - ms * kin.legs[i].lambda_ddot).abs()
                            <= 1e-12 * (1.0 + c.slider_inertia[i].abs()),
                        "{at}, leg {i}: slider inertia part {} N, m_s lambdaddot = {} N",
                        c.slider_inertia[i],
                        ms * kin.legs[i].lambda_ddot
                    );
                    assert!(
                        c.wrench[i] == 0.0,
                        "{at}, leg {i}: wrench part {} N without a wrench",
                        c.wrench[i]
                    );
                }
            }
            let o = opts(false);
            let (kin, d) = solve(&robot, &state, link_model, &o);
            let c = force_contributions(&robot, &kin, &o, &d).expect("contributions");
            // Gravity part: the forces that hold the machine at rest at the same pose.
            let (_, rest) = solve(&robot, &PoseState::at_rest(state.pose), link_model, &o);
            // Platform part: linear in the platform's mass and inertia.
            let (hkin, hd) = solve(&heavy, &state, link_model, &o);
            let hc = force_contributions(&heavy, &hkin, &o, &hd).expect("contributions");
            // Link inertia off: the link-inertia part disappears and nothing else changes.
            let no_link = DynamicsOptions { link_inertia: false, ..o };
            let (nkin, nd) = solve(&robot, &state, link_model, &no_link);
            let nc = force_contributions(&robot, &nkin, &no_link, &nd).expect("contributions");
            for i in 0..LEGS {
                let scale = 1.0 + max_abs(&d.force);
                assert!(
                    (c.gravity[i] - rest.force[i]).abs() <= 1e-9 * scale,
                    "{at}, leg {i}: gravity part {} N, static force at the same pose {} N",
                    c.gravity[i],
                    rest.force[i]
                );
                assert!(
                    (hc.platform[i] - 2.0 * c.platform[i]).abs() <= 1e-9 * scale,
                    "{at}, leg {i}: platform part {} N with twice the platform mass and inertia, 2 x {} N without",
                    hc.platform[i],
                    c.platform[i]
                );
                assert!(
                    nc.link_inertia[i] == 0.0,
                    "{at}, leg {i}: link-inertia part {} N with link inertia off",
                    nc.link_inertia[i]
                );
                assert!(
                    (nd.force[i] - (d.force[i] - c.link_inertia[i])).abs() <= 1e-9 * scale,
                    "{at}, leg {i}: tau without link inertia {} N, tau with it minus its part {} N",
                    nd.force[i],
                    d.force[i] - c.link_inertia[i]
                );
            }
        }
    }
}

#[test]
fn slider_inertia_part_is_m_s_times_the_slider_acceleration_from_positions() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    let path = SinePath::fast(&robot);
    let o = opts(false);
    for k in 0..6 {
        let t = 0.31 * k as f64 + 0.02;
        let cfg = configs_around(&robot, &model, &|t| path.pose(t), t, H, 2);
        let (kin, d) = solve(&robot, &path.state(t), LinkModel::Exact, &o);
        let c = force_contributions(&robot, &kin, &o, &d).expect("contributions");
        for i in 0..LEGS {
            let accel = d2(&std::array::from_fn(|k| cfg[k].lambda[i]), H);
            let expected = model.slider_mass * accel;
            assert!(
                (c.slider_inertia[i] - expected).abs() <= 1e-6,
                "t = {t:.3} s, leg {i}: slider inertia part {} N, m_s x (second difference of lambda) = {expected} N",
                c.slider_inertia[i]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Wrenches and payloads.
// ---------------------------------------------------------------------------------------------

fn assert_forces_eq(name: &str, got: &[f64; LEGS], expected: &[f64; LEGS], tol: f64) {
    for i in 0..LEGS {
        assert!(
            (got[i] - expected[i]).abs() <= tol,
            "{name}, leg {i}: {} N, expected {} N (difference {:.3e} N, tolerance {tol:.1e} N)",
            got[i],
            expected[i],
            got[i] - expected[i]
        );
    }
}

/// A point mass (zero inertia) on the platform.
fn point_payload(mass: f64, cg: V3) -> MassProperties {
    MassProperties { mass, cg, inertia: M3::zeros() }
}

#[test]
fn payload_at_the_tool_point_weighs_like_a_force_at_c() {
    let robot = Robot::paper();
    let m_p = 4.0;
    let loaded = robot.with_payload(&point_payload(m_p, V3::zeros())).expect("valid payload");
    let weight = Wrench { force: m_p * robot.spec().gravity, moment: V3::zeros() };
    let mut poses = vec![robot.home()];
    poses.extend(random_poses(&robot, 5, 21));
    for pose in poses {
        let state = PoseState::at_rest(pose);
        for link_model in [LinkModel::Exact, LinkModel::Slender] {
            let (_, with_payload) = solve(&loaded, &state, link_model, &opts(false));
            let (_, with_force) =
                solve(&robot, &state, link_model, &DynamicsOptions { wrench: weight, ..opts(false) });
            assert_forces_eq(
                &format!("{link_model:?}, pose {pose:?}: {m_p} kg at C vs force m_p g at C"),
                &with_payload.force,
                &with_force.force,
                1e-9,
            );
        }
    }
}

#[test]
fn force_away_from_c_equals_force_at_c_plus_its_moment() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    let m_p = 3.0;
    let offset = V3::new(0.08, -0.05, 0.12); // platform frame, from C
    let loaded = robot.with_payload(&point_payload(m_p, offset)).expect("valid payload");
    let f = V3::new(25.0, -40.0, 15.0);
    let mut poses = vec![robot.home()];
    poses.extend(random_poses(&robot, 5, 31));
    for pose in poses {
        let state = PoseState::at_rest(pose);
        let r = rotation(pose[3], pose[4], pose[5]) * offset;
        let (_, bare) = solve(&robot, &state, LinkModel::Exact, &opts(false));
        // (i) The payload's weight acts at C + R offset: same as m_p g at C with moment r x m_p g.
        let weight = m_p * robot.spec().gravity;
        let (_, with_payload) = solve(&loaded, &state, LinkModel::Exact, &opts(false));
        let moved = Wrench { force: weight, moment: r.cross(&weight) };
        let (_, with_wrench) =
            solve(&robot, &state, LinkModel::Exact, &DynamicsOptions { wrench: moved, ..opts(false) });
        assert_forces_eq(
            &format!(
                "pose {pose:?}: point payload at C + R{offset:?} vs its weight at C plus moment r x m g"
            ),
            &with_payload.force,
            &with_wrench.force,
            1e-9,
        );
        // (ii) Virtual power for a force f applied at C + r: J^T tau_f = -f · d(C + R offset)/dX.
        let mut jac = Matrix6::zeros();
        let mut q = Vector6::zeros();
        for j in 0..6 {
            let cfg: [Config; 5] = std::array::from_fn(|k| {
                let mut p = pose;
                p[j] += (k as f64 - 2.0) * H;
                config(&robot, &model, &p)
            });
            for i in 0..LEGS {
                jac[(i, j)] = d1(&std::array::from_fn(|k| cfg[k].lambda[i]), H);
            }
            let point: [V3; 5] = std::array::from_fn(|k| cfg[k].c + cfg[k].r * offset);
            q[j] = -f.dot(&d1(&point, H));
        }
        let tau_f = jac.transpose().lu().solve(&q).expect("regular J");
        let w = Wrench { force: f, moment: r.cross(&f) };
        let (kin, d) = solve(&robot, &state, LinkModel::Exact, &DynamicsOptions { wrench: w, ..opts(false) });
        let c = force_contributions(&robot, &kin, &DynamicsOptions { wrench: w, ..opts(false) }, &d)
            .expect("contributions");
        let expected: [f64; LEGS] = std::array::from_fn(|i| bare.force[i] + tau_f[i]);
        assert_forces_eq(
            &format!("pose {pose:?}: force {f:?} at C + r, virtual power"),
            &d.force,
            &expected,
            1e-6,
        );
        assert_forces_eq(
            &format!("pose {pose:?}: wrench part of the contributions"),
            &c.wrench,
            &std::array::from_fn(|i| tau_f[i]),
            1e-6,
        );
    }
}

#[test]
fn wrench_response_is_linear() {
    let robot = Robot::paper();
    let f = Wrench { force: V3::new(-30.0, 12.0, 45.0), moment: V3::new(2.0, -5.0, 1.5) };
    let twice = Wrench { force: 2.0 * f.force, moment: 2.0 * f.moment };
    let mut states: Vec<PoseState> =
        random_poses(&robot, 3, 41).into_iter().map(PoseState::at_rest).collect();
    states.extend(motion_samples(&robot).into_iter().step_by(3));
    for state in states {
        for link_model in [LinkModel::Exact, LinkModel::Slender] {
            let run = |w: Wrench| {
                solve(&robot, &state, link_model, &DynamicsOptions { wrench: w, ..opts(false) }).1.force
            };
            let (zero, one, two) = (run(Wrench::default()), run(f), run(twice));
            let expected: [f64; LEGS] = std::array::from_fn(|i| zero[i] + 2.0 * (one[i] - zero[i]));
            assert_forces_eq(
                &format!("{link_model:?}, {state:?}: tau(2w) vs tau(0) + 2 (tau(w) - tau(0))"),
                &two,
                &expected,
                1e-9,
            );
            assert!(
                (0..LEGS).any(|i| (one[i] - zero[i]).abs() > 1.0),
                "{link_model:?}, {state:?}: the wrench {f:?} changes no force by more than 1 N"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 7. Slender versus exact link model.
// ---------------------------------------------------------------------------------------------

fn circle_forces(robot: &Robot, link_model: LinkModel) -> Vec<[f64; LEGS]> {
    (0..=60)
        .map(|k| solve(robot, &circle(robot, 0.1, 60.0, 0.05 * k as f64), link_model, &opts(false)).1.force)
        .collect()
}

#[test]
fn slender_and_exact_differ_only_through_the_link_spin_inertia() {
    let robot = Robot::paper();
    let exact = circle_forces(&robot, LinkModel::Exact);
    let slender = circle_forces(&robot, LinkModel::Slender);
    let size = exact.iter().map(|f| max_abs(f)).fold(0.0_f64, f64::max);
    let diff = exact
        .iter()
        .zip(&slender)
        .map(|(e, s)| (0..LEGS).map(|i| (e[i] - s[i]).abs()).fold(0.0_f64, f64::max))
        .fold(0.0_f64, f64::max);
    assert!(
        diff < 1e-6 * size,
        "60 rpm circle: slender and exact forces differ by {diff:.3e} N, more than 1e-6 of their size {size:.3} N"
    );
    assert!(
        diff > 1e-12 * size,
        "60 rpm circle: slender and exact forces are identical (difference {diff:.3e} N): the exact model ignores the spin"
    );
    // Without spin inertia the two models are the same mechanics.
    let no_spin = spinning_link_robot(0.0);
    let exact = circle_forces(&no_spin, LinkModel::Exact);
    let slender = circle_forces(&no_spin, LinkModel::Slender);
    for (k, (e, s)) in exact.iter().zip(&slender).enumerate() {
        assert_forces_eq(
            &format!("I'zz = 0, 60 rpm circle, t = {:.2} s: exact vs slender", 0.05 * k as f64),
            e,
            s,
            1e-9,
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 8. Friction.
// ---------------------------------------------------------------------------------------------

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// v/|v|, and zero for the zero vector.
fn unit(v: &V3) -> V3 {
    let n = v.norm();
    if n > 0.0 { v / n } else { V3::zeros() }
}

#[test]
fn friction_fixed_point_converges_and_matches_the_friction_law() {
    let robot = Robot::paper();
    let fr = robot.spec().friction.clone();
    let o = opts(true);
    for state in motion_samples(&robot) {
        for link_model in [LinkModel::Exact, LinkModel::Slender] {
            let at = format!("{link_model:?}, {state:?}");
            let (kin, d) = solve(&robot, &state, link_model, &o);
            let f = &d.friction;
            assert!(f.iterations >= 2, "{at}: Coulomb friction settled in {} iteration(s)", f.iterations);
            assert!(
                f.iterations <= o.friction_max_iterations && f.change <= o.friction_tolerance,
                "{at}: fixed point reported {} iterations, change {:.3e} N > tolerance {:.1e} N",
                f.iterations,
                f.change,
                o.friction_tolerance
            );
            // The friction returned obeys Eqs. 30-31 for the reactions returned, to the tolerance.
            let slack = 1e-9;
            for i in 0..LEGS {
                let leg = &kin.legs[i];
                let v = leg.lambda_dot;
                let fs = -fr.slider_viscous * v
                    - (fr.slider_coulomb * d.normal[i].norm() + 2.0 * PI * fr.screw_torque / fr.screw_lead)
                        * sign(v);
                assert!(
                    (f.slider[i] - fs).abs() <= slack,
                    "{at}, leg {i}: f_s = {} N, Eq. 30 with |N| gives {fs} N",
                    f.slider[i]
                );
                let w = leg.omega;
                let fu = -fr.u_viscous * w - fr.u_coulomb * d.f_a[i].norm() * unit(&w);
                assert!(
                    (f.u_joint[i] - fu).norm() <= slack,
                    "{at}, leg {i}: f_u = {:?}, Eq. 31 with |F_A| gives {fu:?}",
                    f.u_joint[i]
                );
                let rel = leg.omega - kin.platform.omega;
                let fp = -fr.s_viscous * rel - fr.s_coulomb * d.f_b[i].norm() * unit(&rel);
                assert!(
                    (f.s_joint[i] - fp).norm() <= slack,
                    "{at}, leg {i}: f_p = {:?}, Eq. 31 with |F_B| gives {fp:?}",
                    f.s_joint[i]
                );
            }
        }
    }
}

/// With a budget of one fixed-point step, Newton takes over, and finds the fixed point's answer.
#[test]
fn friction_past_the_fixed_point_budget_newton_finds_the_same_answer() {
    let robot = Robot::paper();
    let state = circle(&robot, 0.1, 60.0, 0.3);
    let kin = inverse_kinematics(&robot, &state, LinkModel::Exact).expect("ik");
    let fixed = inverse_dynamics(&robot, &kin, &opts(true)).expect("fixed point");
    assert_eq!(fixed.friction.method, FrictionMethod::FixedPoint);
    let o = DynamicsOptions { friction_max_iterations: 1, ..opts(true) };
    let newton = inverse_dynamics(&robot, &kin, &o).expect("newton");
    assert_eq!(newton.friction.method, FrictionMethod::Newton, "{:?}", newton.friction);
    assert!(newton.friction.change <= o.friction_tolerance);
    for i in 0..LEGS {
        // Both are within the tolerance of the one solution; the forces move by less than it
        // times the response's gain (well below 1 on the paper machine).
        assert!(
            (newton.force[i] - fixed.force[i]).abs() <= 10.0 * o.friction_tolerance,
            "leg {i}: Newton {} N, fixed point {} N",
            newton.force[i],
            fixed.force[i]
        );
    }
}

#[test]
fn friction_opposes_the_motion_on_the_circle() {
    let robot = Robot::paper();
    for rpm in [20.0, 60.0] {
        for k in 0..=120 {
            let t = 0.025 * k as f64;
            let (kin, d) = solve(&robot, &circle(&robot, 0.1, rpm, t), LinkModel::Exact, &opts(true));
            for i in 0..LEGS {
                let v = kin.legs[i].lambda_dot;
                let fs = d.friction.slider[i];
                if v.abs() > 1e-6 {
                    assert!(
                        fs * v < 0.0 && sign(fs) == -sign(v),
                        "{rpm} rpm circle, t = {t:.3} s, leg {i}: slider friction {fs} N has the sign of lambdadot = {v} m/s"
                    );
                }
                let pu = d.friction.u_joint[i].dot(&kin.legs[i].omega);
                let pp = d.friction.s_joint[i].dot(&(kin.legs[i].omega - kin.platform.omega));
                assert!(
                    pu <= 0.0 && pp <= 0.0,
                    "{rpm} rpm circle, t = {t:.3} s, leg {i}: joint friction power U {pu:.3e} W, S {pp:.3e} W (must be <= 0)"
                );
            }
        }
    }
}

/// Eq. 33 computed here: from rest at home, Xddot = +A for t < 1.5 s, -A from 1.5 s on.
fn eq33_pose(home: &Pose, t: f64) -> Pose {
    let a = PAPER_CONSTANT_ACCELERATION;
    std::array::from_fn(|k| {
        if t < 1.5 {
            home[k] + 0.5 * a[k] * t * t
        } else {
            let dt = t - 1.5;
            home[k] + 0.5 * a[k] * 1.5 * 1.5 + a[k] * 1.5 * dt - 0.5 * a[k] * dt * dt
        }
    })
}

#[test]
fn constant_acceleration_leaves_the_stroke_of_legs_2_then_1_after_2_19_s() {
    let robot = Robot::paper();
    let model = Model::of(&robot, &[]);
    let home = robot.home();
    for t in [0.4, 1.5, 2.2, 2.9] {
        let lib = constant_acceleration(&robot, PAPER_CONSTANT_ACCELERATION, 1.5, t).pose;
        let mine = eq33_pose(&home, t);
        for k in 0..6 {
            assert!(
                (lib[k] - mine[k]).abs() < 1e-12,
                "Eq. 33 at t = {t} s, coordinate {k}: {} vs {}",
                lib[k],
                mine[k]
            );
        }
    }
    // First time each leg's lambda leaves [0, stroke], on a 0.1 ms grid up to 2.3 s.
    let dt = 1e-4;
    let mut first: [Option<f64>; LEGS] = [None; LEGS];
    let mut order = Vec::new();
    for k in 0..=23_000 {
        let t = k as f64 * dt;
        let (lambda, _) = inverse_kinematics_position(&robot, &eq33_pose(&home, t)).unwrap_or_else(|e| {
            panic!("Eq. 33 at t = {t:.4} s is unreachable before leaving the stroke: {e}")
        });
        for i in 0..LEGS {
            if first[i].is_none() && !(0.0..=model.stroke[i]).contains(&lambda[i]) {
                first[i] = Some(t);
                order.push(i);
            }
        }
    }
    assert_eq!(order, vec![1, 0], "legs leaving the stroke before 2.3 s, in order (first times {first:?})");
    for i in [1, 0] {
        let t = first[i].expect("left");
        assert!(
            t > 2.19 && t < 2.3,
            "leg {i} leaves the stroke at t = {t:.4} s, expected shortly after 2.19 s"
        );
    }
    // The inverse dynamics still evaluates there (the stroke is a check, not a singularity).
    let t = first[0].expect("left") + 0.01;
    let state = constant_acceleration(&robot, PAPER_CONSTANT_ACCELERATION, 1.5, t);
    let (_, d) = solve(&robot, &state, LinkModel::Exact, &opts(true));
    assert!(d.force.iter().all(|f| f.is_finite()), "t = {t} s: forces {:?}", d.force);
}

// ---------------------------------------------------------------------------------------------
// 9. Bad inputs.
// ---------------------------------------------------------------------------------------------

#[test]
fn non_finite_wrench_is_an_error() {
    let robot = Robot::paper();
    let kin = inverse_kinematics(&robot, &circle(&robot, 0.1, 40.0, 0.2), LinkModel::Slender).expect("ik");
    let bad = [
        (Wrench { force: V3::new(f64::NAN, 0.0, 0.0), moment: V3::zeros() }, "wrench.force"),
        (Wrench { force: V3::new(0.0, 0.0, f64::INFINITY), moment: V3::zeros() }, "wrench.force"),
        (Wrench { force: V3::zeros(), moment: V3::new(0.0, f64::NAN, 0.0) }, "wrench.moment"),
        (Wrench { force: V3::zeros(), moment: V3::new(f64::NEG_INFINITY, 0.0, 0.0) }, "wrench.moment"),
    ];
    for (wrench, field) in bad {
        for friction in [true, false] {
            let o = DynamicsOptions { wrench, ..opts(friction) };
            match inverse_dynamics(&robot, &kin, &o) {
                Err(DynamicsError::NotFinite { field: f }) => {
                    assert_eq!(f, field, "wrench {wrench:?}: error names field {f}, expected {field}")
                }
                other => panic!("wrench {wrench:?}, friction {friction}: expected NotFinite, got {other:?}"),
            }
        }
    }
}
