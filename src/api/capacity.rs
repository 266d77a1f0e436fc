//! `hexaslide capacity` / `POST /v1/capacity` (the datasheet at a reference pose) and
//! `hexaslide workspace` / `POST /v1/workspace` (a map over a grid of poses): the JSON contract
//! and its mapping to [`crate::capacity`].

use serde::{Deserialize, Serialize};

use super::error::{ApiError, finite_all};
use super::evaluate::{CommonOptions, LinkModelDto, Prepared, prepare};
use super::model_file::BodyFile;
use super::robots::{RobotRef, Robots};
use crate::cancel::Cancel;
use crate::capacity::heatmap::{HeatValue, heatmap_svg};
use crate::capacity::workspace::{Extent, Grid, GridPoint};
use crate::capacity::{
    Axis, Binding, Bound, CapacityError, CapacityOptions, Datasheet, Range, Summary, datasheet, workspace,
    workspace_summary,
};
use crate::model::Pose;

/// Default cap on the number of grid points of one workspace request (the CLI's; the service
/// has its own `limits.max_samples`).
pub const DEFAULT_MAX_POINTS: usize = 1_000_000;

/// Largest number of values along one grid direction.
pub const MAX_AXIS_POINTS: usize = 100_000;

fn yes() -> bool {
    true
}

/// The options every capacity request shares with evaluate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapacityRequest {
    /// A robot name or an inline robot. Default "paper".
    #[serde(default)]
    pub robot: RobotRef,
    /// "slender" (default) or "exact".
    #[serde(default)]
    pub link_model: LinkModelDto,
    /// Joint friction (zero at rest, so no figure changes). Default true.
    #[serde(default = "yes")]
    pub friction: bool,
    /// Link inertia (enters the accelerations). Default true.
    #[serde(default = "yes")]
    pub link_inertia: bool,
    /// Tool or workpiece on the platform.
    #[serde(default)]
    pub payload: Option<BodyFile>,
    /// Tolerance of the friction solve (N). Default 1e-10.
    #[serde(default)]
    pub friction_tolerance: Option<f64>,
    /// The reference pose [x, y, z, psi, theta, phi] (m, rad). Default the robot's home.
    #[serde(default)]
    pub reference: Option<[f64; 6]>,
}

/// One figure on the wire: `value` (null when no limit bounds it), the `limit` that ends it
/// and its `leg` (0-based; absent for the singularity measure and the search range).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundOut {
    /// The figure.
    pub value: Option<f64>,
    /// The limit: stroke, u_joint, s_joint, singularity, unreachable, u_joint_locked,
    /// slider_speed, slider_acceleration, force, search_range; null when unbounded.
    pub limit: Option<String>,
    /// The leg, 0-based.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg: Option<usize>,
}

impl From<&Bound> for BoundOut {
    fn from(b: &Bound) -> Self {
        Self {
            value: b.value.is_finite().then_some(b.value),
            limit: b.binding.map(|x| x.limit.as_str().to_string()),
            leg: b.binding.and_then(|x| x.leg),
        }
    }
}

/// The + and - figures of one quantity (magnitudes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RangeOut {
    /// Along +.
    pub plus: BoundOut,
    /// Along -.
    pub minus: BoundOut,
}

impl From<&Range> for RangeOut {
    fn from(r: &Range) -> Self {
        Self { plus: (&r.plus).into(), minus: (&r.minus).into() }
    }
}

/// One value per pose coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerCoordinate<T> {
    /// x (m).
    pub x: T,
    /// y (m).
    pub y: T,
    /// z (m).
    pub z: T,
    /// psi (rad).
    pub psi: T,
    /// theta (rad).
    pub theta: T,
    /// phi (rad).
    pub phi: T,
}

impl<T> PerCoordinate<T> {
    fn from_array(a: [T; 6]) -> Self {
        let [x, y, z, psi, theta, phi] = a;
        Self { x, y, z, psi, theta, phi }
    }
}

/// One value per base axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerAxis<T> {
    /// Along / about x.
    pub x: T,
    /// Along / about y.
    pub y: T,
    /// Along / about z.
    pub z: T,
}

