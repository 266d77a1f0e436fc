//! Reading a solved profile of machine timing: the accelerations the rows admit, where the
//! profile switches inside an interval, why a path has no admissible motion, and the finished
//! timing with its phases and their binding limits.

use super::*;

/// The smallest and the largest `u` that `rows` admit at squared speed `x`.
pub(super) fn u_range(rows: &[Row], x: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in rows.iter().filter(|r| r.p != 0.0) {
        let (a, b) = ((r.lo - r.q * x) / r.p, (r.hi - r.q * x) / r.p);
        let (a, b) = if r.p > 0.0 { (a, b) } else { (b, a) };
        (lo, hi) = (lo.max(a), hi.min(b));
    }
    (lo, hi)
}

/// Where the profile switches inside interval `k`.
pub(super) enum Switch {
    /// At one of its ends already: nothing to split.
    Resolved,
    /// Inside, at this parameter.
    At(f64),
    /// Not located (no neighbour on one side, or equal neighbouring accelerations).
    Unknown,
}

/// Locates the switch inside interval `k` of a solution: the arc of the left neighbour's path
/// acceleration from the interval's start (`x = x_a + 2 u_l (s − s_a)`) meets the arc of the
/// right neighbour's into its end (`x = x_b + 2 u_r (s − s_b)`). For rows that do not change
/// along the interval (a slider coordinate linear in the path parameter) this is the exact
/// switch of the continuous profile, so splitting there removes the smearing of a constant
/// `s̈` per interval; on varying rows it is the secant estimate, refined by the next rounds.
pub(super) fn switch_point(k: usize, grid: &[f64], sol: &reachability::Solution) -> Switch {
    let n = sol.u.len();
    if k == 0 || k + 1 >= n {
        return Switch::Unknown;
    }
    let (sa, sb) = (grid[k], grid[k + 1]);
    let (xa, xb) = (sol.x[k], sol.x[k + 1]);
    let (ul, ur) = (sol.u[k - 1], sol.u[k + 1]);
    let scale = ul.abs().max(ur.abs());
    if !(scale > 0.0) || (ul - ur).abs() <= 1e-9 * scale {
        return Switch::Unknown;
    }
    // x_a + 2 u_l (s − s_a) = x_b + 2 u_r (s − s_b).
    let s = (xb - xa + 2.0 * ul * sa - 2.0 * ur * sb) / (2.0 * (ul - ur));
    let eps = 1e-6 * (sb - sa);
    if !s.is_finite() {
        Switch::Unknown
    } else if (s - sa).abs() <= eps || (s - sb).abs() <= eps {
        Switch::Resolved
    } else if s > sa && s < sb {
        Switch::At(s)
    } else {
        Switch::Unknown
    }
}

/// Names an infeasibility.
pub(super) fn infeasible(m: &Model<'_>, ivs: &[Interval], e: Infeasible, lim: &PathLimits) -> TimingError {
    let describe = |t: u32| match binding(t) {
        Some(Binding { source: LimitSource::Slider(i), limit: Limit::Force }) => {
            format!("the force limit of leg {} ({} N)", i + 1, lim.slider_force)
        }
        Some(Binding { source: LimitSource::Slider(i), limit: Limit::Acceleration }) => {
            format!("the acceleration limit of slider {} ({} m/s²)", i + 1, lim.slider_acceleration)
        }
        Some(b) => format!("the {} limit of {}", b.limit, b.source),
        None => "the path's end at rest".into(),
    };
    let at = |k: usize| {
        let k = k.min(ivs.len() - 1);
        (ivs[k].a.s, ivs[k].seg)
    };
    match e {
        Infeasible::Stuck { point, rows } => {
            let (s, seg) = at(point);
            let why = match rows {
                Some((a, b)) if a != b => format!("{} and {} cannot both hold", describe(a), describe(b)),
                Some((a, _)) => format!("{} cannot hold", describe(a)),
                None => "the limits leave no admissible motion".into(),
            };
            m.error(s, seg, format!("no speed along the path keeps the limits: {why} (even at rest or creeping)"))
        }
        Infeasible::Start { lo, .. } => m.error(
            0.0,
            0,
            format!("the limits cannot be kept when starting from rest (the path needs a squared speed of at least {lo:.3e} there)"),
        ),
        Infeasible::Halt { interval } => {
            let (s, seg) = at(interval);
            m.error(s, seg, "the limits stop the motion on the path (no admissible speed above zero)".into())
        }
    }
}

/// Relative change of the path speed over an interval that follows a speed cap above which it
/// is not called a cruise.
pub(super) const CRUISE_CHANGE: f64 = 0.05;

/// Times and phases of a solution.
pub(super) fn finish(sol: reachability::Solution, grid: Vec<f64>, seg: Vec<u32>) -> MachineTiming {
    let n = seg.len();
    let dts = reachability::interval_times(&grid, &sol.x);
    let mut times = Vec::with_capacity(n + 1);
    let mut t = 0.0;
    for dt in &dts {
        times.push(t);
        t += dt;
    }
    times.push(t);
    let mut phases: LocalPhases = Vec::new();
    for k in 0..n {
        let u = sol.u[k];
        let (kind, b) = match sol.active[k] {
            Active::Row(tg) => {
                (if u >= 0.0 { PhaseKind::Accelerate } else { PhaseKind::Decelerate }, binding(tg))
            }
            // Following a speed cap is a cruise, unless the interval holds a start or a stop
            // (from rest to the cap within it, e.g. a feed reached in 2 ms): then it accelerates
            // or decelerates, bound by no limit of its own (the phase table says what happens).
            Active::Follow(SetBound::Cap(tg)) => {
                let (v0, v1) = (sol.x[k].max(0.0).sqrt(), sol.x[k + 1].max(0.0).sqrt());
                if v1 > (1.0 + CRUISE_CHANGE) * v0 {
                    (PhaseKind::Accelerate, None)
                } else if v0 > (1.0 + CRUISE_CHANGE) * v1 {
                    (PhaseKind::Decelerate, None)
                } else {
                    (PhaseKind::Cruise, binding(tg))
                }
            }
            Active::Follow(SetBound::Rows(tg)) => (PhaseKind::Cruise, binding(tg)),
            Active::Follow(SetBound::Decelerate(tg)) => (PhaseKind::Decelerate, binding(tg)),
            Active::Follow(SetBound::End) => (PhaseKind::Decelerate, None),
        };
        let (t0, t1) = (times[k], times[k + 1]);
        if !(t1 > t0) {
            continue;
        }
        match phases.last_mut() {
            Some(last) if last.2 == kind && last.3 == b => last.1 = t1,
            _ => phases.push((t0, t1, kind, b)),
        }
    }
    MachineTiming { grid, seg, x: sol.x, u: sol.u, times, phases, hint: Hint::default() }
}
