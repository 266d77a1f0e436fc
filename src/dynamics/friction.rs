//! The joint friction of Eq. 31 solved for its reaction magnitudes: the fixed point, and the
//! Newton and continuation solves that take over where the fixed point stalls, down to the
//! verdict that no consistent friction exists (self-locking).
//!
//! The universal joint's Coulomb moment is proportional to |F_A|, the spherical joint's to
//! |F_B|, and both reactions depend on the friction: with x = (|F_A,1..6|, |F_B,1..6|) the twelve
//! magnitudes, the friction is consistent when x = g(x), g(x) the magnitudes of the reactions
//! that the friction evaluated at x causes. The directions of the moments (the joints' relative
//! angular velocities) do not depend on x, and the response of Eqs. 23-28 is linear, so
//! F_A(x) and F_B(x) are affine in x ([`System`], set up once per sample) and g is a vector of
//! norms of affine functions: convex and piecewise smooth.
//!
//! 1. **Fixed point** (the fast path): x ← g(x) from the friction-free magnitudes. It contracts
//!    with a factor of the order of the Coulomb coefficients over the link lengths (up to about
//!    0.1 on the paper machine): seven steps reach 1e-10 N.
//! 2. **Newton** on r(x) = g(x) - x with a backtracking line search on max |r|, when the fixed
//!    point grows (from the friction-free magnitudes) or runs out of its budget (from its last
//!    iterate): stiffer joints.
//! 3. **Continuation** in the Coulomb coefficients, scaled by μ from 0 (where g is constant and
//!    x = g exactly) to 1, Newton at each step from the last solution, halving the step when
//!    Newton fails. The branch of solutions that starts at the friction-free reactions either
//!    reaches μ = 1 or ends at a fold, where the Jacobian of r is singular and the magnitudes
//!    run away: there the joints lock, and the error names the joints that carry the runaway
//!    (the large components of the null vector) and the fraction μ of the coefficients up to
//!    which a consistent friction exists.

use nalgebra::{SMatrix, SVector, Vector3};

use super::{Dynamics, DynamicsError, DynamicsOptions, Geometry, unit};
use crate::kinematics::Kinematics;
use crate::model::{LEGS, Robot};

/// Which solve found the friction (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionMethod {
    /// The fixed-point iteration (also when no term depends on the reactions).
    #[default]
    FixedPoint,
    /// Newton on the twelve magnitudes, after the fixed point stalled.
    Newton,
    /// Newton along a continuation in the Coulomb coefficients, after both stalled.
    Continuation,
}

impl FrictionMethod {
    /// The wire name (snake_case).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::FixedPoint => "fixed_point",
            Self::Newton => "newton",
            Self::Continuation => "continuation",
        }
    }
}

/// A joint of a leg whose friction takes part in a lock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Joint {
    /// The universal joint at A (its Coulomb moment scales with |F_A|).
    Universal,
    /// The spherical joint at B (its Coulomb moment scales with |F_B|).
    Spherical,
}

impl Joint {
    /// The wire name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Universal => "universal",
            Self::Spherical => "spherical",
        }
    }
}

/// A joint named by a self-locking verdict: leg index (0-based) and joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LockedJoint {
    /// Leg index, 0-based.
    pub leg: usize,
    /// Which joint.
    pub joint: Joint,
}

/// Newton steps per solve.
const NEWTON_ITERATIONS: u32 = 40;
/// Backtracking halvings per Newton step.
const LINE_SEARCH_HALVINGS: u32 = 30;
/// Continuation: first step in μ, and the step below which the branch is taken to end at a
/// fold.
const FIRST_STEP: f64 = 0.25;
const SMALLEST_STEP: f64 = 1e-7;
/// Continuation steps (accepted or halved) before giving up.
const CONTINUATION_STEPS: u32 = 400;
/// Fixed-point steps in a row whose change grows before the fixed point is given up.
const GROWING_STEPS: u32 = 3;

type Vec12 = SVector<f64, 12>;
type Mat12 = SMatrix<f64, 12, 12>;

