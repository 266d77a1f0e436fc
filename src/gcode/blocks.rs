//! Which program line runs when: the time span of every line that moves or dwells, on the
//! trajectory planned from its [`Translation`].
//!
//! A move's span ends when the path reaches its waypoint (at an exact stop, the end of its
//! piece; inside a blended chain, when the path passes the corner: the middle of the corner's
//! blend arc) and starts where the previous one ended; a dwell's span is its part of its
//! waypoint's dwell piece. A line with a dwell and a move (`G4 P1 X2`) spans both. The spans
//! tile the trajectory from 0 to its duration, so every sample lies in a block.

use super::{SourceKind, Translation};
use crate::planner::{PieceKind, Trajectory};

/// One program line's time span.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockTime {
    /// 1-based program line.
    pub line: usize,
    /// Its N number.
    pub n: Option<f64>,
    /// Start (s).
    pub t_start: f64,
    /// End (s).
    pub t_end: f64,
}

/// The spans of the lines of `tr` on `trajectory` (planned from `tr.waypoints`), in program
/// order.
pub fn block_times(tr: &Translation, trajectory: &Trajectory) -> Vec<BlockTime> {
    let n = tr.waypoints.len();
    // Move span (start, arrival) per waypoint, and dwell span per waypoint.
    let mut arrive: Vec<Option<(f64, f64)>> = vec![None; n];
    let mut dwell: Vec<Option<(f64, f64)>> = vec![None; n];
    for (index, p) in trajectory.pieces().iter().enumerate() {
        match p.kind {
            PieceKind::Dwell => {
                if let Some(d) = dwell.get_mut(p.last_waypoint) {
                    *d = Some((p.t_start, p.t_end));
                }
            }
            PieceKind::Blended => {
                let corners = trajectory.corner_times(index);
                let (first, last) = (p.first_waypoint, p.last_waypoint);
                let mut t0 = p.t_start;
                // The chain's waypoints, unless the planner dropped some inside it.
                let interior = last.saturating_sub(first + 1);
                for w in first + 1..=last.min(n - 1) {
                    let t1 = if w == last {
                        p.t_end
                    } else if corners.len() == interior {
                        corners[w - first - 1]
                    } else {
                        p.t_start + (p.t_end - p.t_start) * (w - first) as f64 / (last - first) as f64
                    };
                    arrive[w] = Some((t0, t1));
                    t0 = t1;
                }
            }
            _ => {
                if let Some(a) = arrive.get_mut(p.last_waypoint) {
                    *a = Some((p.t_start, p.t_end));
                }
            }
        }
    }
    let mut out: Vec<BlockTime> = Vec::with_capacity(tr.source_map.len());
    // Time already given to earlier dwells of the same waypoint.
    let mut dwell_used = (usize::MAX, 0.0);
    let mut clock = 0.0_f64;
    for e in &tr.source_map {
        let span = match e.kind {
            SourceKind::Move => arrive.get(e.waypoint).copied().flatten(),
            SourceKind::Dwell(seconds) => dwell.get(e.waypoint).copied().flatten().map(|(a, b)| {
                if dwell_used.0 != e.waypoint {
                    dwell_used = (e.waypoint, 0.0);
                }
                let s = (a + dwell_used.1).min(b);
                dwell_used.1 += seconds;
                (s, (a + dwell_used.1).min(b))
            }),
        };
        // A part the planner did not keep (a zero dwell) takes no time.
        let (t_start, t_end) = span.unwrap_or((clock, clock));
        clock = clock.max(t_end);
        match out.last_mut() {
            Some(b) if b.line == e.line => {
                b.t_start = b.t_start.min(t_start);
                b.t_end = b.t_end.max(t_end);
            }
            _ => out.push(BlockTime { line: e.line, n: e.n, t_start, t_end }),
        }
    }
    out
}
