//! Inverse dynamics by the Newton-Euler route of Section 3: actuator forces (Eq. 29), joint
//! reactions (Eqs. 21, 27, 28), friction (Eqs. 30-32) and the split of the forces into their
//! sources (Section 4).
//!
//! # The equations, as derived here
//!
//! Per leg i (index dropped), with Q = m_l (Pddot - g) the net force the link needs and
//! H = I_l omegadot_l + omega_l x (I_l omega_l) its rate of angular momentum about P:
//!
//! * slider, Eqs. 20-21: `tau = m_s (lambdaddot - a·g) - f_s + a·F_A`,
//!   `N = (F_A - m_s g) - a a·(F_A - m_s g)`;
//! * link, Eq. 22: `F_A + F_B = Q` and `(l/2) n x (F_B - F_A) + f_u + f_p + M_A c = H`, where
//!   F_A acts on the link at A (from the slider), F_B at B (from the platform), f_u and f_p are
//!   the friction moments of the universal and spherical joints on the link, and M_A c is the
//!   universal joint's constraint moment. Eliminating F_A:
//!   `l n x F_B = W - M_A c` with `W = H - f_u - f_p + (l/2) n x Q`; the n-component gives
//!   `M_A = n·W / n·c`, and the part of F_B normal to the link is
//!   `F_B⊥ = -(1/l) n x (W - M_A c)` (Eqs. 23-24; for the slender model c = n as in the paper,
//!   for the exact model c = unit(alpha x beta), the direction the joint cannot turn about);
//! * platform, Eq. 25: `m g + f - Σ F_B = m Gddot` and
//!   `M + GC x f - Σ f_p - Σ GB_i x F_B = I omegadot + omega x I omega`. Writing
//!   `F_B = F_B⊥ + s n` gives `T1 s = T` (Eq. 26) with T1 = [n_i ; GB_i x n_i] and
//!   `T = [m g - m Gddot + f - Σ F_B⊥ ; M + GC x f - I omegadot - omega x I omega - Σ f_p - Σ GB_i x F_B⊥]`;
//! * then `F_A = Q - F_B` (Eq. 28) and tau from the slider equation (Eq. 29).
//!
//! Everything is linear in the sources (inertia, gravity, wrench, friction) once the Coulomb
//! friction magnitudes are fixed. The joints' depend on |F_A| and |F_B| and are found in
//! `friction` (a fixed point, with Newton and a continuation where it stalls, to
//! [`DynamicsOptions::friction_tolerance`], or the verdict that the joints lock); the
//! slider's depends on |N| and moves no reaction, so it is evaluated once, from the final N.
//! Linearity gives the contributions
//! ([`force_contributions`]) exactly: they add up to the total.

// The per-leg loops index several parallel arrays at once: index arithmetic is the clearest form.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::forward::t1_matrix;
use crate::kinematics::{Kinematics, LegMotion, LinkModel};
use crate::linalg::Lu6;
use crate::model::{LEGS, Leg, Robot};

pub mod drive;
mod friction;

pub use drive::{MotorSetpoints, motor_setpoints};
pub use friction::{FrictionMethod, Joint, LockedJoint};

fn locked_list(joints: &[LockedJoint]) -> String {
    if joints.is_empty() {
        return "none identified".to_string();
    }
    let names: Vec<String> =
        joints.iter().map(|j| format!("leg {} {}", j.leg + 1, j.joint.as_str())).collect();
    names.join(", ")
}

/// Speeds (m/s or rad/s) at or below which sign() and unit() are zero: no Coulomb friction at
/// rest, and nothing divides by zero.
pub const REST_SPEED: f64 = 1e-12;
/// Default tolerance of the friction fixed point: the iteration stops when no |F_A| or |F_B|
/// moved by more than this (N) in the last step.
pub const FRICTION_TOLERANCE: f64 = 1e-10;
/// Default iteration budget of the friction fixed point.
pub const FRICTION_MAX_ITERATIONS: u32 = 100;

/// An external wrench on the platform, base frame: the force acts at the tool point C.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// f(t) (N), applied at C.
    pub force: Vector3<f64>,
    /// M(t) (N·m), a free moment.
    pub moment: Vector3<f64>,
}