/// The affine system of one sample (see the module docs), laid out leg-fastest so that the
/// fixed point's loops work on two legs at once. Every field is a multiple of 16 bytes long and
/// the struct 16-byte aligned, so each row pair is aligned and SSE2 folds its loads into the
/// arithmetic (8-byte aligned, every pair cost a separate unaligned load: README "Speed of
/// the core").
#[repr(C, align(16))]
struct System {
    /// Viscous parts and Coulomb directions (per unit reaction magnitude) of f_u and f_p.
    u_visc: [Vector3<f64>; LEGS],
    u_dir: [Vector3<f64>; LEGS],
    s_visc: [Vector3<f64>; LEGS],
    s_dir: [Vector3<f64>; LEGS],
    /// F_B⊥ caused by the friction: P0 + x_A PU + x_B PS, [component][leg].
    p0: [[f64; LEGS]; 3],
    pu: [[f64; LEGS]; 3],
    ps: [[f64; LEGS]; 3],
    n: [[f64; LEGS]; 3],
    /// F_A and F_B with the viscous friction only.
    fa: [[f64; LEGS]; 3],
    fb: [[f64; LEGS]; 3],
    /// Eq. 26's right-hand side: T0 + Σ (x_A TU + x_B TS), [leg][row]: each leg's column is
    /// contiguous, so the sum is three pairs of rows scaled by each magnitude (no shuffles).
    t0: [f64; 6],
    tu: [[f64; 6]; LEGS],
    ts: [[f64; 6]; LEGS],
    /// Whether any joint has Coulomb friction (else x = g(x) in one step).
    coulomb: bool,
}

impl System {
    // Its fields are initialised in place (zeroed temporaries copied in cost five memcpy calls
    // a sample).
    #[inline(always)]
    fn new(robot: &Robot, kin: &Kinematics, geo: &Geometry, out: &Dynamics) -> Self {
        let fr = robot.friction();
        let mut sys = Self {
            u_visc: [Vector3::zeros(); LEGS],
            u_dir: [Vector3::zeros(); LEGS],
            s_visc: [Vector3::zeros(); LEGS],
            s_dir: [Vector3::zeros(); LEGS],
            p0: [[0.0; LEGS]; 3],
            pu: [[0.0; LEGS]; 3],
            ps: [[0.0; LEGS]; 3],
            n: [[0.0; LEGS]; 3],
            fa: [[0.0; LEGS]; 3],
            fb: [[0.0; LEGS]; 3],
            t0: [0.0; 6],
            tu: [[0.0; 6]; LEGS],
            ts: [[0.0; 6]; LEGS],
            coulomb: fr.u_coulomb > 0.0 || fr.s_coulomb > 0.0,
        };
        for (i, k) in kin.legs.iter().enumerate() {
            let rel = k.omega - kin.platform.omega;
            sys.u_visc[i] = -fr.u_viscous * k.omega;
            sys.u_dir[i] = -fr.u_coulomb * unit(&k.omega);
            sys.s_visc[i] = -fr.s_viscous * rel;
            sys.s_dir[i] = -fr.s_coulomb * unit(&rel);
            let ni = &geo.n[i];
            let c = &geo.c_scaled[i];
            let inv_l = 1.0 / robot.legs()[i].link_length;
            // F_B⊥ caused by the moment source w = -m: (1/l) n x (m - (n·m) c).
            let resp = |m: Vector3<f64>| ni.cross(&(m - ni.dot(&m) * c)) * inv_l;
            let v0 = resp(sys.u_visc[i] + sys.s_visc[i]);
            let (vu, vs) = (resp(sys.u_dir[i]), resp(sys.s_dir[i]));
            let gb = &geo.gb[i];
            let m0 = gb.cross(&v0) + sys.s_visc[i];
            let (mu, ms) = (gb.cross(&vu), gb.cross(&vs) + sys.s_dir[i]);
            for r in 0..3 {
                sys.p0[r][i] = v0[r];
                sys.pu[r][i] = vu[r];
                sys.ps[r][i] = vs[r];
                sys.n[r][i] = ni[r];
                sys.fa[r][i] = out.f_a[i][r] - v0[r];
                sys.fb[r][i] = out.f_b[i][r] + v0[r];
                sys.t0[r] -= v0[r];
                sys.t0[3 + r] -= m0[r];
                sys.tu[i][r] = -vu[r];
                sys.tu[i][3 + r] = -mu[r];
                sys.ts[i][r] = -vs[r];
                sys.ts[i][3 + r] = -ms[r];
            }
        }
        sys
    }

