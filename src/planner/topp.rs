//! Time-optimal parametrisation of a blended path (phase-plane TOPP).
//!
//! The path q(s) (arc length s, pose space) is timed by s(t) under the per-coordinate limits
//! `|q'_k ṡ| ≤ v_k`, `|q'_k s̈ + q''_k ṡ²| ≤ a_k` and the feed `|C'| ṡ ≤ feed`. In the phase
//! plane (s, x = ṡ²) with u = s̈ = dx/(2 ds) the acceleration constraints are linear in (u, x).
//! The method is TOPP-RA's (Pham & Pham, "A New Approach to Time-Optimal Path
//! Parameterization Based on Reachability Analysis", 2018): a backward pass computes, at every
//! stage boundary, the largest x from which the end can still be reached at rest (the upper
//! end of the controllable set), and a forward pass takes the largest admissible u at every
//! stage so as to stay inside those sets. The forward greedy choice is time-optimal for the
//! discretised problem.
//!
//! Stages:
//! * a **line** segment is one stage with constant constraints (q'' = 0):
//!   `|u| ≤ A = min_k a_k/|q'_k|`, `x ≤ V²`; its greedy solution is solved exactly
//!   (accelerate / cruise / decelerate, at most three sub-stages), so lines carry no
//!   discretisation error;
//! * a **blend arc** is cut into cells of at most [`CELL_ANGLE`] of turning angle, u constant
//!   per cell (x linear in s). The acceleration constraints are imposed at both ends of each
//!   cell (at the far end through x_b = x_a + 2Δu, TOPP-RA's first-order interpolation), with
//!   each limit lowered by a margin that bounds the excess between the ends: for coordinate k,
//!   f(φ) = u g_k(φ) + x(φ) c_k(φ) has |f''| ≤ M_k (5|u| + x/r) (M_k the coordinate's largest
//!   in-plane component, r the radius, φ the arc's angle), so `max |f| ≤ max(|f(a)|, |f(b)|) +
//!   h²/8 · M_k (5U + X/r)` over a cell of angle h, with U and X bounds of |u| and x in the
//!   cell. The velocity limits use the largest |q'_k| over the cell and the feed the largest
//!   |C'| over the arc. So the limits hold **everywhere**, not only at grid points.
//!
//! The result is stored as cells of constant s̈ (s quadratic in t), evaluated analytically.

#![allow(clippy::needless_range_loop)]
use crate::kinematics::PoseState;

use super::blend::{BlendedPath, Segment};
use super::profile::Limit;
use super::trajectory::{Binding, LimitSource, LocalPhases, MinLimit, PathLimits, PhaseKind};

/// Largest turning angle (rad) of one cell on a blend arc.
pub const CELL_ANGLE: f64 = 0.02;
/// Fewest cells on one blend arc.
pub const MIN_ARC_CELLS: usize = 4;
/// Newton steps of the velocity-limit-curve search of a cell (a piecewise-linear root: a few
/// suffice; this is a safety bound).
const MVC_STEPS: usize = 30;
/// |P| below this (the u-coefficient of an acceleration constraint) makes the constraint a
/// pure bound on x.
const P_EPS: f64 = 1e-12;

/// An acceleration constraint `|p u + q x| ≤ a` of a cell, `p ≥ 0`, from coordinate `coord`,
/// with the reciprocals the passes need (`inv_p = 1/p`, `inv_den = 1/(p − 2Δq)`).
#[derive(Debug, Clone, Copy)]
struct Slab {
    p: f64,
    q: f64,
    a: f64,
    inv_p: f64,
    inv_den: f64,
    coord: usize,
}

#[derive(Debug, Clone, Copy)]
enum StageKind {
    /// Constant constraints: |u| ≤ a, x ≤ xcap.
    Line { a: f64, a_bind: Option<Binding>, xcap: f64, v_bind: Option<Binding> },
    /// A cell of a blend arc: slabs `slabs[first..first + count]`, caps of x at its two ends
    /// from the velocity limits and the feed, and the velocity limit curve at its start.
    Cell { first: usize, count: usize, cap_a: MinLimit, cap_b: MinLimit, mvc: f64, mvc_bind: Option<Binding> },
}

#[derive(Debug, Clone, Copy)]
struct Stage {
    seg: usize,
    s0: f64,
    len: f64,
    kind: StageKind,
}

