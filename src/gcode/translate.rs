//! The interpreter: LinuxCNC's modal state and order of execution over the blocks, into
//! waypoints.
//!
//! Modal state at the start: G17, G90, G91.1, G94, no motion mode, no feed, path mode = the
//! request's `blend_tolerance` (waypoints without a corner tolerance of their own), units =
//! [`Options::units`] or none. Within a block the order of execution is LinuxCNC's: feed mode,
//! F, S, T, M6, M3-M5, M7-M9, dwell (G4), plane, units, cutter compensation, tool length,
//! coordinate system, path mode, distance modes, canned-cycle return, motion, stop (M0 M1 M2
//! M30).
//!
//! - F is kept in m/s: it keeps its physical value across a later G20/G21 (LinuxCNC converts
//!   it); an F set before any units takes the first units set.
//! - A move to the current pose (all six coordinates within 1e-12) is dropped with a warning
//!   (`zero_length_move`); its F stays modal and a G4 on its line still dwells.
//! - The corner at the end of a move gets the path mode in force when the move was programmed
//!   (G61/G61.1: 0, G64 P: P, plain G64: `plain_g64_tolerance` or 0 with a warning). The
//!   planner rounds corners between linear moves only; a G0 in `rapid: "linear"` mode is an
//!   exact stop at both ends (the corners next to it get 0), and G4, M0 and M1 are exact stops.

use super::frame::{pose_angles_in, word_angles_in};
use super::lex::{Lexer, LineKind, lines};
use super::parse::{Block, Group, ValueAt, code_name, parse};
use super::{GcodeError, GcodeWarning, Options, RapidMode, SourceEntry, SourceKind, Translation, Units};
use crate::model::Pose;
use crate::planner::types::MIN_MOVE;
use crate::planner::{Move, Waypoint};

