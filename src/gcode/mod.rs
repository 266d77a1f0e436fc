//! G-code (RS274/NGC, LinuxCNC's dialect) programs into planner waypoints.
//!
//! [`translate`](fn@translate) turns program text plus [`Options`] into the planner's
//! [`Waypoint`]s (per-waypoint feed, corner tolerance, dwell, arc
//! radius tolerance), [`GcodeWarning`]s and a source map (waypoint → program line and N
//! number). Pure: no I/O, no wire types. Layers: [`lex`] (lines, comments, words), [`parse`]
//! (one block: codes, values, modal groups, refusals), [`translate`](mod@translate) (the modal
//! state and LinuxCNC's order of execution, moves and arcs), [`angles`] (A/B/C conventions),
//! [`frame`] (the work frame: program axes in the base frame), [`blocks`] (which block runs
//! when, on a planned trajectory).
//!
//! Units: lengths in program units (G21 mm = 0.001 m, G20 inch = 0.0254 m) into m, F in units
//! per minute into m/s, A/B/C in degrees into rad. Program X0 Y0 Z0 is
//! [`Options::work_origin`] in the base frame; the program axes are the columns of
//! [`Options::work_rotation`] (by default +Z against gravity: [`WorkRotation::from_gravity`]).

pub mod angles;
pub mod blocks;
pub mod frame;
pub mod lex;
pub mod parse;
pub mod translate;

use core::fmt;

use crate::model::Pose;
use crate::planner::Waypoint;

pub use angles::AngleConvention;
pub use blocks::{BlockTime, block_times};
pub use frame::{FrameError, WorkRotation};
pub use translate::translate;

/// Length units of a program.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    /// G21: millimetres.
    Mm,
    /// G20: inches.
    Inch,
}

impl Units {
    /// Metres per program unit.
    pub fn metres(self) -> f64 {
        match self {
            Self::Mm => 1e-3,
            Self::Inch => 0.0254,
        }
    }

    /// LinuxCNC's smallest arc radius, in program units (0.00005 in, 0.00127 mm).
    pub fn min_radius(self) -> f64 {
        match self {
            Self::Mm => 0.00127,
            Self::Inch => 0.00005,
        }
    }

    /// LinuxCNC's arc radius tolerance t, in program units: `2 × 0.001 in × √2` or
    /// `2 × 0.01 mm × √2`.
    pub fn radius_tolerance(self) -> f64 {
        match self {
            Self::Mm => 2.0 * 0.01 * core::f64::consts::SQRT_2,
            Self::Inch => 2.0 * 0.001 * core::f64::consts::SQRT_2,
        }
    }

    /// "mm" or "inch".
    pub fn name(self) -> &'static str {
        match self {
            Self::Mm => "mm",
            Self::Inch => "inch",
        }
    }
}

/// How G0 moves are planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RapidMode {
    /// The tool point on a straight line (LinuxCNC's G0), without feed cap: a linear move
    /// whose waypoint has no feed.
    #[default]
    Linear,
    /// Each slider on its own profile (the planner's rapid move): faster, but the tool point
    /// leaves the straight line between the end points.
    Slider,
}

/// What the translation needs besides the text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Units of a program that sets none (G20/G21) before its first length word; `None`: such
    /// a program is refused at that word.
    pub units: Option<Units>,
    /// The pose before the first line (base frame, m and rad).
    pub start: Pose,
    /// Base-frame position (m) of program X0 Y0 Z0.
    pub work_origin: [f64; 3],
    /// The program axes in the base frame: base position = `work_origin + W (X, Y, Z)`.
    pub work_rotation: WorkRotation,
    /// How A/B/C map onto the pose angles.
    pub angles: AngleConvention,
    /// How G0 is planned.
    pub rapid: RapidMode,
    /// The corner tolerance (m) of a `G64` without P; `None`: 0 (exact stop) and a warning.
    pub plain_g64_tolerance: Option<f64>,
    /// The most moves (waypoints after the start) the caller takes; `None`: no limit. A longer
    /// program is refused ([`GcodeError::too_large`]) at the line of its first move beyond the
    /// limit, as soon as that line is read: the rest is never translated, so the translation's
    /// memory stays bounded by the limit whatever the text's length.
    pub max_moves: Option<usize>,
}

impl Options {
    /// The defaults for a robot whose home pose is `home` and whose gravity is `gravity`
    /// (base frame): start at home, program zero at the home pose's tool point, program +Z
    /// against gravity ([`WorkRotation::from_gravity`]), direct angles, linear rapids, no
    /// units.
    pub fn new(home: Pose, gravity: [f64; 3]) -> Self {
        Self {
            units: None,
            start: home,
            work_origin: [home[0], home[1], home[2]],
            work_rotation: WorkRotation::from_gravity(gravity),
            angles: AngleConvention::Direct,
            rapid: RapidMode::Linear,
            plain_g64_tolerance: None,
            max_moves: None,
        }
    }
}

/// Why a program was not translated: the first error, at its line and column (1-based; the
/// column of the offending word's letter or character; for an arc's geometry the G2/G3 word,
/// else the block's first axis word).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GcodeError {
    /// 1-based physical line.
    pub line: usize,
    /// 1-based character column.
    pub column: usize,
    /// What is wrong.
    pub message: String,
    /// The program is over the caller's [`Options::max_moves`]: a cost limit, not a fault of
    /// the program.
    pub too_large: bool,
}

impl fmt::Display for GcodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "gcode:{}:{}: {}", self.line, self.column, self.message)
    }
}

impl std::error::Error for GcodeError {}

/// Something accepted but not planned as written, reported once per kind (and word) with its
/// first place and how often it occurred.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GcodeWarning {
    /// Machine-readable: `ignored_word`, `plain_g64`, `g64_q_ignored`, `zero_length_move`,
    /// `rotary_feed`, `no_program_end`, `after_program_end`.
    pub code: &'static str,
    /// First line.
    pub line: usize,
    /// Its column.
    pub column: usize,
    /// Occurrences.
    pub count: usize,
    /// What happened.
    pub message: String,
}

/// What a source-map entry stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SourceKind {
    /// The move that reaches the waypoint.
    Move,
    /// A dwell (s) at the waypoint.
    Dwell(f64),
}

/// Where a waypoint's move, or a dwell at it, comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceEntry {
    /// Index into [`Translation::waypoints`].
    pub waypoint: usize,
    /// 1-based program line.
    pub line: usize,
    /// Column of the block's motion word (or first axis word), or of its G4.
    pub column: usize,
    /// The line's N number.
    pub n: Option<f64>,
    /// A move or a dwell.
    pub kind: SourceKind,
}

/// A translated program.
#[derive(Debug, Clone, PartialEq)]
pub struct Translation {
    /// Waypoint 0 is the start pose; each later one ends one move.
    pub waypoints: Vec<Waypoint>,
    /// In program order: one `Move` entry per waypoint after the first, and one `Dwell` entry
    /// per G4.
    pub source_map: Vec<SourceEntry>,
    /// In order of first occurrence.
    pub warnings: Vec<GcodeWarning>,
    /// The work frame the program was read in ([`Options::work_rotation`]).
    pub work_rotation: WorkRotation,
}

impl Translation {
    /// The entry of the move that reaches waypoint `i` (none for the start).
    pub fn move_source(&self, i: usize) -> Option<&SourceEntry> {
        let from = self.source_map.partition_point(|e| e.waypoint < i);
        self.source_map[from..].iter().take_while(|e| e.waypoint == i).find(|e| e.kind == SourceKind::Move)
    }
}
