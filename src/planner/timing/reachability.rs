//! Time-optimal path parametrisation by reachability analysis (TOPP-RA: Pham & Pham, "A New
//! Approach to Time-Optimal Path Parameterization Based on Reachability Analysis", IEEE T-RO
//! 34(3), 2018), for any constraints affine in the path acceleration and the squared speed.
//!
//! The path parameter runs over a grid `s_0 < … < s_N`. On interval `i` (length `Δ_i`) the path
//! acceleration `u_i = s̈` is constant, so the squared speed `x = ṡ²` is linear in `s`:
//! `x_{i+1} = x_i + 2 Δ_i u_i`, and the interval lasts `2 Δ_i / (√x_i + √x_{i+1})`. The
//! constraints of interval `i` are rows `lo ≤ p u_i + q x_i ≤ hi` (a constraint of the far end
//! `s_{i+1}` enters with `x_{i+1}` substituted: TOPP-RA's first-order interpolation) and
//! caps `x_k ≤ cap_k` at the grid points (velocity limits, the feed).
//!
//! * **Backward pass**: the controllable sets `K_i = [lo_i, hi_i]`, the squared speeds at `s_i`
//!   from which some admissible sequence of controls reaches the end speed; `K_N = {x_end}`.
//!   For a fixed `x` the admissible `u` form an interval `[U_lo(x), U_hi(x)]` (each row is a
//!   band of slope `−q/p` in the (x, u) plane), and `g(x) = U_hi(x) − U_lo(x)` is concave and
//!   piecewise linear, so the ends of `K_i` are the roots of `g`, found by Newton's method from
//!   outside (monotone, exact after a few kinks).
//! * **Forward pass**: from `x_0`, the largest admissible `u_i` that keeps `x_{i+1}` in
//!   `K_{i+1}`: time-optimal for the discretised problem (the paper's Theorem).
//!
//! Everything here is plain arithmetic over the rows; what a row means (a slider's force, a
//! coordinate's acceleration) is the caller's, carried as an opaque tag.

/// One constraint row of an interval: `lo ≤ p u + q x ≤ hi` for the interval's `u` and the
/// squared speed `x` at its start. `lo` may be `−∞` and `hi` `+∞`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Coefficient of `u`.
    pub p: f64,
    /// Coefficient of `x`.
    pub q: f64,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// The caller's name for the row.
    pub tag: u32,
}

/// A discretised problem.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// Grid `s_0 < … < s_N` (N ≥ 1).
    pub grid: &'a [f64],
    /// The rows of all intervals, interval by interval.
    pub rows: &'a [Row],
    /// Interval `i`'s rows are `rows[row_start[i]..row_start[i + 1]]` (N + 1 entries).
    pub row_start: &'a [usize],
    /// Caps `x_k ≤ cap[k]` at the grid points (N + 1 entries, `+∞` for none).
    pub cap: &'a [f64],
    /// The tag of each cap.
    pub cap_tag: &'a [u32],
    /// Squared speed at `s_0`.
    pub x_start: f64,
    /// Squared speed at `s_N`.
    pub x_end: f64,
}

/// What bounds the upper end of a controllable set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetBound {
    /// The end of the path.
    End,
    /// The cap of that grid point (its tag).
    Cap(u32),
    /// Braking later on, at the row (its tag) that bounds the deceleration.
    Decelerate(u32),
    /// The rows themselves leave no admissible `u` above it (a limit curve of the
    /// acceleration-type rows; the tag of one of the two rows that meet there).
    Rows(u32),
}

/// Why an interval's `u` is what it is in the forward pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Active {
    /// The largest `u` admissible at `x_i`: that row (its tag) bounds it.
    Row(u32),
    /// The largest `u` that keeps `x_{i+1}` in the next controllable set, bounded as given.
    Follow(SetBound),
}

/// The optimal profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Squared speeds at the grid points (N + 1).
    pub x: Vec<f64>,
    /// Path accelerations of the intervals (N).
    pub u: Vec<f64>,
    /// Why each `u` (N).
    pub active: Vec<Active>,
}

