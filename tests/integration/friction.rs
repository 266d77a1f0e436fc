//! Joint friction on stiff joints (issue 15): the friction is found wherever a consistent one
//! exists, and a state where none exists is named self-locking.
//!
//! The reference is a second formulation written here: the Newton-Euler equations of the six
//! links and the platform as one 42 x 42 linear system in F_A, F_B and the universal joints'
//! constraint moments M_A (no elimination, no T1), for given joint friction moments. The
//! friction law (Eq. 31) is evaluated here from the reaction magnitudes, and the search for a
//! consistent friction where the library finds none is a Levenberg-Marquardt search from many
//! starts on the magnitudes, unrelated to the library's fixed point, Newton and continuation.
//! The motion (link directions, angular velocities and accelerations) is the library's
//! kinematics, tested on its own in `kinematics.rs`.

#![allow(clippy::needless_range_loop)]

use hexaslide::dynamics::{
    Dynamics, DynamicsError, DynamicsOptions, FRICTION_TOLERANCE, FrictionMethod, REST_SPEED,
    inverse_dynamics,
};
use hexaslide::kinematics::{Kinematics, LinkModel, PoseState, inverse_kinematics};
use hexaslide::model::{Robot, paper_spec};
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SVector, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

type V3 = Vector3<f64>;
type Vec12 = SVector<f64, 12>;
type Mat12 = SMatrix<f64, 12, 12>;

const LEGS: usize = 6;

/// The paper machine with `factor` times its universal- and spherical-joint Coulomb
/// coefficients.
fn stiff_robot(factor: f64) -> Robot {
    let mut spec = paper_spec();
    spec.name = format!("paper-{factor}x");
    spec.friction.u_coulomb *= factor;
    spec.friction.s_coulomb *= factor;
    Robot::new(spec).expect("valid robot")
}

fn random_state(robot: &Robot, rng: &mut StdRng) -> PoseState {
    let home = robot.home();
    let mut u = |s: f64| rng.random_range(-s..s);
    PoseState {
        pose: [
            home[0] + u(0.03),
            home[1] + u(0.03),
            home[2] + u(0.03),
            home[3] + u(0.1),
            home[4] + u(0.1),
            home[5] + u(0.1),
        ],
        velocity: [u(0.5), u(0.5), u(0.5), u(2.0), u(2.0), u(2.0)],
        acceleration: [u(10.0), u(10.0), u(10.0), u(40.0), u(40.0), u(40.0)],
    }
}

fn cross_matrix(v: &V3) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

fn unit_or_zero(v: &V3) -> V3 {
    let n = v.norm();
    if n > REST_SPEED { v / n } else { V3::zeros() }
}

/// The Newton-Euler equations of the links and the platform at one instant, as one linear
/// system A y = b(f_u, f_p) with y = (F_A,1..6, F_B,1..6, M_A,1..6), factored once.
struct Equations {
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
    /// The friction-free right-hand side.
    b0: DVector<f64>,
    /// Relative angular velocities of the universal (link) and spherical (link - platform)
    /// joints.
    omega_u: [V3; LEGS],
    omega_s: [V3; LEGS],
}

