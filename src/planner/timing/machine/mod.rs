//! Machine timing: the time-optimal speed along a fixed path under the machine's own limits.
//!
//! Along a path `q(s)` ([`PathGeom`]) moving at `ṡ`, `s̈` (with `x = ṡ²`, `u = s̈`):
//!
//! ```text
//! q̇ = q' ṡ,   q̈ = q' u + q'' x,   λ̇ᵢ = λ'ᵢ ṡ,   λ̈ᵢ = λ'ᵢ u + λ''ᵢ x,
//! τᵢ = Aᵢ u + Bᵢ x + Cᵢ + Φᵢ
//! ```
//!
//! The decomposition of the actuator force is exact without friction: the Newton-Euler
//! inverse dynamics is affine in the accelerations and quadratic in the velocities, so three
//! evaluations per grid point give its coefficients, `C = τ(q, 0, 0)` (gravity, payload,
//! wrench), `A = τ(q, 0, q') − C` and `B = τ(q, q', q'') − C` (friction off); `λ'` and `λ''` are
//! the slider accelerations of the same two states. `Φ` is the joint friction (Coulomb terms
//! that depend on the reaction magnitudes, viscous terms ∝ ṡ): it is not affine in (u, x), so it
//! enters linearised on the previous profile (linearise, solve, verify, repeat): at each end of
//! each interval `Φᵢ ≈ cᵢ + duᵢ u + dxᵢ x` (`Lin`), from the full inverse dynamics at the
//! profile's (x, u), at the opposite `u` (a secant across both signs of the path acceleration:
//! a switch of the profile that moves by an interval puts braking where accelerating was) and
//! at 95% of x. A slider's Coulomb force jumps where it reverses (`λ'ᵢ = 0`): knots sit at
//! those reversals and each side's friction is evaluated just inside its own interval.
//!
//! Constraints (each limit lowered by [`MARGIN`]; the feed is not):
//! `|λ'ᵢ| ṡ ≤ v`, `|λ'ᵢ u + λ''ᵢ x| ≤ a`, `|τᵢ| ≤ F`, `|C'| ṡ ≤ feed`, and any per-coordinate
//! `|q'_k| ṡ ≤ v_k`, `|q'_k u + q''_k x| ≤ a_k`. They are imposed at both ends of every grid
//! interval ([`super::reachability`], first-order interpolation) and the profile is solved by
//! TOPP-RA.
//!
//! **Rounds.** After each solve the full model (friction included) is evaluated at both ends
//! and the middle of every interval of the new profile. The friction linearisations are
//! replaced by new ones made on it; an interval whose middle comes within half the margin of a
//! limit is split in two, and an interval inside which the profile switches (from a limited
//! acceleration to a cruise or a braking, or back) is split where the switch is
//! (`switch_point`: where the neighbours' acceleration arcs meet; exact when the rows do not
//! change along the interval), or halved while it lasts more than [`SWITCH_TIME`] when that
//! point is not found. An interval beside a step of the speed cap (a feed change at a segment
//! junction) that follows the cap with x linear in s, well below the cap inside it, is split
//! where the limits' acceleration from its low end reaches the cap (else halved). The profile is accepted when nothing is split, every end and middle
//! keeps a quarter of the margin with the full model, and the linearised friction it was solved
//! with is within a quarter of the force margin of the friction found on it: the limits then
//! hold on the grid, at the middles and, by the smoothness of the rows on a fine grid, between
//! them (the plan's own checks confirm it at every sample and refine around every peak). At
//! most [`MAX_ROUNDS`] rounds; a profile not accepted by then is returned as it is, and the
//! planner's slow-down fallback stretches it if it breaks a limit at a sample.
//!
//! **Grid.** Knots at segment junctions and, with friction, at slider reversals; intervals of
//! at most [`GRID_STEP`] of pose-space length and [`GRID_TURN`] of tangent turning, at least
//! [`MIN_INTERVALS`] per segment; then the splits of the rounds.

#![allow(clippy::needless_range_loop)] // index arithmetic over the six legs is the clearest form here

use crate::dynamics::{Dynamics, DynamicsError, DynamicsOptions, LockedJoint};
use crate::kinematics::{IkError, Kinematics, LinkModel, PoseState};
use crate::model::{LEGS, Pose, Robot};

use super::super::geometry::{Derivs, PathGeom};
use super::super::profile::Limit;
use super::super::types::{Binding, LimitSource, LocalPhases, PathLimits, PhaseKind};
use super::Hint;
use super::reachability::{self, Active, Infeasible, Problem, Row, SetBound};

mod finish;
use finish::{Switch, finish, infeasible, switch_point, u_range};

