//! Jerk-limited machine timing: a seven-phase (double-S) profile of the path parameter whose
//! speed, acceleration and jerk bounds keep the slider speed, acceleration, jerk and force
//! limits everywhere on the path.
//!
//! Along `q(s)` with `|ṡ| ≤ ω`, `|s̈| ≤ α`, `|s⃛| ≤ j` (the bounds of a double-S profile of
//! `s`), the slider rates
//!
//! ```text
//! λ̇ = λ' ṡ,   λ̈ = λ' s̈ + λ'' ṡ²,   λ⃛ = λ' s⃛ + 3 λ'' ṡ s̈ + λ''' ṡ³,
//! τ = A s̈ + B ṡ² + C + Φ
//! ```
//!
//! are bounded at every point by `|λ'| ω`, `|λ'| α + |λ''| ω²`,
//! `|λ'| j + 3 |λ''| ω α + |λ'''| ω³` and `|C| + |A| α + |B| ω² + |Φ|`. So for a speed bound ω
//! the largest admissible α and j follow pointwise in closed form (the smallest over a grid of
//! the path and the six legs), and ω is chosen by golden-section search on the profile's
//! duration, as for arcs ([`crate::planner::path`]). `λ'''` is a central difference of `λ''`;
//! the friction `Φ` is evaluated with the full inverse dynamics at the corners of the bounds
//! (`ṡ² ∈ {creep, ω²}`, `s̈ = ±α`) and the search repeated with it ([`FRICTION_PASSES`]). The
//! limits are lowered by [`MARGIN`], the grid is machine timing's.
//!
//! This is not time-optimal: one set of bounds holds for the whole piece (a long path is timed
//! at the bounds of its worst point), but it is smooth (continuous `s̈`, bounded `s⃛`) and keeps
//! every limit by construction; the planner's checks verify the forces at every sample.

#![allow(clippy::needless_range_loop)] // index arithmetic over the six legs is the clearest form here

use crate::dynamics::{Dynamics, DynamicsOptions};
use crate::kinematics::{Kinematics, PoseState};
use crate::model::{LEGS, Robot};

use super::super::geometry::PathGeom;
use super::super::profile::{AxisLimits, AxisProfile, Limit};
use super::super::types::{LimitSource, MinLimit, PathLimits, ProfileBindings};
use super::machine::{GRID_STEP, GRID_TURN, MARGIN, MIN_INTERVALS, MachineModel, TimingError, path_rows};

/// Passes of the search with the friction of the previous pass's bounds.
pub const FRICTION_PASSES: usize = 3;
/// Golden-section steps of the speed search.
const SEARCH_STEPS: usize = 80;
/// Relative step of the central difference of λ'' (fraction of the segment's length).
const DIFF_STEP: f64 = 1e-5;
/// Slider speed (m/s) at which the friction of the lowest speed is evaluated.
const CREEP_SPEED: f64 = 1e-6;

/// The rows at one grid point.
struct Point {
    seg: usize,
    s: f64,
    lam1: [f64; LEGS],
    lam2: [f64; LEGS],
    lam3: [f64; LEGS],
    a: [f64; LEGS],
    b: [f64; LEGS],
    c: [f64; LEGS],
    /// |Φ| bound per leg (friction), from the previous pass.
    phi: [f64; LEGS],
    /// |C'| and |q'_k|, |q''_k| of the coordinates.
    dc: f64,
    /// The feed of the point's segment (a blended chain's segments have their moves').
    feed: Option<f64>,
    d1: [f64; 6],
    d2: [f64; 6],
}

/// Limits lowered by the margin.
struct Bounds {
    v: f64,
    a: f64,
    j: f64,
    f: f64,
    cv: [f64; 6],
    ca: [f64; 6],
}

