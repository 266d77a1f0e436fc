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
//! friction magnitudes are fixed; those depend on |N|, |F_A| and |F_B|, and are found by
//! fixed-point iteration ([`DynamicsOptions::friction_tolerance`]). Linearity gives the
//! contributions ([`force_contributions`]) exactly: they add up to the total.

use std::f64::consts::PI;

use nalgebra::Vector3;

use crate::kinematics::{Kinematics, LinkModel};
use crate::linalg::Lu6;
use crate::model::{LEGS, Robot};

/// Speeds (m/s or rad/s) at or below which sign() and unit() are zero: no Coulomb friction at
/// rest, and nothing divides by zero.
pub const REST_SPEED: f64 = 1e-12;
/// Default tolerance of the friction fixed point: the iteration stops when no |F_A|, |F_B| or
/// |N| moved by more than this (N) in the last step.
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
    /// The friction fixed point did not settle.
    #[error(
        "friction fixed point did not converge in {iterations} iterations (last change {change:.3e} N > tolerance {tolerance:.1e} N)"
    )]
    FrictionNotConverged {
        /// Iterations taken.
        iterations: u32,
        /// Last change (N).
        change: f64,
        /// Tolerance (N).
        tolerance: f64,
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
    /// Fixed-point iterations taken (0 without Coulomb friction).
    pub iterations: u32,
    /// Last change of the iteration (N).
    pub change: f64,
}

/// The answer of the inverse dynamics at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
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

struct Response {
    force: [f64; LEGS],
    f_a: [Vector3<f64>; LEGS],
    f_b: [Vector3<f64>; LEGS],
    u_moment: [Vector3<f64>; LEGS],
}

impl Geometry {
    fn new(robot: &Robot, kin: &Kinematics) -> Result<Self, DynamicsError> {
        let n = kin.legs.map(|l| l.n);
        let gb = std::array::from_fn(|i| kin.legs[i].b.pos - kin.g.pos);
        let c_scaled = std::array::from_fn(|i| match kin.link_model {
            LinkModel::Slender => n[i],
            LinkModel::Exact => {
                // c ∝ alpha x beta ∝ n - (n·alpha) alpha, and n·(n - p alpha) = 1 - p².
                let alpha = robot.legs()[i].u_axis;
                let p = n[i].dot(&alpha);
                (n[i] - p * alpha) / (1.0 - p * p)
            }
        });
        let mut t1 = [[0.0; 6]; 6];
        for i in 0..LEGS {
            let m = gb[i].cross(&n[i]);
            for c in 0..3 {
                t1[c][i] = n[i][c];
                t1[3 + c][i] = m[c];
            }
        }
        let lu = Lu6::factor(t1).map_err(|s| DynamicsError::Singular { relative_pivot: s.relative_pivot })?;
        Ok(Self { n, c_scaled, gb, lu })
    }

