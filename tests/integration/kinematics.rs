//! Kinematics (paper Section 2; `src/kinematics/`) against independent computations: the
//! elementary rotations of Eq. 1, central finite differences along smooth pose paths, the
//! universal-joint frame of Eq. 13 built here, forward kinematics as the inverse of inverse
//! kinematics, a bisection for the home height, the symmetries of the paper's machine, and the
//! discriminant of Eq. 8 computed here for the error cases.

use hexaslide::kinematics::platform::{PlatformMotion, euler_rate_matrix, rotation};
use hexaslide::kinematics::{
    FkOptions, ForwardKinematicsError, IkError, LinkModel, PoseState, forward_kinematics, inverse_kinematics,
    inverse_kinematics_position, jacobian, singularity,
};
use hexaslide::model::{PAPER_HOME_Z, Robot, paper_spec};
use nalgebra::{Matrix3, Matrix6, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

type Pose = [f64; 6];

// ---------------------------------------------------------------------------------------------
// Independent helpers
// ---------------------------------------------------------------------------------------------

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Eq. 1 from elementary rotations: R_Y(theta) R_X(psi) R_z(phi).
fn r_elementary(psi: f64, theta: f64, phi: f64) -> Matrix3<f64> {
    rot_y(theta) * rot_x(psi) * rot_z(phi)
}

/// The vector of the antisymmetric part of `m` (m = w^x gives w).
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(0.5 * (m[(2, 1)] - m[(1, 2)]), 0.5 * (m[(0, 2)] - m[(2, 0)]), 0.5 * (m[(1, 0)] - m[(0, 1)]))
}

/// Largest absolute difference of two vectors.
fn vdiff(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (a - b).amax()
}

/// Eq. 8 computed here, from the leg data and an independently built R: (lambda, k, B).
fn eq8(robot: &Robot, pose: &Pose) -> Vec<(f64, f64, Vector3<f64>)> {
    let r = r_elementary(pose[3], pose[4], pose[5]);
    let c = Vector3::new(pose[0], pose[1], pose[2]);
    robot
        .legs()
        .iter()
        .map(|leg| {
            let b = c + r * leg.platform_joint;
            let d = b - leg.rail_start;
            let ad = leg.rail_axis.dot(&d);
            let k = ad * ad - d.dot(&d) + leg.link_length * leg.link_length;
            (ad - k.max(0.0).sqrt(), k, b)
        })
        .collect()
}

fn home() -> Pose {
    [0.0, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.0]
}

/// A smooth pose path X_k(t) = base_k + sum_j amp_kj sin(w_kj t + ph_kj), with its exact first
/// and second derivatives.
struct Path {
    base: Pose,
    amp: [[f64; 3]; 6],
    w: [[f64; 3]; 6],
    ph: [[f64; 3]; 6],
}

impl Path {
    /// A random path around `base`: each of the three terms has an amplitude up to `lin` (m)
    /// for x, y, z and up to `ang` (rad) for the angles; frequencies 0.5..3 rad/s.
    fn random(rng: &mut StdRng, base: Pose, lin: f64, ang: f64) -> Self {
        let mut p = Path { base, amp: [[0.0; 3]; 6], w: [[0.0; 3]; 6], ph: [[0.0; 3]; 6] };
        for k in 0..6 {
            let scale = if k < 3 { lin } else { ang };
            for j in 0..3 {
                p.amp[k][j] = scale * rng.random_range(-1.0..1.0);
                p.w[k][j] = rng.random_range(0.5..3.0);
                p.ph[k][j] = rng.random_range(0.0..std::f64::consts::TAU);
            }
        }
        p
    }

    fn pose(&self, t: f64) -> Pose {
        std::array::from_fn(|k| {
            self.base[k]
                + (0..3).map(|j| self.amp[k][j] * (self.w[k][j] * t + self.ph[k][j]).sin()).sum::<f64>()
        })
    }

    fn state(&self, t: f64) -> PoseState {
        let mut s = PoseState::at_rest(self.pose(t));
        for k in 0..6 {
            for j in 0..3 {
                let (a, w, arg) = (self.amp[k][j], self.w[k][j], self.w[k][j] * t + self.ph[k][j]);
                s.velocity[k] += a * w * arg.cos();
                s.acceleration[k] -= a * w * w * arg.sin();
            }
        }
        s
    }
}