    /// s of Eq. 26 for the magnitudes x and the Coulomb scale `scale`.
    #[inline(always)]
    fn along(&self, geo: &Geometry, xa: &[f64; LEGS], xb: &[f64; LEGS], scale: f64) -> [f64; 6] {
        let mut t = [0.0; 6];
        for i in 0..LEGS {
            for r in 0..6 {
                t[r] += self.tu[i][r] * xa[i] + self.ts[i][r] * xb[i];
            }
        }
        for r in 0..6 {
            t[r] = self.t0[r] + scale * t[r];
        }
        geo.lu.solve(&t)
    }

    /// The change ΔF_B of leg i's F_B caused by the friction (F_A changes by the opposite),
    /// less its viscous part P0 (which `fa` and `fb` hold already).
    #[inline]
    fn coulomb_delta(&self, i: usize, xa: f64, xb: f64, s: f64, scale: f64) -> Vector3<f64> {
        Vector3::from_fn(|r, _| scale * (xa * self.pu[r][i] + xb * self.ps[r][i]) + s * self.n[r][i])
    }

    /// g(x) and, when asked, its Jacobian, at the Coulomb scale `scale`: x = (x_A, x_B).
    fn g(&self, geo: &Geometry, x: &Vec12, scale: f64, jac: Option<&mut Mat12>) -> Vec12 {
        let xa: [f64; LEGS] = std::array::from_fn(|i| x[i]);
        let xb: [f64; LEGS] = std::array::from_fn(|i| x[LEGS + i]);
        let s = self.along(geo, &xa, &xb, scale);
        let mut g = Vec12::zeros();
        let mut dirs = [(Vector3::zeros(), Vector3::zeros()); LEGS];
        for i in 0..LEGS {
            let d = self.coulomb_delta(i, xa[i], xb[i], s[i], scale);
            let fa = Vector3::new(self.fa[0][i], self.fa[1][i], self.fa[2][i]) - d;
            let fb = Vector3::new(self.fb[0][i], self.fb[1][i], self.fb[2][i]) + d;
            g[i] = fa.norm();
            g[LEGS + i] = fb.norm();
            dirs[i] = (unit(&fa), unit(&fb));
        }
        if let Some(jac) = jac {
            // dΔF_B,i/dx_j = scale (PU or PS)_i δ_ij + n_i (T1⁻¹ (TU or TS)_j)_i; then
            // d|F_A,i| = -û_A·dΔ and d|F_B,i| = û_B·dΔ.
            for j in 0..2 * LEGS {
                let (leg, cols) = if j < LEGS { (j, &self.tu) } else { (j - LEGS, &self.ts) };
                let col: [f64; 6] = std::array::from_fn(|r| scale * cols[leg][r]);
                let ds = geo.lu.solve(&col);
                for i in 0..LEGS {
                    let mut dd = Vector3::from_fn(|r, _| ds[i] * self.n[r][i]);
                    if i == leg {
                        let p = if j < LEGS { &self.pu } else { &self.ps };
                        dd += scale * Vector3::new(p[0][i], p[1][i], p[2][i]);
                    }
                    jac[(i, j)] = -dirs[i].0.dot(&dd);
                    jac[(LEGS + i, j)] = dirs[i].1.dot(&dd);
                }
            }
        }
        g
    }