    /// The linear map from sources to forces (Eqs. 23-29).
    #[inline]
    fn respond(&self, robot: &Robot, src: &Sources) -> Response {
        let mut f_perp = [Vector3::zeros(); LEGS];
        let mut u_moment = [Vector3::zeros(); LEGS];
        let mut tf = src.tf;
        let mut tm = src.tm;
        for i in 0..LEGS {
            let leg = &robot.legs()[i];
            let n = &self.n[i];
            let w = src.h[i] + (0.5 * leg.link_length) * n.cross(&src.q[i]);
            let m_a = n.dot(&w) * self.c_scaled[i];
            let fp = -n.cross(&(w - m_a)) / leg.link_length;
            tf -= fp;
            tm -= self.gb[i].cross(&fp) + src.fp[i];
            f_perp[i] = fp;
            u_moment[i] = m_a;
        }
        let s = self.lu.solve(&[tf.x, tf.y, tf.z, tm.x, tm.y, tm.z]);
        let mut force = [0.0; LEGS];
        let mut f_a = [Vector3::zeros(); LEGS];
        let mut f_b = [Vector3::zeros(); LEGS];
        for i in 0..LEGS {
            f_b[i] = f_perp[i] + s[i] * self.n[i];
            f_a[i] = src.q[i] - f_b[i];
            force[i] = src.s[i] + robot.legs()[i].rail_axis.dot(&f_a[i]);
        }
        Response { force, f_a, f_b, u_moment }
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
/// with I_l = R_l I'_l R_lᵀ (Eq. 14), computed in the link frame.
#[inline]
fn link_momentum_rate(
    kin_leg: &crate::kinematics::LegMotion,
    inertia: &nalgebra::Matrix3<f64>,
) -> Vector3<f64> {
    let rl = &kin_leg.link_frame;
    let w = rl.tr_mul(&kin_leg.omega);
    let wd = rl.tr_mul(&kin_leg.omega_dot);
    let iw = inertia * w;
    rl * (inertia * wd + w.cross(&iw))
}

/// The source terms that do not depend on friction, split into groups in the order of
/// [`Contributions`]' fields (slider inertia, link inertia, platform, gravity, wrench).
fn motion_sources(robot: &Robot, kin: &Kinematics, opts: &DynamicsOptions) -> [Sources; 5] {
    let g = robot.gravity();
    let plat = robot.platform();
    let mut groups = [Sources::default(); 5];
    let [slider, link, platform, gravity, wrench] = &mut groups;
    for (i, leg) in robot.legs().iter().enumerate() {
        let k = &kin.legs[i];
        slider.s[i] = leg.slider_mass * k.lambda_ddot;
        if opts.link_inertia {
            link.q[i] = leg.link_mass * k.p_ddot;
            link.h[i] = link_momentum_rate(k, &leg.link_inertia);
        }
        gravity.s[i] = -leg.slider_mass * leg.rail_axis.dot(g);
        gravity.q[i] = -leg.link_mass * g;
    }
    let r = &kin.platform.r;
    let w = &kin.platform.omega;
    let i_world = r * plat.inertia * r.transpose();
    platform.tf = -plat.mass * kin.g.acc;
    platform.tm = -(i_world * kin.platform.omega_dot + w.cross(&(i_world * w)));
    gravity.tf = plat.mass * g;
    // GC = C - G = -R CG'.
    let gc = -kin.g.rel;
    wrench.tf = opts.wrench.force;
    wrench.tm = opts.wrench.moment + gc.cross(&opts.wrench.force);
    groups
}

fn sum_sources(groups: &[Sources]) -> Sources {
    let mut t = Sources::default();
    for g in groups {
        for i in 0..LEGS {
            t.q[i] += g.q[i];
            t.h[i] += g.h[i];
            t.fp[i] += g.fp[i];
            t.s[i] += g.s[i];
        }
        t.tf += g.tf;
        t.tm += g.tm;
    }
    t
}

/// Friction sources of the three groups (slider, universal, spherical) for given reaction
/// magnitudes.
fn friction_sources(
    robot: &Robot,
    kin: &Kinematics,
    mag_a: &[f64; LEGS],
    mag_b: &[f64; LEGS],
    mag_n: &[f64; LEGS],
) -> (FrictionTerms, [Sources; 3]) {
    let fr = robot.friction();
    let screw = 2.0 * PI * fr.screw_torque / fr.screw_lead;
    let mut terms = FrictionTerms::default();
    let mut groups = [Sources::default(); 3];
    for i in 0..LEGS {
        let k = &kin.legs[i];
        let fs =
            -fr.slider_viscous * k.lambda_dot - (fr.slider_coulomb * mag_n[i] + screw) * sign(k.lambda_dot);
        let rel = k.omega - kin.platform.omega;
        let fu = -fr.u_viscous * k.omega - fr.u_coulomb * mag_a[i] * unit(&k.omega);
        let fp = -fr.s_viscous * rel - fr.s_coulomb * mag_b[i] * unit(&rel);
        terms.slider[i] = fs;
        terms.u_joint[i] = fu;
        terms.s_joint[i] = fp;
        groups[0].s[i] = -fs;
        groups[1].h[i] = -fu;
        groups[2].h[i] = -fp;
        groups[2].fp[i] = fp;
    }
    (terms, groups)
}

fn normal_force(robot: &Robot, f_a: &[Vector3<f64>; LEGS]) -> [Vector3<f64>; LEGS] {
    std::array::from_fn(|i| {
        let leg = &robot.legs()[i];
        let v = f_a[i] - leg.slider_mass * robot.gravity();
        v - leg.rail_axis * leg.rail_axis.dot(&v)
    })
}

fn add_response(a: &mut Response, b: &Response) {
    for i in 0..LEGS {
        a.force[i] += b.force[i];
        a.f_a[i] += b.f_a[i];
        a.f_b[i] += b.f_b[i];
        a.u_moment[i] += b.u_moment[i];
    }
}

/// Inverse dynamics at one instant: the actuator forces and joint reactions that produce the
/// motion `kin` (from [`crate::kinematics::inverse_kinematics`]) under `opts`.
pub fn inverse_dynamics(
    robot: &Robot,
    kin: &Kinematics,
    opts: &DynamicsOptions,
) -> Result<Dynamics, DynamicsError> {
    for (field, v) in [("wrench.force", &opts.wrench.force), ("wrench.moment", &opts.wrench.moment)] {
        if !v.iter().all(|x| x.is_finite()) {
            return Err(DynamicsError::NotFinite { field });
        }
    }
    let geo = Geometry::new(robot, kin)?;
    let base = geo.respond(robot, &sum_sources(&motion_sources(robot, kin, opts)));
    if !opts.friction {
        let normal = normal_force(robot, &base.f_a);
        return Ok(Dynamics {
            force: base.force,
            f_a: base.f_a,
            f_b: base.f_b,
            normal,
            u_moment: base.u_moment,
            friction: FrictionTerms::default(),
        });
    }
    // Fixed point on the reaction magnitudes the Coulomb terms depend on: evaluate the friction
    // for the current magnitudes, solve, and repeat until the magnitudes settle. The forces
    // returned are exactly the response to the friction returned; their magnitudes differ from
    // the ones the friction was evaluated with by at most the tolerance. (The slider's friction
    // acts along its rail and so does not feed back; |N| is iterated so that f_s uses the final N.)
    let fr = robot.friction();
    let coulomb = fr.u_coulomb > 0.0 || fr.s_coulomb > 0.0 || fr.slider_coulomb > 0.0;
    let mut mags = [[0.0; LEGS]; 3];
    let mut iterations = 0;
    loop {
        iterations += 1;
        let (terms, groups) = friction_sources(robot, kin, &mags[0], &mags[1], &mags[2]);
        let mut total = geo.respond(robot, &sum_sources(&groups));
        add_response(&mut total, &base);
        let normal = normal_force(robot, &total.f_a);
        let mut change = 0.0_f64;
        for i in 0..LEGS {
            let now = [total.f_a[i].norm(), total.f_b[i].norm(), normal[i].norm()];
            for (m, v) in mags.iter_mut().zip(now) {
                change = change.max((v - m[i]).abs());
                m[i] = v;
            }
        }
        let tolerance = opts.friction_tolerance;
        if !change.is_finite()
            || (coulomb && change > tolerance && iterations >= opts.friction_max_iterations)
        {
            return Err(DynamicsError::FrictionNotConverged { iterations, change, tolerance });
        }
        if !coulomb || change <= tolerance {
            return Ok(Dynamics {
                force: total.force,
                f_a: total.f_a,
                f_b: total.f_b,
                normal,
                u_moment: total.u_moment,
                friction: FrictionTerms { iterations, change: if coulomb { change } else { 0.0 }, ..terms },
            });
        }
    }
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
    let motion = motion_sources(robot, kin, opts);
    let f = &dynamics.friction;
    let mut fric = [Sources::default(); 3];
    for i in 0..LEGS {
        fric[0].s[i] = -f.slider[i];
        fric[1].h[i] = -f.u_joint[i];
        fric[2].h[i] = -f.s_joint[i];
        fric[2].fp[i] = f.s_joint[i];
    }
    let part = |s: &Sources| geo.respond(robot, s).force;
    Ok(Contributions {
        slider_inertia: part(&motion[0]),
        link_inertia: part(&motion[1]),
        platform: part(&motion[2]),
        gravity: part(&motion[3]),
        wrench: part(&motion[4]),
        slider_friction: part(&fric[0]),
        u_friction: part(&fric[1]),
        s_friction: part(&fric[2]),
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