/// Why the problem has no solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Infeasible {
    /// No squared speed at grid point `point` can continue to the end: the rows of interval
    /// `point` conflict even at the slowest speed allowed there. `rows` are the tags of two
    /// rows that conflict at the smallest admissible `x` (when two are involved).
    Stuck {
        /// Grid point index.
        point: usize,
        /// Tags of the lower and the upper bound of `u` that cross.
        rows: Option<(u32, u32)>,
    },
    /// The start speed is not in the first controllable set.
    Start {
        /// The set's ends.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Two consecutive grid points both at rest: the path cannot be traversed (interval
    /// index).
    Halt {
        /// Interval index.
        interval: usize,
    },
}

/// Relative tolerance of the root searches (u units, relative to |U_hi| + |U_lo|).
const GAP_TOL: f64 = 1e-12;
/// Newton steps of one root search (piecewise linear: a few suffice).
const ROOT_STEPS: usize = 64;

/// A row normalised to `lo + slope x ≤ u ≤ hi + slope x`.
#[derive(Debug, Clone, Copy)]
struct Band {
    slope: f64,
    lo: f64,
    hi: f64,
    tag: u32,
}

/// The tag of the controllable-set band of the backward pass (never a caller's tag).
const K_TAG: u32 = u32::MAX;

/// Appends the bands of one interval's `rows` to `out`; rows with p ≈ 0 become bounds on x,
/// returned as `(x_lo, x_hi, tag of the row that sets x_hi)`. `None` if a row with p = q = 0
/// excludes every state.
fn bands(rows: &[Row], out: &mut Vec<Band>) -> Option<(f64, f64, u32)> {
    let (mut xlo, mut xhi, mut xhi_tag) = (0.0_f64, f64::INFINITY, K_TAG);
    for r in rows {
        if r.p.abs() > 1e-9 * r.q.abs() && r.p != 0.0 {
            let ip = 1.0 / r.p;
            let (lo, hi) = if r.p > 0.0 { (r.lo * ip, r.hi * ip) } else { (r.hi * ip, r.lo * ip) };
            out.push(Band { slope: -r.q * ip, lo, hi, tag: r.tag });
        } else if r.q != 0.0 {
            let iq = 1.0 / r.q;
            let (lo, hi) = if r.q > 0.0 { (r.lo * iq, r.hi * iq) } else { (r.hi * iq, r.lo * iq) };
            xlo = xlo.max(lo);
            if hi < xhi {
                (xhi, xhi_tag) = (hi, r.tag);
            }
        } else if !(r.lo <= 0.0 && 0.0 <= r.hi) {
            return None;
        }
    }
    Some((xlo, xhi, xhi_tag))
}

/// `U_hi(x)`, `U_lo(x)` and the bands that set them.
#[inline]
fn envelope(b: &[Band], x: f64) -> (f64, usize, f64, usize) {
    let (mut hi, mut hj) = (f64::INFINITY, usize::MAX);
    let (mut lo, mut lj) = (f64::NEG_INFINITY, usize::MAX);
    for (j, band) in b.iter().enumerate() {
        let c = band.slope * x;
        let h = band.hi + c;
        if h < hi {
            (hi, hj) = (h, j);
        }
        let l = band.lo + c;
        if l > lo {
            (lo, lj) = (l, j);
        }
    }
    (hi, hj, lo, lj)
}

#[inline]
fn feasible_gap(hi: f64, lo: f64) -> bool {
    hi - lo >= -GAP_TOL * (hi.abs() + lo.abs())
}