impl Equations {
    fn new(robot: &Robot, kin: &Kinematics) -> Self {
        let g = robot.gravity();
        let plat = robot.platform();
        let mut a = DMatrix::<f64>::zeros(42, 42);
        let mut b0 = DVector::<f64>::zeros(42);
        let fa = |i: usize| 3 * i;
        let fb = |i: usize| 18 + 3 * i;
        let ma = |i: usize| 36 + i;
        for i in 0..LEGS {
            let (leg, k) = (&robot.legs()[i], &kin.legs[i]);
            let n = k.n;
            // The universal joint turns freely about its fixed axis alpha and about beta, which
            // is perpendicular to alpha and to the link; its constraint moment is along
            // alpha x beta (the slender model takes it along the link, as the paper does).
            let c = match kin.link_model {
                LinkModel::Slender => n,
                LinkModel::Exact => {
                    let alpha = leg.u_axis;
                    let beta = alpha.cross(&n).normalize();
                    alpha.cross(&beta).normalize()
                }
            };
            // Link: F_A + F_B = m_l (Pddot - g).
            let q = leg.link_mass * (k.p_ddot - g);
            // Link, moments about its centre P: (l/2) n x (F_B - F_A) + M_A c + f_u + f_p = H.
            let rl = &k.link_frame;
            let (w, wd) = (rl.transpose() * k.omega, rl.transpose() * k.omega_dot);
            let h = rl * (leg.link_inertia * wd + w.cross(&(leg.link_inertia * w)));
            let nx = cross_matrix(&n) * (0.5 * leg.link_length);
            for r in 0..3 {
                a[(3 * i + r, fa(i) + r)] = 1.0;
                a[(3 * i + r, fb(i) + r)] = 1.0;
                b0[3 * i + r] = q[r];
                for col in 0..3 {
                    a[(18 + 3 * i + r, fb(i) + col)] = nx[(r, col)];
                    a[(18 + 3 * i + r, fa(i) + col)] = -nx[(r, col)];
                }
                a[(18 + 3 * i + r, ma(i))] = c[r];
                b0[18 + 3 * i + r] = h[r];
            }
            // Platform: m g - Σ F_B = m Gddot and -Σ GB_i x F_B - Σ f_p = I omegadot + omega x I omega.
            let gb = cross_matrix(&(k.b.pos - kin.g.pos));
            for r in 0..3 {
                a[(36 + r, fb(i) + r)] = -1.0;
                for col in 0..3 {
                    a[(39 + r, fb(i) + col)] = -gb[(r, col)];
                }
            }
        }
        let rp = &kin.platform.r;
        let (w, wd) = (rp.transpose() * kin.platform.omega, rp.transpose() * kin.platform.omega_dot);
        let hp = rp * (plat.inertia * wd + w.cross(&(plat.inertia * w)));
        let lin = plat.mass * (kin.g.acc - g);
        for r in 0..3 {
            b0[36 + r] = lin[r];
            b0[39 + r] = hp[r];
        }
        Self {
            lu: a.lu(),
            b0,
            omega_u: kin.legs.map(|l| l.omega),
            omega_s: kin.legs.map(|l| l.omega - kin.platform.omega),
        }
    }

    /// F_A and F_B for the joint friction moments f_u, f_p on the links (the platform gets
    /// -f_p).
    fn reactions(&self, f_u: &[V3; LEGS], f_p: &[V3; LEGS]) -> ([V3; LEGS], [V3; LEGS]) {
        let mut b = self.b0.clone();
        for i in 0..LEGS {
            for r in 0..3 {
                b[18 + 3 * i + r] -= f_u[i][r] + f_p[i][r];
                b[39 + r] += f_p[i][r];
            }
        }
        let y = self.lu.solve(&b).expect("the link and platform equations are regular");
        (
            std::array::from_fn(|i| V3::new(y[3 * i], y[3 * i + 1], y[3 * i + 2])),
            std::array::from_fn(|i| V3::new(y[18 + 3 * i], y[19 + 3 * i], y[20 + 3 * i])),
        )
    }

    /// Eq. 31 at the reaction magnitudes x = (|F_A|, |F_B|), the Coulomb part scaled by `scale`.
    fn friction_law(&self, robot: &Robot, x: &Vec12, scale: f64) -> ([V3; LEGS], [V3; LEGS]) {
        let fr = robot.friction();
        let f_u = std::array::from_fn(|i| {
            -fr.u_viscous * self.omega_u[i] - scale * fr.u_coulomb * x[i] * unit_or_zero(&self.omega_u[i])
        });
        let f_p = std::array::from_fn(|i| {
            -fr.s_viscous * self.omega_s[i]
                - scale * fr.s_coulomb * x[LEGS + i] * unit_or_zero(&self.omega_s[i])
        });
        (f_u, f_p)
    }

    /// The reactions as an affine function of the magnitudes: F(x) = F0 + B x, 36 rows
    /// (F_A then F_B, three components each), at full Coulomb coefficients.
    fn affine(&self, robot: &Robot) -> (DVector<f64>, DMatrix<f64>) {
        let flat = |(fa, fb): ([V3; LEGS], [V3; LEGS])| {
            DVector::from_iterator(36, fa.iter().chain(fb.iter()).flat_map(|v| [v.x, v.y, v.z]))
        };
        let (u0, p0) = self.friction_law(robot, &Vec12::zeros(), 1.0);
        let f0 = flat(self.reactions(&u0, &p0));
        let mut b = DMatrix::zeros(36, 12);
        for j in 0..12 {
            let (u, p) = self.friction_law(robot, &Vec12::from_fn(|k, _| f64::from(k == j)), 1.0);
            let col = flat(self.reactions(&u, &p)) - &f0;
            b.set_column(j, &col);
        }
        (f0, b)
    }
}