/// A jerk-limited timing of `geom`: the profile of its parameter over `[0, S]` and the
/// binding limit of its speed, acceleration and jerk bounds.
pub fn time_path_jerk(
    robot: &Robot,
    geom: &PathGeom,
    lim: &PathLimits,
    model: &MachineModel,
    jerk: f64,
) -> Result<(AxisProfile, ProfileBindings), TimingError> {
    let k = 1.0 - MARGIN;
    let bounds = Bounds {
        v: lim.slider_velocity * k,
        a: lim.slider_acceleration * k,
        j: jerk * k,
        f: lim.slider_force * k,
        cv: core::array::from_fn(|c| lim.velocity[c] * k),
        ca: core::array::from_fn(|c| lim.acceleration[c] * k),
    };
    let mut pts = grid(robot, geom, model, lim.feed)?;
    let length = geom.length();
    let fail = |p: &Point, reason: String| TimingError {
        fraction: (p.s / length).clamp(0.0, 1.0),
        pose: geom.derivs(p.seg, p.s).0,
        reason,
        locked: None,
    };
    let mut best = None;
    for _ in 0..FRICTION_PASSES {
        let (w, limits, bind) = search(&pts, &bounds, length).ok_or_else(|| {
            let p = &pts[0];
            fail(p, "no speed keeps the slider speed, acceleration, jerk and force limits".into())
        })?;
        best = Some((limits, bind));
        if !model.dynamics.friction {
            break;
        }
        for (i, p) in pts.iter_mut().enumerate() {
            if i % 16 == 0 {
                model.cancel.check().map_err(|c| fail(p, c.to_string()))?;
            }
            p.phi = friction_bound(robot, geom, model, p, w, limits.a_max).map_err(|e| fail(p, e))?;
        }
    }
    let (limits, bind) = best.expect("at least one pass");
    let profile = AxisProfile::new(length, &limits)
        .map_err(|e| fail(&pts[0], format!("the jerk-limited profile overflows: {e}")))?;
    Ok((profile, bind))
}

/// The grid of machine timing: knots at segment ends, intervals of at most [`GRID_STEP`] and
/// [`GRID_TURN`], at least [`MIN_INTERVALS`] per segment.
fn grid(
    robot: &Robot,
    geom: &PathGeom,
    model: &MachineModel,
    feed: Option<f64>,
) -> Result<Vec<Point>, TimingError> {
    let mut out = Vec::new();
    let length = geom.length();
    for seg in 0..geom.segment_count() {
        let (s0, s1) = geom.segment_range(seg);
        let len = s1 - s0;
        if !(len > 0.0) {
            continue;
        }
        let mid = geom.derivs(seg, 0.5 * (s0 + s1)).1;
        let pose_len = len * mid.iter().map(|x| x * x).sum::<f64>().sqrt();
        let n = ((pose_len / GRID_STEP).ceil().max((geom.segment_turning(seg) / GRID_TURN).ceil()) as usize)
            .max(MIN_INTERVALS);
        let h = DIFF_STEP * len;
        for i in 0..=n {
            let s = s0 + len * i as f64 / n as f64;
            if i % 16 == 0
                && let Err(c) = model.cancel.check()
            {
                return Err(TimingError {
                    fraction: (s / length).clamp(0.0, 1.0),
                    pose: geom.derivs(seg, s).0,
                    reason: c.to_string(),
                    locked: None,
                });
            }
            let rows = |s: f64| {
                path_rows(robot, geom, seg, s, model)
                    .map_err(|e| TimingError { fraction: (s / length).clamp(0.0, 1.0), ..e })
            };
            let r = rows(s)?;
            // λ''' by a central difference inside the segment (one-sided at its ends).
            let (lo, hi) = ((s - h).max(s0), (s + h).min(s1));
            let (rl, rh) = (rows(lo)?, rows(hi)?);
            let lam3 = core::array::from_fn(|l| (rh.lambda2[l] - rl.lambda2[l]) / (hi - lo));
            let (_, d1, d2) = geom.derivs(seg, s);
            out.push(Point {
                seg,
                s,
                lam1: r.lambda1,
                lam2: r.lambda2,
                lam3,
                a: r.a,
                b: r.b,
                c: r.c,
                phi: [0.0; LEGS],
                dc: (d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]).sqrt(),
                feed: geom.segment_feed(seg, feed),
                d1,
                d2,
            });
        }
    }
    Ok(out)
}

/// The largest α for speed bound `w`, and what binds it.
fn accel_bound(pts: &[Point], b: &Bounds, w: f64) -> MinLimit {
    let w2 = w * w;
    let mut a = MinLimit::NONE;
    for p in pts {
        for i in 0..LEGS {
            let g = p.lam1[i].abs().max(1e-300);
            a.offer(((b.a - p.lam2[i].abs() * w2) / g).max(0.0), LimitSource::Slider(i), Limit::Acceleration);
            let af = p.a[i].abs().max(1e-300);
            let room = b.f - p.c[i].abs() - p.b[i].abs() * w2 - p.phi[i];
            a.offer((room / af).max(0.0), LimitSource::Slider(i), Limit::Force);
        }
        for k in 0..6 {
            if b.ca[k].is_finite() && p.d1[k] != 0.0 {
                let room = b.ca[k] - p.d2[k].abs() * w2;
                a.offer((room / p.d1[k].abs()).max(0.0), LimitSource::Coordinate(k), Limit::Acceleration);
            }
        }
    }
    a
}

