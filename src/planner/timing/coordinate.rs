//! Time-optimal parametrisation of a blended path (phase-plane TOPP).
//!
//! The path q(s) (arc length s, pose space) is timed by s(t) under the per-coordinate limits
//! `|q'_k ṡ| ≤ v_k`, `|q'_k s̈ + q''_k ṡ²| ≤ a_k` and each segment's feed `|C'| ṡ ≤ feed` (jerk is not
//! constrained). In the phase plane (s, x = ṡ²) with u = s̈ = dx/(2 ds) the acceleration
//! constraints are linear in (u, x). The method is TOPP-RA's (Pham & Pham, "A New Approach to
//! Time-Optimal Path Parameterization Based on Reachability Analysis", 2018): a backward pass
//! computes, at every stage boundary, the largest x from which the end can still be reached at
//! rest (the upper end of the controllable set), and a forward pass takes the largest
//! admissible u at every stage so as to stay inside those sets. The greedy forward choice is
//! time-optimal for the discretised problem.
//!
//! Stages:
//! * a **line** segment is one stage with constant constraints (q'' = 0):
//!   `|u| ≤ A = min_k a_k/|q'_k|`, `x ≤ V²`; its greedy solution is computed exactly
//!   (accelerate, cruise, decelerate: at most three cells), so lines carry no discretisation
//!   error;
//! * a **blend arc** is cut into cells of at most [`CELL_ANGLE`] of turning angle with u
//!   constant per cell (x linear in s). Every constraint is imposed at both ends of each cell
//!   (at the far end through x_b = x_a + 2Δu: TOPP-RA's first-order interpolation) with the
//!   limit lowered by a margin that bounds the excess between the ends, so **the limits hold
//!   everywhere**, not only at grid points. With φ the arc's angle (cell width h, radius r),
//!   g = q' and w (q'' = −w/r) rotating unit vectors, M_k² = g_k² + w_k², and bounds U of |u|
//!   and X of x over the cell: the acceleration f = u g_k − x w_k / r has
//!   |f''| ≤ M_k (5|u| + x/r), so `max |f| ≤ max(|f(a)|, |f(b)|) + h²/8 · M_k (5U + X/r)`;
//!   the squared speed F = x g_k² has |F''| ≤ 2 M_k² (2 U r + X) (and |C'|² the same with
//!   M_k² → |C'|² + |W|²), so `max F ≤ max(F(a), F(b)) + h²/8 · 2 M_k² (2 U r + X)`.
//!
//! The discretisation error is first order in the cell width (the constant u of a cell obeys
//! the tighter of its two ends): with `CELL_ANGLE` = 0.01 rad, durations are within about
//! 0.15% of the exact time-optimal one on paths made only of blend arcs and within a few
//! hundredths of a percent on typical ones.
//!
//! The result is stored as cells of constant s̈ (s quadratic in t), evaluated analytically.

#![allow(clippy::needless_range_loop)] // index arithmetic over parallel arrays is the clearest form here

use crate::kinematics::PoseState;

use super::super::blend::{BlendedPath, Segment};
use super::super::profile::Limit;
use super::super::types::{Binding, LimitSource, LocalPhases, MinLimit, PathLimits, PhaseKind};
use super::Hint;

/// Largest turning angle (rad) of one cell on a blend arc.
pub const CELL_ANGLE: f64 = 0.01;
/// Fewest cells on one blend arc.
pub const MIN_ARC_CELLS: usize = 4;
/// Newton steps of the velocity-limit-curve search of a cell (a piecewise-linear root: a few
/// suffice; this is a safety bound).
const MVC_STEPS: usize = 30;
/// Smallest u-coefficient |p| of an acceleration constraint; below it p is raised to this
/// (the constraint is then, in effect, a bound on x alone).
const P_EPS: f64 = 1e-12;
/// Acceleration constraints per arc cell: one per coordinate and cell end.
const SLABS: usize = 12;

/// The acceleration constraints of one arc cell, `|p u + q x| ≤ a` with `p > 0`, stored
/// divided by p: the admissible u lie in `[slope x − half, slope x + half]` with
/// `slope = −q/p` and `half = a/p`. Unused entries are neutral (`slope = 0`, `half = ∞`).
#[derive(Debug, Clone, Copy)]
struct Slabs {
    slope: [f64; SLABS],
    half: [f64; SLABS],
    coord: [u8; SLABS],
}

impl Slabs {
    const NEUTRAL: Self = Self { slope: [0.0; SLABS], half: [f64::INFINITY; SLABS], coord: [0; SLABS] };