/// r(x) = |F0 + B x| - x per joint and its Jacobian.
fn residual(f0: &DVector<f64>, b: &DMatrix<f64>, x: &Vec12) -> (Vec12, Mat12) {
    let xd = DVector::from_column_slice(x.as_slice());
    let f = f0 + b * xd;
    let mut r = Vec12::zeros();
    let mut jac = Mat12::zeros();
    for j in 0..12 {
        let v = V3::new(f[3 * j], f[3 * j + 1], f[3 * j + 2]);
        let norm = v.norm();
        r[j] = norm - x[j];
        let u = if norm > 0.0 { v / norm } else { V3::zeros() };
        for k in 0..12 {
            jac[(j, k)] = u.x * b[(3 * j, k)] + u.y * b[(3 * j + 1, k)] + u.z * b[(3 * j + 2, k)];
        }
        jac[(j, j)] -= 1.0;
    }
    (r, jac)
}

/// The smallest max |r| a projected Levenberg-Marquardt search reaches from `starts`.
fn search(f0: &DVector<f64>, b: &DMatrix<f64>, starts: &[Vec12]) -> f64 {
    let mut best = f64::INFINITY;
    for start in starts {
        let mut x = *start;
        let (mut r, mut jac) = residual(f0, b, &x);
        let mut lambda = 1e-3;
        for _ in 0..300 {
            let jtj = jac.transpose() * jac;
            let grad = jac.transpose() * r;
            let damped = jtj + Mat12::from_diagonal(&(jtj.diagonal() * lambda)) + Mat12::identity() * 1e-12;
            let Some(dx) = damped.lu().solve(&(-grad)) else { break };
            let trial = (x + dx).map(|v| v.max(0.0));
            let (rt, jt) = residual(f0, b, &trial);
            if rt.norm_squared() < r.norm_squared() {
                (x, r, jac) = (trial, rt, jt);
                lambda = (lambda * 0.3).max(1e-12);
            } else {
                lambda *= 10.0;
                if lambda > 1e12 {
                    break;
                }
            }
            if r.amax() < 1e-9 {
                break;
            }
        }
        best = best.min(r.amax());
    }
    best
}

/// What the answer of one state is checked for: its friction satisfies Eq. 31 at magnitudes
/// within the tolerance of the answer's own reactions, and its reactions are the second
/// formulation's response to its friction.
fn check_answer(name: &str, robot: &Robot, kin: &Kinematics, d: &Dynamics, tol: f64) {
    let eq = Equations::new(robot, kin);
    let fr = robot.friction();
    let scale = d.f_a.iter().chain(&d.f_b).fold(1.0_f64, |m, v| m.max(v.norm()));
    // Eq. 31: f_u = -c_u omega - mu_u x_A unit(omega), with x_A within tol of |F_A|.
    let joints = [
        (fr.u_viscous, fr.u_coulomb, &eq.omega_u, &d.friction.u_joint, &d.f_a, "universal"),
        (fr.s_viscous, fr.s_coulomb, &eq.omega_s, &d.friction.s_joint, &d.f_b, "spherical"),
    ];
    for (visc, coulomb, omega, moment, reaction, joint) in joints {
        for i in 0..LEGS {
            let coul = moment[i] + visc * omega[i];
            let dir = unit_or_zero(&omega[i]);
            let x = -coul.dot(&dir) / coulomb;
            let off_axis = (coul + coulomb * x * dir).norm();
            assert!(
                off_axis <= 1e-12 * (1.0 + coul.norm()),
                "{name}: leg {i} {joint} joint: the Coulomb moment is not along the joint's motion ({off_axis:.3e})"
            );
            if dir.norm() > 0.0 {
                let gap = (x - reaction[i].norm()).abs();
                assert!(
                    gap <= tol * (1.0 + 1e-6) + 1e-12 * scale,
                    "{name}: leg {i} {joint} joint: friction evaluated at {x:.12} N but the reaction is {:.12} N \
                     (gap {gap:.3e} N > tolerance {tol:.1e} N; {:?} in {} iterations, change {:.3e})",
                    reaction[i].norm(),
                    d.friction.method,
                    d.friction.iterations,
                    d.friction.change
                );
            }
        }
    }
    let (fa, fb) = eq.reactions(&d.friction.u_joint, &d.friction.s_joint);
    for i in 0..LEGS {
        let err = (fa[i] - d.f_a[i]).norm().max((fb[i] - d.f_b[i]).norm());
        assert!(
            err <= 1e-9 * scale,
            "{name}: leg {i}: the reactions are not the response to the friction: F_A {} vs {}, F_B {} vs {} \
             (second formulation), error {err:.3e} N",
            d.f_a[i],
            fa[i],
            d.f_b[i],
            fb[i]
        );
    }
    // The actuator force from the slider's equation (Eq. 29 with Eq. 30's friction).
    let g = robot.gravity();
    let screw = 2.0 * std::f64::consts::PI * fr.screw_torque / fr.screw_lead;
    for i in 0..LEGS {
        let (leg, k) = (&robot.legs()[i], &kin.legs[i]);
        let a = leg.rail_axis;
        let v = d.f_a[i] - leg.slider_mass * g;
        let normal = v - a * a.dot(&v);
        let sign = if k.lambda_dot > REST_SPEED {
            1.0
        } else if k.lambda_dot < -REST_SPEED {
            -1.0
        } else {
            0.0
        };
        let f_s = -fr.slider_viscous * k.lambda_dot - (fr.slider_coulomb * normal.norm() + screw) * sign;
        let tau = leg.slider_mass * (k.lambda_ddot - a.dot(g)) - f_s + a.dot(&d.f_a[i]);
        assert!(
            (tau - d.force[i]).abs() <= 1e-9 * scale,
            "{name}: leg {i}: tau {} N, the slider's equation gives {tau} N",
            d.force[i]
        );
        assert!((f_s - d.friction.slider[i]).abs() <= 1e-9 * scale, "{name}: leg {i}: f_s");
    }
}