/// What the inverse dynamics includes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsOptions {
    /// Joint friction (Eqs. 30-31) on or off.
    pub friction: bool,
    /// Link inertia on or off. Off drops m_l Pddot and the link's angular-momentum rate; the
    /// links' weight stays.
    pub link_inertia: bool,
    /// External wrench on the platform.
    pub wrench: Wrench,
    /// Tolerance of the friction fixed point (N).
    pub friction_tolerance: f64,
    /// Iteration budget of the friction fixed point.
    pub friction_max_iterations: u32,
}

impl Default for DynamicsOptions {
    fn default() -> Self {
        Self {
            friction: true,
            link_inertia: true,
            wrench: Wrench::default(),
            friction_tolerance: FRICTION_TOLERANCE,
            friction_max_iterations: FRICTION_MAX_ITERATIONS,
        }
    }
}

/// Why the inverse dynamics has no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// T1 (Eq. 26) is singular: the platform is at a parallel singularity and the link forces
    /// along the links are undetermined.
    #[error("T1 is singular (relative pivot {relative_pivot:.3e}): the pose is at a parallel singularity")]
    Singular {
        /// Smallest relative pivot of the factorisation.
        relative_pivot: f64,
    },
    /// The joint friction did not settle (numerically: the magnitudes are not finite, or the
    /// continuation ran out of steps without reaching a lock).
    #[error(
        "joint friction did not converge in {iterations} iterations (last change {change:.3e} N > tolerance {tolerance:.1e} N)"
    )]
    FrictionNotConverged {
        /// Iterations taken.
        iterations: u32,
        /// Last change (N).
        change: f64,
        /// Tolerance (N).
        tolerance: f64,
    },
    /// No consistent set of joint friction exists: the Coulomb moments raise the reactions
    /// faster than the reactions can carry them, and the joints lock. A consistent friction
    /// exists up to `scale` times the Coulomb coefficients.
    #[error(
        "the joints lock under friction (self-locking): no consistent joint friction exists; one exists up to {scale:.4} times the Coulomb coefficients; joints involved: {}",
        locked_list(joints)
    )]
    SelfLocking {
        /// The largest fraction of the Coulomb coefficients at which the friction is consistent.
        scale: f64,
        /// The joints whose reactions run away at the lock.
        joints: Vec<LockedJoint>,
    },
    /// A non-finite number in the options.
    #[error("{field} must be a finite number")]
    NotFinite {
        /// Field name.
        field: &'static str,
    },
}

/// Friction forces and moments at the converged fixed point (all zero with friction off).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionTerms {
    /// f_s: friction force of each linear guide on its slider, along +a (N).
    pub slider: [f64; LEGS],
    /// f_u: friction moment of each universal joint on its link (N·m, base frame).
    pub u_joint: [Vector3<f64>; LEGS],
    /// f_p: friction moment of each spherical joint on its link (N·m, base frame); the platform
    /// receives -f_p.
    pub s_joint: [Vector3<f64>; LEGS],
    /// Friction evaluations of the fixed point (1 when no term depends on the reactions).
    pub iterations: u32,
    /// Last change of the iteration (N): max |g(x) - x| at the magnitudes returned.
    pub change: f64,
    /// Which solve found the friction.
    pub method: FrictionMethod,
}

/// The answer of the inverse dynamics at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dynamics {
    /// tau_i: force of each actuator on its slider along +a_i (N).
    pub force: [f64; LEGS],
    /// F_A: force of the slider on the link at A (N, base frame).
    pub f_a: [Vector3<f64>; LEGS],
    /// F_B: force of the platform on the link at B (N, base frame); the platform receives -F_B.
    pub f_b: [Vector3<f64>; LEGS],
    /// N: normal force of the linear guide on the slider (N, base frame, perpendicular to a).
    pub normal: [Vector3<f64>; LEGS],
    /// M_A c: the universal joint's constraint moment on the link (N·m, base frame).
    pub u_moment: [Vector3<f64>; LEGS],
    /// Friction at the fixed point.
    pub friction: FrictionTerms,
}

/// The actuator forces split by their source; the eight parts add up to [`Dynamics::force`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Contributions {
    /// m_s lambdaddot.
    pub slider_inertia: [f64; LEGS],
    /// Link inertia (Eq. 34): m_l Pddot and the links' angular-momentum rates.
    pub link_inertia: [f64; LEGS],
    /// Platform inertia: m Gddot, I omegadot + omega x I omega (payload included).
    pub platform: [f64; LEGS],
    /// Weight of sliders, links and platform.
    pub gravity: [f64; LEGS],
    /// The external wrench.
    pub wrench: [f64; LEGS],
    /// Linear-guide and ball-screw friction (Eq. 30).
    pub slider_friction: [f64; LEGS],
    /// Universal-joint friction (Eq. 32, first line).
    pub u_friction: [f64; LEGS],
    /// Spherical-joint friction (Eq. 32, second line).
    pub s_friction: [f64; LEGS],
}