    fn bind(&self, j: usize) -> Option<Binding> {
        coord_bind(self.coord[j] as usize, Limit::Acceleration)
    }

    /// Largest admissible u at x, and the constraint that sets it.
    #[inline]
    fn upper(&self, x: f64) -> (f64, usize) {
        let (mut hi, mut arg) = (f64::INFINITY, 0);
        for j in 0..SLABS {
            let u = self.slope[j] * x + self.half[j];
            if u < hi {
                (hi, arg) = (u, j);
            }
        }
        (hi, arg)
    }

    /// Largest x ≤ `cap` at which some u satisfies every constraint (the velocity limit curve,
    /// capped). The gap `D(x) = max_j lower_j(x) − min_j upper_j(x)` is convex and piecewise
    /// linear with `D(0) < 0`; Newton's method from the right (from `cap`) decreases
    /// monotonically onto its root and, D being piecewise linear, ends on it after a few steps.
    fn mvc(&self, cap: f64) -> (f64, Option<Binding>) {
        let mut x = cap;
        let mut bind = None;
        if !x.is_finite() {
            return (x, bind);
        }
        for _ in 0..MVC_STEPS {
            let (mut lo, mut lo_j) = (f64::NEG_INFINITY, 0);
            let (mut hi, mut hi_j) = (f64::INFINITY, 0);
            for j in 0..SLABS {
                let c = self.slope[j] * x;
                if c - self.half[j] > lo {
                    (lo, lo_j) = (c - self.half[j], j);
                }
                if c + self.half[j] < hi {
                    (hi, hi_j) = (c + self.half[j], j);
                }
            }
            let gap = lo - hi;
            let slope = self.slope[lo_j] - self.slope[hi_j];
            // On the root (up to rounding) or below it: done.
            if !(gap > 1e-14 * (lo.abs() + hi.abs()) && slope > 0.0) {
                break;
            }
            let next = x - gap / slope;
            if !(next < x) {
                break;
            }
            x = next.max(0.0);
            bind = self.bind(lo_j);
        }
        (x, bind)
    }
}

#[derive(Debug, Clone, Copy)]
enum StageKind {
    /// Constant constraints: |u| ≤ a, x ≤ xcap.
    Line { a: f64, a_bind: Option<Binding>, xcap: f64, v_bind: Option<Binding> },
    /// A cell of a blend arc: its acceleration constraints `cells[cell]`, the caps of x at its
    /// two ends from the velocity limits and the feed, and the velocity limit curve at its
    /// start.
    Cell { cell: usize, cap_a: MinLimit, cap_b: MinLimit, mvc: f64, mvc_bind: Option<Binding> },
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
    /// A velocity limit or the feed (cruise).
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
    /// The cell of the previous query: sequential queries check it and its successor before
    /// searching.
    hint: Hint,
}