/// Load capacity at rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoadOut {
    /// Largest payload mass (kg), at the payload's CG and inertia per kg (a point mass at C
    /// without a payload).
    pub mass: BoundOut,
    /// Largest external force at C along ± each base axis (N), with the payload.
    pub force: PerAxis<RangeOut>,
    /// Largest external moment about ± each base axis (N·m), with the payload.
    pub moment: PerAxis<RangeOut>,
}

/// The datasheet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CapacityResponse {
    /// Robot name.
    pub robot: String,
    /// The reference pose.
    pub reference: [f64; 6],
    /// The payload's mass (kg; 0 without one).
    pub payload_mass: f64,
    /// Actuator forces holding the reference at rest, payload included (N).
    pub holding_force: [f64; 6],
    /// Travel from the reference along ± each coordinate, the other five held (m, rad).
    pub travel: PerCoordinate<RangeOut>,
    /// Largest speed along each coordinate (m/s, rad/s: pose rates), by the slider speed limit.
    pub speed: PerCoordinate<BoundOut>,
    /// Largest acceleration from rest along ± each coordinate (m/s², rad/s²).
    pub acceleration: PerCoordinate<RangeOut>,
    /// Load capacity at rest.
    pub load: LoadOut,
}

fn prepared(
    robots: &Robots,
    r: &CapacityRequest,
) -> Result<(Prepared, std::sync::Arc<crate::model::Robot>), ApiError> {
    let p = prepare(
        robots,
        &CommonOptions {
            robot: &r.robot,
            link_model: r.link_model,
            friction: r.friction,
            link_inertia: r.link_inertia,
            wrench: None,
            payload: r.payload.as_ref(),
            friction_tolerance: r.friction_tolerance,
        },
    )?;
    let bare = robots.resolve(&r.robot)?;
    Ok((p, bare))
}

fn reference_of(r: &CapacityRequest, robot: &crate::model::Robot) -> Result<Pose, ApiError> {
    let pose = r.reference.unwrap_or(robot.home());
    finite_all("reference", &pose)?;
    Ok(pose)
}

/// A core capacity error on the wire, naming `field` (the reference pose).
pub fn capacity_error(e: CapacityError, field: &str) -> ApiError {
    match e {
        CapacityError::Payload(m) => m.into(),
        CapacityError::Kinematics(crate::kinematics::IkError::NotFinite { index, value, .. }) => {
            ApiError::invalid(format!("{field}[{index}]"), format!("must be a finite number, got {value}"))
        }
        CapacityError::ReferenceOutside { binding, value, limit } => {
            ApiError::infeasible(field, e.to_string()).with_details(serde_json::json!({
                "limit": binding.limit.as_str(),
                "leg": binding.leg,
                "value": value.is_finite().then_some(value),
                "bound": limit.is_finite().then_some(limit),
            }))
        }
        CapacityError::CannotHold { leg, force, limit } => ApiError::infeasible(field, e.to_string())
            .with_details(
                serde_json::json!({ "limit": "force", "leg": leg, "value": force, "bound": limit }),
            ),
        other => ApiError::infeasible(field, other.to_string()),
    }
}

fn options(p: &Prepared) -> CapacityOptions {
    CapacityOptions { link_model: p.link_model, dynamics: p.options, cancel: Default::default() }
}

/// Runs a capacity request.
pub fn capacity(robots: &Robots, req: &CapacityRequest) -> Result<CapacityResponse, ApiError> {
    let (p, bare) = prepared(robots, req)?;
    let reference = reference_of(req, &bare)?;
    let payload = req.payload.as_ref().map(BodyFile::to_core);
    let d = datasheet(&bare, payload.as_ref(), &reference, &options(&p))
        .map_err(|e| capacity_error(e, "reference"))?;
    Ok(response(bare.name(), payload.map_or(0.0, |m| m.mass), &d))
}