/// Per-sample geometry shared by every linear solve: link directions, constraint-moment axes,
/// moment arms, and the factored T1.
struct Geometry {
    n: [Vector3<f64>; LEGS],
    /// c_i / (n_i·c_i): M_A c = (n·W) * this.
    c_scaled: [Vector3<f64>; LEGS],
    gb: [Vector3<f64>; LEGS],
    lu: Lu6,
}

/// The sources of one linear solve (see the module docs).
#[derive(Clone, Copy, Default)]
struct Sources {
    /// Q_i = m_l (Pddot - g) or a part of it.
    q: [Vector3<f64>; LEGS],
    /// Link moment sources H_i - f_u,i - f_p,i.
    h: [Vector3<f64>; LEGS],
    /// f_p,i, which the platform also receives (negated).
    fp: [Vector3<f64>; LEGS],
    /// Slider sources: m_s (lambdaddot - a·g) - f_s.
    s: [f64; LEGS],
    /// Platform force source m g - m Gddot + f.
    tf: Vector3<f64>,
    /// Platform moment source M + GC x f - I omegadot - omega x I omega.
    tm: Vector3<f64>,
}

impl Geometry {
    /// Zeros, to be filled by [`Geometry::fill`] where the geometry will live (a returned
    /// `Result<Geometry>` would be copied into place).
    fn zeroed() -> Self {
        let z = [Vector3::zeros(); LEGS];
        Self { n: z, c_scaled: z, gb: z, lu: Lu6::zeroed() }
    }

    fn fill(&mut self, robot: &Robot, kin: &Kinematics) -> Result<(), DynamicsError> {
        for (i, leg) in kin.legs.iter().enumerate() {
            let n = leg.n;
            self.n[i] = n;
            self.gb[i] = leg.b.pos - kin.g.pos;
            self.c_scaled[i] = match kin.link_model {
                LinkModel::Slender => n,
                LinkModel::Exact => {
                    // c ∝ alpha x beta ∝ n - (n·alpha) alpha, and n·(n - p alpha) = 1 - p².
                    let alpha = robot.legs()[i].u_axis;
                    let p = n.dot(&alpha);
                    (n - p * alpha) / (1.0 - p * p)
                }
            };
        }
        *self.lu.matrix_mut() = t1_matrix(&self.n, &self.gb);
        self.lu.factor_in_place().map_err(|s| DynamicsError::Singular { relative_pivot: s.relative_pivot })
    }

    fn new(robot: &Robot, kin: &Kinematics) -> Result<Self, DynamicsError> {
        let mut geo = Self::zeroed();
        geo.fill(robot, kin)?;
        Ok(geo)
    }

    /// The linear map from sources to forces (Eqs. 23-29): fills `out.force`, `out.f_a`,
    /// `out.f_b` and `out.u_moment` (nothing else).
    #[inline]
    fn respond(&self, robot: &Robot, src: &impl SourceTerms, out: &mut Dynamics) {
        let (mut tf, mut tm) = src.platform();
        for i in 0..LEGS {
            let leg = &robot.legs()[i];
            let ls = src.leg(i);
            let n = &self.n[i];
            let w = ls.h + (0.5 * leg.link_length) * n.cross(&ls.q);
            let m_a = n.dot(&w) * self.c_scaled[i];
            let fp = n.cross(&(w - m_a)) * (-1.0 / leg.link_length);
            tf -= fp;
            tm -= self.gb[i].cross(&fp) + ls.fp;
            // F_B⊥ for now; the part along n is added below.
            out.f_b[i] = fp;
            out.u_moment[i] = m_a;
            out.f_a[i] = ls.q;
            out.force[i] = ls.s;
        }
        let s = self.lu.solve(&[tf.x, tf.y, tf.z, tm.x, tm.y, tm.z]);
        for i in 0..LEGS {
            out.f_b[i] += s[i] * self.n[i];
            out.f_a[i] -= out.f_b[i];
            out.force[i] += robot.legs()[i].rail_axis.dot(&out.f_a[i]);
        }
    }
}