fn coord_bind(k: usize, limit: Limit) -> Option<Binding> {
    Some(Binding { source: LimitSource::Coordinate(k), limit })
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
                StageKind::Cell { cell, cap_a, cap_b, mvc, mvc_bind } => {
                    let sl = &slabs[cell];
                    let be = beta[i + 1].min(cap_b.value);
                    let two_d = 2.0 * st.len;
                    let (mut b, mut tag) = if cap_a.value <= mvc {
                        (cap_a.value, Tag::Cap(cap_a.binding))
                    } else {
                        (mvc, Tag::Mvc(mvc_bind))
                    };
                    let mut arg = None;
                    for j in 0..SLABS {
                        // x + 2Δ lower_j(x) ≤ be and x + 2Δ upper_j(x) ≥ 0, with
                        // lower/upper = slope x ∓ half: x (1 + 2Δ slope) ≤ be + 2Δ half and
                        // x (1 + 2Δ slope) ≥ −2Δ half.
                        let den = 1.0 + two_d * sl.slope[j];
                        let x = if den > 0.0 {
                            (be + two_d * sl.half[j]) / den
                        } else if den < 0.0 {
                            two_d * sl.half[j] / -den
                        } else {
                            continue;
                        };
                        if x < b {
                            b = x;
                            arg = Some(j);
                        }
                    }
                    if let Some(j) = arg {
                        tag = Tag::Decel(sl.bind(j));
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
                        // Accelerate to the peak, cruise on the cap, decelerate to xe.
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
                StageKind::Cell { cell, cap_b, .. } => {
                    let sl = &slabs[cell];
                    let be = beta[i + 1].min(cap_b.value);
                    let two_d = 2.0 * st.len;
                    let xa = x.min(beta[i]);
                    let (up, arg) = sl.upper(xa);
                    let follow = (be - xa) / two_d;
                    let mark = if up <= follow {
                        (PhaseKind::Accelerate, sl.bind(arg))
                    } else if beta[i + 1] > cap_b.value {
                        (PhaseKind::Cruise, cap_b.binding)
                    } else {
                        match tags[i + 1] {
                            Tag::Cap(b) | Tag::Mvc(b) => (PhaseKind::Cruise, b),
                            Tag::Decel(b) => (PhaseKind::Decelerate, b),
                            Tag::End => (PhaseKind::Decelerate, None),
                        }
                    };
                    let u = up.min(follow);
                    let xb = (xa + two_d * u).clamp(0.0, be);
                    let u = (xb - xa) / two_d;
                    cells.push(Cell { s0: st.s0, s1: st.s0 + st.len, v0: xa.max(0.0).sqrt(), u, seg });
                    marks.push(mark);
                    x = xb;
                }
            }
        }
        // Cell times: 2Δ / (v0 + v1) is exact for constant u.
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
        Some(Self { times, cells, phases, hint: Hint::default() })
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// Phases (piece-local time).
    pub fn phases(&self) -> LocalPhases {
        self.phases.clone()
    }

    /// Start time of every constant-s̈ cell and the duration at the end (piece-local,
    /// unscaled): where the path acceleration may jump.
    pub fn knots(&self) -> &[f64] {
        &self.times
    }

    /// Number of constant-s̈ cells.
    pub fn cell_count(&self) -> usize {
        self.cells.len()
    }

    /// Path parameter s, ṡ, s̈ and the segment index at `tau` (clamped to the cells).
    #[inline]
    pub fn parameter(&self, tau: f64) -> (f64, f64, f64, usize) {
        let i = self.hint.locate(&self.times, tau);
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

/// Number of cells of a blend arc of length `len` and radius `r`.
fn arc_cells(len: f64, r: f64) -> usize {
    ((len / r / CELL_ANGLE).ceil() as usize).max(MIN_ARC_CELLS)
}

/// The stages of a path and the acceleration constraints of its arc cells.
fn build_stages(path: &BlendedPath, lim: &PathLimits) -> (Vec<Stage>, Vec<Slabs>) {
    let n_cells: usize = path
        .segments()
        .iter()
        .map(|g| match &g.geom {
            Segment::Line { .. } => 1,
            Segment::Circle { r, .. } => arc_cells(g.len, *r),
        })
        .sum();
    let mut stages = Vec::with_capacity(n_cells);
    let mut slabs = Vec::with_capacity(n_cells);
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
                if let Some(f) = g.feed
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
                arc_stages(seg, g.s0, g.len, ex, ey, *r, lim, g.feed, &mut stages, &mut slabs);
            }
        }
    }
    (stages, slabs)
}