/// Central first and second differences of a vector-valued f at t.
fn diffs<const N: usize>(f: impl Fn(f64) -> [f64; N], t: f64, h1: f64, h2: f64) -> ([f64; N], [f64; N]) {
    let (p1, m1) = (f(t + h1), f(t - h1));
    let (p2, c, m2) = (f(t + h2), f(t), f(t - h2));
    (
        std::array::from_fn(|i| (p1[i] - m1[i]) / (2.0 * h1)),
        std::array::from_fn(|i| (p2[i] - 2.0 * c[i] + m2[i]) / (h2 * h2)),
    )
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn a3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Random paths in the workspace around home that the IK accepts over t in [0, 2].
fn workspace_paths(seed: u64, count: usize) -> Vec<Path> {
    let robot = Robot::paper();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    while out.len() < count {
        let mut base = home();
        base[0] = rng.random_range(-0.05..0.05);
        base[1] = rng.random_range(-0.05..0.05);
        base[2] += rng.random_range(-0.04..0.04);
        for b in base.iter_mut().skip(3) {
            *b = rng.random_range(-0.05..0.05);
        }
        let p = Path::random(&mut rng, base, 0.015, 0.03);
        let ok = (0..=20).all(|k| inverse_kinematics_position(&robot, &p.pose(0.1 * k as f64)).is_ok());
        if ok {
            out.push(p);
        }
    }
    out
}

/// Sample times on [0.2, 1.8].
const TIMES: [f64; 5] = [0.2, 0.55, 0.9, 1.3, 1.8];

// ---------------------------------------------------------------------------------------------
// 1. Eqs. 1-3
// ---------------------------------------------------------------------------------------------

#[test]
fn rotation_is_ry_rx_rz_of_eq1() {
    let mut rng = StdRng::seed_from_u64(11);
    for sample in 0..200 {
        let (psi, theta, phi) =
            (rng.random_range(-3.2..3.2), rng.random_range(-3.2..3.2), rng.random_range(-3.2..3.2));
        let expected = r_elementary(psi, theta, phi);
        let got = rotation(psi, theta, phi);
        let err = (got - expected).amax();
        assert!(
            err < 1e-14,
            "sample {sample}: rotation({psi}, {theta}, {phi}) differs from R_Y R_X R_z by {err:e}\n got {got}\n expected {expected}"
        );
        let pm = PlatformMotion::new(&PoseState::at_rest([0.0, 0.0, 0.0, psi, theta, phi]));
        let err = (pm.r - expected).amax();
        assert!(err < 1e-14, "sample {sample}: PlatformMotion.r differs from R_Y R_X R_z by {err:e}");
    }
    // Each angle alone is the documented elementary rotation (catches swapped angle slots).
    let a = 0.3;
    assert!((rotation(a, 0.0, 0.0) - rot_x(a)).amax() < 1e-15, "psi must turn about base X");
    assert!((rotation(0.0, a, 0.0) - rot_y(a)).amax() < 1e-15, "theta must turn about base Y");
    assert!((rotation(0.0, 0.0, a) - rot_z(a)).amax() < 1e-15, "phi must turn about z");
}

#[test]
fn omega_and_omega_dot_match_differences_of_r() {
    // Larger angles than the workspace: Eqs. 2-3 hold everywhere.
    let mut rng = StdRng::seed_from_u64(12);
    let (h, h_w) = (1e-5, 1e-5);
    for path_no in 0..6 {
        let base = [
            0.0,
            0.0,
            0.0,
            rng.random_range(-0.8..0.8),
            rng.random_range(-0.8..0.8),
            rng.random_range(-3.0..3.0),
        ];
        let path = Path::random(&mut rng, base, 0.1, 0.4);
        for &t in &TIMES {
            let r_at = |t: f64| {
                let x = path.pose(t);
                r_elementary(x[3], x[4], x[5])
            };
            let r = r_at(t);
            let r_dot = (r_at(t + h) - r_at(t - h)) / (2.0 * h);
            let omega_fd = vee(&(r_dot * r.transpose()));
            // Rdot Rᵀ must be (numerically) antisymmetric: checks the difference itself.
            let sym = (r_dot * r.transpose() + r * r_dot.transpose()).amax();
            assert!(sym < 1e-8, "path {path_no} t={t}: Rdot Rᵀ not antisymmetric ({sym:e})");
            let s = path.state(t);
            let pm = PlatformMotion::new(&s);
            // Truncation h² |R'''|/6 ~ 1e-10 and round-off eps/h ~ 1e-11 for |omega| ~ 1.
            let err = vdiff(&pm.omega, &omega_fd);
            assert!(
                err < 1e-8,
                "path {path_no} t={t}: omega {:?} vs vee(Rdot Rᵀ) {:?}, differ by {err:e}",
                a3(&pm.omega),
                a3(&omega_fd)
            );
            // Eq. 2 as a matrix.
            let e = euler_rate_matrix(s.pose[3], s.pose[4]);
            let w_e = e * Vector3::new(s.velocity[3], s.velocity[4], s.velocity[5]);
            assert!(
                vdiff(&w_e, &omega_fd) < 1e-8,
                "path {path_no} t={t}: E(psi,theta) rates {w_e:?} vs {omega_fd:?}"
            );
            // omegadot: central difference of omega (which was just checked against R).
            let w_at = |t: f64| PlatformMotion::new(&path.state(t)).omega;
            let wd_fd = (w_at(t + h_w) - w_at(t - h_w)) / (2.0 * h_w);
            let err = vdiff(&pm.omega_dot, &wd_fd);
            assert!(
                err < 1e-7,
                "path {path_no} t={t}: omega_dot {:?} vs d(omega)/dt {:?}, differ by {err:e}",
                a3(&pm.omega_dot),
                a3(&wd_fd)
            );
            // And independently of the code's omega: omegadot = vee(Rddot Rᵀ) (Rdot Rdotᵀ is
            // symmetric), Rddot by a second difference with h = 1e-4.
            let h2 = 1e-4;
            let r_ddot = (r_at(t + h2) - 2.0 * r + r_at(t - h2)) / (h2 * h2);
            let wd_r = vee(&(r_ddot * r.transpose()));
            let err = vdiff(&pm.omega_dot, &wd_r);
            assert!(
                err < 1e-5,
                "path {path_no} t={t}: omega_dot {:?} vs vee(Rddot Rᵀ) {:?} ({err:e})",
                a3(&pm.omega_dot),
                a3(&wd_r)
            );
            // Point motion of B (Eq. 4) against differences of C + R CB'.
            let cb = Vector3::new(0.11, -0.157, 0.02);
            let b_at = |t: f64| {
                let x = path.pose(t);
                a3(&(v3([x[0], x[1], x[2]]) + r_at(t) * cb))
            };
            let (bd, bdd) = diffs(b_at, t, 1e-5, 1e-4);
            let bm = pm.point(&cb);
            assert!(vdiff(&bm.vel, &v3(bd)) < 1e-8, "path {path_no} t={t}: Bdot {:?} vs {bd:?}", a3(&bm.vel));
            assert!(
                vdiff(&bm.acc, &v3(bdd)) < 1e-5,
                "path {path_no} t={t}: Bddot {:?} vs {bdd:?}",
                a3(&bm.acc)
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Eqs. 9-10
// ---------------------------------------------------------------------------------------------

#[test]
fn slider_rates_match_differences_of_lambda() {
    let robot = Robot::paper();
    for (p, path) in workspace_paths(21, 8).iter().enumerate() {
        let lambda =
            |t: f64| inverse_kinematics_position(&robot, &path.pose(t)).expect("path is reachable").0;
        for &t in &TIMES {
            // h = 1e-5: truncation h² lambda'''/6 ~ 1e-11, round-off eps lambda / h ~ 1e-11.
            // h = 1e-4 for the second difference: round-off 4 eps lambda / h² ~ 2e-8.
            let (ld_fd, ldd_fd) = diffs(lambda, t, 1e-5, 1e-4);
            let kin = inverse_kinematics(&robot, &path.state(t), LinkModel::Slender).expect("reachable");
            let exact = eq8(&robot, &path.pose(t));
            for i in 0..6 {
                let m = &kin.legs[i];
                assert!(
                    (m.lambda - exact[i].0).abs() < 1e-13,
                    "path {p} t={t} leg {i}: lambda {} vs Eq. 8 computed here {}",
                    m.lambda,
                    exact[i].0
                );
                assert!(
                    (m.discriminant - exact[i].1).abs() < 1e-13,
                    "path {p} t={t} leg {i}: discriminant {} vs {}",
                    m.discriminant,
                    exact[i].1
                );
                let tol1 = 1e-8 * (1.0 + m.lambda_dot.abs());
                assert!(
                    (m.lambda_dot - ld_fd[i]).abs() < tol1,
                    "path {p} t={t} leg {i}: lambda_dot {} vs central difference {} (diff {:e})",
                    m.lambda_dot,
                    ld_fd[i],
                    m.lambda_dot - ld_fd[i]
                );
                let tol2 = 1e-6 * (1.0 + m.lambda_ddot.abs());
                assert!(
                    (m.lambda_ddot - ldd_fd[i]).abs() < tol2,
                    "path {p} t={t} leg {i}: lambda_ddot {} vs second difference {} (diff {:e})",
                    m.lambda_ddot,
                    ldd_fd[i],
                    m.lambda_ddot - ldd_fd[i]
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Link direction and centre of mass
// ---------------------------------------------------------------------------------------------

#[test]
fn link_direction_and_cg_acceleration_match_differences() {
    let robot = Robot::paper();
    for (p, path) in workspace_paths(31, 6).iter().enumerate() {
        for &t in &TIMES {
            let kin = inverse_kinematics(&robot, &path.state(t), LinkModel::Slender).expect("reachable");
            let exact = eq8(&robot, &path.pose(t));
            for (i, leg) in robot.legs().iter().enumerate() {
                // n computed here: (B - A)/l with A = A0 + lambda a, B = C + R CB'.
                let n_here = |t: f64| {
                    let (lam, _, b) = eq8(&robot, &path.pose(t))[i];
                    a3(&((b - (leg.rail_start + lam * leg.rail_axis)) / leg.link_length))
                };
                let cg_here = |t: f64| {
                    let (lam, _, _) = eq8(&robot, &path.pose(t))[i];
                    let a = leg.rail_start + lam * leg.rail_axis;
                    a3(&(a + 0.5 * leg.link_length * v3(n_here(t))))
                };
                let m = &kin.legs[i];
                let n0 = v3(n_here(t));
                assert!((n0.norm() - 1.0).abs() < 1e-12, "leg {i}: |B - A| != l");
                assert!(
                    vdiff(&m.n, &n0) < 1e-13,
                    "path {p} t={t} leg {i}: n {:?} vs (B-A)/l {:?}",
                    a3(&m.n),
                    a3(&n0)
                );
                assert!(vdiff(&m.b.pos, &exact[i].2) < 1e-13, "path {p} t={t} leg {i}: B");
                let a_here = leg.rail_start + exact[i].0 * leg.rail_axis;
                assert!(
                    vdiff(&m.a, &a_here) < 1e-13,
                    "path {p} t={t} leg {i}: A {:?} vs {:?}",
                    a3(&m.a),
                    a3(&a_here)
                );
                let (nd, ndd) = diffs(n_here, t, 1e-5, 1e-4);
                assert!(
                    vdiff(&m.n_dot, &v3(nd)) < 1e-8,
                    "path {p} t={t} leg {i}: n_dot {:?} vs central difference {nd:?}",
                    a3(&m.n_dot)
                );
                assert!(
                    vdiff(&m.n_ddot, &v3(ndd)) < 1e-6,
                    "path {p} t={t} leg {i}: n_ddot {:?} vs second difference {ndd:?}",
                    a3(&m.n_ddot)
                );
                let (_, pdd) = diffs(cg_here, t, 1e-5, 1e-4);
                assert!(
                    vdiff(&m.p_ddot, &v3(pdd)) < 1e-6,
                    "path {p} t={t} leg {i}: p_ddot {:?} vs second difference of A + (l/2) n {pdd:?}",
                    a3(&m.p_ddot)
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Link angular velocity, exact (Eq. 13) and slender (Eq. 19)
// ---------------------------------------------------------------------------------------------

/// Eq. 13 built here: y = unit(n x alpha), x = y x n, z = n.
fn link_frame_here(n: &Vector3<f64>, alpha: &Vector3<f64>) -> Matrix3<f64> {
    let y = n.cross(alpha).normalize();
    let x = y.cross(n);
    Matrix3::from_columns(&[x, y, *n])
}

#[test]
fn exact_link_angular_velocity_matches_universal_joint_frame() {
    let robot = Robot::paper();
    let mut max_spin = 0.0_f64;
    for (p, path) in workspace_paths(41, 6).iter().enumerate() {
        for &t in &TIMES {
            let kin = inverse_kinematics(&robot, &path.state(t), LinkModel::Exact).expect("reachable");
            for (i, leg) in robot.legs().iter().enumerate() {
                let rl_at = |t: f64| {
                    let (_, n) = inverse_kinematics_position(&robot, &path.pose(t)).expect("reachable");
                    link_frame_here(&n[i], &leg.u_axis)
                };
                let m = &kin.legs[i];
                let rl = rl_at(t);
                assert!(
                    (m.link_frame - rl).amax() < 1e-12,
                    "path {p} t={t} leg {i}: link_frame\n{}\nvs Eq. 13 built here\n{rl}",
                    m.link_frame
                );
                let h = 1e-5;
                let rl_dot = (rl_at(t + h) - rl_at(t - h)) / (2.0 * h);
                let w_fd = vee(&(rl_dot * rl.transpose()));
                let err = vdiff(&m.omega, &w_fd);
                assert!(
                    err < 1e-8 * (1.0 + m.omega.norm()),
                    "path {p} t={t} leg {i}: exact omega_l {:?} vs vee(Rdot_l R_lᵀ) {:?} ({err:e})",
                    a3(&m.omega),
                    a3(&w_fd)
                );
                max_spin = max_spin.max(m.omega.dot(&m.n).abs());
                let w_at = |t: f64| {
                    inverse_kinematics(&robot, &path.state(t), LinkModel::Exact).expect("reachable").legs[i]
                        .omega
                };
                let wd_fd = (w_at(t + h) - w_at(t - h)) / (2.0 * h);
                let err = vdiff(&m.omega_dot, &wd_fd);
                assert!(
                    err < 1e-7 * (1.0 + m.omega_dot.norm()),
                    "path {p} t={t} leg {i}: exact omega_dot_l {:?} vs d(omega_l)/dt {:?} ({err:e})",
                    a3(&m.omega_dot),
                    a3(&wd_fd)
                );
            }
        }
    }
    // The exact model must actually carry a spin about n here, or the test above is moot.
    assert!(max_spin > 1e-4, "no sample had a spin about the link (max |omega_l·n| = {max_spin:e})");
}

#[test]
fn slender_link_angular_velocity_is_exact_without_spin() {
    let robot = Robot::paper();
    for (p, path) in workspace_paths(42, 5).iter().enumerate() {
        for &t in &TIMES {
            let s = path.state(t);
            let slender = inverse_kinematics(&robot, &s, LinkModel::Slender).expect("reachable");
            let exact = inverse_kinematics(&robot, &s, LinkModel::Exact).expect("reachable");
            for i in 0..6 {
                let (ms, me) = (&slender.legs[i], &exact.legs[i]);
                let n = ms.n;
                let w_expected = n.cross(&ms.n_dot);
                assert!(
                    vdiff(&ms.omega, &w_expected) < 1e-14,
                    "path {p} t={t} leg {i}: slender omega != n x ndot"
                );
                assert!(
                    ms.omega.dot(&n).abs() < 1e-14,
                    "path {p} t={t} leg {i}: slender omega not perpendicular to n"
                );
                let wd_expected = n.cross(&ms.n_ddot);
                assert!(
                    vdiff(&ms.omega_dot, &wd_expected) < 1e-13,
                    "path {p} t={t} leg {i}: slender omega_dot != n x nddot"
                );
                let projected = me.omega - me.omega.dot(&n) * n;
                assert!(
                    vdiff(&ms.omega, &projected) < 1e-13,
                    "path {p} t={t} leg {i}: slender omega {:?} vs exact minus its n part {:?}",
                    a3(&ms.omega),
                    a3(&projected)
                );
                // Both models agree on everything but the link rotation.
                assert_eq!(ms.lambda_ddot, me.lambda_ddot, "leg {i}: lambda_ddot depends on the link model");
                assert_eq!(ms.p_ddot, me.p_ddot, "leg {i}: p_ddot depends on the link model");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Forward kinematics and the Jacobian
// ---------------------------------------------------------------------------------------------

fn random_workspace_pose(rng: &mut StdRng) -> Pose {
    [
        rng.random_range(-0.1..0.1),
        rng.random_range(-0.1..0.1),
        PAPER_HOME_Z + rng.random_range(-0.08..0.08),
        rng.random_range(-0.15..0.15),
        rng.random_range(-0.15..0.15),
        rng.random_range(-0.15..0.15),
    ]
}

#[test]
fn forward_kinematics_inverts_inverse_kinematics() {
    let robot = Robot::paper();
    let mut rng = StdRng::seed_from_u64(51);
    let total = 250;
    let mut kept = 0;
    for sample in 0..total {
        let x = random_workspace_pose(&mut rng);
        let Ok((lambda, _)) = inverse_kinematics_position(&robot, &x) else { continue };
        if lambda.iter().zip(robot.legs()).any(|(l, leg)| !(0.0..=leg.stroke).contains(l)) {
            continue;
        }
        kept += 1;
        let sol = forward_kinematics(&robot, &lambda, &FkOptions::default())
            .unwrap_or_else(|e| panic!("sample {sample}: FK failed for pose {x:?}: {e}"));
        let err = (0..6).map(|k| (sol.pose[k] - x[k]).abs()).fold(0.0, f64::max);
        assert!(
            err < 1e-10,
            "sample {sample}: FK(IK(X)) = {:?}, X = {x:?}, max difference {err:e} ({} iterations)",
            sol.pose,
            sol.iterations
        );
        assert!(sol.residual <= 1e-12, "sample {sample}: reported residual {:e}", sol.residual);
    }
    assert!(
        kept * 10 > total * 9,
        "only {kept} of {total} random poses were reachable and inside the stroke"
    );
}

#[test]
fn jacobian_matches_differences_of_lambda() {
    let robot = Robot::paper();
    let mut rng = StdRng::seed_from_u64(52);
    for sample in 0..25 {
        let x = random_workspace_pose(&mut rng);
        let Ok(j) = jacobian(&robot, &x) else { continue };
        let h = 1e-6;
        let mut j_fd = Matrix6::zeros();
        for c in 0..6 {
            let (mut xp, mut xm) = (x, x);
            xp[c] += h;
            xm[c] -= h;
            let lp: Vec<f64> = eq8(&robot, &xp).iter().map(|e| e.0).collect();
            let lm: Vec<f64> = eq8(&robot, &xm).iter().map(|e| e.0).collect();
            for r in 0..6 {
                j_fd[(r, c)] = (lp[r] - lm[r]) / (2.0 * h);
            }
        }
        // Truncation h² lambda'''/6 ~ 1e-12, round-off eps/h ~ 1e-10.
        for r in 0..6 {
            for c in 0..6 {
                assert!(
                    (j[(r, c)] - j_fd[(r, c)]).abs() < 1e-8 * (1.0 + j_fd[(r, c)].abs()),
                    "sample {sample} pose {x:?}: J[leg {r}][coord {c}] = {} vs central difference {}",
                    j[(r, c)],
                    j_fd[(r, c)]
                );
            }
        }
        // lambdadot = J Xdot (Eq. 9 and the Jacobian are the same derivative).
        let v: Pose = std::array::from_fn(|_| rng.random_range(-0.2..0.2));
        let kin = inverse_kinematics(
            &robot,
            &PoseState { pose: x, velocity: v, acceleration: [0.0; 6] },
            LinkModel::Slender,
        )
        .expect("reachable");
        let jv = j * nalgebra::Vector6::from_column_slice(&v);
        for i in 0..6 {
            assert!(
                (jv[i] - kin.legs[i].lambda_dot).abs() < 1e-12,
                "sample {sample} leg {i}: J Xdot {} vs lambda_dot {}",
                jv[i],
                kin.legs[i].lambda_dot
            );
        }
    }
}

#[test]
fn singularity_measures_match_t1_built_here() {
    let robot = Robot::paper();
    let mut rng = StdRng::seed_from_u64(53);
    for sample in 0..20 {
        let x = if sample == 0 { home() } else { random_workspace_pose(&mut rng) };
        let Ok(s) = singularity(&robot, &x) else { continue };
        let exact = eq8(&robot, &x);
        let r = r_elementary(x[3], x[4], x[5]);
        let g = v3([x[0], x[1], x[2]]) + r * Vector3::new(0.0, 0.0, 0.007);
        let mut t1 = Matrix6::zeros();
        let mut min_t = (f64::INFINITY, 0);
        for (i, leg) in robot.legs().iter().enumerate() {
            let (lam, _, b) = exact[i];
            let n = (b - leg.rail_start - lam * leg.rail_axis) / leg.link_length;
            let m = (b - g).cross(&n);
            for c in 0..3 {
                t1[(c, i)] = n[c];
                t1[(3 + c, i)] = m[c];
            }
            let tr = n.dot(&leg.rail_axis).abs();
            if tr < min_t.0 {
                min_t = (tr, i);
            }
        }
        let sv = t1.singular_values();
        let cond = sv.max() / sv.min();
        assert!(
            (s.t1_condition - cond).abs() < 1e-9 * cond,
            "sample {sample}: t1_condition {} vs {cond} from T1 built here",
            s.t1_condition
        );
        assert!((s.min_transmission - min_t.0).abs() < 1e-13, "sample {sample}: min_transmission");
        assert_eq!(s.min_transmission_leg, min_t.1, "sample {sample}: min_transmission_leg");
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Home height and symmetries of the paper's machine
// ---------------------------------------------------------------------------------------------

#[test]
fn home_height_gives_mean_lambda_of_half_the_stroke() {
    let robot = Robot::paper();
    let mean = |z: f64| {
        let e = eq8(&robot, &[0.0, 0.0, z, 0.0, 0.0, 0.0]);
        assert!(e.iter().all(|x| x.1 > 0.0), "z = {z} unreachable while bisecting");
        e.iter().map(|x| x.0).sum::<f64>() / 6.0 - 0.35
    };
    let (mut lo, mut hi) = (0.8, 1.05);
    assert!(
        mean(lo) * mean(hi) < 0.0,
        "bisection bracket [{lo}, {hi}] does not straddle the root: {} {}",
        mean(lo),
        mean(hi)
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mean(mid) * mean(lo) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    let z = 0.5 * (lo + hi);
    assert!((z - PAPER_HOME_Z).abs() < 1e-9, "bisection gives z_home = {z}, PAPER_HOME_Z = {PAPER_HOME_Z}");
    assert_eq!(robot.home(), home(), "the paper robot's home pose");
    // And through the library's IK.
    let (lambda, _) = inverse_kinematics_position(&robot, &home()).expect("home reachable");
    let m = lambda.iter().sum::<f64>() / 6.0;
    assert!((m - 0.35).abs() < 1e-9, "mean lambda at home is {m}");
}

/// For each leg i the leg j with Rz(angle) X_i ≈ X_j for A0, A1 and CB' (to `tol`).
fn leg_map(robot: &Robot, rot: &Matrix3<f64>, mirror: bool, tol: f64) -> [usize; 6] {
    let spec = robot.spec();
    std::array::from_fn(|i| {
        let li = &spec.legs[i];
        let t = |v: &Vector3<f64>| if mirror { Vector3::new(-v.x, v.y, v.z) } else { rot * v };
        let found: Vec<usize> = (0..6)
            .filter(|&j| {
                let lj = &spec.legs[j];
                vdiff(&t(&li.rail_start), &lj.rail_start) < tol
                    && vdiff(&t(&li.rail_end), &lj.rail_end) < tol
                    && vdiff(&t(&li.platform_joint), &lj.platform_joint) < tol
            })
            .collect();
        assert_eq!(found.len(), 1, "leg {i}: no unique image under the symmetry (found {found:?})");
        found[0]
    })
}

#[test]
fn paper_machine_has_threefold_symmetry() {
    let robot = Robot::paper();
    let rz120 = rot_z(2.0 * std::f64::consts::PI / 3.0);
    // The Appendix's data are rounded to 4 digits: the images agree to a few 1e-5 m.
    let map = leg_map(&robot, &rz120, false, 2e-4);
    // Paper legs 1 -> 5 -> 3 -> 1 and 2 -> 6 -> 4 -> 2 (0-based below).
    assert_eq!(map, [4, 5, 0, 1, 2, 3], "120° rotation about z maps legs as {map:?}");
    // At home and at any pose C = (0, 0, z), phi about z, the symmetry holds: lambda is equal
    // along each orbit {1, 3, 5}, {2, 4, 6}. The tolerance reflects the 4-digit data
    // (|image - data| ~ 5e-5 m, amplified by 1/(n·a) ~ 2).
    let mut rng = StdRng::seed_from_u64(61);
    for sample in 0..20 {
        let pose = if sample == 0 {
            home()
        } else {
            [0.0, 0.0, PAPER_HOME_Z + rng.random_range(-0.05..0.05), 0.0, 0.0, rng.random_range(-0.2..0.2)]
        };
        let (lambda, _) = inverse_kinematics_position(&robot, &pose).expect("reachable");
        for (i, &j) in map.iter().enumerate() {
            assert!(
                (lambda[i] - lambda[j]).abs() < 3e-4,
                "sample {sample} pose {pose:?}: lambda[{i}] = {} vs lambda[{j}] = {} (legs map under 120°)",
                lambda[i],
                lambda[j]
            );
        }
    }
    // Orbits are distinct: the two families have different lambda at a rotated pose.
    let (lambda, _) =
        inverse_kinematics_position(&robot, &[0.0, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.1]).expect("reachable");
    assert!((lambda[0] - lambda[1]).abs() > 1e-3, "phi = 0.1 should separate legs 1 and 2: {lambda:?}");
}

#[test]
fn exactly_symmetric_machine_permutes_lambda_under_rotation() {
    // A machine whose legs 3..6 are exact 120° images of legs 1 and 2 (base and platform
    // points alike): rotating a pose about the base z axis by 120° (C -> Rz C; for R = R_z(phi)
    // the platform points map as Rz R CB' = R (Rz CB'), so phi stays) must permute lambda
    // exactly.
    let mut spec = paper_spec();
    let rz120 = rot_z(2.0 * std::f64::consts::PI / 3.0);
    let (l0, l1) = (spec.legs[0].clone(), spec.legs[1].clone());
    let img = |l: &hexaslide::model::LegSpec, r: &Matrix3<f64>| hexaslide::model::LegSpec {
        rail_start: r * l.rail_start,
        rail_end: r * l.rail_end,
        zero: 0.0,
        link_length: None,
        platform_joint: r * l.platform_joint,
        u_axis: None,
    };
    // Paper leg order: 1 -> 5 -> 3 (0 -> 4 -> 2) and 2 -> 6 -> 4 (1 -> 5 -> 3).
    spec.legs[4] = img(&l0, &rz120);
    spec.legs[2] = img(&l0, &(rz120 * rz120));
    spec.legs[5] = img(&l1, &rz120);
    spec.legs[3] = img(&l1, &(rz120 * rz120));
    let robot = Robot::new(spec).expect("symmetric machine valid");
    let map = leg_map(&robot, &rz120, false, 1e-12);
    assert_eq!(map, [4, 5, 0, 1, 2, 3]);
    let mut rng = StdRng::seed_from_u64(62);
    for sample in 0..30 {
        let x = [
            rng.random_range(-0.08..0.08),
            rng.random_range(-0.08..0.08),
            PAPER_HOME_Z + rng.random_range(-0.05..0.05),
            0.0,
            0.0,
            rng.random_range(-0.15..0.15),
        ];
        let c = rz120 * v3([x[0], x[1], x[2]]);
        let xr = [c.x, c.y, c.z, 0.0, 0.0, x[5]];
        let (Ok((l, _)), Ok((lr, _))) =
            (inverse_kinematics_position(&robot, &x), inverse_kinematics_position(&robot, &xr))
        else {
            continue;
        };
        for i in 0..6 {
            assert!(
                (l[i] - lr[map[i]]).abs() < 1e-12,
                "sample {sample}: lambda[{i}] = {} at X but lambda[{}] = {} at the rotated pose",
                l[i],
                map[i],
                lr[map[i]]
            );
        }
    }
}

#[test]
fn paper_machine_is_mirror_symmetric_in_x() {
    // The Appendix data are exactly mirror-symmetric in x (legs 1<->6, 2<->5, 3<->4). Mirroring
    // the pose, M R M with M = diag(-1, 1, 1), gives (-x, y, z, psi, -theta, -phi) for Eq. 1.
    let robot = Robot::paper();
    let map = leg_map(&robot, &Matrix3::identity(), true, 1e-15);
    assert_eq!(map, [5, 4, 3, 2, 1, 0]);
    let mut rng = StdRng::seed_from_u64(63);
    for sample in 0..40 {
        let x = random_workspace_pose(&mut rng);
        let xm = [-x[0], x[1], x[2], x[3], -x[4], -x[5]];
        let r = r_elementary(x[3], x[4], x[5]);
        let m = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
        assert!((m * r * m - r_elementary(xm[3], xm[4], xm[5])).amax() < 1e-15);
        let (Ok((l, _)), Ok((lm, _))) =
            (inverse_kinematics_position(&robot, &x), inverse_kinematics_position(&robot, &xm))
        else {
            continue;
        };
        for i in 0..6 {
            assert!(
                (l[i] - lm[map[i]]).abs() < 1e-13,
                "sample {sample} pose {x:?}: lambda[{i}] = {} but mirrored lambda[{}] = {}",
                l[i],
                map[i],
                lm[map[i]]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 7. Errors
// ---------------------------------------------------------------------------------------------

fn unreachable_legs(e: &IkError) -> Vec<(usize, f64)> {
    match e {
        IkError::Unreachable { legs } => legs.iter().map(|u| (u.leg, u.discriminant)).collect(),
        other => panic!("expected IkError::Unreachable, got {other:?}"),
    }
}

fn assert_unreachable_exactly(robot: &Robot, pose: &Pose, what: &str) -> Vec<usize> {
    let expected: Vec<(usize, f64)> =
        eq8(robot, pose).iter().enumerate().filter(|(_, e)| e.1 < 0.0).map(|(i, e)| (i, e.1)).collect();
    let e1 = inverse_kinematics(robot, &PoseState::at_rest(*pose), LinkModel::Slender).expect_err(what);
    let e2 = inverse_kinematics_position(robot, pose).expect_err(what);
    for e in [e1, e2] {
        let got = unreachable_legs(&e);
        let got_legs: Vec<usize> = got.iter().map(|g| g.0).collect();
        let exp_legs: Vec<usize> = expected.iter().map(|g| g.0).collect();
        assert_eq!(
            got_legs, exp_legs,
            "{what}: legs reported {got:?}, discriminants computed here {expected:?}"
        );
        for ((_, kg), (i, ke)) in got.iter().zip(&expected) {
            assert!((kg - ke).abs() < 1e-12 * (1.0 + ke.abs()), "{what}: leg {i} discriminant {kg} vs {ke}");
        }
        let msg = e.to_string();
        // Messages number the legs 1..6, like the paper.
        for i in &exp_legs {
            let n = i + 1;
            assert!(msg.contains(&format!("leg {n} ")), "{what}: message {msg:?} does not name leg {n}");
        }
    }
    expected.iter().map(|e| e.0).collect()
}

#[test]
fn far_pose_is_unreachable_for_every_leg() {
    let robot = Robot::paper();
    let legs = assert_unreachable_exactly(&robot, &[0.0, 0.0, 3.0, 0.0, 0.0, 0.0], "z = 3 m");
    assert_eq!(legs, vec![0, 1, 2, 3, 4, 5], "z = 3 m should be out of reach of every leg");
}

#[test]
fn pose_near_the_edge_lists_exactly_the_failing_legs() {
    let robot = Robot::paper();
    // Walk out from home along several directions until some (not all) legs lose reach, at a
    // point where no discriminant is within 1e-6 m² of zero (so the classification is sharp).
    let mut found = 0;
    for dir in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [-0.6, 0.8, 0.0], [0.7, 0.0, 0.7]] {
        let mut s = 0.0;
        while s < 2.0 {
            s += 0.002;
            let pose = [dir[0] * s, dir[1] * s, PAPER_HOME_Z + dir[2] * s, 0.0, 0.0, 0.0];
            let e = eq8(&robot, &pose);
            let bad = e.iter().filter(|x| x.1 < 0.0).count();
            if bad > 0 {
                if bad < 6 && e.iter().all(|x| x.1.abs() > 1e-6) {
                    let legs = assert_unreachable_exactly(&robot, &pose, &format!("pose {pose:?}"));
                    assert!(!legs.is_empty() && legs.len() < 6);
                    found += 1;
                }
                break;
            }
        }
    }
    assert!(found >= 3, "only {found} edge poses with a partial set of failing legs were found");
}

#[test]
fn non_finite_inputs_are_named() {
    let robot = Robot::paper();
    let base = PoseState::at_rest(home());
    let cases: [(&str, usize, f64); 6] = [
        ("pose", 2, f64::NAN),
        ("pose", 5, f64::INFINITY),
        ("velocity", 0, f64::NAN),
        ("velocity", 4, f64::NEG_INFINITY),
        ("acceleration", 1, f64::INFINITY),
        ("acceleration", 3, f64::NAN),
    ];
    for (field, index, value) in cases {
        let mut s = base;
        match field {
            "pose" => s.pose[index] = value,
            "velocity" => s.velocity[index] = value,
            _ => s.acceleration[index] = value,
        }
        for model in [LinkModel::Slender, LinkModel::Exact] {
            match inverse_kinematics(&robot, &s, model) {
                Err(IkError::NotFinite { field: f, index: i, value: v }) => {
                    assert_eq!((f, i), (field, index), "{field}[{index}] = {value}: error names {f}[{i}]");
                    assert!(v.is_nan() == value.is_nan() && (v.is_nan() || v == value));
                }
                other => panic!("{field}[{index}] = {value}: expected NotFinite, got {other:?}"),
            }
        }
        if field == "pose" {
            match inverse_kinematics_position(&robot, &s.pose) {
                Err(IkError::NotFinite { field: "pose", index: i, .. }) => assert_eq!(i, index),
                other => panic!("position IK with pose[{index}] = {value}: got {other:?}"),
            }
            assert!(jacobian(&robot, &s.pose).is_err(), "jacobian with pose[{index}] = {value}");
            assert!(singularity(&robot, &s.pose).is_err(), "singularity with pose[{index}] = {value}");
        }
    }
}

#[test]
fn forward_kinematics_errors() {
    let robot = Robot::paper();
    let (good, _) = inverse_kinematics_position(&robot, &home()).expect("home");
    // NaN or infinite slider positions.
    for (index, value) in [(0, f64::NAN), (3, f64::INFINITY), (5, f64::NEG_INFINITY)] {
        let mut l = good;
        l[index] = value;
        match forward_kinematics(&robot, &l, &FkOptions::default()) {
            Err(ForwardKinematicsError::NotFinite { index: i, .. }) => assert_eq!(i, index),
            other => panic!("slider_position[{index}] = {value}: expected NotFinite, got {other:?}"),
        }
    }
    // Slider positions no pose can produce: an error, not a panic or a NaN pose.
    for l in [[5.0; 6], [-5.0; 6], [0.0, 0.7, 0.0, 0.7, 0.0, 0.7], [1e6; 6]] {
        let r = std::panic::catch_unwind(|| forward_kinematics(&robot, &l, &FkOptions::default()));
        match r {
            Ok(Err(_)) => {}
            Ok(Ok(sol)) => {
                // Only acceptable if it is a genuine solution.
                let (back, _) = inverse_kinematics_position(&robot, &sol.pose).expect("solution reachable");
                let res = (0..6).map(|i| (back[i] - l[i]).abs()).fold(0.0, f64::max);
                panic!("lambda = {l:?}: FK claims pose {:?} (residual {res:e})", sol.pose);
            }
            Err(_) => panic!("lambda = {l:?}: forward kinematics panicked"),
        }
    }
    // One Newton step from home cannot reach a pose far away to 1e-12.
    let far = [0.08, -0.06, PAPER_HOME_Z + 0.05, 0.1, -0.1, 0.12];
    let (target, _) = inverse_kinematics_position(&robot, &far).expect("reachable");
    let opts = FkOptions { max_iterations: 1, ..FkOptions::default() };
    match forward_kinematics(&robot, &target, &opts) {
        Err(ForwardKinematicsError::NotConverged { iterations, residual, tolerance }) => {
            assert_eq!(iterations, 1);
            assert!(
                residual > tolerance && residual.is_finite(),
                "residual {residual}, tolerance {tolerance}"
            );
        }
        other => panic!("max_iterations = 1 from home: expected NotConverged, got {other:?}"),
    }
    // ... while the default budget gets there from home, and from an explicit start too.
    let sol = forward_kinematics(&robot, &target, &FkOptions::default()).expect("converges");
    let err = (0..6).map(|k| (sol.pose[k] - far[k]).abs()).fold(0.0, f64::max);
    assert!(err < 1e-10, "FK from home: {:?} vs {far:?}", sol.pose);
    let opts = FkOptions { initial: Some([0.05, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.0]), ..FkOptions::default() };
    let sol = forward_kinematics(&robot, &target, &opts).expect("converges");
    let err = (0..6).map(|k| (sol.pose[k] - far[k]).abs()).fold(0.0, f64::max);
    assert!(err < 1e-10, "FK from a given start: {:?} vs {far:?}", sol.pose);
    // An unreachable starting guess is reported as such.
    let opts = FkOptions { initial: Some([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]), ..FkOptions::default() };
    assert!(
        matches!(forward_kinematics(&robot, &target, &opts), Err(ForwardKinematicsError::BadInitial(_))),
        "unreachable initial pose"
    );
}

#[test]
fn in_place_update_equals_inverse_kinematics() {
    let robot = Robot::paper();
    let mut kin = inverse_kinematics(&robot, &PoseState::at_rest(home()), LinkModel::Slender).expect("home");
    for (p, path) in workspace_paths(71, 3).iter().enumerate() {
        for &t in &TIMES {
            for model in [LinkModel::Slender, LinkModel::Exact] {
                let s = path.state(t);
                kin.update(&robot, &s, model).expect("reachable");
                let fresh = inverse_kinematics(&robot, &s, model).expect("reachable");
                assert!(kin == fresh, "path {p} t={t} {model:?}: update differs from inverse_kinematics");
            }
        }
    }
    // Errors are the same, and a later good update recovers.
    let far = PoseState::at_rest([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]);
    let e1 = kin.update(&robot, &far, LinkModel::Slender).expect_err("unreachable");
    let e2 = inverse_kinematics(&robot, &far, LinkModel::Slender).expect_err("unreachable");
    assert_eq!(e1, e2, "update and inverse_kinematics report different errors");
    let mut nan = PoseState::at_rest(home());
    nan.velocity[1] = f64::NAN;
    assert!(matches!(
        kin.update(&robot, &nan, LinkModel::Exact),
        Err(IkError::NotFinite { field: "velocity", index: 1, .. })
    ));
    let s = PoseState::at_rest(home());
    kin.update(&robot, &s, LinkModel::Exact).expect("home");
    assert!(kin == inverse_kinematics(&robot, &s, LinkModel::Exact).unwrap(), "update after an error");
}