/// One leg's sources (see [`Sources`]).
struct LegSource {
    q: Vector3<f64>,
    h: Vector3<f64>,
    fp: Vector3<f64>,
    s: f64,
}

/// Something that yields the sources of a linear solve: stored ([`Sources`]) or computed
/// on the fly from the motion ([`MotionSources`], which keeps the hot path free of a 0.5 KB
/// intermediate).
trait SourceTerms {
    fn leg(&self, i: usize) -> LegSource;
    fn platform(&self) -> (Vector3<f64>, Vector3<f64>);
}

impl SourceTerms for Sources {
    #[inline]
    fn leg(&self, i: usize) -> LegSource {
        LegSource { q: self.q[i], h: self.h[i], fp: self.fp[i], s: self.s[i] }
    }

    #[inline]
    fn platform(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.tf, self.tm)
    }
}

#[inline]
fn sign(x: f64) -> f64 {
    if x > REST_SPEED {
        1.0
    } else if x < -REST_SPEED {
        -1.0
    } else {
        0.0
    }
}

#[inline]
fn unit(v: &Vector3<f64>) -> Vector3<f64> {
    let n = v.norm();
    if n > REST_SPEED { v / n } else { Vector3::zeros() }
}

/// The link's angular-momentum rate about its centre, H = I_l omegadot + omega x (I_l omega),
/// with I_l = R_l I'_l R_lᵀ (Eq. 14). For an axisymmetric link, I_l = a 1 + (c - a) n nᵀ and
/// H = a omegadot + (c - a) ((n·omegadot) n + (n·omega) omega x n), with no frame needed;
/// otherwise it is computed in the link frame.
#[inline]
fn link_momentum_rate(leg: &Leg, k: &LegMotion) -> Vector3<f64> {
    match leg.link_inertia_axisymmetric {
        Some((a, c)) => {
            let (n, w, wd) = (&k.n, &k.omega, &k.omega_dot);
            a * wd + (c - a) * (n.dot(wd) * n + n.dot(w) * w.cross(n))
        }
        None => link_momentum_rate_general(&leg.link_inertia, k),
    }
}

/// [`link_momentum_rate`] for any inertia, in the link frame of Eq. 13.
#[inline]
fn link_momentum_rate_general(inertia: &Matrix3<f64>, k: &LegMotion) -> Vector3<f64> {
    let rl = &k.link_frame;
    let w = rl.tr_mul(&k.omega);
    let wd = rl.tr_mul(&k.omega_dot);
    rl * (inertia * wd + w.cross(&(inertia * w)))
}

/// Source groups, one bit each, in the order of [`Contributions`]' fields.
const SLIDER_INERTIA: u8 = 1;
const LINK_INERTIA: u8 = 2;
const PLATFORM: u8 = 4;
const GRAVITY: u8 = 8;
const WRENCH: u8 = 16;
const SLIDER_FRICTION: u8 = 32;
const U_FRICTION: u8 = 64;
const S_FRICTION: u8 = 128;
const MOTION: u8 = SLIDER_INERTIA | LINK_INERTIA | PLATFORM | GRAVITY | WRENCH;

/// The friction-free source terms of the groups in `parts`, computed when asked for.
struct MotionSources<'a> {
    robot: &'a Robot,
    kin: &'a Kinematics,
    opts: &'a DynamicsOptions,
    parts: u8,
}