fn response(robot: &str, payload_mass: f64, d: &Datasheet) -> CapacityResponse {
    let ranges = |r: &[Range; 6]| PerCoordinate::from_array(std::array::from_fn(|k| RangeOut::from(&r[k])));
    let per_axis = |r: &[Range; 3]| PerAxis { x: (&r[0]).into(), y: (&r[1]).into(), z: (&r[2]).into() };
    CapacityResponse {
        robot: robot.to_string(),
        reference: d.reference,
        payload_mass,
        holding_force: d.holding_force,
        travel: ranges(&d.travel),
        speed: PerCoordinate::from_array(std::array::from_fn(|k| BoundOut::from(&d.speed[k]))),
        acceleration: ranges(&d.acceleration),
        load: LoadOut {
            mass: (&d.load.mass).into(),
            force: per_axis(&d.load.force),
            moment: per_axis(&d.load.moment),
        },
    }
}

/// Evenly spaced values on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisDto {
    /// First value.
    pub min: f64,
    /// Last value at most (>= min).
    pub max: f64,
    /// Spacing (> 0).
    pub step: f64,
}

/// What a workspace request grids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GridKind {
    /// Positions of C in a horizontal plane at `height` (x and y gridded), at the reference
    /// orientation.
    #[default]
    Slice,
    /// Positions of C in a box (x, y and z gridded), at the reference orientation.
    Box,
    /// Orientations at the reference position: the reference orientation tilted by `tilt`
    /// about the horizontal axis at `azimuth`.
    Tilt,
}

/// The grid of a workspace request.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridDto {
    /// "slice" (default), "box" or "tilt".
    #[serde(default)]
    pub kind: GridKind,
    /// x values of C (m): slice and box.
    #[serde(default)]
    pub x: Option<AxisDto>,
    /// y values of C (m): slice and box.
    #[serde(default)]
    pub y: Option<AxisDto>,
    /// z values of C (m): box.
    #[serde(default)]
    pub z: Option<AxisDto>,
    /// Height of a slice (m). Default the reference's z.
    #[serde(default)]
    pub height: Option<f64>,
    /// Tilt angles (rad, 0..pi): tilt.
    #[serde(default)]
    pub tilt: Option<AxisDto>,
    /// Azimuths of the tilt axis (rad, from base x towards base y): tilt. Default 0 to 350°
    /// in steps of 10°.
    #[serde(default)]
    pub azimuth: Option<AxisDto>,
}

/// A workspace request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceRequest {
    /// A robot name or an inline robot. Default "paper".
    #[serde(default)]
    pub robot: RobotRef,
    /// "slender" (default) or "exact".
    #[serde(default)]
    pub link_model: LinkModelDto,
    /// Joint friction (zero at rest). Default true.
    #[serde(default = "yes")]
    pub friction: bool,
    /// Link inertia. Default true.
    #[serde(default = "yes")]
    pub link_inertia: bool,
    /// Tool or workpiece on the platform (enters the force ratio and the T1 condition).
    #[serde(default)]
    pub payload: Option<BodyFile>,
    /// Tolerance of the friction solve (N). Default 1e-10.
    #[serde(default)]
    pub friction_tolerance: Option<f64>,
    /// The reference pose: orientation of a slice or box, position of a tilt grid, centre of
    /// the summaries. Default the robot's home.
    #[serde(default)]
    pub reference: Option<[f64; 6]>,
    /// The grid.
    pub grid: GridDto,
    /// Include an SVG heat map of this measure (a slice or tilt grid only): "stroke_margin",
    /// "joint_angle", "t1_condition" or "force_ratio".
    #[serde(default)]
    pub heatmap: Option<HeatValueDto>,
    /// Include the points (default true). False: the summary only (`points` empty), computed
    /// with reachability checks alone, which large boxes need.
    #[serde(default = "yes")]
    pub points: bool,
}

/// A heat-map measure on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeatValueDto {
    /// Least stroke margin.
    #[default]
    StrokeMargin,
    /// Largest joint deflection.
    JointAngle,
    /// T1 condition.
    T1Condition,
    /// Static force ratio.
    ForceRatio,
}

impl From<HeatValueDto> for HeatValue {
    fn from(v: HeatValueDto) -> Self {
        match v {
            HeatValueDto::StrokeMargin => Self::StrokeMargin,
            HeatValueDto::JointAngle => Self::JointAngle,
            HeatValueDto::T1Condition => Self::T1Condition,
            HeatValueDto::ForceRatio => Self::ForceRatio,
        }
    }
}