/// Fraction by which the slider, force and coordinate limits are lowered for the solve: room
/// for the change of friction between rounds and for the rows between grid points.
pub const MARGIN: f64 = 3e-3;
/// Largest pose-space length (m, rad) of one initial grid interval.
pub const GRID_STEP: f64 = 5e-3;
/// Largest turning (rad) of the path's tangent over one initial grid interval.
pub const GRID_TURN: f64 = 0.02;
/// Fewest intervals per segment.
pub const MIN_INTERVALS: usize = 8;
/// Largest number of linearise-solve-verify rounds.
pub const MAX_ROUNDS: usize = 8;
/// Intervals at a switch of the profile that `switch_point` cannot locate are halved while
/// they last longer than this (s).
pub const SWITCH_TIME: f64 = 2e-3;
/// Largest number of grid intervals of one piece (splitting stops there).
pub const MAX_INTERVALS: usize = 200_000;
/// Step of the friction's secant in the path acceleration, as a fraction of the path
/// acceleration at which the fastest slider reaches its acceleration limit ([`Lin`]).
const DU_STEP: f64 = 0.1;
/// Step of the friction's secant in the squared speed, as a fraction of it.
const DX_STEP: f64 = 0.05;
/// How far inside an interval (fraction of an initial interval) the friction of an end at a
/// slider reversal is evaluated.
const REVERSAL_NUDGE: f64 = 1e-6;
/// Slider speed (m/s) at which the friction of a point at rest is evaluated: Coulomb friction
/// acts as soon as the motion starts, so a point at rest is judged by its first motion.
const CREEP_SPEED: f64 = 1e-6;

/// The model of the dynamics used by machine timing.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineModel {
    /// Link model of the kinematics and dynamics.
    pub link_model: LinkModel,
    /// What the dynamics includes (friction, link inertia, wrench, friction tolerance).
    pub dynamics: DynamicsOptions,
    /// Asked every [`CANCEL_EVERY`] model evaluations: a tripped token stops the timing with
    /// an error that says so.
    pub cancel: crate::cancel::Cancel,
}

/// Model evaluations (a few inverse-dynamics calls each, some µs) between two questions to the
/// cancellation token.
pub const CANCEL_EVERY: u32 = 64;

/// Why a path cannot be timed.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingError {
    /// Path parameter where it happens, as a fraction of the piece (0..1).
    pub fraction: f64,
    /// Pose there.
    pub pose: Pose,
    /// What is wrong.
    pub reason: String,
    /// When the joints lock under friction there: the fraction of the Coulomb coefficients up
    /// to which a consistent friction exists, and the joints involved.
    pub locked: Option<(f64, Vec<LockedJoint>)>,
}

/// What a constraint row or cap stands for (its tag: kind << 8 | index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
enum Kind {
    SliderVelocity = 1,
    SliderAcceleration = 2,
    Force = 3,
    CoordinateVelocity = 4,
    CoordinateAcceleration = 5,
    Feed = 6,
}

const fn tag(kind: Kind, index: usize) -> u32 {
    ((kind as u32) << 8) | index as u32
}

fn binding(tag: u32) -> Option<Binding> {
    let i = (tag & 0xff) as usize;
    let (source, limit) = match tag >> 8 {
        1 => (LimitSource::Slider(i), Limit::Velocity),
        2 => (LimitSource::Slider(i), Limit::Acceleration),
        3 => (LimitSource::Slider(i), Limit::Force),
        4 => (LimitSource::Coordinate(i), Limit::Velocity),
        5 => (LimitSource::Coordinate(i), Limit::Acceleration),
        6 => (LimitSource::Feed, Limit::Velocity),
        _ => return None,
    };
    Some(Binding { source, limit })
}

/// The rows' coefficients at one grid point, for one segment.
#[derive(Debug, Clone, Copy)]
struct Point {
    s: f64,
    d: Derivs,
    /// λ', λ''.
    lam1: [f64; LEGS],
    lam2: [f64; LEGS],
    /// τ = A u + B x + C without friction.
    a: [f64; LEGS],
    b: [f64; LEGS],
    c: [f64; LEGS],
    /// |C'| (the tool point's speed per unit ṡ).
    dc: f64,
    /// The feed on this point's segment.
    feed: Option<f64>,
}

/// One grid interval: its segment, its two ends and their friction offsets, and its middle
/// (the rows there do not change between rounds: computed once, when first checked).
#[derive(Debug, Clone, Copy)]
struct Interval {
    seg: usize,
    a: Point,
    b: Point,
    fa: Lin,
    fb: Lin,
    mid: Option<Point>,
    /// Where the friction of an end is evaluated when not at the end itself: just inside the
    /// interval at a slider reversal ([`REVERSAL_NUDGE`]), so that each side of the reversal
    /// is judged with its own sign of the Coulomb force.
    ea: Option<Point>,
    eb: Option<Point>,
}