/// Starts of the independent search: the friction-free magnitudes, scaled, and random points.
fn starts(eq: &Equations, robot: &Robot, rng: &mut StdRng) -> Vec<Vec12> {
    let (u0, p0) = eq.friction_law(robot, &Vec12::zeros(), 0.0);
    let (fa, fb) = eq.reactions(&u0, &p0);
    let x0 = Vec12::from_fn(|j, _| if j < LEGS { fa[j].norm() } else { fb[j - LEGS].norm() });
    let top = x0.amax();
    let mut v = vec![x0, x0 * 2.0, x0 * 10.0, Vec12::zeros()];
    for _ in 0..12 {
        let span = top * [1.0, 5.0, 50.0][rng.random_range(0..3)];
        v.push(Vec12::from_fn(|_, _| rng.random_range(0.0..span)));
    }
    v
}

struct Tally {
    answered: [usize; 3],
    locked: usize,
}

fn stiff_case(factor: f64, states: usize, seed: u64, searched: usize) -> Tally {
    let robot = stiff_robot(factor);
    let mut rng = StdRng::seed_from_u64(seed);
    let opts = DynamicsOptions::default();
    let mut tally = Tally { answered: [0; 3], locked: 0 };
    for k in 0..states {
        let state = random_state(&robot, &mut rng);
        for model in [LinkModel::Slender, LinkModel::Exact] {
            let name = format!("{factor}x, state {k}, {model:?}");
            let Ok(kin) = inverse_kinematics(&robot, &state, model) else { continue };
            match inverse_dynamics(&robot, &kin, &opts) {
                Ok(d) => {
                    check_answer(&name, &robot, &kin, &d, opts.friction_tolerance);
                    let m = match d.friction.method {
                        FrictionMethod::FixedPoint => 0,
                        FrictionMethod::Newton => 1,
                        FrictionMethod::Continuation => 2,
                    };
                    tally.answered[m] += 1;
                }
                Err(DynamicsError::SelfLocking { scale, joints }) => {
                    assert!((0.0..1.0).contains(&scale), "{name}: scale {scale}");
                    assert!(!joints.is_empty(), "{name}: a lock names no joint");
                    tally.locked += 1;
                    if tally.locked <= searched {
                        let eq = Equations::new(&robot, &kin);
                        let (f0, b) = eq.affine(&robot);
                        let best = search(&f0, &b, &starts(&eq, &robot, &mut rng));
                        eprintln!(
                            "{name}: self-locking up to {scale:.4}, {joints:?}; search's best residual {best:.3e} N"
                        );
                        assert!(
                            best > 1e-6,
                            "{name}: refused as self-locking (up to {scale:.4}), but the search finds a consistent \
                             friction (max residual {best:.3e} N)"
                        );
                    }
                }
                Err(e) => panic!("{name}: neither an answer nor self-locking: {e}"),
            }
        }
    }
    eprintln!(
        "{factor}x: fixed point {}, Newton {}, continuation {}, self-locking {}",
        tally.answered[0], tally.answered[1], tally.answered[2], tally.locked
    );
    tally
}

