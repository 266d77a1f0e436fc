//! G-code on the wire: `gcode_options`, `hexaslide gcode` / `POST /v1/gcode/translate`, and
//! the pieces of a G-code plan (`"gcode"` in place of `"waypoints"`): the translation's
//! waypoints in the plan request's JSON form, its warnings, its source map and the answer's
//! `blocks`.

use serde::{Deserialize, Serialize};

use super::error::{ApiError, finite_all};
use super::robots::{RobotRef, Robots};
use super::waypoint::{MoveDto, WaypointDto};
use crate::gcode::{
    AngleConvention, BlockTime, FrameError, GcodeError, GcodeWarning, Options, RapidMode, SourceKind,
    Translation, Units, WorkRotation,
};
use crate::model::Robot;
use crate::planner::{Move, Waypoint};

/// `gcode_options.units`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnitsDto {
    /// Millimetres (G21).
    Mm,
    /// Inches (G20).
    Inch,
}

/// `gcode_options.angles`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnglesDto {
    /// psi = A, theta = B, phi = C (the default).
    #[default]
    Direct,
    /// LinuxCNC's genhexkins roll, pitch, yaw: R = Rz(C) Ry(B) Rx(A).
    LinuxcncRpy,
    /// PI hexapods' U, V, W about the moving axes: R = Rx(A) Ry(B) Rz(C).
    PiUvw,
}

/// `gcode_options.rapid`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RapidDto {
    /// G0 moves the tool point on a straight line, without feed cap (the default).
    #[default]
    Linear,
    /// G0 is a per-slider rapid (`"move": "rapid"`).
    Slider,
}

/// How a program is read.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GcodeOptionsDto {
    /// Units of a program that sets none (G20/G21) before its first length word.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<UnitsDto>,
    /// Pose before the first line (base frame); default the robot's home.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 6]>,
    /// Base-frame position (m) of program X0 Y0 Z0; default the home pose's tool point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub work_origin: Option<[f64; 3]>,
    /// The program axes in the base frame, 3 rows of 3 (column k = program axis k); default
    /// program +Z against the robot's gravity, right-handed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub work_rotation: Option<[[f64; 3]; 3]>,
    /// "direct" (default), "linuxcnc_rpy" or "pi_uvw".
    #[serde(default)]
    pub angles: AnglesDto,
    /// "linear" (default) or "slider".
    #[serde(default)]
    pub rapid: RapidDto,
    /// Corner tolerance (m) of a G64 without P; default 0 (exact stops) with a warning.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plain_g64_tolerance: Option<f64>,
}

/// `hexaslide gcode` / `POST /v1/gcode/translate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TranslateRequest {
    /// The robot whose home is the default start and work origin; default "paper".
    #[serde(default)]
    pub robot: RobotRef,
    /// The program text.
    pub gcode: String,
    /// How to read it.
    #[serde(default)]
    pub gcode_options: Option<GcodeOptionsDto>,
}

/// A warning of the translation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GcodeWarningOut {
    /// Machine-readable kind.
    pub code: String,
    /// First line.
    pub line: usize,
    /// Its column.
    pub column: usize,
    /// Occurrences.
    pub count: usize,
    /// What happened.
    pub message: String,
}

/// One entry of the source map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SourceOut {
    /// Index into `waypoints`.
    pub waypoint: usize,
    /// 1-based program line.
    pub line: usize,
    /// Its N number, if any.
    pub n: Option<serde_json::Number>,
    /// "move" (the line's move reaches the waypoint) or "dwell" (the line dwells there).
    pub kind: String,
    /// The dwell (s), for "dwell".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seconds: Option<f64>,
}

/// The translation of a program.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TranslateResponse {
    /// Waypoint 0 is the start pose; each later one ends one move (the plan request's form).
    pub waypoints: Vec<WaypointDto>,
    /// Accepted but not planned as written, once per kind with the first line and a count.
    pub warnings: Vec<GcodeWarningOut>,
    /// Waypoint -> program line, in program order.
    pub source_map: Vec<SourceOut>,
    /// The work rotation the program was read in (given or the default), rows.
    pub work_rotation: [[f64; 3]; 3],
}