/// The friction offset of one grid point linearised in the path acceleration and the squared
/// speed, `Φᵢ ≈ cᵢ + duᵢ u + dxᵢ x` (zero without friction).
#[derive(Debug, Clone, Copy, Default)]
struct Lin {
    c: [f64; LEGS],
    du: [f64; LEGS],
    dx: [f64; LEGS],
}

impl Lin {
    #[inline]
    fn at(&self, i: usize, x: f64, u: f64) -> f64 {
        self.c[i] + self.du[i] * u + self.dx[i] * x
    }

    /// The largest difference between the friction `f` found at (x, u) and this prediction.
    fn error(&self, f: &[f64; LEGS], x: f64, u: f64) -> f64 {
        (0..LEGS).fold(0.0, |m, i| m.max((f[i] - self.at(i, x, u)).abs()))
    }
}

/// Evaluates the model along one path.
struct Model<'a> {
    robot: &'a Robot,
    geom: &'a PathGeom,
    model: &'a MachineModel,
    no_friction: DynamicsOptions,
    kin: Kinematics,
    dynamics: Dynamics,
    /// The path's feed (a blended chain's segments have their own).
    feed: Option<f64>,
    /// Evaluations since the cancellation token was last asked.
    ticks: u32,
}

/// The full model at one state: slider velocity, acceleration and force.
struct Loads {
    lambda_dot: [f64; LEGS],
    lambda_ddot: [f64; LEGS],
    force: [f64; LEGS],
}

impl<'a> Model<'a> {
    fn new(robot: &'a Robot, geom: &'a PathGeom, model: &'a MachineModel, feed: Option<f64>) -> Self {
        let no_friction = DynamicsOptions { friction: false, ..model.dynamics };
        Self {
            robot,
            geom,
            model,
            no_friction,
            kin: Kinematics::default(),
            dynamics: Dynamics::default(),
            feed,
            ticks: 0,
        }
    }

    /// Counts one model evaluation; every [`CANCEL_EVERY`], the cancellation token's verdict.
    fn tick(&mut self, s: f64, seg: usize) -> Result<(), TimingError> {
        self.ticks += 1;
        if self.ticks >= CANCEL_EVERY {
            self.ticks = 0;
            if let Err(c) = self.model.cancel.check() {
                return Err(self.error(s, seg, c.to_string()));
            }
        }
        Ok(())
    }

    fn error(&self, s: f64, seg: usize, reason: String) -> TimingError {
        error_at(self.geom, s, seg, reason)
    }

    /// τ and λ̈ without friction at pose q with velocity v and acceleration w.
    fn no_friction(
        &mut self,
        q: &Pose,
        v: &Pose,
        w: &Pose,
        s: f64,
        seg: usize,
    ) -> Result<([f64; LEGS], [f64; LEGS]), TimingError> {
        let st = PoseState { pose: *q, velocity: *v, acceleration: *w };
        let geom = self.geom;
        self.kin.update(self.robot, &st, self.model.link_model).map_err(ik_err(geom, s, seg))?;
        self.dynamics.update(self.robot, &self.kin, &self.no_friction).map_err(dyn_err(geom, s, seg))?;
        Ok((self.dynamics.force, self.kin.lambda_ddot()))
    }

    fn point(&mut self, seg: usize, s: f64) -> Result<Point, TimingError> {
        self.tick(s, seg)?;
        let d = self.geom.derivs(seg, s);
        let zero = [0.0; 6];
        let (c, _) = self.no_friction(&d.0, &zero, &zero, s, seg)?;
        let (fa, lam1) = self.no_friction(&d.0, &zero, &d.1, s, seg)?;
        let (fb, lam2) = self.no_friction(&d.0, &d.1, &d.2, s, seg)?;
        let a = core::array::from_fn(|i| fa[i] - c[i]);
        let b = core::array::from_fn(|i| fb[i] - c[i]);
        let dc = (d.1[0] * d.1[0] + d.1[1] * d.1[1] + d.1[2] * d.1[2]).sqrt();
        Ok(Point { s, d, lam1, lam2, a, b, c, dc, feed: self.geom.segment_feed(seg, self.feed) })
    }

    /// The full model (friction included) at a point moving with (x, u).
    fn full(&mut self, seg: usize, p: &Point, x: f64, u: f64) -> Result<Loads, TimingError> {
        let sd = x.max(0.0).sqrt();
        let st = PoseState {
            pose: p.d.0,
            velocity: core::array::from_fn(|k| p.d.1[k] * sd),
            acceleration: core::array::from_fn(|k| p.d.1[k] * u + p.d.2[k] * x),
        };
        let geom = self.geom;
        self.kin.update(self.robot, &st, self.model.link_model).map_err(ik_err(geom, p.s, seg))?;
        self.dynamics.update(self.robot, &self.kin, &self.model.dynamics).map_err(dyn_err(geom, p.s, seg))?;
        Ok(Loads {
            lambda_dot: self.kin.lambda_dot(),
            lambda_ddot: self.kin.lambda_ddot(),
            force: self.dynamics.force,
        })
    }