    /// Newton on r(x) = g(x) - x at the Coulomb scale `scale` from `x`, with a backtracking
    /// line search on max |r|; the solution and the steps taken, or None.
    #[cold]
    #[inline(never)]
    fn newton(&self, geo: &Geometry, x: &Vec12, scale: f64, tol: f64) -> (Option<Vec12>, u32) {
        let mut x = *x;
        let mut jac = Mat12::zeros();
        let mut r = self.g(geo, &x, scale, Some(&mut jac)) - x;
        let mut norm = r.amax();
        for step in 1..=NEWTON_ITERATIONS {
            if !norm.is_finite() {
                return (None, step);
            }
            if norm <= tol {
                return (Some(x), step);
            }
            jac -= Mat12::identity();
            let Some(dx) = jac.lu().solve(&(-r)) else { return (None, step) };
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..LINE_SEARCH_HALVINGS {
                // Magnitudes are not negative (g never is, so no solution is lost).
                let trial = (x + alpha * dx).map(|v| v.max(0.0));
                let rt = self.g(geo, &trial, scale, None) - trial;
                let nt = rt.amax();
                if nt.is_finite() && nt < (1.0 - 1e-4 * alpha) * norm {
                    x = trial;
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                return (None, step);
            }
            r = self.g(geo, &x, scale, Some(&mut jac)) - x;
            norm = r.amax();
        }
        if norm <= tol { (Some(x), NEWTON_ITERATIONS) } else { (None, NEWTON_ITERATIONS) }
    }

    /// The joints carrying the runaway at a fold at `x`, `scale`: the large components of the
    /// null vector of the Jacobian of r, among the joints with Coulomb friction in motion.
    fn locked_joints(&self, geo: &Geometry, x: &Vec12, scale: f64) -> Vec<LockedJoint> {
        let mut jac = Mat12::zeros();
        self.g(geo, x, scale, Some(&mut jac));
        jac -= Mat12::identity();
        let svd = jac.svd(false, true);
        let Some(v_t) = svd.v_t else { return Vec::new() };
        let k = svd.singular_values.imin();
        let v = v_t.row(k).transpose();
        let biggest = v.amax();
        let mut joints = Vec::new();
        for j in 0..2 * LEGS {
            let (leg, joint, dir) = if j < LEGS {
                (j, Joint::Universal, &self.u_dir[j])
            } else {
                (j - LEGS, Joint::Spherical, &self.s_dir[j - LEGS])
            };
            if v[j].abs() >= 0.25 * biggest && dir.norm() > 0.0 {
                joints.push(LockedJoint { leg, joint });
            }
        }
        joints
    }
}

/// The joint friction moments (Eq. 31) and the reactions they cause, on top of the
/// friction-free answer in `out` (see the module docs for the three solves). The iteration
/// stops when max |g(x) - x| <= tolerance; the forces returned are exactly the response to
/// the friction returned, which was evaluated at x.
#[inline]
pub(super) fn joint_friction(
    robot: &Robot,
    kin: &Kinematics,
    opts: &DynamicsOptions,
    geo: &Geometry,
    out: &mut Dynamics,
) -> Result<(), DynamicsError> {
    let sys = System::new(robot, kin, geo, out);
    let mut xa: [f64; LEGS] = std::array::from_fn(|i| out.f_a[i].norm());
    let mut xb: [f64; LEGS] = std::array::from_fn(|i| out.f_b[i].norm());
    let tol = opts.friction_tolerance;
    let mut iterations = 0;
    let mut growing = 0;
    let mut last_change = f64::INFINITY;
    // Where Newton starts if the fixed point gives up: the friction-free magnitudes when it
    // grows, its last iterate when it runs out of steps while still contracting.
    let start = (xa, xb);
    loop {
        iterations += 1;
        let s = sys.along(geo, &xa, &xb, 1.0);
        // g(x): the magnitudes of F_A = F_A,0 - ΔF_B and F_B = F_B,0 + ΔF_B.
        let mut ga2 = [0.0; LEGS];
        let mut gb2 = [0.0; LEGS];
        for r in 0..3 {
            for i in 0..LEGS {
                let e = xa[i] * sys.pu[r][i] + xb[i] * sys.ps[r][i] + s[i] * sys.n[r][i];
                let (ea, eb) = (sys.fa[r][i] - e, sys.fb[r][i] + e);
                ga2[i] += ea * ea;
                gb2[i] += eb * eb;
            }
        }
        // max |g(x) - x| by plain compares (a NaN drops out of them), with the sum of the
        // changes, which a NaN or an infinity reaches, standing in when it is not finite.
        let (mut change, mut total) = (0.0_f64, 0.0_f64);
        let (mut ga, mut gb) = ([0.0; LEGS], [0.0; LEGS]);
        for i in 0..LEGS {
            ga[i] = ga2[i].sqrt();
            gb[i] = gb2[i].sqrt();
            let (da, db) = ((ga[i] - xa[i]).abs(), (gb[i] - xb[i]).abs());
            let d = if da > db { da } else { db };
            change = if d > change { d } else { change };
            total += da + db;
        }
        if !total.is_finite() {
            change = total;
        }
        if !sys.coulomb || change <= tol {
            finish(robot, geo, &sys, &xa, &xb, &s, out);
            out.friction.iterations = iterations;
            out.friction.change = if sys.coulomb { change } else { 0.0 };
            out.friction.method = FrictionMethod::FixedPoint;
            return Ok(());
        }
        growing = if change >= last_change { growing + 1 } else { 0 };
        last_change = change;
        if !change.is_finite() || growing >= GROWING_STEPS {
            (xa, xb) = start;
            break;
        }
        if iterations >= opts.friction_max_iterations {
            break;
        }
        (xa, xb) = (ga, gb);
    }
    fallback(robot, geo, &sys, &xa, &xb, iterations, tol, out)
}

/// Newton from (xa, xb), then the continuation: the slow path, kept out of the fixed point's
/// frame.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn fallback(
    robot: &Robot,
    geo: &Geometry,
    sys: &System,
    xa: &[f64; LEGS],
    xb: &[f64; LEGS],
    mut iterations: u32,
    tol: f64,
    out: &mut Dynamics,
) -> Result<(), DynamicsError> {
    let from = Vec12::from_fn(|j, _| if j < LEGS { xa[j] } else { xb[j - LEGS] });
    let (solution, steps) = sys.newton(geo, &from, 1.0, tol);
    iterations += steps;
    let (x, method) = match solution {
        Some(x) => (x, FrictionMethod::Newton),
        None => {
            let (x, steps) = continuation(sys, geo, tol)?;
            iterations += steps;
            (x, FrictionMethod::Continuation)
        }
    };
    let xa: [f64; LEGS] = std::array::from_fn(|i| x[i]);
    let xb: [f64; LEGS] = std::array::from_fn(|i| x[LEGS + i]);
    let s = sys.along(geo, &xa, &xb, 1.0);
    let change = (sys.g(geo, &x, 1.0, None) - x).amax();
    finish(robot, geo, sys, &xa, &xb, &s, out);
    out.friction.iterations = iterations;
    out.friction.change = change;
    out.friction.method = method;
    Ok(())
}