/// The cells of one blend arc (start `s0`, length `len`, `q = c + r (ex cos φ + ey sin φ)`).
#[allow(clippy::too_many_arguments)]
fn arc_stages(
    seg: usize,
    s0: f64,
    len: f64,
    ex: &[f64; 6],
    ey: &[f64; 6],
    r: f64,
    lim: &PathLimits,
    feed: Option<f64>,
    stages: &mut Vec<Stage>,
    slabs: &mut Vec<Slabs>,
) {
    let angle = len / r;
    let cells = arc_cells(len, r);
    let h = angle / cells as f64;
    let delta = len / cells as f64;
    let inv_r = 1.0 / r;
    let m: [f64; 6] = core::array::from_fn(|k| (ex[k] * ex[k] + ey[k] * ey[k]).sqrt());
    // |C'|² + |W|² = xx + yy (W the C part of w): bounds |d|C'|²/dφ| and its second derivative.
    let trace_c = (0..3).map(|k| ex[k] * ex[k] + ey[k] * ey[k]).sum::<f64>();
    let c2 = |g: &[f64; 6]| g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    let feed2 = feed.map(|f| f * f);
    let v2: [f64; 6] = core::array::from_fn(|k| lim.velocity[k] * lim.velocity[k]);
    // g = q' = −ex sin φ + ey cos φ and w = ex cos φ + ey sin φ, advanced cell by cell by the
    // rotation through h (drift ~1e-16 per cell; the last end is computed directly).
    let (sh, ch) = h.sin_cos();
    let (mut ga, mut wa): ([f64; 6], [f64; 6]) = (*ey, *ex);
    // 1/q'_k² and 1/|C'|² at the cell's start (∞ where zero).
    let inv =
        |g: &[f64; 6]| -> ([f64; 6], f64) { (core::array::from_fn(|k| 1.0 / (g[k] * g[k])), 1.0 / c2(g)) };
    let (mut ia, mut ica) = inv(&ga);
    let h2 = 0.125 * h * h;
    for cell in 0..cells {
        let (gb, wb): ([f64; 6], [f64; 6]) = if cell + 1 == cells {
            let (s, c) = angle.sin_cos();
            (
                core::array::from_fn(|k| -s * ex[k] + c * ey[k]),
                core::array::from_fn(|k| c * ex[k] + s * ey[k]),
            )
        } else {
            (
                core::array::from_fn(|k| ga[k] * ch - wa[k] * sh),
                core::array::from_fn(|k| wa[k] * ch + ga[k] * sh),
            )
        };
        let (ib, icb) = inv(&gb);
        // Velocity and feed without margin: x_a cap, and a bound of x over the cell (for each
        // limit, the larger of the two ends' caps).
        let mut cap_a0 = f64::INFINITY;
        let mut x_cell = f64::INFINITY;
        for k in 0..6 {
            cap_a0 = cap_a0.min(v2[k] * ia[k]);
            x_cell = x_cell.min(v2[k] * ia[k].max(ib[k]));
        }
        if let Some(f2) = feed2 {
            cap_a0 = cap_a0.min(f2 * ica);
            x_cell = x_cell.min(f2 * ica.max(icb));
        }
        // Acceleration constraints without margin: at a, |g_a u − (w_a/r) x_a| ≤ a_k; at b,
        // |g_b u − (w_b/r)(x_a + 2Δu)| ≤ a_k.
        let mut sl = Slabs::NEUTRAL;
        let mut inv_p = [0.0; SLABS];
        for k in 0..6 {
            if m[k] == 0.0 {
                continue;
            }
            let (ca, cb) = (-wa[k] * inv_r, -wb[k] * inv_r);
            for (e, (p, q)) in [(ga[k], ca), (gb[k] + 2.0 * delta * cb, cb)].into_iter().enumerate() {
                let (p, q) = if p < 0.0 { (-p, -q) } else { (p, q) };
                let ip = 1.0 / p.max(P_EPS);
                let j = 2 * k + e;
                inv_p[j] = ip;
                sl.slope[j] = -q * ip;
                sl.half[j] = lim.acceleration[k] * ip;
                sl.coord[j] = k as u8;
            }
        }
        // Bounds: x_a ≤ x0, |u| ≤ u_max, x ≤ x_max over the cell.
        let (x0, _) = sl.mvc(cap_a0);
        let mut u_max = f64::INFINITY;
        for j in 0..SLABS {
            u_max = u_max.min(sl.half[j] + sl.slope[j].abs() * x0);
        }
        let x_max = x_cell.min(x0 + 2.0 * delta * u_max);
        // Margins (module docs).
        let coef = h2 * (5.0 * u_max + x_max * inv_r);
        for j in 0..SLABS {
            let k = sl.coord[j] as usize;
            sl.half[j] = (sl.half[j] - coef * m[k] * inv_p[j]).max(0.0);
        }
        let vcoef = h2 * 2.0 * (2.0 * u_max * r + x_max);
        let mut cap_a = MinLimit::NONE;
        let mut cap_b = MinLimit::NONE;
        // budget / G, with 1/G = ∞ where G = 0 (no cap unless the budget is spent).
        let end_cap = |budget: f64, inv_g: f64| if budget > 0.0 { budget * inv_g } else { 0.0 };
        for k in 0..6 {
            if m[k] == 0.0 {
                continue;
            }
            let budget = v2[k] - vcoef * m[k] * m[k];
            cap_a.offer(end_cap(budget, ia[k]), LimitSource::Coordinate(k), Limit::Velocity);
            cap_b.offer(end_cap(budget, ib[k]), LimitSource::Coordinate(k), Limit::Velocity);
        }
        if let Some(f2) = feed2 {
            let budget = f2 - vcoef * trace_c;
            cap_a.offer(end_cap(budget, ica), LimitSource::Feed, Limit::Velocity);
            cap_b.offer(end_cap(budget, icb), LimitSource::Feed, Limit::Velocity);
        }
        let (mvc, mvc_bind) = sl.mvc(cap_a.value);
        stages.push(Stage {
            seg,
            s0: s0 + delta * cell as f64,
            len: if cell + 1 == cells { len - delta * cell as f64 } else { delta },
            kind: StageKind::Cell { cell: slabs.len(), cap_a, cap_b, mvc, mvc_bind },
        });
        slabs.push(sl);
        (ga, wa, ia, ica) = (gb, wb, ib, icb);
    }
}