/// What bounds the controllable set's upper end at a stage boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Tag {
    /// The end of the path (rest).
    End,
    /// A velocity limit or feed (cruise).
    Cap(Option<Binding>),
    /// The acceleration limits themselves (the velocity limit curve of a curved cell).
    Mvc(Option<Binding>),
    /// Deceleration needed further on, at this acceleration limit.
    Decel(Option<Binding>),
}

/// One cell of the timing: s(τ) = s0 + v0 τ + u τ²/2 for τ ∈ [0, t1 − t0].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cell {
    s0: f64,
    s1: f64,
    v0: f64,
    u: f64,
    seg: u32,
}

/// The time-optimal timing of a [`BlendedPath`].
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// Start time of each cell, and the duration at the end.
    times: Vec<f64>,
    cells: Vec<Cell>,
    /// Phases (unscaled piece time).
    phases: LocalPhases,
}

fn coord_bind(k: usize, limit: Limit) -> Option<Binding> {
    Some(Binding { source: LimitSource::Coordinate(k), limit })
}

/// Largest x ≤ `cap` of a cell such that some u satisfies every slab (the velocity limit
/// curve, capped). With the slab bounds `lower_j(x) = (−a_j − q_j x)/p_j` and
/// `upper_j(x) = (a_j − q_j x)/p_j`, the gap `D(x) = max_j lower_j(x) − min_j upper_j(x)` is
/// convex and piecewise linear with `D(0) < 0`; its root is found by Newton's method from the
/// right (from `cap`), which for a convex function decreases monotonically onto the root and,
/// the function being piecewise linear, ends on it after a few steps.
fn mvc(slabs: &[Slab], cap: f64) -> (f64, Option<Binding>) {
    let mut x = cap;
    let mut bind = None;
    for sl in slabs {
        if sl.p <= P_EPS && sl.q != 0.0 && sl.a < x * sl.q.abs() {
            x = sl.a / sl.q.abs();
            bind = coord_bind(sl.coord, Limit::Acceleration);
        }
    }
    if !x.is_finite() {
        return (x, bind);
    }
    for _ in 0..MVC_STEPS {
        // Active lower and upper bounds at x, and their slopes in x.
        let (mut lo, mut lo_slope, mut lo_coord) = (f64::NEG_INFINITY, 0.0, 0);
        let (mut hi, mut hi_slope) = (f64::INFINITY, 0.0);
        for sl in slabs {
            if sl.p <= P_EPS {
                continue;
            }
            let slope = -sl.q * sl.inv_p;
            let c = slope * x;
            let half = sl.a * sl.inv_p;
            if c - half > lo {
                (lo, lo_slope, lo_coord) = (c - half, slope, sl.coord);
            }
            if c + half < hi {
                (hi, hi_slope) = (c + half, slope);
            }
        }
        let gap = lo - hi;
        let slope = lo_slope - hi_slope;
        if !(gap > 0.0 && slope > 0.0) {
            break;
        }
        let next = x - gap / slope;
        if !(next < x) {
            break;
        }
        x = next.max(0.0);
        bind = coord_bind(lo_coord, Limit::Acceleration);
    }
    (x, bind)
}