    /// The friction offset Φ = τ_full − (A u + B x + C) at a point moving with (x, u); a point
    /// at rest is judged at a creeping speed (Coulomb friction acts as soon as it moves).
    fn friction(
        &mut self,
        seg: usize,
        p: &Point,
        x: f64,
        u: f64,
    ) -> Result<([f64; LEGS], Loads), TimingError> {
        self.tick(p.s, seg)?;
        if !self.model.dynamics.friction {
            let l = self.full(seg, p, x, u)?;
            return Ok(([0.0; LEGS], l));
        }
        let lmax = p.lam1.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let creep = if lmax > 0.0 { (CREEP_SPEED / lmax).powi(2) } else { 0.0 };
        let xe = x.max(creep);
        let l = self.full(seg, p, xe, u)?;
        let f = core::array::from_fn(|i| l.force[i] - (p.a[i] * u + p.b[i] * xe + p.c[i]));
        Ok((f, l))
    }

    /// λ'ᵢ at parameter s (kinematics only).
    fn lam1(&mut self, seg: usize, s: f64, i: usize) -> Result<f64, TimingError> {
        let d = self.geom.derivs(seg, s);
        let st = PoseState { pose: d.0, velocity: d.1, acceleration: [0.0; 6] };
        let geom = self.geom;
        self.kin.update(self.robot, &st, self.model.link_model).map_err(ik_err(geom, s, seg))?;
        Ok(self.kin.lambda_dot()[i])
    }

    /// The first slider reversal strictly between two points of a segment (a λ'ᵢ of opposite
    /// signs at the two; only with friction, where it matters): its parameter, by the Illinois
    /// method on λ'ᵢ.
    fn reversal(&mut self, seg: usize, a: &Point, b: &Point) -> Result<Option<f64>, TimingError> {
        if !self.model.dynamics.friction {
            return Ok(None);
        }
        let mut first: Option<f64> = None;
        for i in 0..LEGS {
            let (mut s0, mut f0, mut s1, mut f1) = (a.s, a.lam1[i], b.s, b.lam1[i]);
            if !(f0 * f1 < 0.0) {
                continue;
            }
            let (mut side, mut r) = (0, s0);
            for _ in 0..60 {
                r = (s0 * f1 - s1 * f0) / (f1 - f0);
                if !(r > s0 && r < s1) || s1 - s0 <= 1e-12 * (b.s - a.s) {
                    break;
                }
                let f = self.lam1(seg, r, i)?;
                if f == 0.0 {
                    break;
                }
                if f * f1 < 0.0 {
                    (s0, f0) = (r, f);
                    if side == -1 {
                        f1 *= 0.5;
                    }
                    side = -1;
                } else {
                    (s1, f1) = (r, f);
                    if side == 1 {
                        f0 *= 0.5;
                    }
                    side = 1;
                }
            }
            if r > a.s && r < b.s && first.is_none_or(|f| r < f) {
                first = Some(r);
            }
        }
        Ok(first)
    }

    /// The friction offset at (x, u) and its linearisation there ([`Lin`]): secants over a
    /// step of [`DU_STEP`] of the path acceleration that the slider acceleration limit allows
    /// (towards the other sign of `u`) and of [`DX_STEP`] of `x`. The offset is the friction
    /// of reaction magnitudes that are norms of affine functions of (u, x), so it is nearly
    /// affine: the rows stay right when a round moves a switch of the profile (where `u`
    /// jumps from accelerating to braking) and the rounds converge like Newton's method.
    fn linearised(
        &mut self,
        seg: usize,
        p: &Point,
        x: f64,
        u: f64,
        lim: &PathLimits,
    ) -> Result<(Lin, [f64; LEGS], Loads), TimingError> {
        let (f, l) = self.friction(seg, p, x, u)?;
        if !self.model.dynamics.friction {
            return Ok((Lin::default(), f, l));
        }
        let lmax = p.lam1.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let mut lin = Lin { c: f, ..Lin::default() };
        if lmax > 0.0 {
            let du = -(DU_STEP * (lim.slider_acceleration / lmax)).max(2.0 * u.abs())
                * if u > 0.0 { 1.0 } else { -1.0 };
            let (f1, _) = self.friction(seg, p, x, u + du)?;
            for i in 0..LEGS {
                lin.du[i] = (f1[i] - f[i]) / du;
            }
        }
        if DX_STEP > 0.0 && x > 0.0 {
            let dx = -DX_STEP * x;
            let (f2, _) = self.friction(seg, p, x + dx, u)?;
            for i in 0..LEGS {
                lin.dx[i] = (f2[i] - f[i]) / dx;
            }
        }
        for i in 0..LEGS {
            lin.c[i] = f[i] - lin.du[i] * u - lin.dx[i] * x;
        }
        Ok((lin, f, l))
    }
}