impl SourceTerms for MotionSources<'_> {
    #[inline]
    fn leg(&self, i: usize) -> LegSource {
        let (leg, k, parts) = (&self.robot.legs()[i], &self.kin.legs[i], self.parts);
        let g = self.robot.gravity();
        let mut src = LegSource { q: Vector3::zeros(), h: Vector3::zeros(), fp: Vector3::zeros(), s: 0.0 };
        if parts & SLIDER_INERTIA != 0 {
            src.s += leg.slider_mass * k.lambda_ddot;
        }
        if self.opts.link_inertia && parts & LINK_INERTIA != 0 {
            src.q += leg.link_mass * k.p_ddot;
            src.h += link_momentum_rate(leg, k);
        }
        if parts & GRAVITY != 0 {
            src.s -= leg.slider_mass * leg.rail_axis.dot(g);
            src.q -= leg.link_mass * g;
        }
        src
    }

    #[inline]
    fn platform(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (kin, plat, parts) = (self.kin, self.robot.platform(), self.parts);
        let (mut tf, mut tm) = (Vector3::zeros(), Vector3::zeros());
        if parts & PLATFORM != 0 {
            // I omegadot + omega x I omega with I = R I' Rᵀ, evaluated in the platform frame.
            let r = &kin.platform.r;
            let w = r.tr_mul(&kin.platform.omega);
            let wd = r.tr_mul(&kin.platform.omega_dot);
            tf -= plat.mass * kin.g.acc;
            tm -= r * (plat.inertia * wd + w.cross(&(plat.inertia * w)));
        }
        if parts & GRAVITY != 0 {
            tf += plat.mass * self.robot.gravity();
        }
        if parts & WRENCH != 0 {
            // GC = C - G = -R CG'.
            let gc = -kin.g.rel;
            tf += self.opts.wrench.force;
            tm += self.opts.wrench.moment + gc.cross(&self.opts.wrench.force);
        }
        (tf, tm)
    }
}

fn motion_sources<'a>(
    robot: &'a Robot,
    kin: &'a Kinematics,
    opts: &'a DynamicsOptions,
    parts: u8,
) -> MotionSources<'a> {
    MotionSources { robot, kin, opts, parts }
}

/// The source terms of the friction groups in `parts`.
fn friction_sources(terms: &FrictionTerms, parts: u8) -> Sources {
    let mut src = Sources::default();
    for i in 0..LEGS {
        if parts & SLIDER_FRICTION != 0 {
            src.s[i] = -terms.slider[i];
        }
        if parts & U_FRICTION != 0 {
            src.h[i] -= terms.u_joint[i];
        }
        if parts & S_FRICTION != 0 {
            src.h[i] -= terms.s_joint[i];
            src.fp[i] = terms.s_joint[i];
        }
    }
    src
}

fn normal_force(robot: &Robot, f_a: &[Vector3<f64>; LEGS]) -> [Vector3<f64>; LEGS] {
    std::array::from_fn(|i| {
        let leg = &robot.legs()[i];
        let v = f_a[i] - leg.slider_mass * robot.gravity();
        v - leg.rail_axis * leg.rail_axis.dot(&v)
    })
}

/// Inverse dynamics at one instant: the actuator forces and joint reactions that produce the
/// motion `kin` (from [`crate::kinematics::inverse_kinematics`]) under `opts`.
pub fn inverse_dynamics(
    robot: &Robot,
    kin: &Kinematics,
    opts: &DynamicsOptions,
) -> Result<Dynamics, DynamicsError> {
    let mut d = Dynamics::default();
    d.update(robot, kin, opts)?;
    Ok(d)
}

/// [`inverse_dynamics`], and the 1-norm condition number ||T1||₁ ||T1⁻¹||₁ of Eq. 26's T1 from
/// the same factorisation (six extra solves): the planner's cheap singularity measure. For a
/// 6x6 matrix the 2-norm condition number lies within a factor 6 of it either way.
pub fn inverse_dynamics_with_condition(
    robot: &Robot,
    kin: &Kinematics,
    opts: &DynamicsOptions,
) -> Result<(Dynamics, f64), DynamicsError> {
    let mut d = Dynamics::default();
    let cond = d.update_with_condition(robot, kin, opts)?;
    Ok((d, cond))
}

impl Dynamics {
    /// [`inverse_dynamics`] in place, for loops over many samples (as [`Kinematics::update`]):
    /// the ~1 KB answer is written where it lives. On error the contents are unspecified.
    pub fn update(
        &mut self,
        robot: &Robot,
        kin: &Kinematics,
        opts: &DynamicsOptions,
    ) -> Result<(), DynamicsError> {
        let mut geo = Geometry::zeroed();
        geo.fill(robot, kin)?;
        solve(robot, kin, opts, &geo, self)
    }

    /// [`inverse_dynamics_with_condition`] in place; returns the condition number.
    pub fn update_with_condition(
        &mut self,
        robot: &Robot,
        kin: &Kinematics,
        opts: &DynamicsOptions,
    ) -> Result<f64, DynamicsError> {
        let mut geo = Geometry::zeroed();
        geo.fill(robot, kin)?;
        solve(robot, kin, opts, &geo, self)?;
        let mut norm = 0.0_f64;
        for j in 0..LEGS {
            let m = geo.gb[j].cross(&geo.n[j]);
            norm = norm.max(geo.n[j].abs().sum() + m.abs().sum());
        }
        Ok(norm * geo.lu.inverse_norm1())
    }
}