#[test]
fn four_times_the_joint_friction_always_has_an_answer() {
    let t = stiff_case(4.0, 60, 41, 0);
    assert_eq!(t.locked, 0, "4x: {} states refused", t.locked);
    assert!(t.answered.iter().sum::<usize>() >= 100, "4x: too few reachable states ({:?})", t.answered);
}

#[test]
fn ten_times_the_joint_friction_is_answered_or_named_self_locking() {
    let t = stiff_case(10.0, 60, 42, 6);
    assert!(t.locked > 0, "10x: no state locks: the test cannot see the verdict ({:?})", t.answered);
    assert!(
        t.answered[1] + t.answered[2] > 0,
        "10x: the fixed point answered everything it answered ({:?}): the fallback is not exercised",
        t.answered
    );
}

#[test]
fn twenty_times_the_joint_friction_is_answered_or_named_self_locking() {
    let t = stiff_case(20.0, 40, 43, 6);
    assert!(t.locked > 0, "20x: no state locks ({:?})", t.answered);
}

/// A state where slider `leg`'s speed is `speed` (m/s): the platform velocity's component
/// along that slider's row of the Jacobian is set by a linear solve on the IK's own speeds.
fn state_with_slider_speed(robot: &Robot, leg: usize, speed: f64) -> PoseState {
    let mut rng = StdRng::seed_from_u64(7);
    let base = random_state(robot, &mut rng);
    let lambda_dot = |v: [f64; 6]| {
        let s = PoseState { velocity: v, ..base };
        inverse_kinematics(robot, &s, LinkModel::Exact).unwrap().legs[leg].lambda_dot
    };
    // lambda_dot is linear in the velocity: remove the part along row `leg` of J, then add
    // `speed` along it.
    let row: [f64; 6] = std::array::from_fn(|j| lambda_dot(std::array::from_fn(|k| f64::from(k == j))));
    let norm2: f64 = row.iter().map(|x| x * x).sum();
    let along = lambda_dot(base.velocity);
    let velocity = std::array::from_fn(|j| base.velocity[j] + (speed - along) * row[j] / norm2);
    PoseState { velocity, ..base }
}

#[test]
fn one_slider_at_rest_and_just_above_and_below_the_rest_threshold() {
    for factor in [1.0, 4.0] {
        let robot = stiff_robot(factor);
        for speed in [0.0, 0.5 * REST_SPEED, 2.0 * REST_SPEED, -2.0 * REST_SPEED, 1e-3] {
            let state = state_with_slider_speed(&robot, 2, speed);
            let kin = inverse_kinematics(&robot, &state, LinkModel::Exact).unwrap();
            let got = kin.legs[2].lambda_dot;
            assert!((got - speed).abs() <= 0.25 * REST_SPEED, "slider 3 speed {got:e}, wanted {speed:e}");
            let others_move = (0..LEGS).filter(|&i| i != 2).all(|i| kin.legs[i].lambda_dot.abs() > 1e-3);
            assert!(others_move, "the other sliders should move");
            let d = inverse_dynamics(&robot, &kin, &DynamicsOptions::default()).unwrap();
            let name = format!("{factor}x, slider 3 at {speed:e} m/s");
            check_answer(&name, &robot, &kin, &d, FRICTION_TOLERANCE);
            let coulomb_part = d.friction.slider[2] + robot.friction().slider_viscous * got;
            if speed.abs() < REST_SPEED {
                assert_eq!(coulomb_part, 0.0, "{name}: a slider at rest has no Coulomb friction");
            } else {
                assert!(coulomb_part.abs() > 1.0, "{name}: a moving slider has its Coulomb friction");
            }
        }
    }
}

/// A trajectory of a robot: the state at time t.
type Trajectory = dyn Fn(&Robot, f64) -> PoseState;