fn error_at(geom: &PathGeom, s: f64, seg: usize, reason: String) -> TimingError {
    let len = geom.length();
    TimingError { fraction: (s / len).clamp(0.0, 1.0), pose: geom.derivs(seg, s).0, reason, locked: None }
}

fn ik_err(geom: &PathGeom, s: f64, seg: usize) -> impl Fn(IkError) -> TimingError + '_ {
    move |e| error_at(geom, s, seg, format!("the path leaves the workspace: {e}"))
}

fn dyn_err(geom: &PathGeom, s: f64, seg: usize) -> impl Fn(DynamicsError) -> TimingError + '_ {
    move |e| {
        let mut err = error_at(geom, s, seg, format!("the inverse dynamics has no answer: {e}"));
        if let DynamicsError::SelfLocking { scale, joints } = e {
            err.locked = Some((scale, joints));
        }
        err
    }
}

/// Limits of one solve, margins applied.
struct Bounds {
    v: f64,
    a: f64,
    f: f64,
    cv: [f64; 6],
    ca: [f64; 6],
}

impl Bounds {
    fn new(lim: &PathLimits, factor: f64) -> Self {
        Self {
            v: lim.slider_velocity * factor,
            a: lim.slider_acceleration * factor,
            f: lim.slider_force * factor,
            cv: core::array::from_fn(|k| lim.velocity[k] * factor),
            ca: core::array::from_fn(|k| lim.acceleration[k] * factor),
        }
    }

    /// The cap of x at a point and its tag.
    fn cap(&self, p: &Point) -> (f64, u32) {
        let (mut cap, mut t) = (f64::INFINITY, 0);
        let mut offer = |value: f64, tg: u32| {
            if value < cap {
                (cap, t) = (value, tg);
            }
        };
        for i in 0..LEGS {
            let l = p.lam1[i].abs();
            if l > 0.0 {
                offer((self.v / l).powi(2), tag(Kind::SliderVelocity, i));
            }
        }
        if let Some(f) = p.feed
            && p.dc > 0.0
        {
            offer((f / p.dc).powi(2), tag(Kind::Feed, 0));
        }
        for k in 0..6 {
            let d = p.d.1[k].abs();
            if d > 0.0 && self.cv[k].is_finite() {
                offer((self.cv[k] / d).powi(2), tag(Kind::CoordinateVelocity, k));
            }
        }
        (cap, t)
    }

    /// The rows of an interval.
    fn rows(&self, iv: &Interval, out: &mut Vec<Row>) {
        let two_d = 2.0 * (iv.b.s - iv.a.s);
        for (p, f, k2) in [(&iv.a, &iv.fa, 0.0), (&iv.b, &iv.fb, two_d)] {
            for i in 0..LEGS {
                out.push(Row {
                    p: p.lam1[i] + k2 * p.lam2[i],
                    q: p.lam2[i],
                    lo: -self.a,
                    hi: self.a,
                    tag: tag(Kind::SliderAcceleration, i),
                });
                let (pa, pb) = (p.a[i] + f.du[i], p.b[i] + f.dx[i]);
                let off = p.c[i] + f.c[i];
                out.push(Row {
                    p: pa + k2 * pb,
                    q: pb,
                    lo: -self.f - off,
                    hi: self.f - off,
                    tag: tag(Kind::Force, i),
                });
            }
            for k in 0..6 {
                if self.ca[k].is_finite() {
                    out.push(Row {
                        p: p.d.1[k] + k2 * p.d.2[k],
                        q: p.d.2[k],
                        lo: -self.ca[k],
                        hi: self.ca[k],
                        tag: tag(Kind::CoordinateAcceleration, k),
                    });
                }
            }
        }
    }
}

/// The largest load (value over limit, unmargined) of the full model's answer at a state.
fn load(l: &Loads, p: &Point, sd: f64, lim: &PathLimits) -> f64 {
    let mut m = 0.0_f64;
    for i in 0..LEGS {
        m = m.max(l.lambda_dot[i].abs() / lim.slider_velocity);
        m = m.max(l.lambda_ddot[i].abs() / lim.slider_acceleration);
        m = m.max(l.force[i].abs() / lim.slider_force);
    }
    for k in 0..6 {
        if lim.velocity[k].is_finite() {
            m = m.max((p.d.1[k] * sd).abs() / lim.velocity[k]);
        }
    }
    m
}

/// The coordinate accelerations' load (not part of [`Loads`]).
fn coord_load(p: &Point, x: f64, u: f64, lim: &PathLimits) -> f64 {
    (0..6)
        .filter(|&k| lim.acceleration[k].is_finite())
        .map(|k| (p.d.1[k] * u + p.d.2[k] * x).abs() / lim.acceleration[k])
        .fold(0.0, f64::max)
}