/// One grid point on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointOut {
    /// The pose [x, y, z, psi, theta, phi].
    pub pose: [f64; 6],
    /// Keeps every geometric limit.
    pub reachable: bool,
    /// The first limit broken (null when reachable).
    pub limit: Option<String>,
    /// Its leg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg: Option<usize>,
    /// Least stroke margin (m).
    pub stroke_margin: Option<f64>,
    /// Largest joint deflection (rad).
    pub joint_angle: Option<f64>,
    /// T1 condition number.
    pub t1_condition: Option<f64>,
    /// max |tau| / force limit at rest, payload included.
    pub force_ratio: Option<f64>,
}

impl From<&GridPoint> for PointOut {
    fn from(p: &GridPoint) -> Self {
        Self {
            pose: p.pose,
            reachable: p.reachable,
            limit: p.binding.map(|b: Binding| b.limit.as_str().to_string()),
            leg: p.binding.and_then(|b| b.leg),
            stroke_margin: p.stroke_margin,
            joint_angle: p.joint_angle,
            t1_condition: p.t1_condition,
            force_ratio: p.force_ratio,
        }
    }
}

/// A region about the reference on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExtentOut {
    /// Half-side (cube, square), radius (cylinder, disk) or tilt (cone) (m or rad).
    pub size: f64,
    /// "unreachable" (an unreachable grid point ends it) or "grid" (the grid's extent does).
    pub limited_by: String,
}

impl From<&Extent> for ExtentOut {
    fn from(e: &Extent) -> Self {
        Self { size: e.size, limited_by: if e.limited_by_grid { "grid" } else { "unreachable" }.to_string() }
    }
}

/// Summaries of a map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryOut {
    /// Grid points.
    pub points: usize,
    /// Reachable grid points.
    pub reachable: usize,
    /// Reachable area of a slice (m²): reachable points times the cell.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub area: Option<f64>,
    /// Reachable volume of a box (m³).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub volume: Option<f64>,
    /// Largest cube (square in a slice) about the reference whose grid points are all
    /// reachable: `size` is its half-side.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cube: Option<ExtentOut>,
    /// Largest cylinder (disk in a slice) about the vertical through the reference, height =
    /// diameter, whose grid points are all reachable: `size` is its radius.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cylinder: Option<ExtentOut>,
    /// Tilt grids: the largest tilt reachable in every gridded azimuth.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cone: Option<ExtentOut>,
}

/// The workspace answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorkspaceResponse {
    /// Robot name.
    pub robot: String,
    /// The reference pose.
    pub reference: [f64; 6],
    /// The grid kind.
    pub kind: GridKind,
    /// Values along the grid's directions (x, y, z; or tilt, azimuth, 1); points are listed
    /// with the first direction fastest.
    pub dims: [usize; 3],
    /// Summaries.
    pub summary: SummaryOut,
    /// The points (empty with `"points": false`).
    pub points: Vec<PointOut>,
    /// The SVG heat map, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub svg: Option<String>,
}

fn axis(field: &str, a: Option<&AxisDto>) -> Result<Axis, ApiError> {
    let a = a.ok_or_else(|| ApiError::invalid(field, "required for this grid kind"))?;
    for (name, v) in [("min", a.min), ("max", a.max), ("step", a.step)] {
        if !v.is_finite() {
            return Err(ApiError::invalid(
                format!("{field}.{name}"),
                format!("must be a finite number, got {v}"),
            ));
        }
    }
    if !(a.step > 0.0) {
        return Err(ApiError::invalid(format!("{field}.step"), format!("must be > 0, got {}", a.step)));
    }
    if !(a.max >= a.min) {
        return Err(ApiError::invalid(
            format!("{field}.max"),
            format!("must be >= min ({}), got {}", a.min, a.max),
        ));
    }
    let ax = Axis { min: a.min, max: a.max, step: a.step };
    if ax.count() > MAX_AXIS_POINTS {
        return Err(ApiError::invalid(
            format!("{field}.step"),
            format!(
                "{} values from {} to {} in steps of {}: more than {MAX_AXIS_POINTS} along one direction",
                ax.count(),
                a.min,
                a.max,
                a.step
            ),
        ));
    }
    Ok(ax)
}