/// Largest x in [xa, xb] with U_lo(x) ≤ U_hi(x), and the two bands that meet there (None
/// when xb itself is admissible).
fn max_root(b: &[Band], xa: f64, xb: f64) -> Option<(f64, Option<(usize, usize)>)> {
    let mut x = xb;
    for _ in 0..ROOT_STEPS {
        let (hi, hj, lo, lj) = envelope(b, x);
        if feasible_gap(hi, lo) {
            return Some((x, (x < xb).then_some((lj, hj))));
        }
        if hj == usize::MAX || lj == usize::MAX {
            return None;
        }
        // A supergradient of the concave gap; if it is not negative, every smaller x is worse.
        let s = b[hj].slope - b[lj].slope;
        if !(s < 0.0) {
            return None;
        }
        let next = x - (hi - lo) / s;
        if !(next < x) {
            // The step is below the resolution of x: x is the root up to rounding.
            return Some((x, Some((lj, hj))));
        }
        if next < xa {
            let (hi, _, lo, _) = envelope(b, xa);
            return feasible_gap(hi, lo).then_some((xa, Some((lj, hj))));
        }
        x = next;
    }
    let (hi, hj, lo, lj) = envelope(b, x);
    feasible_gap(hi, lo).then_some((x, Some((lj, hj))))
}

/// Smallest x in [xa, xb] with U_lo(x) ≤ U_hi(x).
fn min_root(b: &[Band], xa: f64, xb: f64) -> Option<f64> {
    let mut x = xa;
    for _ in 0..ROOT_STEPS {
        let (hi, hj, lo, lj) = envelope(b, x);
        if feasible_gap(hi, lo) {
            return Some(x);
        }
        if hj == usize::MAX || lj == usize::MAX {
            return None;
        }
        let s = b[hj].slope - b[lj].slope;
        if !(s > 0.0) {
            return None;
        }
        let next = x - (hi - lo) / s;
        if next > xb {
            return None;
        }
        if !(next > x) {
            return Some(x);
        }
        x = next;
    }
    None
}

/// Solves the problem: the time-optimal squared speeds and accelerations.
pub fn solve(pb: &Problem<'_>) -> Result<Solution, Infeasible> {
    let n = pb.grid.len() - 1;
    let mut k_lo = vec![0.0_f64; n + 1];
    let mut k_hi = vec![0.0_f64; n + 1];
    let mut bound = vec![SetBound::End; n + 1];
    k_lo[n] = pb.x_end;
    k_hi[n] = pb.x_end;
    // Every interval's bands, once (both passes use them).
    let mut all: Vec<Band> = Vec::with_capacity(pb.rows.len());
    let mut band_start = Vec::with_capacity(n + 1);
    let mut x_bounds = Vec::with_capacity(n);
    for i in 0..n {
        band_start.push(all.len());
        let rows = &pb.rows[pb.row_start[i]..pb.row_start[i + 1]];
        x_bounds.push(bands(rows, &mut all).ok_or(Infeasible::Stuck { point: i, rows: None })?);
    }
    band_start.push(all.len());
    let mut scratch: Vec<Band> = Vec::with_capacity(64);
    for i in (0..n).rev() {
        let (xlo, xhi, xhi_tag) = x_bounds[i];
        scratch.clear();
        scratch.extend_from_slice(&all[band_start[i]..band_start[i + 1]]);
        let two_d = 2.0 * (pb.grid[i + 1] - pb.grid[i]);
        scratch.push(Band {
            slope: -1.0 / two_d,
            lo: k_lo[i + 1] / two_d,
            hi: k_hi[i + 1] / two_d,
            tag: K_TAG,
        });
        let xa = xlo.max(0.0);
        let xb = xhi.min(pb.cap[i]);
        if !(xa <= xb) {
            return Err(Infeasible::Stuck { point: i, rows: None });
        }
        let Some((top, meet)) = max_root(&scratch, xa, xb) else {
            let (_, hj, _, lj) = envelope(&scratch, xa);
            let tags = (lj != usize::MAX && hj != usize::MAX).then(|| (scratch[lj].tag, scratch[hj].tag));
            return Err(Infeasible::Stuck { point: i, rows: tags });
        };
        let bottom = min_root(&scratch, xa, top).unwrap_or(top);
        k_lo[i] = bottom;
        k_hi[i] = top;
        bound[i] = match meet {
            None if xb == pb.cap[i] => SetBound::Cap(pb.cap_tag[i]),
            // Bounded by a row that constrains x alone (its u-coefficient vanishes).
            None => SetBound::Rows(xhi_tag),
            Some((lj, hj)) => {
                let (lt, ht) = (scratch[lj].tag, scratch[hj].tag);
                if ht == K_TAG {
                    SetBound::Decelerate(lt)
                } else if lt == K_TAG {
                    SetBound::Rows(ht)
                } else {
                    SetBound::Rows(lt)
                }
            }
        };
    }
    if !(pb.x_start >= k_lo[0] * (1.0 - 1e-9) - 1e-300 && pb.x_start <= k_hi[0] * (1.0 + 1e-9) + 1e-300) {
        return Err(Infeasible::Start { lo: k_lo[0], hi: k_hi[0] });
    }
    let mut x = vec![0.0_f64; n + 1];
    let mut u = vec![0.0_f64; n];
    let mut active = vec![Active::Follow(SetBound::End); n];
    let mut xi = pb.x_start;
    for i in 0..n {
        xi = xi.clamp(k_lo[i], k_hi[i]);
        x[i] = xi;
        let band = &all[band_start[i]..band_start[i + 1]];
        let two_d = 2.0 * (pb.grid[i + 1] - pb.grid[i]);
        let (hi, hj, _, _) = envelope(band, xi);
        let follow = (k_hi[i + 1] - xi) / two_d;
        let (mut ui, act) = if hj != usize::MAX && hi <= follow {
            (hi, Active::Row(band[hj].tag))
        } else {
            (follow, Active::Follow(bound[i + 1]))
        };
        ui = ui.max((k_lo[i + 1] - xi) / two_d);
        let xn = (xi + two_d * ui).clamp(k_lo[i + 1], k_hi[i + 1]).max(0.0);
        u[i] = (xn - xi) / two_d;
        active[i] = act;
        if xi <= 0.0 && xn <= 0.0 {
            return Err(Infeasible::Halt { interval: i });
        }
        xi = xn;
    }
    x[n] = xi;
    Ok(Solution { x, u, active })
}