/// The timed path: constant s̈ on each grid interval.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineTiming {
    grid: Vec<f64>,
    seg: Vec<u32>,
    x: Vec<f64>,
    u: Vec<f64>,
    /// Start time of each interval, and the duration at the end.
    times: Vec<f64>,
    phases: LocalPhases,
    hint: Hint,
}

impl MachineTiming {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// Phases (piece-local time).
    pub fn phases(&self) -> LocalPhases {
        self.phases.clone()
    }

    /// Start time of every constant-s̈ grid interval and the duration at the end (piece-local,
    /// unscaled): where the path acceleration may jump.
    pub fn knots(&self) -> &[f64] {
        &self.times
    }

    /// Number of grid intervals.
    pub fn intervals(&self) -> usize {
        self.u.len()
    }

    /// `(s, ṡ, s̈, segment)` at piece time `tau`.
    #[inline]
    pub fn parameter(&self, tau: f64) -> (f64, f64, f64, usize) {
        let i = self.hint.locate(&self.times, tau);
        let dt = (tau - self.times[i]).max(0.0);
        let v0 = self.x[i].max(0.0).sqrt();
        let u = self.u[i];
        let s = (self.grid[i] + dt * (v0 + 0.5 * u * dt)).clamp(self.grid[i], self.grid[i + 1]);
        let v = (v0 + u * dt).max(0.0);
        (s, v, u, self.seg[i] as usize)
    }

    /// Pose state at piece time `tau` on `geom`.
    #[inline]
    pub fn state(&self, geom: &PathGeom, tau: f64) -> PoseState {
        if tau >= self.duration() {
            return PoseState::at_rest(geom.end_pose());
        }
        let (s, v, a, seg) = self.parameter(tau);
        geom.state(seg, s, v, a)
    }
}

/// The coefficients of machine timing's rows at one point of a path (friction off):
/// `λ̇ = λ' ṡ`, `λ̈ = λ' s̈ + λ'' ṡ²`, `τ = A s̈ + B ṡ² + C`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathRows {
    /// λ' (m per unit of the path parameter).
    pub lambda1: [f64; LEGS],
    /// λ''.
    pub lambda2: [f64; LEGS],
    /// A (N per unit of s̈).
    pub a: [f64; LEGS],
    /// B (N per unit of ṡ²).
    pub b: [f64; LEGS],
    /// C (N): gravity, payload and wrench at rest.
    pub c: [f64; LEGS],
}

/// [`PathRows`] at parameter `s` of segment `seg` of `geom`.
pub fn path_rows(
    robot: &Robot,
    geom: &PathGeom,
    seg: usize,
    s: f64,
    model: &MachineModel,
) -> Result<PathRows, TimingError> {
    let p = Model::new(robot, geom, model, None).point(seg, s)?;
    Ok(PathRows { lambda1: p.lam1, lambda2: p.lam2, a: p.a, b: p.b, c: p.c })
}

/// The initial grid: per segment, equal intervals.
fn initial_grid(geom: &PathGeom, model: &mut Model<'_>) -> Result<Vec<Interval>, TimingError> {
    let mut out = Vec::new();
    for seg in 0..geom.segment_count() {
        let (s0, s1) = geom.segment_range(seg);
        if !(s1 > s0) {
            continue;
        }
        let mid = geom.derivs(seg, 0.5 * (s0 + s1)).1;
        let speed = mid.iter().map(|v| v * v).sum::<f64>().sqrt();
        let len = speed * (s1 - s0);
        let n = ((len / GRID_STEP).ceil().max((geom.segment_turning(seg) / GRID_TURN).ceil()) as usize)
            .clamp(MIN_INTERVALS, MAX_INTERVALS);
        let mut prev = model.point(seg, s0)?;
        for k in 1..=n {
            let s = if k == n { s1 } else { s0 + (s1 - s0) * k as f64 / n as f64 };
            let p = model.point(seg, s)?;
            let mut ea = None;
            // Knots at the slider reversals inside (λ'ᵢ changes sign): a slider's Coulomb force
            // jumps there, so no interval may straddle one.
            while let Some(r) = model.reversal(seg, ea.as_ref().unwrap_or(&prev), &p)? {
                let h = (p.s - prev.s).min(r - prev.s).min(p.s - r);
                let nudge = REVERSAL_NUDGE * (s1 - s0) / n as f64;
                let knot = model.point(seg, r)?;
                let eb = Some(model.point(seg, r - nudge.min(0.5 * h))?);
                out.push(Interval {
                    seg,
                    a: prev,
                    b: knot,
                    fa: Lin::default(),
                    fb: Lin::default(),
                    mid: None,
                    ea,
                    eb,
                });
                ea = Some(model.point(seg, r + nudge.min(0.5 * h))?);
                prev = knot;
            }
            out.push(Interval {
                seg,
                a: prev,
                b: p,
                fa: Lin::default(),
                fb: Lin::default(),
                mid: None,
                ea,
                eb: None,
            });
            prev = p;
        }
    }
    Ok(out)
}