/// Continuation from μ = 0 (the friction-free magnitudes with viscous friction, exact) to 1:
/// the solution at μ = 1 and the Newton steps taken, or the fold where the branch ends.
#[cold]
#[inline(never)]
fn continuation(sys: &System, geo: &Geometry, tol: f64) -> Result<(Vec12, u32), DynamicsError> {
    let mut x = sys.g(geo, &Vec12::zeros(), 0.0, None);
    let (mut scale, mut step, mut steps) = (0.0_f64, FIRST_STEP, 0);
    for _ in 0..CONTINUATION_STEPS {
        if scale >= 1.0 {
            return Ok((x, steps));
        }
        let next = (scale + step).min(1.0);
        let (solution, taken) = sys.newton(geo, &x, next, tol);
        steps += taken;
        match solution {
            Some(found) => {
                (x, scale) = (found, next);
                step *= 2.0;
            }
            None if step > SMALLEST_STEP => step *= 0.5,
            None => {
                let joints = sys.locked_joints(geo, &x, scale);
                return Err(DynamicsError::SelfLocking { scale, joints });
            }
        }
    }
    if scale >= 1.0 {
        return Ok((x, steps));
    }
    let change = (sys.g(geo, &x, scale, None) - x).amax();
    Err(DynamicsError::FrictionNotConverged { iterations: steps, change, tolerance: tol })
}

/// Writes the friction at x and the reactions it causes into `out`.
#[inline(always)]
fn finish(
    robot: &Robot,
    geo: &Geometry,
    sys: &System,
    xa: &[f64; LEGS],
    xb: &[f64; LEGS],
    s: &[f64; 6],
    out: &mut Dynamics,
) {
    for i in 0..LEGS {
        let f_u = sys.u_visc[i] + xa[i] * sys.u_dir[i];
        let f_p = sys.s_visc[i] + xb[i] * sys.s_dir[i];
        let p0 = Vector3::new(sys.p0[0][i], sys.p0[1][i], sys.p0[2][i]);
        let delta = p0 + sys.coulomb_delta(i, xa[i], xb[i], s[i], 1.0);
        let w = -(f_u + f_p);
        out.f_a[i] -= delta;
        out.f_b[i] += delta;
        out.u_moment[i] += geo.n[i].dot(&w) * geo.c_scaled[i];
        out.force[i] -= robot.legs()[i].rail_axis.dot(&delta);
        out.friction.u_joint[i] = f_u;
        out.friction.s_joint[i] = f_p;
    }
}