/// One line's time span in a G-code plan's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockOut {
    /// 1-based program line.
    pub line: usize,
    /// Its N number, if any.
    pub n: Option<serde_json::Number>,
    /// Start (s).
    pub t_start: f64,
    /// End (s).
    pub t_end: f64,
}

/// An N number as JSON: an integer when it is one.
pub fn n_json(n: Option<f64>) -> Option<serde_json::Number> {
    let n = n?;
    if n.fract() == 0.0 && (0.0..9.0e15).contains(&n) {
        Some(serde_json::Number::from(n as u64))
    } else {
        serde_json::Number::from_f64(n)
    }
}

/// `gcode_options.work_rotation`, validated: a NaN or infinite entry is invalid input (400),
/// a matrix that is not a rotation (not orthonormal within 1e-9, or left-handed) is refused
/// as a check the schema cannot state (422, like an inertia matrix that is not one).
pub fn work_rotation(rows: [[f64; 3]; 3]) -> Result<WorkRotation, ApiError> {
    const FIELD: &str = "gcode_options.work_rotation";
    WorkRotation::new(rows).map_err(|e| match e {
        FrameError::NotFinite { .. } => ApiError::invalid(FIELD, e.to_string()),
        FrameError::NotOrthonormal { .. } | FrameError::LeftHanded => {
            ApiError::infeasible(FIELD, e.to_string())
        }
    })
}

/// The core options of `dto` for `robot` (defaults from its home pose and gravity), validated.
pub fn options(robot: &Robot, dto: Option<&GcodeOptionsDto>) -> Result<Options, ApiError> {
    let g = robot.gravity();
    let mut o = Options::new(robot.home(), [g[0], g[1], g[2]]);
    let Some(d) = dto else { return Ok(o) };
    o.units = d.units.map(|u| match u {
        UnitsDto::Mm => Units::Mm,
        UnitsDto::Inch => Units::Inch,
    });
    if let Some(s) = d.start {
        finite_all("gcode_options.start", &s)?;
        o.start = s;
    }
    if let Some(w) = d.work_origin {
        finite_all("gcode_options.work_origin", &w)?;
        o.work_origin = w;
    }
    if let Some(w) = d.work_rotation {
        o.work_rotation = work_rotation(w)?;
    }
    o.angles = match d.angles {
        AnglesDto::Direct => AngleConvention::Direct,
        AnglesDto::LinuxcncRpy => AngleConvention::LinuxcncRpy,
        AnglesDto::PiUvw => AngleConvention::PiUvw,
    };
    o.rapid = match d.rapid {
        RapidDto::Linear => RapidMode::Linear,
        RapidDto::Slider => RapidMode::Slider,
    };
    if let Some(t) = d.plain_g64_tolerance {
        if !(t.is_finite() && t >= 0.0) {
            return Err(ApiError::invalid(
                "gcode_options.plain_g64_tolerance",
                format!("must be a finite number >= 0 (m), got {t}"),
            ));
        }
        o.plain_g64_tolerance = Some(t);
    }
    Ok(o)
}

/// A program error on the wire: field `gcode`, with line and column.
pub fn gcode_error(e: GcodeError) -> ApiError {
    if e.too_large {
        let message = format!(
            "{} (limits.max_moves, the server's limit per request): split the program into several plans",
            e.message
        );
        return ApiError::too_large("gcode", message).at(e.line, e.column);
    }
    ApiError::invalid("gcode", e.message).at(e.line, e.column)
}

/// Translates `text` for `robot`, refusing it (413) as soon as it has more than `max_moves`
/// moves (`None`: no limit): the rest of the text is then never translated.
pub fn translate_program(
    robot: &Robot,
    text: &str,
    dto: Option<&GcodeOptionsDto>,
    max_moves: Option<usize>,
) -> Result<Translation, ApiError> {
    let mut o = options(robot, dto)?;
    o.max_moves = max_moves;
    crate::gcode::translate(text, &o).map_err(gcode_error)
}