fn solve(
    robot: &Robot,
    kin: &Kinematics,
    opts: &DynamicsOptions,
    geo: &Geometry,
    out: &mut Dynamics,
) -> Result<(), DynamicsError> {
    for (field, v) in [("wrench.force", &opts.wrench.force), ("wrench.moment", &opts.wrench.moment)] {
        if !v.iter().all(|x| x.is_finite()) {
            return Err(DynamicsError::NotFinite { field });
        }
    }
    geo.respond(robot, &motion_sources(robot, kin, opts, MOTION), out);
    out.friction = FrictionTerms::default();
    if opts.friction {
        friction::joint_friction(robot, kin, opts, geo, out)?;
    }
    out.normal = normal_force(robot, &out.f_a);
    if opts.friction {
        // Eq. 30 with the final |N|: the slider's friction acts along its rail and moves no
        // reaction, so it needs no iteration.
        let fr = robot.friction();
        let screw = 2.0 * PI * fr.screw_torque / fr.screw_lead;
        for (i, k) in kin.legs.iter().enumerate() {
            let f_s = -fr.slider_viscous * k.lambda_dot
                - (fr.slider_coulomb * out.normal[i].norm() + screw) * sign(k.lambda_dot);
            out.friction.slider[i] = f_s;
            out.force[i] -= f_s;
        }
    }
    Ok(())
}

/// The actuator forces split by source (Section 4's study), for the friction found by
/// [`inverse_dynamics`] (`dynamics.friction`). By linearity the parts add up to
/// `dynamics.force`.
pub fn force_contributions(
    robot: &Robot,
    kin: &Kinematics,
    opts: &DynamicsOptions,
    dynamics: &Dynamics,
) -> Result<Contributions, DynamicsError> {
    let geo = Geometry::new(robot, kin)?;
    let mut scratch = Dynamics::default();
    let mut motion = |parts| {
        geo.respond(robot, &motion_sources(robot, kin, opts, parts), &mut scratch);
        scratch.force
    };
    let mut scratch = Dynamics::default();
    let mut friction = |parts| {
        geo.respond(robot, &friction_sources(&dynamics.friction, parts), &mut scratch);
        scratch.force
    };
    Ok(Contributions {
        slider_inertia: motion(SLIDER_INERTIA),
        link_inertia: motion(LINK_INERTIA),
        platform: motion(PLATFORM),
        gravity: motion(GRAVITY),
        wrench: motion(WRENCH),
        slider_friction: friction(SLIDER_FRICTION),
        u_friction: friction(U_FRICTION),
        s_friction: friction(S_FRICTION),
    })
}

impl Contributions {
    /// The sum of the parts, leg by leg.
    pub fn total(&self) -> [f64; LEGS] {
        std::array::from_fn(|i| {
            self.slider_inertia[i]
                + self.link_inertia[i]
                + self.platform[i]
                + self.gravity[i]
                + self.wrench[i]
                + self.slider_friction[i]
                + self.u_friction[i]
                + self.s_friction[i]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{PoseState, inverse_kinematics};

    /// The axisymmetric shortcut and the link-frame computation agree (the paper's link is
    /// axisymmetric, so the integration tests only ever take the shortcut).
    #[test]
    fn axisymmetric_momentum_rate_matches_link_frame_form() {
        let robot = Robot::paper();
        let state = PoseState {
            pose: [0.03, -0.02, robot.home()[2] + 0.01, 0.05, -0.04, 0.1],
            velocity: [0.3, -0.2, 0.1, 0.8, -0.5, 1.1],
            acceleration: [-2.0, 1.5, 0.7, 3.0, -4.0, 2.5],
        };
        for model in [LinkModel::Slender, LinkModel::Exact] {
            let kin = inverse_kinematics(&robot, &state, model).unwrap();
            for (leg, k) in robot.legs().iter().zip(&kin.legs) {
                assert!(leg.link_inertia_axisymmetric.is_some());
                let fast = link_momentum_rate(leg, k);
                let general = link_momentum_rate_general(&leg.link_inertia, k);
                assert!((fast - general).norm() <= 1e-12 * (1.0 + general.norm()), "{fast} vs {general}");
            }
        }
    }
}