impl Timing {
    /// Times `path` under `lim` (jerk limits are not used). `None` if the path cannot be
    /// traversed (a limit leaves no admissible motion) or the numbers overflow.
    pub fn new(path: &BlendedPath, lim: &PathLimits) -> Option<Self> {
        let (stages, slabs) = build_stages(path, lim);
        let n = stages.len();
        if n == 0 {
            return None;
        }
        // Backward pass.
        let mut beta = vec![0.0_f64; n + 1];
        let mut tags = vec![Tag::End; n + 1];
        for i in (0..n).rev() {
            let st = &stages[i];
            let (b, tag) = match st.kind {
                StageKind::Line { a, a_bind, xcap, v_bind } => {
                    let xe = beta[i + 1].min(xcap);
                    let dec = xe + 2.0 * a * st.len;
                    if xcap <= dec { (xcap, Tag::Cap(v_bind)) } else { (dec, Tag::Decel(a_bind)) }
                }
                StageKind::Cell { first, count, cap_a, cap_b, mvc, mvc_bind } => {
                    let be = beta[i + 1].min(cap_b.value);
                    let two_d = 2.0 * st.len;
                    let (mut b, mut tag) = if cap_a.value <= mvc {
                        (cap_a.value, Tag::Cap(cap_a.binding))
                    } else {
                        (mvc, Tag::Mvc(mvc_bind))
                    };
                    for sl in &slabs[first..first + count] {
                        if sl.p <= P_EPS {
                            continue;
                        }
                        // den = p − 2Δq > 0: x + 2Δ lower(x) ≤ be; den < 0: x + 2Δ upper(x) ≥ 0.
                        let x = if sl.inv_den > 0.0 {
                            (be * sl.p + two_d * sl.a) * sl.inv_den
                        } else if sl.inv_den < 0.0 {
                            -two_d * sl.a * sl.inv_den
                        } else {
                            continue;
                        };
                        if x < b {
                            b = x;
                            tag = Tag::Decel(coord_bind(sl.coord, Limit::Acceleration));
                        }
                    }
                    (b.max(0.0), tag)
                }
            };
            beta[i] = b;
            tags[i] = tag;
        }
        // Forward pass.
        let mut cells: Vec<Cell> = Vec::with_capacity(n + 8);
        let mut marks: Vec<(PhaseKind, Option<Binding>)> = Vec::with_capacity(n + 8);
        let mut x = 0.0_f64;
        for (i, st) in stages.iter().enumerate() {
            let seg = st.seg as u32;
            match st.kind {
                StageKind::Line { a, a_bind, xcap, v_bind } => {
                    let xe = beta[i + 1].min(xcap);
                    let xs = x.min(xcap);
                    let l = st.len;
                    let mut push = |s0: f64, s1: f64, x0: f64, u: f64, mark| {
                        if s1 > s0 {
                            cells.push(Cell { s0, s1, v0: x0.max(0.0).sqrt(), u, seg });
                            marks.push(mark);
                        }
                    };
                    if xs + 2.0 * a * l <= xe {
                        push(st.s0, st.s0 + l, xs, a, (PhaseKind::Accelerate, a_bind));
                        x = xs + 2.0 * a * l;
                    } else {
                        let xp = xcap.min(0.5 * (xs + xe) + a * l).max(xs).max(xe);
                        let l1 = ((xp - xs) / (2.0 * a)).clamp(0.0, l);
                        let l3 = ((xp - xe) / (2.0 * a)).clamp(0.0, l - l1);
                        let s1 = st.s0 + l1;
                        let s2 = st.s0 + l - l3;
                        push(st.s0, s1, xs, a, (PhaseKind::Accelerate, a_bind));
                        push(s1, s2, xp, 0.0, (PhaseKind::Cruise, v_bind));
                        push(s2, st.s0 + l, xp, -a, (PhaseKind::Decelerate, a_bind));
                        x = xe;
                    }
                }
                StageKind::Cell { first, count, cap_b, .. } => {
                    let be = beta[i + 1].min(cap_b.value);
                    let two_d = 2.0 * st.len;
                    let xa = x.min(beta[i]);
                    let mut up = MinLimit::NONE;
                    for sl in &slabs[first..first + count] {
                        if sl.p > P_EPS {
                            up.offer(
                                (sl.a - sl.q * xa) / sl.p,
                                LimitSource::Coordinate(sl.coord),
                                Limit::Acceleration,
                            );
                        }
                    }
                    let follow = (be - xa) / two_d;
                    let mark = if up.value <= follow {
                        (PhaseKind::Accelerate, up.binding)
                    } else if beta[i + 1] > cap_b.value {
                        (PhaseKind::Cruise, cap_b.binding)
                    } else {
                        match tags[i + 1] {
                            Tag::Cap(b) | Tag::Mvc(b) => (PhaseKind::Cruise, b),
                            Tag::Decel(b) => (PhaseKind::Decelerate, b),
                            Tag::End => (PhaseKind::Decelerate, None),
                        }
                    };
                    let u = up.value.min(follow);
                    let xb = (xa + two_d * u).clamp(0.0, be);
                    let u = (xb - xa) / two_d;
                    cells.push(Cell { s0: st.s0, s1: st.s0 + st.len, v0: xa.max(0.0).sqrt(), u, seg });
                    marks.push(mark);
                    x = xb;
                }
            }
        }
        // Cell times.
        let mut times = Vec::with_capacity(cells.len() + 1);
        let mut t = 0.0;
        for c in &cells {
            times.push(t);
            let v1 = (c.v0 * c.v0 + 2.0 * c.u * (c.s1 - c.s0)).max(0.0).sqrt();
            let dt = 2.0 * (c.s1 - c.s0) / (c.v0 + v1);
            if !(dt.is_finite() && dt >= 0.0) {
                return None;
            }
            t += dt;
        }
        times.push(t);
        if !(t > 0.0 && t.is_finite()) {
            return None;
        }
        // Phases: runs of equal marks.
        let mut phases: LocalPhases = Vec::new();
        for (i, &(kind, binding)) in marks.iter().enumerate() {
            let (t0, t1) = (times[i], times[i + 1]);
            if t1 <= t0 {
                continue;
            }
            match phases.last_mut() {
                Some(last) if last.2 == kind && last.3 == binding => last.1 = t1,
                _ => phases.push((t0, t1, kind, binding)),
            }
        }
        Some(Self { times, cells, phases })
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// Phases (piece-local time).
    pub fn phases(&self) -> LocalPhases {
        self.phases.clone()
    }

    /// Number of constant-s̈ cells.
    pub fn cell_count(&self) -> usize {
        self.cells.len()
    }

    /// Path parameter, its rate and its second derivative at `tau` (clamped).
    #[inline]
    pub fn parameter(&self, tau: f64) -> (f64, f64, f64, usize) {
        let n = self.cells.len();
        let i = self.times[1..n].partition_point(|&t| t <= tau);
        let c = &self.cells[i];
        let dt = (tau - self.times[i]).max(0.0);
        let s = (c.s0 + dt * (c.v0 + 0.5 * c.u * dt)).min(c.s1);
        let v = (c.v0 + c.u * dt).max(0.0);
        (s, v, c.u, c.seg as usize)
    }

    /// Pose state at `tau` on `path`.
    #[inline]
    pub fn state(&self, path: &BlendedPath, tau: f64) -> PoseState {
        if tau >= self.duration() {
            return PoseState::at_rest(path.end());
        }
        let (s, v, a, seg) = self.parameter(tau);
        let g = &path.segments()[seg];
        let (q, d1, d2) = g.geom.local((s - g.s0).clamp(0.0, g.len));
        let mut out = PoseState { pose: q, ..PoseState::default() };
        let v2 = v * v;
        for k in 0..6 {
            out.velocity[k] = d1[k] * v;
            out.acceleration[k] = d1[k] * a + d2[k] * v2;
        }
        out
    }
}

/// The stages of a path and the slabs of its arc cells.
fn build_stages(path: &BlendedPath, lim: &PathLimits) -> (Vec<Stage>, Vec<Slab>) {
    let mut stages = Vec::new();
    let mut slabs = Vec::new();
    for (seg, g) in path.segments().iter().enumerate() {
        match &g.geom {
            Segment::Line { dir, .. } => {
                let mut a = MinLimit::NONE;
                let mut v = MinLimit::NONE;
                for k in 0..6 {
                    let d = dir[k].abs();
                    if d > 0.0 {
                        a.offer(lim.acceleration[k] / d, LimitSource::Coordinate(k), Limit::Acceleration);
                        let vk = lim.velocity[k] / d;
                        v.offer(vk * vk, LimitSource::Coordinate(k), Limit::Velocity);
                    }
                }
                let dc = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
                if let Some(f) = lim.feed
                    && dc > 0.0
                {
                    let vf = f / dc;
                    v.offer(vf * vf, LimitSource::Feed, Limit::Velocity);
                }
                stages.push(Stage {
                    seg,
                    s0: g.s0,
                    len: g.len,
                    kind: StageKind::Line { a: a.value, a_bind: a.binding, xcap: v.value, v_bind: v.binding },
                });
            }
            Segment::Circle { x: ex, y: ey, r, .. } => {
                let r = *r;
                let angle = g.len / r;
                let cells = ((angle / CELL_ANGLE).ceil() as usize).max(MIN_ARC_CELLS);
                let h = angle / cells as f64;
                let delta = g.len / cells as f64;
                let m: [f64; 6] = core::array::from_fn(|k| (ex[k] * ex[k] + ey[k] * ey[k]).sqrt());
                // |C'|² + |W|² = xx + yy, W the C part of w (bounds |d|C'|²/dφ| and its
                // second derivative).
                let trace_c = ex[0] * ex[0]
                    + ex[1] * ex[1]
                    + ex[2] * ex[2]
                    + ey[0] * ey[0]
                    + ey[1] * ey[1]
                    + ey[2] * ey[2];
                let at = |phi: f64| {
                    let (s, c) = phi.sin_cos();
                    let g: [f64; 6] = core::array::from_fn(|k| -s * ex[k] + c * ey[k]);
                    let w: [f64; 6] = core::array::from_fn(|k| c * ex[k] + s * ey[k]);
                    (g, w)
                };
                let c2 = |g: &[f64; 6]| g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
                let feed2 = lim.feed.map(|f| f * f);
                let v2: [f64; 6] = core::array::from_fn(|k| lim.velocity[k] * lim.velocity[k]);
                let (mut ga, mut wa) = at(0.0);
                for cell in 0..cells {
                    let (gb, wb) = at(h * (cell + 1) as f64);
                    // Velocity and feed: x_e G(e) ≤ v² at both ends (G = q'_k² or |C'|²).
                    // A bound of x over the cell from them: for each limit, the larger of
                    // the two ends' caps.
                    let mut cap_a0 = f64::INFINITY;
                    let mut x_cell = f64::INFINITY;
                    for k in 0..6 {
                        let (gka, gkb) = (ga[k] * ga[k], gb[k] * gb[k]);
                        cap_a0 = cap_a0.min(v2[k] / gka);
                        x_cell = x_cell.min((v2[k] / gka).max(v2[k] / gkb));
                    }
                    if let Some(f2) = feed2 {
                        cap_a0 = cap_a0.min(f2 / c2(&ga));
                        x_cell = x_cell.min((f2 / c2(&ga)).max(f2 / c2(&gb)));
                    }
                    // Acceleration slabs without margin.
                    let first = slabs.len();
                    for k in 0..6 {
                        if m[k] == 0.0 {
                            continue;
                        }
                        let (ca, cb) = (-wa[k] / r, -wb[k] / r);
                        for (p, q) in [(ga[k], ca), (gb[k] + 2.0 * delta * cb, cb)] {
                            let (p, q) = if p < 0.0 { (-p, -q) } else { (p, q) };
                            let den = p - 2.0 * delta * q;
                            let inv_den = if den != 0.0 { 1.0 / den } else { 0.0 };
                            slabs.push(Slab {
                                p,
                                q,
                                a: lim.acceleration[k],
                                inv_p: 1.0 / p,
                                inv_den,
                                coord: k,
                            });
                        }
                    }
                    let count = slabs.len() - first;
                    // Bounds: x_a ≤ x0, |u| ≤ u_max, x ≤ x_max over the cell.
                    let (x0, _) = mvc(&slabs[first..], cap_a0);
                    let mut u_max = f64::INFINITY;
                    for sl in &slabs[first..] {
                        if sl.p > P_EPS {
                            u_max = u_max.min((sl.a + sl.q.abs() * x0) * sl.inv_p);
                        }
                    }
                    let x_max = x_cell.min(x0 + 2.0 * delta * u_max);
                    // Margins (module docs): acceleration h²/8 M_k (5U + X/r), velocity
                    // h²/8 · 2 M_k² (2 U r + X) on x G.
                    let h2 = 0.125 * h * h;
                    let coef = h2 * (5.0 * u_max + x_max / r);
                    for sl in &mut slabs[first..] {
                        sl.a = (sl.a - coef * m[sl.coord]).max(0.0);
                    }
                    let vcoef = h2 * 2.0 * (2.0 * u_max * r + x_max);
                    let mut cap_a = MinLimit::NONE;
                    let mut cap_b = MinLimit::NONE;
                    let end_cap = |budget: f64, gg: f64| {
                        if budget < 0.0 {
                            0.0
                        } else if gg > 0.0 {
                            budget / gg
                        } else {
                            f64::INFINITY
                        }
                    };
                    for k in 0..6 {
                        if m[k] == 0.0 {
                            continue;
                        }
                        let budget = v2[k] - vcoef * m[k] * m[k];
                        cap_a.offer(
                            end_cap(budget, ga[k] * ga[k]),
                            LimitSource::Coordinate(k),
                            Limit::Velocity,
                        );
                        cap_b.offer(
                            end_cap(budget, gb[k] * gb[k]),
                            LimitSource::Coordinate(k),
                            Limit::Velocity,
                        );
                    }
                    if let Some(f2) = feed2 {
                        let budget = f2 - vcoef * trace_c;
                        cap_a.offer(end_cap(budget, c2(&ga)), LimitSource::Feed, Limit::Velocity);
                        cap_b.offer(end_cap(budget, c2(&gb)), LimitSource::Feed, Limit::Velocity);
                    }
                    let (mvc1, mvc_bind) = mvc(&slabs[first..], cap_a.value);
                    stages.push(Stage {
                        seg,
                        s0: g.s0 + delta * cell as f64,
                        len: if cell + 1 == cells { g.len - delta * cell as f64 } else { delta },
                        kind: StageKind::Cell { first, count, cap_a, cap_b, mvc: mvc1, mvc_bind },
                    });
                    (ga, wa) = (gb, wb);
                }
            }
        }
    }
    (stages, slabs)
}