fn unexpected(field: &str, given: bool, kind: &str) -> Result<(), ApiError> {
    if given {
        return Err(ApiError::invalid(field, format!("not a field of a {kind}")));
    }
    Ok(())
}

/// The core grid of a request at `reference` (validated: every range finite, steps > 0,
/// min <= max, at most [`MAX_AXIS_POINTS`] per direction).
pub fn grid_of(g: &GridDto, reference: &Pose) -> Result<Grid, ApiError> {
    let o = [reference[3], reference[4], reference[5]];
    match g.kind {
        GridKind::Slice => {
            unexpected("grid.z", g.z.is_some(), "slice grid (its height is grid.height)")?;
            unexpected("grid.tilt", g.tilt.is_some(), "slice grid")?;
            unexpected("grid.azimuth", g.azimuth.is_some(), "slice grid")?;
            let h = g.height.unwrap_or(reference[2]);
            if !h.is_finite() {
                return Err(ApiError::invalid("grid.height", format!("must be a finite number, got {h}")));
            }
            Ok(Grid::Positions {
                x: axis("grid.x", g.x.as_ref())?,
                y: axis("grid.y", g.y.as_ref())?,
                z: Axis::single(h),
                orientation: o,
            })
        }
        GridKind::Box => {
            unexpected("grid.height", g.height.is_some(), "box grid (its heights are grid.z)")?;
            unexpected("grid.tilt", g.tilt.is_some(), "box grid")?;
            unexpected("grid.azimuth", g.azimuth.is_some(), "box grid")?;
            Ok(Grid::Positions {
                x: axis("grid.x", g.x.as_ref())?,
                y: axis("grid.y", g.y.as_ref())?,
                z: axis("grid.z", g.z.as_ref())?,
                orientation: o,
            })
        }
        GridKind::Tilt => {
            for (f, given) in
                [("grid.x", g.x.is_some()), ("grid.y", g.y.is_some()), ("grid.z", g.z.is_some())]
            {
                unexpected(f, given, "tilt grid")?;
            }
            unexpected("grid.height", g.height.is_some(), "tilt grid")?;
            let tilt = axis("grid.tilt", g.tilt.as_ref())?;
            if !(tilt.min >= 0.0 && tilt.max <= std::f64::consts::PI) {
                return Err(ApiError::invalid(
                    "grid.tilt",
                    format!("must lie in [0, pi] rad, got [{}, {}]", tilt.min, tilt.max),
                ));
            }
            let ten = 10f64.to_radians();
            let azimuth = match g.azimuth.as_ref() {
                Some(a) => axis("grid.azimuth", Some(a))?,
                None => Axis { min: 0.0, max: 35.0 * ten, step: ten },
            };
            Ok(Grid::Tilts {
                position: [reference[0], reference[1], reference[2]],
                orientation: o,
                tilt,
                azimuth,
            })
        }
    }
}

/// The reference pose of a workspace request and its grid, for a size check before any work.
pub fn workspace_grid(robots: &Robots, req: &WorkspaceRequest) -> Result<(Pose, Grid), ApiError> {
    let robot = robots.resolve(&req.robot)?;
    let reference = req.reference.unwrap_or(robot.home());
    finite_all("reference", &reference)?;
    Ok((reference, grid_of(&req.grid, &reference)?))
}

/// Threads for a workspace map: the machine's cores, at most 8.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()).min(8)
}

/// Runs a workspace request of at most `max_points` grid points on `threads` threads.
pub fn run_workspace(
    robots: &Robots,
    req: &WorkspaceRequest,
    max_points: usize,
    threads: usize,
) -> Result<WorkspaceResponse, ApiError> {
    run_workspace_cancellable(robots, req, max_points, threads, &Cancel::default())
}