/// The largest |tau_slender - tau_exact| over a trajectory as a fraction of the largest |tau|.
fn model_gap(robot: &Robot, friction: bool, state: &dyn Fn(f64) -> PoseState) -> f64 {
    let opts = DynamicsOptions { friction, ..Default::default() };
    let (mut gap, mut top) = (0.0_f64, 0.0_f64);
    for k in 0..=600 {
        let s = state(0.005 * k as f64);
        let force = |model| {
            let kin = inverse_kinematics(robot, &s, model).unwrap();
            inverse_dynamics(robot, &kin, &opts).unwrap().force
        };
        let (slender, exact) = (force(LinkModel::Slender), force(LinkModel::Exact));
        for i in 0..LEGS {
            gap = gap.max((slender[i] - exact[i]).abs());
            top = top.max(exact[i].abs());
        }
    }
    gap / top
}

/// The README's table of the link models' difference with friction on and off, on the paper's
/// trajectories, recomputed here (3 s at 5 ms, as the paper samples them).
#[test]
fn link_models_differ_with_friction_as_the_readme_says() {
    use hexaslide::trajectories::{PAPER_CONSTANT_ACCELERATION, circle, constant_acceleration};
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let cases: [(&str, Box<Trajectory>); 4] = [
        (
            "constant acceleration (Eq. 33)",
            Box::new(|r, t| constant_acceleration(r, PAPER_CONSTANT_ACCELERATION, 1.5, t)),
        ),
        ("circle, 20 rpm", Box::new(|r, t| circle(r, 0.1, 20.0, t))),
        ("circle, 40 rpm", Box::new(|r, t| circle(r, 0.1, 40.0, t))),
        ("circle, 60 rpm", Box::new(|r, t| circle(r, 0.1, 60.0, t))),
    ];
    let pct = |x: f64| if x < 1e-4 { format!("{:.1e}", x * 100.0) } else { format!("{:.2}", x * 100.0) };
    let mut missing = Vec::new();
    for (name, state) in &cases {
        let mut cells = Vec::new();
        for (friction, factor) in [(false, 1.0), (true, 1.0), (true, 4.0)] {
            let robot = stiff_robot(factor);
            cells.push(pct(model_gap(&robot, friction, &|t| state(&robot, t))));
        }
        let row = format!("| {name} | {} |", cells.join(" | "));
        if !readme.contains(&row) {
            missing.push(row);
        }
    }
    assert!(
        missing.is_empty(),
        "README.md lacks these rows (or their numbers changed):\n{}",
        missing.join("\n")
    );
}

/// A moving state of the paper machine (m, rad and their rates) that locks with 20x the
/// joints' Coulomb coefficients (the 20x test finds every such state locked).
fn locking_state() -> PoseState {
    let robot = stiff_robot(20.0);
    let state = random_state(&robot, &mut StdRng::seed_from_u64(43));
    let kin = inverse_kinematics(&robot, &state, LinkModel::Slender).unwrap();
    assert!(matches!(
        inverse_dynamics(&robot, &kin, &DynamicsOptions::default()),
        Err(DynamicsError::SelfLocking { .. })
    ));
    state
}