/// The accepted-and-ignored words: (word, what it is).
const IGNORED_M: &[(u16, &str)] = &[
    (30, "M3 (spindle on, clockwise)"),
    (40, "M4 (spindle on, counter-clockwise)"),
    (50, "M5 (spindle stop)"),
    (60, "M6 (tool change)"),
    (70, "M7 (mist coolant)"),
    (80, "M8 (flood coolant)"),
    (90, "M9 (coolant off)"),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Plane {
    Xy,
    Zx,
    Yz,
}

impl Plane {
    /// Indices (first in-plane axis, second, the plane's axis) into x, y, z: a1 × a2 = axis.
    fn axes(self) -> (usize, usize, usize) {
        match self {
            Self::Xy => (0, 1, 2),
            Self::Zx => (2, 0, 1),
            Self::Yz => (1, 2, 0),
        }
    }

    fn code(self) -> &'static str {
        match self {
            Self::Xy => "G17",
            Self::Zx => "G18",
            Self::Yz => "G19",
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Xy => "XY",
            Self::Zx => "ZX",
            Self::Yz => "YZ",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Motion {
    Rapid,
    Feed,
    Cw,
    Ccw,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Feed {
    /// m/s.
    Mps(f64),
    /// Units per minute, before any units were set.
    Pending(f64),
}

/// Offset letters per axis index x, y, z.
const OFFSET: [u8; 3] = [b'I', b'J', b'K'];
const AXIS: [u8; 3] = [b'X', b'Y', b'Z'];
const ROTARY: [u8; 3] = [b'A', b'B', b'C'];

struct State<'a> {
    opts: &'a Options,
    units: Option<Units>,
    plane: Plane,
    incremental: bool,
    arc_absolute: bool,
    motion: Option<Motion>,
    feed: Option<Feed>,
    /// The corner tolerance (m) of the path mode; `None`: the request's.
    path_mode: Option<f64>,
    /// Program position (m, program frame) and A B C (degrees).
    pos: [f64; 3],
    abc: [f64; 3],
    seen_motion: bool,
    /// The key of each warning (its code and word), aligned with `out.warnings`.
    warn_keys: Vec<String>,
    out: Translation,
}

fn err(line: usize, column: usize, message: impl Into<String>) -> GcodeError {
    GcodeError { line, column, message: message.into(), too_large: false }
}

/// Shortest decimal of a value for messages.
fn num(x: f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    if r == 0.0 { "0".into() } else { format!("{r}") }
}

impl State<'_> {
    fn warn(
        &mut self,
        code: &'static str,
        key: &str,
        line: usize,
        column: usize,
        message: impl FnOnce() -> String,
    ) {
        // Warnings are few: a linear search is cheap.
        let found =
            self.out.warnings.iter().zip(&self.warn_keys).position(|(w, k)| w.code == code && k == key);
        if let Some(i) = found {
            self.out.warnings[i].count += 1;
            return;
        }
        self.warn_keys.push(key.to_string());
        self.out.warnings.push(GcodeWarning { code, line, column, count: 1, message: message() });
    }

    /// Metres per program unit at a length word.
    fn unit(&mut self, line: usize, column: usize) -> Result<f64, GcodeError> {
        if self.units.is_none() {
            self.units = self.opts.units;
        }
        self.units.map(Units::metres).ok_or_else(|| {
            err(
                line,
                column,
                "a length before any units: the program sets neither G20 nor G21 before it, and gcode_options.units is not given",
            )
        })
    }

    fn last(&self) -> &Waypoint {
        &self.out.waypoints[self.out.waypoints.len() - 1]
    }

    fn last_mut(&mut self) -> &mut Waypoint {
        let n = self.out.waypoints.len();
        &mut self.out.waypoints[n - 1]
    }

    /// Makes the current waypoint an exact stop (not the start, whose corner is unused).
    fn exact_stop(&mut self) {
        if self.out.waypoints.len() > 1 {
            self.last_mut().blend_tolerance = Some(0.0);
        }
    }

    /// The base-frame position of a program position (m): `work_origin + W pos`.
    fn base(&self, pos: &[f64; 3]) -> [f64; 3] {
        let o = self.opts.work_origin;
        let p = self.opts.work_rotation.to_base(*pos);
        [o[0] + p[0], o[1] + p[1], o[2] + p[2]]
    }

    /// The base-frame pose of a program position.
    fn pose(&self, pos: &[f64; 3], abc: &[f64; 3], line: usize, column: usize) -> Result<Pose, GcodeError> {
        let prev = self.last().pose;
        let [psi, theta, phi] =
            pose_angles_in(self.opts.angles, &self.opts.work_rotation, *abc, [prev[3], prev[4], prev[5]])
                .map_err(|m| err(line, column, m))?;
        let [x, y, z] = self.base(pos);
        Ok([x, y, z, psi, theta, phi])
    }

    fn feed_mps(&mut self, line: usize, column: usize) -> Result<f64, GcodeError> {
        match self.feed {
            None => Err(err(line, column, "feed move with zero feed rate (no F yet)")),
            Some(Feed::Mps(f)) if f > 0.0 => Ok(f),
            Some(Feed::Mps(_)) => Err(err(line, column, "feed move with zero feed rate (F0 in force)")),
            Some(Feed::Pending(raw)) => {
                let u = self.unit(line, column)?;
                let f = raw * u / 60.0;
                self.feed = Some(Feed::Mps(f));
                self.feed_mps(line, column)
            }
        }
    }
}

/// Translates a program. The first error stops it.
pub fn translate(text: &str, opts: &Options) -> Result<Translation, GcodeError> {
    let start = opts.start;
    let w = &opts.work_rotation;
    // The start in program coordinates: Wᵀ (start - work_origin), its angles by Wᵀ R W.
    let abc = word_angles_in(opts.angles, w, [start[3], start[4], start[5]]);
    let o = opts.work_origin;
    let mut st = State {
        opts,
        units: None,
        plane: Plane::Xy,
        incremental: false,
        arc_absolute: false,
        motion: None,
        feed: None,
        path_mode: None,
        pos: w.to_work([start[0] - o[0], start[1] - o[1], start[2] - o[2]]),
        abc,
        seen_motion: false,
        warn_keys: Vec::new(),
        out: Translation {
            waypoints: vec![Waypoint::new(start, Move::Linear)],
            source_map: Vec::new(),
            warnings: Vec::new(),
            work_rotation: *w,
        },
    };
    let mut lexer = Lexer::default();
    let mut block = Block::default();
    let mut first_nonblank = true;
    let mut percent_open = false;
    let mut ended = false;
    let mut last_line = 0;
    let mut after_end: Option<(usize, usize)> = None;
    for (line, text) in lines(text) {
        last_line = line;
        if ended {
            if after_end.is_none() && !text.trim().is_empty() && text.trim() != "%" {
                after_end = Some((line, 0));
            }
            if let Some((_, n)) = after_end.as_mut()
                && !text.trim().is_empty()
            {
                *n += 1;
            }
            continue;
        }
        match lexer.lex(line, text)? {
            LineKind::Blank => continue,
            LineKind::Percent(col) => {
                if first_nonblank {
                    percent_open = true;
                } else if percent_open {
                    ended = true;
                } else {
                    return Err(err(
                        line,
                        col,
                        "'%' only opens a program on its first line and then closes it; this program was not opened with '%'",
                    ));
                }
            }
            LineKind::Words => {
                parse(line, &lexer.words, &mut block)?;
                ended = execute(&mut st, line, &block)?;
                if let Some(max) = opts.max_moves
                    && st.out.waypoints.len() > max.saturating_add(1)
                {
                    return Err(GcodeError {
                        line,
                        column: 1,
                        message: format!(
                            "the program has more than {max} moves by this line, over the limit of {max} moves"
                        ),
                        too_large: true,
                    });
                }
            }
        }
        first_nonblank = false;
    }
    // In order of first occurrence: line, then column.
    st.out.warnings.sort_by_key(|w| (w.line, w.column));
    if let Some((line, count)) = after_end {
        st.out.warnings.push(GcodeWarning {
            code: "after_program_end",
            line,
            column: 1,
            count,
            message: format!("{count} line(s) after the end of the program are ignored"),
        });
    }
    if !ended {
        st.out.warnings.push(GcodeWarning {
            code: "no_program_end",
            line: last_line.max(1),
            column: 1,
            count: 1,
            message: "the program has no end (M2, M30 or a closing %): it is planned to its last line (LinuxCNC refuses it)".into(),
        });
    }
    Ok(st.out)
}

/// Executes one block; `Ok(true)` when it ends the program.
fn execute(st: &mut State, line: usize, b: &Block) -> Result<bool, GcodeError> {
    // An O number alone before the first motion is a program number.
    if let Some(o) = b.get(b'O') {
        let alone = b.g.is_empty()
            && b.m.is_empty()
            && b.n.is_none()
            && b.values.iter().enumerate().all(|(i, v)| v.is_none() || i == (b'O' - b'A') as usize);
        if !alone || st.seen_motion {
            return Err(err(
                line,
                o.column,
                "O words are not supported except a program number alone on its line before the first move (O-word flow control is not)",
            ));
        }
        return Ok(false);
    }
    // Words that need a user on this block.
    let g4 = b.has_g(40);
    let g64 = b.has_g(640);
    if let Some(q) = b.get(b'Q') {
        if g64.is_none() {
            return Err(err(line, q.column, "a Q word is only accepted with G64 (and ignored there)"));
        }
        st.warn("g64_q_ignored", "G64 Q", line, q.column, || {
            "G64 Q (naive cam tolerance) is ignored: corners are blended within P".into()
        });
    }
    // Feed mode (G94 is the only one), F.
    if let Some(f) = b.get(b'F') {
        // F0 is a feed (LinuxCNC's rule): refused only by a feed move that would run at it.
        if !(f.value >= 0.0) {
            return Err(err(line, f.column, format!("the feed rate must be >= 0, got F{}", f.value)));
        }
        st.feed = Some(match st.units {
            Some(u) => Feed::Mps(f.value * u.metres() / 60.0),
            None => Feed::Pending(f.value),
        });
    }
    // S, T, M6, spindle, coolant: accepted and ignored.
    if let Some(s) = b.get(b'S') {
        st.warn("ignored_word", "S", line, s.column, || "S (spindle speed) is accepted and ignored".into());
    }
    if let Some(t) = b.get(b'T') {
        st.warn("ignored_word", "T", line, t.column, || "T (tool select) is accepted and ignored".into());
    }
    for m in &b.m {
        if let Some((_, what)) = IGNORED_M.iter().find(|(c, _)| *c == m.code) {
            st.warn("ignored_word", &code_name('M', m.code), line, m.column, || {
                format!("{what} is accepted and ignored")
            });
        }
    }
    // Dwell.
    if let Some(g) = g4 {
        let p = b.get(b'P').ok_or_else(|| err(line, g.column, "G4 needs a P word (the dwell in seconds)"))?;
        if !(p.value >= 0.0) {
            return Err(err(line, p.column, format!("the dwell must be >= 0 s, got P{}", p.value)));
        }
        if p.value > crate::planner::types::MAX_DWELL {
            return Err(err(
                line,
                p.column,
                format!("the dwell P{} s is longer than the limit of 1e6 s", p.value),
            ));
        }
        let w = st.out.waypoints.len() - 1;
        st.last_mut().dwell += p.value;
        st.exact_stop();
        st.out.source_map.push(SourceEntry {
            waypoint: w,
            line,
            column: g.column,
            n: b.n,
            kind: SourceKind::Dwell(p.value),
        });
    }
    // Plane.
    if let Some(c) = b.g_of(Group::Plane) {
        st.plane = match c.code {
            170 => Plane::Xy,
            180 => Plane::Zx,
            _ => Plane::Yz,
        };
    }
    // Units.
    if let Some(c) = b.g_of(Group::Units) {
        let u = if c.code == 200 { Units::Inch } else { Units::Mm };
        st.units = Some(u);
        if let Some(Feed::Pending(raw)) = st.feed {
            st.feed = Some(Feed::Mps(raw * u.metres() / 60.0));
        }
    }
    // Cutter compensation off, tool length, coordinate system: accepted and ignored.
    for (c, _) in &b.g {
        let what = match c.code {
            400 => "G40 (cutter compensation off) is accepted and ignored",
            490 => "G49 (tool length offset off) is accepted and ignored",
            430 => {
                "G43 (tool length offset) is accepted and ignored: the program is planned for the robot's tool point C"
            }
            540 => {
                "G54 (work coordinate system 1) is accepted and ignored: program zero is gcode_options.work_origin"
            }
            970 => "G97 (spindle speed mode) is accepted and ignored",
            980 => "G98 (canned cycle return) is accepted and ignored",
            990 => "G99 (canned cycle return) is accepted and ignored",
            800 => "G80 (cancel canned cycle) is accepted: it only clears the motion mode",
            _ => continue,
        };
        let key = what.split(' ').next().unwrap_or("");
        st.warn("ignored_word", key, line, c.column, || what.to_string());
    }
    // Path mode.
    if let Some(c) = b.g_of(Group::PathControl) {
        st.path_mode = match c.code {
            610 | 611 => Some(0.0),
            _ => match b.get(b'P') {
                Some(p) => {
                    if !(p.value >= 0.0) {
                        return Err(err(
                            line,
                            p.column,
                            format!("the G64 tolerance must be >= 0, got P{}", p.value),
                        ));
                    }
                    let u = st.unit(line, p.column)?;
                    Some(p.value * u)
                }
                None => match st.opts.plain_g64_tolerance {
                    Some(t) => Some(t),
                    None => {
                        st.warn("plain_g64", "G64 ", line, c.column, || {
                            "G64 without P (best speed, no limit in LinuxCNC) is planned with corner tolerance 0 (exact stops): give P, or gcode_options.plain_g64_tolerance".into()
                        });
                        Some(0.0)
                    }
                },
            },
        };
    }
    // Distance modes.
    if let Some(c) = b.g_of(Group::Distance) {
        st.incremental = c.code == 910;
    }
    if let Some(c) = b.g_of(Group::ArcDistance) {
        st.arc_absolute = c.code == 901;
    }
    // Motion.
    let motion_word = b.g_of(Group::Motion);
    if let Some(c) = motion_word {
        st.motion = match c.code {
            0 => Some(Motion::Rapid),
            10 => Some(Motion::Feed),
            20 => Some(Motion::Cw),
            30 => Some(Motion::Ccw),
            _ => None,
        };
    }
    let first_axis =
        [b'X', b'Y', b'Z', b'A', b'B', b'C'].iter().filter_map(|&l| b.get(l)).min_by_key(|v| v.column);
    let arc_words = [b'I', b'J', b'K', b'R'].iter().filter_map(|&l| b.get(l)).min_by_key(|v| v.column);
    let is_arc = matches!(st.motion, Some(Motion::Cw | Motion::Ccw));
    if let Some(w) = arc_words.filter(|_| !is_arc) {
        let l = [b'I', b'J', b'K', b'R'].iter().find(|&&l| b.get(l).map(|v| v.column) == Some(w.column));
        let l = l.map_or('I', |&l| l as char);
        return Err(err(line, w.column, format!("{l} word with no arc (G2 or G3) in force")));
    }
    let moves = first_axis.is_some() || (is_arc && arc_words.is_some());
    // P: G4's, G64's, or an arc's turn count; never two of them.
    if let Some(p) = b.get(b'P') {
        let users = usize::from(g4.is_some()) + usize::from(g64.is_some()) + usize::from(is_arc && moves);
        if users == 0 {
            return Err(err(line, p.column, "a P word needs G4, G64 or an arc (G2 or G3) on its line"));
        }
        if users > 1 {
            return Err(err(
                line,
                p.column,
                "a P word with two users on one line (G4, G64, an arc): put them on separate lines",
            ));
        }
    }
    if moves {
        let Some(motion) = st.motion else {
            let col = first_axis.or(arc_words).map_or(1, |v| v.column);
            return Err(err(
                line,
                col,
                "axis words with no motion mode in force (G0, G1, G2 or G3 first; G80 clears it)",
            ));
        };
        let column =
            motion_word.map_or_else(|| first_axis.or(arc_words).map_or(1, |v| v.column), |c| c.column);
        st.seen_motion = true;
        match motion {
            Motion::Rapid | Motion::Feed => linear(st, line, column, b, motion == Motion::Rapid)?,
            Motion::Cw | Motion::Ccw => arc(st, line, column, b, motion == Motion::Ccw)?,
        }
    }
    // Stop.
    for m in &b.m {
        match m.code {
            0 | 10 => {
                st.exact_stop();
                let key = code_name('M', m.code);
                st.warn("ignored_word", &key, line, m.column, || {
                    format!("{key} (program pause) is planned as an exact stop; there is no pause")
                });
            }
            20 | 300 => return Ok(true),
            _ => {}
        }
    }
    Ok(false)
}

/// The end of a move: program position (m) and A B C (degrees) after the axis words.
fn target(st: &mut State, line: usize, b: &Block) -> Result<([f64; 3], [f64; 3]), GcodeError> {
    let mut pos = st.pos;
    let mut abc = st.abc;
    for k in 0..3 {
        if let Some(v) = b.get(AXIS[k]) {
            let u = st.unit(line, v.column)?;
            pos[k] = if st.incremental { pos[k] + v.value * u } else { v.value * u };
        }
        if let Some(v) = b.get(ROTARY[k]) {
            abc[k] = if st.incremental { abc[k] + v.value } else { v.value };
        }
    }
    Ok((pos, abc))
}

fn same_pose(a: &Pose, b: &Pose) -> bool {
    (0..6).all(|k| (a[k] - b[k]).abs() <= MIN_MOVE)
}

fn push_move(
    st: &mut State,
    line: usize,
    column: usize,
    n: Option<f64>,
    w: Waypoint,
    pos: [f64; 3],
    abc: [f64; 3],
) {
    st.pos = pos;
    st.abc = abc;
    st.out.waypoints.push(w);
    st.out.source_map.push(SourceEntry {
        waypoint: st.out.waypoints.len() - 1,
        line,
        column,
        n,
        kind: SourceKind::Move,
    });
}

fn drop_zero(st: &mut State, line: usize, column: usize) {
    st.warn("zero_length_move", "a move", line, column, || {
        "a move to the current position is dropped (its F stays modal)".into()
    });
}

fn linear(st: &mut State, line: usize, column: usize, b: &Block, rapid: bool) -> Result<(), GcodeError> {
    let (pos, abc) = target(st, line, b)?;
    let pose = st.pose(&pos, &abc, line, column)?;
    if same_pose(&pose, &st.last().pose) {
        st.pos = pos;
        st.abc = abc;
        drop_zero(st, line, column);
        return Ok(());
    }
    let w = if rapid {
        match st.opts.rapid {
            RapidMode::Slider => Waypoint::new(pose, Move::Rapid),
            RapidMode::Linear => {
                // An exact stop at both ends: a G0 is never blended into a feed move.
                if st.out.waypoints.len() > 1 && st.last().motion == Move::Linear {
                    st.last_mut().blend_tolerance = Some(0.0);
                }
                Waypoint { blend_tolerance: Some(0.0), ..Waypoint::new(pose, Move::Linear) }
            }
        }
    } else {
        let feed = st.feed_mps(line, column)?;
        let from = st.last().pose;
        let rotary_only = (0..3).all(|k| (pose[k] - from[k]).abs() <= MIN_MOVE);
        let feed = if rotary_only {
            st.warn("rotary_feed", "F on a rotary", line, column, || {
                "F on a rotary-only move (A/B/C, no X/Y/Z change) is deg/min in LinuxCNC; the planner has no angular feed: the move is planned on the coordinate and machine limits".into()
            });
            None
        } else {
            Some(feed)
        };
        // A G0 before this move ended in an exact stop already.
        Waypoint { feed, blend_tolerance: st.path_mode, ..Waypoint::new(pose, Move::Linear) }
    };
    push_move(st, line, column, b.n, w, pos, abc);
    Ok(())
}

fn fmt3(v: &[f64; 3]) -> String {
    format!("({}, {}, {})", num(v[0]), num(v[1]), num(v[2]))
}

fn arc(st: &mut State, line: usize, column: usize, b: &Block, ccw: bool) -> Result<(), GcodeError> {
    let (i1, i2, ia) = st.plane.axes();
    let plane = st.plane;
    if let Some(k) = b.get(OFFSET[ia]) {
        return Err(err(
            line,
            k.column,
            format!(
                "{} word given for an arc in the {} plane ({})",
                OFFSET[ia] as char,
                plane.name(),
                plane.code()
            ),
        ));
    }
    let feed = st.feed_mps(line, column)?;
    let start_pos = st.pos;
    let (end_pos, abc) = target(st, line, b)?;
    let u = st.unit(line, column)?;
    let units = st.units.unwrap_or(Units::Mm);
    // In-plane coordinates in program units.
    let p = |v: &[f64; 3]| [v[i1] / u, v[i2] / u];
    let (s, e) = (p(&start_pos), p(&end_pos));
    let offsets: [Option<ValueAt>; 2] = [b.get(OFFSET[i1]), b.get(OFFSET[i2])];
    let r_word = b.get(b'R');
    let min_r = units.min_radius();
    let center: [f64; 2] = match r_word {
        Some(r) => {
            if let Some(o) = offsets.iter().flatten().next() {
                return Err(err(line, o.column, "an arc takes either R or I/J/K offsets, not both"));
            }
            let d = [e[0] - s[0], e[1] - s[1]];
            let chord = d[0].hypot(d[1]);
            if chord * u <= MIN_MOVE {
                return Err(err(
                    line,
                    column,
                    "radius-format arc: the current point is the same as the end point (a full circle needs I/J/K)",
                ));
            }
            let rr = r.value.abs();
            if rr == 0.0 {
                return Err(err(line, r.column, "radius-format arc: R must not be 0"));
            }
            let mut h = 0.5 * chord;
            if rr < h - min_r {
                return Err(err(
                    line,
                    column,
                    format!(
                        "radius-format arc: radius too small to reach the end point (R{} for a chord of {} {})",
                        num(r.value),
                        num(chord),
                        units.name()
                    ),
                ));
            }
            if h > rr * (1.0 - 1e-12) {
                h = rr;
            }
            let dist = (rr * rr - h * h).max(0.0).sqrt();
            let mid = [0.5 * (s[0] + e[0]), 0.5 * (s[1] + e[1])];
            let unit_d = [d[0] / chord, d[1] / chord];
            // Left of the start -> end direction (a1 × a2 = the plane's axis).
            let left = [-unit_d[1], unit_d[0]];
            let cw = !ccw;
            let right_side = (cw && r.value > 0.0) || (!cw && r.value < 0.0);
            let sign = if right_side { -1.0 } else { 1.0 };
            // Any positive radius (LinuxCNC's zero-radius check is the centre format's).
            [mid[0] + sign * dist * left[0], mid[1] + sign * dist * left[1]]
        }
        None => {
            if offsets.iter().all(Option::is_none) {
                return Err(err(line, column, "an arc needs I/J/K offsets (its centre) or R"));
            }
            let c = if st.arc_absolute {
                let (Some(a), Some(bb)) = (offsets[0], offsets[1]) else {
                    let missing = if offsets[0].is_none() { OFFSET[i1] } else { OFFSET[i2] };
                    return Err(err(
                        line,
                        column,
                        format!(
                            "G90.1 (absolute arc centres) needs both in-plane offsets: {} is missing",
                            missing as char
                        ),
                    ));
                };
                [a.value, bb.value]
            } else {
                [s[0] + offsets[0].map_or(0.0, |v| v.value), s[1] + offsets[1].map_or(0.0, |v| v.value)]
            };
            let r1 = (s[0] - c[0]).hypot(s[1] - c[1]);
            let r2 = (e[0] - c[0]).hypot(e[1] - c[1]);
            let describe = || {
                let mut sv = [0.0; 3];
                let mut cv = [0.0; 3];
                let mut ev = [0.0; 3];
                for k in 0..3 {
                    sv[k] = start_pos[k] / u;
                    ev[k] = end_pos[k] / u;
                    cv[k] = sv[k];
                }
                cv[i1] = c[0];
                cv[i2] = c[1];
                format!(
                    "start {}, centre {}, end {}, r1 = {}, r2 = {} {}",
                    fmt3(&sv),
                    fmt3(&cv),
                    fmt3(&ev),
                    num(r1),
                    num(r2),
                    units.name()
                )
            };
            if r1 < min_r || r2 < min_r {
                return Err(err(line, column, format!("zero-radius arc: {}", describe())));
            }
            let t = units.radius_tolerance();
            let e_abs = (r1 - r2).abs();
            if e_abs > 100.0 * t || (e_abs > t && e_abs / r1.max(r2) > 0.001) {
                return Err(err(
                    line,
                    column,
                    format!(
                        "radius to end of arc differs from radius to start by {} {}: {}",
                        num(e_abs),
                        units.name(),
                        describe()
                    ),
                ));
            }
            c
        }
    };
    // Turns.
    let p = match b.get(b'P') {
        None => 1,
        Some(pv) => {
            if !(pv.value >= 1.0 && pv.value.fract() == 0.0 && pv.value <= 1e6) {
                return Err(err(
                    line,
                    pv.column,
                    format!("the arc's P (turn count) must be an integer >= 1, got P{}", pv.value),
                ));
            }
            pv.value as u32
        }
    };
    let pose = st.pose(&end_pos, &abc, line, column)?;
    // The centre (in the start's plane) and the normal (right-hand rule: G3 +axis, G2 -axis)
    // in the work frame, then in the base frame.
    let mut center_w = start_pos;
    center_w[i1] = center[0] * u;
    center_w[i2] = center[1] * u;
    let center3 = st.base(&center_w);
    let mut normal_w = [0.0; 3];
    normal_w[ia] = if ccw { 1.0 } else { -1.0 };
    let normal = st.opts.work_rotation.to_base(normal_w);
    // Start and end coincide in the plane (the planner's test): full turns only.
    let ps = [(start_pos[i1] - center[0] * u), (start_pos[i2] - center[1] * u)];
    let pe = [(end_pos[i1] - center[0] * u), (end_pos[i2] - center[1] * u)];
    let rho = ps[0].hypot(ps[1]);
    let sgn = normal_w[ia];
    // e1 = ps/rho, e2 = n × e1 = sgn (-e1[1], e1[0]) in (a1, a2).
    let (e1, e2) = ([ps[0] / rho, ps[1] / rho], [-sgn * ps[1] / rho, sgn * ps[0] / rho]);
    let signed = (pe[0] * e2[0] + pe[1] * e2[1]).atan2(pe[0] * e1[0] + pe[1] * e1[1]);
    let coincident = (signed * rho).abs() <= crate::planner::types::ARC_TOLERANCE * 1e-3;
    let turns = if coincident { p } else { p - 1 };
    let radius_tolerance = match units {
        Units::Mm => None,
        Units::Inch => Some(units.radius_tolerance() * u),
    };
    let w = Waypoint {
        feed: Some(feed),
        radius_tolerance,
        ..Waypoint::new(pose, Move::Arc { center: center3, normal, turns })
    };
    push_move(st, line, column, b.n, w, end_pos, abc);
    Ok(())
}