/// [`run_workspace`], stopped early when `cancel` trips (an error naming the request).
pub fn run_workspace_cancellable(
    robots: &Robots,
    req: &WorkspaceRequest,
    max_points: usize,
    threads: usize,
    cancel: &Cancel,
) -> Result<WorkspaceResponse, ApiError> {
    let (reference, grid) = workspace_grid(robots, req)?;
    if grid.len() > max_points {
        return Err(too_many_points(&grid, max_points));
    }
    let heat = req.heatmap.map(HeatValue::from);
    if heat.is_some() && !req.points {
        return Err(ApiError::invalid("heatmap", "a heat map needs the points: not with \"points\": false"));
    }
    if heat.is_some() && grid.dims()[2] != 1 {
        return Err(ApiError::invalid("heatmap", "a heat map needs a slice or tilt grid, not a box"));
    }
    let p = prepare(
        robots,
        &CommonOptions {
            robot: &req.robot,
            link_model: req.link_model,
            friction: req.friction,
            link_inertia: req.link_inertia,
            wrench: None,
            payload: req.payload.as_ref(),
            friction_tolerance: req.friction_tolerance,
        },
    )?;
    if !req.points {
        // The summary alone: one reachable flag per point, nothing else stored.
        let summary = workspace_summary(&p.robot, &grid, &reference, threads);
        return Ok(workspace_response(p.robot.name(), req.grid.kind, &reference, &grid, &summary, &[], None));
    }
    let map = workspace(
        &p.robot,
        &grid,
        &reference,
        &CapacityOptions { cancel: cancel.clone(), ..options(&p) },
        threads,
    );
    cancel.check().map_err(|c| ApiError::infeasible("request", c.to_string()))?;
    let svg = match heat {
        Some(h) => {
            let mark = match grid {
                Grid::Positions { .. } => Some([reference[0], reference[1]]),
                Grid::Tilts { .. } => None,
            };
            Some(heatmap_svg(&map, h, mark).ok_or_else(|| {
                ApiError::invalid(
                    "heatmap",
                    "a heat map needs at least two values along both grid directions",
                )
            })?)
        }
        None => None,
    };
    Ok(workspace_response(
        p.robot.name(),
        req.grid.kind,
        &reference,
        &map.grid,
        &map.summary,
        &map.points,
        svg,
    ))
}

/// The error of a grid over `max_points` points (the service answers it with 413).
pub fn too_many_points(grid: &Grid, max_points: usize) -> ApiError {
    let [a, b, c] = grid.dims();
    ApiError::invalid(
        "grid",
        format!("{a} x {b} x {c} = {} grid points exceed the limit of {max_points} per request", grid.len()),
    )
}

fn workspace_response(
    robot: &str,
    kind: GridKind,
    reference: &Pose,
    grid: &Grid,
    s: &Summary,
    points: &[GridPoint],
    svg: Option<String>,
) -> WorkspaceResponse {
    let positions = matches!(grid, Grid::Positions { .. });
    WorkspaceResponse {
        robot: robot.to_string(),
        reference: *reference,
        kind,
        dims: grid.dims(),
        summary: SummaryOut {
            points: s.points,
            reachable: s.reachable,
            area: (positions && s.dimension == 2).then_some(s.measure),
            volume: (positions && s.dimension == 3).then_some(s.measure),
            cube: s.cube.as_ref().map(Into::into),
            cylinder: s.cylinder.as_ref().map(Into::into),
            cone: s.cone.as_ref().map(Into::into),
        },
        points: points.iter().map(Into::into).collect(),
        svg,
    }
}

/// The points of a workspace answer as CSV: a header, then one row per point (empty cells for
/// absent values).
pub fn workspace_csv(resp: &WorkspaceResponse) -> String {
    use std::fmt::Write;
    let mut s = String::from(
        "x,y,z,psi,theta,phi,reachable,limit,leg,stroke_margin,joint_angle,t1_condition,force_ratio\n",
    );
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for p in &resp.points {
        let pose: Vec<String> = p.pose.iter().map(|v| v.to_string()).collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{}",
            pose.join(","),
            p.reachable,
            p.limit.as_deref().unwrap_or(""),
            p.leg.map_or(String::new(), |l| l.to_string()),
            opt(p.stroke_margin),
            opt(p.joint_angle),
            opt(p.t1_condition),
            opt(p.force_ratio)
        );
    }
    s
}