/// Durations of the intervals of a solution: `2 Δ_i / (√x_i + √x_{i+1})`.
pub fn interval_times(grid: &[f64], x: &[f64]) -> Vec<f64> {
    (0..grid.len() - 1)
        .map(|i| 2.0 * (grid[i + 1] - grid[i]) / (x[i].max(0.0).sqrt() + x[i + 1].max(0.0).sqrt()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A double integrator s̈ = u with |u| ≤ a and ṡ ≤ v over length L: the trapezoid (or
    /// triangle) time, approached from above as the grid refines.
    #[test]
    fn double_integrator_is_a_trapezoid() {
        let (a, v, l) = (2.0, 0.5, 1.0);
        let exact = l / v + v / a;
        let mut last_err = f64::INFINITY;
        for n in [10, 40, 160, 640] {
            let grid: Vec<f64> = (0..=n).map(|k| l * k as f64 / n as f64).collect();
            let rows: Vec<Row> = (0..n).map(|_| Row { p: 1.0, q: 0.0, lo: -a, hi: a, tag: 1 }).collect();
            let row_start: Vec<usize> = (0..=n).collect();
            let cap = vec![v * v; n + 1];
            let cap_tag = vec![2; n + 1];
            let pb = Problem {
                grid: &grid,
                rows: &rows,
                row_start: &row_start,
                cap: &cap,
                cap_tag: &cap_tag,
                x_start: 0.0,
                x_end: 0.0,
            };
            let sol = solve(&pb).unwrap();
            let t: f64 = interval_times(&grid, &sol.x).iter().sum();
            let err = t - exact;
            assert!(err >= -1e-9, "faster than the optimum: {t} < {exact}");
            assert!(err <= last_err + 1e-12, "error grew: {err} after {last_err}");
            last_err = err;
        }
        // Constant u per interval misses a switch inside an interval by at most about one
        // interval's time (1/640 of the length at 0.5 m/s: 3 ms of 2.25 s).
        assert!(last_err < 2e-3 * exact, "n = 640: {last_err}");
    }
}