/// A core waypoint in the plan request's JSON form.
pub fn waypoint_dto(w: &Waypoint) -> WaypointDto {
    let (motion, center, normal, turns) = match w.motion {
        Move::Linear => (MoveDto::Linear, None, None, None),
        Move::Rapid => (MoveDto::Rapid, None, None, None),
        Move::Arc { center, normal, turns } => (MoveDto::Arc, Some(center), Some(normal), Some(turns)),
    };
    WaypointDto {
        pose: w.pose,
        motion,
        center,
        normal,
        turns: turns.filter(|&t| t > 0),
        radius_tolerance: w.radius_tolerance,
        feed: w.feed,
        blend_tolerance: w.blend_tolerance,
        dwell: (w.dwell > 0.0).then_some(w.dwell),
    }
}

/// The warnings on the wire.
pub fn warnings_out(w: &[GcodeWarning]) -> Vec<GcodeWarningOut> {
    w.iter()
        .map(|w| GcodeWarningOut {
            code: w.code.to_string(),
            line: w.line,
            column: w.column,
            count: w.count,
            message: w.message.clone(),
        })
        .collect()
}

/// The translation on the wire.
pub fn translation_out(t: &Translation) -> TranslateResponse {
    TranslateResponse {
        waypoints: t.waypoints.iter().map(waypoint_dto).collect(),
        warnings: warnings_out(&t.warnings),
        work_rotation: t.work_rotation.rows(),
        source_map: t
            .source_map
            .iter()
            .map(|e| SourceOut {
                waypoint: e.waypoint,
                line: e.line,
                n: n_json(e.n),
                kind: match e.kind {
                    SourceKind::Move => "move".into(),
                    SourceKind::Dwell(_) => "dwell".into(),
                },
                seconds: match e.kind {
                    SourceKind::Move => None,
                    SourceKind::Dwell(s) => Some(s),
                },
            })
            .collect(),
    }
}

/// `hexaslide gcode` / `POST /v1/gcode/translate`, with at most `max_moves` moves (`None`:
/// no limit).
pub fn translate(
    robots: &Robots,
    req: &TranslateRequest,
    max_moves: Option<usize>,
) -> Result<TranslateResponse, ApiError> {
    let robot = robots.resolve(&req.robot)?;
    let t = translate_program(&robot, &req.gcode, req.gcode_options.as_ref(), max_moves)?;
    Ok(translation_out(&t))
}

/// The blocks on the wire.
pub fn blocks_out(b: &[BlockTime]) -> Vec<BlockOut> {
    b.iter().map(|b| BlockOut { line: b.line, n: n_json(b.n), t_start: b.t_start, t_end: b.t_end }).collect()
}

/// Names the G-code line of a planner error about `waypoints[i]` (its field is kept): the
/// message gets `(gcode:LINE:COL, the move of waypoints[i])` and the error the line and column.
pub fn locate(e: ApiError, t: &Translation) -> ApiError {
    let Some(rest) = e.field.strip_prefix("waypoints[") else { return e };
    let Some(i) = rest.split(']').next().and_then(|d| d.parse::<usize>().ok()) else { return e };
    if i == 0 {
        let message =
            format!("{} (the start pose: gcode_options.start, default the robot's home)", e.message);
        return ApiError { message, ..e };
    }
    match t.move_source(i) {
        Some(s) => {
            let n = s.n.map_or(String::new(), |n| {
                format!(", N{}", n_json(Some(n)).map_or(String::new(), |n| n.to_string()))
            });
            let message =
                format!("{} (gcode:{}:{}{n}: the move of line {})", e.message, s.line, s.column, s.line);
            ApiError { message, ..e }.at(s.line, s.column)
        }
        None => e,
    }
}