/// Times `geom` at rest at both ends under `lim` with `model`.
pub fn time_path(
    robot: &Robot,
    geom: &PathGeom,
    lim: &PathLimits,
    model: &MachineModel,
) -> Result<MachineTiming, TimingError> {
    let mut m = Model::new(robot, geom, model, lim.feed);
    let mut ivs = initial_grid(geom, &mut m)?;
    if ivs.is_empty() {
        return Err(m.error(0.0, 0, "the path has no length".into()));
    }
    // Holding the end poses at rest (gravity, payload and wrench alone) must be possible.
    let bounds = Bounds::new(lim, 1.0 - MARGIN);
    for (p, seg) in [(ivs[0].a, ivs[0].seg), (ivs[ivs.len() - 1].b, ivs[ivs.len() - 1].seg)] {
        for i in 0..LEGS {
            if !(p.c[i].abs() <= bounds.f) {
                return Err(m.error(
                    p.s,
                    seg,
                    format!(
                        "holding this pose at rest takes {:.1} N on leg {} (gravity, payload and wrench alone), over the force limit {} N",
                        p.c[i].abs(),
                        i + 1,
                        lim.slider_force
                    ),
                ));
            }
        }
    }
    let mut rows: Vec<Row> = Vec::new();
    // The last solution and the grid and segments it was solved on.
    let mut last: Option<(reachability::Solution, Vec<f64>, Vec<u32>)> = None;
    for _ in 0..MAX_ROUNDS {
        let n = ivs.len();
        let mut grid = Vec::with_capacity(n + 1);
        let mut cap = Vec::with_capacity(n + 1);
        let mut cap_tag = Vec::with_capacity(n + 1);
        let mut row_start = Vec::with_capacity(n + 1);
        rows.clear();
        for (k, iv) in ivs.iter().enumerate() {
            grid.push(iv.a.s);
            let (ca, ta) = bounds.cap(&iv.a);
            let (cb, tb) = if k > 0 { bounds.cap(&ivs[k - 1].b) } else { (f64::INFINITY, 0) };
            let (c, t) = if ca <= cb { (ca, ta) } else { (cb, tb) };
            cap.push(c);
            cap_tag.push(t);
            row_start.push(rows.len());
            bounds.rows(iv, &mut rows);
        }
        grid.push(ivs[n - 1].b.s);
        let (c, t) = bounds.cap(&ivs[n - 1].b);
        cap.push(c);
        cap_tag.push(t);
        row_start.push(rows.len());
        let pb = Problem {
            grid: &grid,
            rows: &rows,
            row_start: &row_start,
            cap: &cap,
            cap_tag: &cap_tag,
            x_start: 0.0,
            x_end: 0.0,
        };
        let sol = match reachability::solve(&pb) {
            Ok(sol) => sol,
            // A later round's friction offsets (evaluated on the previous profile, e.g. with
            // the Coulomb sign of a slider that reverses at a grid point) can leave no
            // admissible speed where the previous round had one: keep the previous profile
            // (the planner's checks verify it and stretch it if it breaks a limit).
            Err(_) if last.is_some() => break,
            Err(e) => return Err(infeasible(&m, &ivs, e, lim)),
        };
        // Verify with the full model at both ends and the middle of every interval; the new
        // friction offsets; the intervals to split.
        let dts = reachability::interval_times(&grid, &sol.x);
        let class = |k: usize| match sol.active[k] {
            Active::Row(_) => 0,
            Active::Follow(SetBound::Cap(_) | SetBound::Rows(_)) => 1,
            Active::Follow(_) => 2,
        };
        let mut worst = 0.0_f64;
        let mut change = 0.0_f64;
        let mut split = Vec::new();
        for (k, iv) in ivs.iter_mut().enumerate() {
            let (xa, xb, u) = (sol.x[k], sol.x[k + 1], sol.u[k]);
            let (fa, va, la) = m.linearised(iv.seg, iv.ea.as_ref().unwrap_or(&iv.a), xa, u, lim)?;
            let (fb, vb, lb) = m.linearised(iv.seg, iv.eb.as_ref().unwrap_or(&iv.b), xb, u, lim)?;
            worst = worst
                .max(load(&la, &iv.a, xa.sqrt(), lim))
                .max(load(&lb, &iv.b, xb.sqrt(), lim))
                .max(coord_load(&iv.a, xa, u, lim))
                .max(coord_load(&iv.b, xb, u, lim));
            // How far the rows the profile was solved with were from the friction found on it.
            change = change.max(iv.fa.error(&va, xa, u)).max(iv.fb.error(&vb, xb, u));
            iv.fa = fa;
            iv.fb = fb;
            let pm = match iv.mid {
                Some(p) => p,
                None => *iv.mid.insert(m.point(iv.seg, 0.5 * (iv.a.s + iv.b.s))?),
            };
            let xm = 0.5 * (xa + xb);
            let (_, lm) = m.friction(iv.seg, &pm, xm, u)?;
            let lm_load = load(&lm, &pm, xm.sqrt(), lim).max(coord_load(&pm, xm, u, lim));
            worst = worst.max(lm_load);
            // Split where the middle comes near a limit, and where the profile switches (from
            // a limited acceleration to a cruise or a braking, or back): the switch lies
            // somewhere inside, so halve the interval while it lasts more than SWITCH_TIME,
            // so that the constant s̈ of an interval does not smear the switch.
            let near = lm_load > 1.0 - 0.5 * MARGIN && iv.b.s - iv.a.s > 1e-9 * geom.length();
            // The first and the last interval start or end at rest: when the first already
            // cruises on a speed cap, or the last one follows a cruise, the start or the stop
            // happens inside it and is smeared too.
            let edge =
                (k == 0 && class(0) == 1) || (k + 1 == n && (class(k) == 1 || (k > 0 && class(k - 1) == 1)));
            // A cap that steps at a grid point (a feed change at a segment junction) leaves the
            // interval beside it following the cap with x linear in s, well below the cap
            // inside it, where the optimum accelerates or brakes at a limit: a switch too.
            let smeared = matches!(sol.active[k], Active::Follow(SetBound::Cap(_)))
                && xm < (1.0 - MARGIN) * bounds.cap(&pm).0;
            let switch =
                edge || (k > 0 && class(k - 1) != class(k)) || (k + 1 < n && class(k + 1) != class(k));
            if near {
                split.push((k, pm, xm, u));
            } else if smeared && dts[k] > SWITCH_TIME {
                // Where the limits' acceleration from the low end reaches the interval's cap.
                let (lo, hi) = u_range(&rows[row_start[k]..row_start[k + 1]], xa.min(xb));
                let cap = bounds.cap(&pm).0;
                let s =
                    if xa < xb { iv.a.s + (cap - xa) / (2.0 * hi) } else { iv.b.s + (cap - xb) / (2.0 * lo) };
                let eps = 1e-6 * (iv.b.s - iv.a.s);
                if s.is_finite() && s > iv.a.s + eps && s < iv.b.s - eps {
                    let p = m.point(iv.seg, s)?;
                    split.push((k, p, xa + 2.0 * u * (s - iv.a.s), u));
                } else {
                    split.push((k, pm, xm, u));
                }
            } else if switch {
                match switch_point(k, &grid, &sol) {
                    Switch::Resolved => {}
                    Switch::At(s) if dts[k] > SWITCH_TIME => {
                        let p = m.point(iv.seg, s)?;
                        split.push((k, p, xa + 2.0 * u * (s - iv.a.s), u));
                    }
                    Switch::At(_) => {}
                    Switch::Unknown if dts[k] > SWITCH_TIME => split.push((k, pm, xm, u)),
                    Switch::Unknown => {}
                }
            }
        }
        // Accepted when nothing is split, the full model keeps a quarter of the margin
        // everywhere checked, and the friction offsets the profile was solved with are those
        // of the profile (to a quarter of the force margin): then the binding limits are
        // reached, not only kept.
        let accepted =
            split.is_empty() && worst <= 1.0 - 0.25 * MARGIN && change <= 0.25 * MARGIN * lim.slider_force;
        let segs = ivs.iter().map(|iv| iv.seg as u32).collect();
        last = Some((sol, grid, segs));
        if accepted || ivs.len() + split.len() > MAX_INTERVALS {
            break;
        }
        // Split, in one pass (`split` holds each interval at most once, in order): inserting
        // one by one moved the tail every time, quadratic in the intervals (a fuzzed plan
        // with 200,000 of them took a minute).
        let mut next = Vec::with_capacity(ivs.len() + split.len());
        let mut split = split.into_iter().peekable();
        for (k, iv) in ivs.into_iter().enumerate() {
            match split.next_if(|s| s.0 == k) {
                Some((_, pm, xm, um)) => {
                    let (fm, _, _) = m.linearised(iv.seg, &pm, xm, um, lim)?;
                    next.push(Interval { b: pm, fb: fm, mid: None, eb: None, ..iv });
                    next.push(Interval { a: pm, fa: fm, mid: None, ea: None, ..iv });
                }
                None => next.push(iv),
            }
        }
        ivs = next;
    }
    let (sol, grid, seg) = last.expect("at least one round");
    Ok(finish(sol, grid, seg))
}