/// The largest j for bounds `w`, `alpha`, and what binds it.
fn jerk_bound(pts: &[Point], b: &Bounds, w: f64, alpha: f64) -> MinLimit {
    let mut j = MinLimit::NONE;
    for p in pts {
        for i in 0..LEGS {
            let g = p.lam1[i].abs().max(1e-300);
            let room = b.j - 3.0 * p.lam2[i].abs() * w * alpha - p.lam3[i].abs() * w * w * w;
            j.offer((room / g).max(0.0), LimitSource::Slider(i), Limit::Jerk);
        }
    }
    j
}

/// The speed bound that minimises the duration, its limits and bindings.
fn search(pts: &[Point], b: &Bounds, length: f64) -> Option<(f64, AxisLimits, ProfileBindings)> {
    let mut cap = MinLimit::NONE;
    for p in pts {
        for i in 0..LEGS {
            if p.lam1[i] != 0.0 {
                cap.offer(b.v / p.lam1[i].abs(), LimitSource::Slider(i), Limit::Velocity);
            }
        }
        if let Some(f) = p.feed
            && p.dc > 0.0
        {
            cap.offer(f / p.dc, LimitSource::Feed, Limit::Velocity);
        }
        for k in 0..6 {
            if b.cv[k].is_finite() && p.d1[k] != 0.0 {
                cap.offer(b.cv[k] / p.d1[k].abs(), LimitSource::Coordinate(k), Limit::Velocity);
            }
        }
    }
    let eval = |w: f64| {
        let a = accel_bound(pts, b, w);
        let j = jerk_bound(pts, b, w, a.value);
        let limits = AxisLimits { v_max: w, a_max: a.value, j_max: Some(j.value) };
        let t = if a.value > 0.0 && j.value > 0.0 && w > 0.0 {
            AxisProfile::min_duration(length, &limits).unwrap_or(f64::INFINITY)
        } else {
            f64::INFINITY
        };
        (t, limits, a, j)
    };
    let w_max = cap.value;
    if !(w_max.is_finite() && w_max > 0.0) {
        return None;
    }
    let (inner, _) = crate::linalg::golden_section_min(|w| eval(w).0, 0.0, w_max, SEARCH_STEPS);
    let (t_in, ..) = eval(inner);
    let (t_cap, ..) = eval(w_max);
    let w = if t_cap <= t_in { w_max } else { inner };
    let (t, limits, a, j) = eval(w);
    if !t.is_finite() {
        return None;
    }
    let velocity = if w == w_max { cap.binding } else { a.binding };
    Some((w, limits, ProfileBindings { velocity, acceleration: a.binding, jerk: j.binding }))
}

/// The largest |Φ| per leg over the corners of the bounds: `ṡ² ∈ {creep, ω²}`, `s̈ = ±α`.
fn friction_bound(
    robot: &Robot,
    geom: &PathGeom,
    model: &MachineModel,
    p: &Point,
    w: f64,
    alpha: f64,
) -> Result<[f64; LEGS], String> {
    let (q, d1, d2) = geom.derivs(p.seg, p.s);
    let lmax = p.lam1.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let creep = if lmax > 0.0 { (CREEP_SPEED / lmax).powi(2) } else { 0.0 };
    let mut kin = Kinematics::default();
    let mut dynamics = Dynamics::default();
    let opts: DynamicsOptions = model.dynamics;
    let mut out = [0.0_f64; LEGS];
    for x in [creep, w * w] {
        for u in [-alpha, alpha] {
            let sd = x.sqrt();
            let st = PoseState {
                pose: q,
                velocity: core::array::from_fn(|k| d1[k] * sd),
                acceleration: core::array::from_fn(|k| d1[k] * u + d2[k] * x),
            };
            kin.update(robot, &st, model.link_model)
                .map_err(|e| format!("the path leaves the workspace: {e}"))?;
            dynamics
                .update(robot, &kin, &opts)
                .map_err(|e| format!("the inverse dynamics has no answer: {e}"))?;
            for i in 0..LEGS {
                let phi = dynamics.force[i] - (p.a[i] * u + p.b[i] * x + p.c[i]);
                out[i] = out[i].max(phi.abs());
            }
        }
    }
    Ok(out)
}