/// Self-locking on the wires: 422 `self-locking` with the joints, FAILED_PRECONDITION with an
/// ErrorInfo SELF_LOCKING, exit code 3; in a plan, `self_locking` violations at the instant.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn self_locking_on_http_grpc_and_the_command_line() {
    use crate::service::{post, start_default};
    use hexaslide_client::{Code, pb};
    use tonic_types::StatusExt;

    let s = start_default().await;
    let mut robot = crate::service::get(&s.url("/v1/robots/paper")).await.json();
    robot["name"] = "stiff".into();
    for k in ["u_coulomb", "s_coulomb"] {
        robot["friction"][k] = (robot["friction"][k].as_f64().unwrap() * 20.0).into();
    }
    let st = locking_state();
    let body = serde_json::json!({
        "robot": robot,
        "samples": [{"pose": robot_home(), "t": 0.0},
                    {"pose": st.pose, "velocity": st.velocity, "acceleration": st.acceleration, "t": 1.0}],
    });
    let reply = post(&s.url("/v1/evaluate"), &body.to_string()).await;
    assert_eq!(reply.status, 422);
    let p = reply.problem();
    assert_eq!(
        (p.kind.as_str(), p.field.as_str()),
        ("urn:hexaslide:problem:self-locking", "samples[1].pose")
    );
    assert!(p.detail.contains("self-locking"), "{}", p.detail);
    let details = p.details.clone().expect("details");
    let scale = details["scale"].as_f64().unwrap();
    assert!(scale > 0.0 && scale < 1.0, "{details}");
    let joints = details["joints"].as_array().unwrap();
    assert!(!joints.is_empty());
    for j in joints {
        assert!(
            j["leg"].as_u64().unwrap() < 6
                && ["universal", "spherical"].contains(&j["joint"].as_str().unwrap())
        );
    }

    // gRPC: the same robot inline, the same verdict.
    let client = s.client().await;
    let mut inline = client.get_robot("paper").await.unwrap();
    inline.name = "stiff".into();
    let f = inline.friction.as_mut().unwrap();
    f.u_coulomb = Some(f.u_coulomb.unwrap() * 20.0);
    f.s_coulomb = Some(f.s_coulomb.unwrap() * 20.0);
    let status = client
        .evaluate(pb::EvaluateRequest {
            robot: Some(pb::RobotRef { robot: Some(pb::robot_ref::Robot::Inline(inline)) }),
            samples: vec![
                hexaslide_client::sample(0.0, robot_home()),
                pb::SampleIn {
                    t: 1.0,
                    pose: st.pose.to_vec(),
                    velocity: st.velocity.to_vec(),
                    acceleration: st.acceleration.to_vec(),
                    ..Default::default()
                },
            ],
            ..Default::default()
        })
        .await
        .expect_err("self-locking");
    assert_eq!((status.code(), status.message()), (Code::FailedPrecondition, p.detail.as_str()));
    let info = status.get_error_details().error_info().cloned().expect("an ErrorInfo");
    assert_eq!(info.reason, "SELF_LOCKING");
    let grpc_details: serde_json::Value = serde_json::from_str(&info.metadata["details"]).unwrap();
    assert_eq!(grpc_details, details);

    // A plan through the locking state's pose, coordinate timing: the first moving samples lock.
    let plan = serde_json::json!({
        "robot": robot, "timing": "coordinate", "sample_period": 0.01,
        "waypoints": [{"pose": robot_home()}, {"pose": st.pose}],
        "limits": {"velocity": [0.5, 0.5, 0.5, 2, 2, 2], "acceleration": [10, 10, 10, 40, 40, 40]},
    });
    let reply = post(&s.url("/v1/plan"), &plan.to_string()).await;
    assert_eq!(reply.status, 422);
    let p = reply.problem();
    assert_eq!((p.kind.as_str(), p.field.as_str()), ("urn:hexaslide:problem:self-locking", "waypoints"));
    let violations = p.details.expect("violations");
    let violations = violations.as_array().unwrap();
    assert!(!violations.is_empty());
    let t = violations[0]["first_time"].as_f64().unwrap();
    assert!(t > 0.0 && p.detail.contains(&format!("t = {t:.6} s")), "{t} vs {}", p.detail);
    for v in violations {
        assert_eq!(v["kind"], "self_locking");
        assert_eq!(v["worst_time"].as_f64(), Some(t));
        assert!(!v["joints"].as_array().unwrap().is_empty());
    }

    // Machine timing meets the lock while timing the path: the piece is named, the details
    // are the evaluate's.
    let mut machine = plan.clone();
    machine.as_object_mut().unwrap().remove("limits");
    machine["timing"] = "machine".into();
    let reply = post(&s.url("/v1/plan"), &machine.to_string()).await;
    assert_eq!(reply.status, 422);
    let p = reply.problem();
    assert_eq!((p.kind.as_str(), p.field.as_str()), ("urn:hexaslide:problem:self-locking", "waypoints[1]"));
    let details = p.details.expect("details");
    assert!(details["scale"].as_f64().is_some_and(|s| s > 0.0 && s < 1.0), "{details}");
    assert!(!details["joints"].as_array().unwrap().is_empty());
    s.stop().await;

    // The command line: exit code 3 and the same message.
    let dir = tempdir();
    let robot_file = dir.join("stiff.json");
    std::fs::write(&robot_file, robot.to_string()).unwrap();
    let mut req = body.clone();
    req["robot"] = "stiff".into();
    let out = crate::cli::run(
        &["evaluate", "--input", "-", "--robot-file", robot_file.to_str().unwrap()],
        &req.to_string(),
    );
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("self-locking"));
}

fn robot_home() -> [f64; 6] {
    Robot::paper().home()
}

fn tempdir() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hexaslide-friction-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
