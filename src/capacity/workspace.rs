//! Workspace maps: on a grid of positions of C at one orientation (a slice at one height, or a
//! box), or of tilts at one position, whether each pose keeps every geometric limit, which one
//! it breaks, and how near it is to the others; with summaries (reachable area or volume, the
//! largest cube and cylinder about the reference, the largest tilt cone).

use super::{Binding, CapacityOptions, Limit, condition_within, pose_measures};
use crate::dynamics::Dynamics;
use crate::frames::rotation;
use crate::kinematics::Kinematics;
use crate::kinematics::forward::t1_matrix;
use crate::kinematics::inverse::{MIN_DISCRIMINANT, MIN_U_JOINT_SINE};
use crate::model::{LEGS, Pose, Robot};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// Relative slack on the last grid value: `max` is on the grid when (max - min)/step is an
/// integer up to rounding.
const GRID_SLACK: f64 = 1e-9;

/// Evenly spaced values min, min + step, ... <= max (one value when min = max).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// First value.
    pub min: f64,
    /// Last value at most.
    pub max: f64,
    /// Spacing (> 0).
    pub step: f64,
}

impl Axis {
    /// One value.
    pub fn single(v: f64) -> Self {
        Self { min: v, max: v, step: 1.0 }
    }

    /// Number of values (the caller has checked min <= max, step > 0, all finite; the count is
    /// saturated, so a huge range never overflows).
    pub fn count(&self) -> usize {
        if self.max <= self.min {
            return 1;
        }
        let n = ((self.max - self.min) / self.step * (1.0 + GRID_SLACK)).floor();
        if n >= (usize::MAX / 2) as f64 { usize::MAX / 2 } else { n as usize + 1 }
    }

    /// The i-th value.
    pub fn value(&self, i: usize) -> f64 {
        self.min + i as f64 * self.step
    }

    /// The last value on the grid.
    pub fn last(&self) -> f64 {
        self.value(self.count() - 1)
    }
}

/// What is gridded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Grid {
    /// Positions of C at a fixed orientation [psi, theta, phi]: a slice when `z` has one value,
    /// a box otherwise.
    Positions {
        /// x values (m).
        x: Axis,
        /// y values (m).
        y: Axis,
        /// z values (m).
        z: Axis,
        /// The orientation (rad).
        orientation: [f64; 3],
    },
    /// Orientations at a fixed position: the reference orientation turned by `tilt` about the
    /// horizontal base axis (cos azimuth, sin azimuth, 0).
    Tilts {
        /// C (m).
        position: [f64; 3],
        /// The orientation tilted from (rad).
        orientation: [f64; 3],
        /// Tilt angles (rad).
        tilt: Axis,
        /// Azimuths of the tilt axis (rad, from base x towards base y).
        azimuth: Axis,
    },
}

impl Grid {
    /// Points per grid direction (x, y, z; or tilt, azimuth, 1).
    pub fn dims(&self) -> [usize; 3] {
        match self {
            Self::Positions { x, y, z, .. } => [x.count(), y.count(), z.count()],
            Self::Tilts { tilt, azimuth, .. } => [tilt.count(), azimuth.count(), 1],
        }
    }

    /// Total number of points (saturating).
    pub fn len(&self) -> usize {
        self.dims().iter().fold(1usize, |a, &n| a.saturating_mul(n))
    }

    /// Whether the grid has no point (never: every axis has at least one value).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The point's indices along the grid directions; the first direction varies fastest.
    pub fn indices(&self, index: usize) -> [usize; 3] {
        let [n0, n1, _] = self.dims();
        [index % n0, (index / n0) % n1, index / (n0 * n1)]
    }

    /// The pose of point `index`.
    pub fn pose(&self, index: usize) -> Pose {
        let [i, j, k] = self.indices(index);
        match self {
            Self::Positions { x, y, z, orientation: o } => {
                [x.value(i), y.value(j), z.value(k), o[0], o[1], o[2]]
            }
            Self::Tilts { position: c, orientation: o, tilt, azimuth } => {
                let e = tilted(o, tilt.value(i), azimuth.value(j));
                [c[0], c[1], c[2], e[0], e[1], e[2]]
            }
        }
    }
}

/// Euler angles [psi, theta, phi] of Eq. 1 of a rotation matrix R = R_Y(theta) R_X(psi) R_z(phi):
/// R e_z = (sin theta cos psi, -sin psi, cos theta cos psi) and the second row of R is
/// (cos psi sin phi, cos psi cos phi, -sin psi).
pub fn euler_angles(r: &Matrix3<f64>) -> [f64; 3] {
    let psi = (-r[(1, 2)]).clamp(-1.0, 1.0).asin();
    let theta = r[(0, 2)].atan2(r[(2, 2)]);
    let phi = r[(1, 0)].atan2(r[(1, 1)]);
    [psi, theta, phi]
}

/// The orientation `o` turned by `tilt` about the base axis (cos azimuth, sin azimuth, 0).
pub fn tilted(o: &[f64; 3], tilt: f64, azimuth: f64) -> [f64; 3] {
    let axis = Unit::new_normalize(Vector3::new(azimuth.cos(), azimuth.sin(), 0.0));
    let r = Rotation3::from_axis_angle(&axis, tilt).into_inner() * rotation(o[0], o[1], o[2]);
    euler_angles(&r)
}

/// The measures at one grid point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPoint {
    /// The pose.
    pub pose: Pose,
    /// Keeps every geometric limit (stroke, joint deflections, T1 condition, reach).
    pub reachable: bool,
    /// The first limit broken (stroke, U joint, S joint by leg, then singularity; or reach),
    /// `None` when reachable.
    pub binding: Option<Binding>,
    /// Least stroke margin over the legs (m; `None` where inverse kinematics has no answer).
    pub stroke_margin: Option<f64>,
    /// Largest joint deflection, universal or spherical (rad).
    pub joint_angle: Option<f64>,
    /// 2-norm condition number of T1 (`None` where infinite or undefined).
    pub t1_condition: Option<f64>,
    /// max_i |tau_i| / force limit holding the pose at rest, payload included (`None` where
    /// inverse kinematics or dynamics has no answer).
    pub force_ratio: Option<f64>,
}

/// How far a region about the reference extends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    /// Half-side of the cube (square), radius of the cylinder (disk), or the cone's tilt
    /// (m or rad).
    pub size: f64,
    /// True when the grid's extent ends it rather than an unreachable point.
    pub limited_by_grid: bool,
}

/// Summaries of a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Grid points.
    pub points: usize,
    /// Reachable grid points.
    pub reachable: usize,
    /// Number of grid directions with more than one value (2: a slice, 3: a box).
    pub dimension: usize,
    /// Reachable points times the cell size (the product of the steps of the directions with
    /// more than one value): m² for a slice, m³ for a box, rad² for tilts.
    pub measure: f64,
    /// Positions only: the largest cube (square in a slice) centred on the reference position,
    /// axes along the base axes, whose grid points are all reachable; `size` its half-side.
    pub cube: Option<Extent>,
    /// Positions only: the largest cylinder (disk in a slice) about the vertical through the
    /// reference position, as high as it is wide (height 2 r, centred on the reference),
    /// whose grid points are all reachable; `size` its radius.
    pub cylinder: Option<Extent>,
    /// Tilts only: the largest tilt up to which every gridded tilt, in every gridded azimuth,
    /// is reachable.
    pub cone: Option<Extent>,
}

/// A workspace map.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceMap {
    /// The grid.
    pub grid: Grid,
    /// The points, first grid direction fastest.
    pub points: Vec<GridPoint>,
    /// Summaries.
    pub summary: Summary,
}

/// How much a map computes per point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Detail {
    /// Every measure at every point.
    #[default]
    Full,
    /// Only what decides `reachable` and `binding`, stopping at the first limit broken (in the
    /// order stroke, U joint, S joint, singularity): `stroke_margin` where inverse kinematics
    /// answers, `t1_condition` only where the 1-norm bound of one LU factorisation does not
    /// decide the condition limit, no `joint_angle` (the deflections are compared through
    /// their cosines) and no `force_ratio`. For summaries of large grids.
    Reachability,
}

/// What a reachability check needs of the platform's orientation, computed once per
/// orientation (once per map for a grid of positions).
#[derive(Debug, Clone, Copy)]
pub struct Oriented {
    /// R CB'_i (m).
    rcb: [Vector3<f64>; LEGS],
    /// B_i - G = R (CB'_i - CG') (m).
    gb: [Vector3<f64>; LEGS],
    /// The home link directions in the platform frame, turned by R.
    home_s: [Vector3<f64>; LEGS],
}

impl Oriented {
    /// For the orientation [psi, theta, phi].
    pub fn new(robot: &Robot, o: &[f64; 3]) -> Self {
        let r = rotation(o[0], o[1], o[2]);
        let legs = robot.legs();
        let cg = robot.platform().cg;
        Self {
            rcb: std::array::from_fn(|i| r * legs[i].platform_joint),
            gb: std::array::from_fn(|i| r * (legs[i].platform_joint - cg)),
            home_s: std::array::from_fn(|i| r * legs[i].home_dir_platform),
        }
    }
}

/// cos(limit) for a deflection limit: angle(u, v) <= limit exactly when u·v >= cos(limit)
/// for unit vectors (the angle lies in [0, pi], where cos decreases).
fn cos_limit(limit: f64) -> f64 {
    if limit >= std::f64::consts::PI { f64::NEG_INFINITY } else { limit.cos() }
}

/// The reachability of one pose ([`Detail::Reachability`]): the positions of Eq. 8 from the
/// precomputed orientation, then the limits in the order of [`super::PoseMeasures::margins`],
/// stopping at the first broken. Fills `stroke_margin` where the legs reach, and
/// `t1_condition` where the 1-norm bound does not decide the condition limit.
pub fn grid_point_reachability(robot: &Robot, pose: &Pose, o: &Oriented) -> GridPoint {
    let mut p = GridPoint {
        pose: *pose,
        reachable: false,
        binding: None,
        stroke_margin: None,
        joint_angle: None,
        t1_condition: None,
        force_ratio: None,
    };
    let legs = robot.legs();
    let c = Vector3::new(pose[0], pose[1], pose[2]);
    let mut lambda = [0.0; LEGS];
    let mut n = [Vector3::zeros(); LEGS];
    let mut bad = None;
    for i in 0..LEGS {
        let leg = &legs[i];
        let d = c + o.rcb[i] - leg.rail_start;
        let ad = leg.rail_axis.dot(&d);
        let k = ad * ad - d.dot(&d) + leg.link_length * leg.link_length;
        if !(k > MIN_DISCRIMINANT) {
            bad.get_or_insert(i);
            continue;
        }
        lambda[i] = ad - k.sqrt();
        n[i] = (d - lambda[i] * leg.rail_axis) / leg.link_length;
    }
    if let Some(i) = bad {
        p.binding = Some(Binding { limit: Limit::Unreachable, leg: Some(i) });
        return p;
    }
    let locked = (0..LEGS)
        .find(|&i| !(n[i].cross(&legs[i].u_axis).norm_squared() > MIN_U_JOINT_SINE * MIN_U_JOINT_SINE));
    if let Some(i) = locked {
        p.binding = Some(Binding { limit: Limit::UJointLocked, leg: Some(i) });
        return p;
    }
    let lim = robot.limits();
    let m = lim.stroke_margin;
    let margins: [f64; LEGS] = std::array::from_fn(|i| (lambda[i] - m).min(legs[i].stroke - m - lambda[i]));
    p.stroke_margin = Some(margins.iter().fold(f64::INFINITY, |a, &b| a.min(b)));
    if let Some(i) = (0..LEGS).find(|&i| !(margins[i] >= 0.0)) {
        p.binding = Some(Binding { limit: Limit::Stroke, leg: Some(i) });
        return p;
    }
    let (cu, cs) = (cos_limit(lim.u_angle), cos_limit(lim.s_angle));
    if let Some(i) = (0..LEGS).find(|&i| !(n[i].dot(&legs[i].home_dir) >= cu)) {
        p.binding = Some(Binding { limit: Limit::UJoint, leg: Some(i) });
        return p;
    }
    if let Some(i) = (0..LEGS).find(|&i| !(n[i].dot(&o.home_s[i]) >= cs)) {
        p.binding = Some(Binding { limit: Limit::SJoint, leg: Some(i) });
        return p;
    }
    let (within, cond) = condition_within(&t1_matrix(&n, &o.gb), lim.max_condition);
    p.t1_condition = cond;
    if !within {
        p.binding = Some(Binding { limit: Limit::Singularity, leg: None });
        return p;
    }
    p.reachable = true;
    p
}

/// The measures at one pose (at rest; friction is zero at rest, so it is left out).
pub fn grid_point(
    robot: &Robot,
    pose: &Pose,
    opts: &CapacityOptions,
    kin: &mut Kinematics,
    dynamics: &mut Dynamics,
) -> GridPoint {
    match pose_measures(robot, pose, opts.link_model, kin) {
        Err(b) => GridPoint {
            pose: *pose,
            reachable: false,
            binding: Some(b),
            stroke_margin: None,
            joint_angle: None,
            t1_condition: None,
            force_ratio: None,
        },
        Ok(m) => {
            let binding = m.first_broken(robot);
            let mut d = opts.dynamics;
            d.friction = false;
            let force_ratio = match dynamics.update(robot, kin, &d) {
                Ok(()) => {
                    let r = dynamics.force.iter().fold(0.0_f64, |a, f| a.max(f.abs())) / robot.limits().force;
                    r.is_finite().then_some(r)
                }
                Err(_) => None,
            };
            GridPoint {
                pose: *pose,
                reachable: binding.is_none(),
                binding,
                stroke_margin: Some(m.min_stroke_margin()),
                joint_angle: Some(m.max_joint_angle()),
                t1_condition: m.t1_condition.is_finite().then_some(m.t1_condition),
                force_ratio,
            }
        }
    }
}

/// The map of `grid` for `robot` (payload included), summaries about `reference`, computed on
/// `threads` threads (at least one; contiguous shares of the points).
pub fn workspace(
    robot: &Robot,
    grid: &Grid,
    reference: &Pose,
    opts: &CapacityOptions,
    threads: usize,
) -> WorkspaceMap {
    workspace_with(robot, grid, reference, opts, threads, Detail::Full)
}

/// [`workspace`] with the given [`Detail`].
pub fn workspace_with(
    robot: &Robot,
    grid: &Grid,
    reference: &Pose,
    opts: &CapacityOptions,
    threads: usize,
    detail: Detail,
) -> WorkspaceMap {
    let n = grid.len();
    let threads = threads.clamp(1, 64).min(n.max(1));
    let mut points = vec![
        GridPoint {
            pose: [0.0; 6],
            reachable: false,
            binding: None,
            stroke_margin: None,
            joint_angle: None,
            t1_condition: None,
            force_ratio: None,
        };
        n
    ];
    let share = n.div_ceil(threads);
    let fill = |start: usize, out: &mut [GridPoint]| {
        let mut kin = Kinematics::default();
        let mut dynamics = Dynamics::default();
        // A grid of positions has one orientation: its rotations are computed once.
        let fixed = match grid {
            Grid::Positions { orientation, .. } => Some(Oriented::new(robot, orientation)),
            Grid::Tilts { .. } => None,
        };
        for (k, p) in out.iter_mut().enumerate() {
            let pose = grid.pose(start + k);
            *p = match detail {
                Detail::Full => grid_point(robot, &pose, opts, &mut kin, &mut dynamics),
                Detail::Reachability => {
                    let o = fixed.unwrap_or_else(|| Oriented::new(robot, &[pose[3], pose[4], pose[5]]));
                    grid_point_reachability(robot, &pose, &o)
                }
            };
        }
    };
    if threads == 1 {
        fill(0, &mut points);
    } else {
        std::thread::scope(|s| {
            for (t, chunk) in points.chunks_mut(share).enumerate() {
                let fill = &fill;
                s.spawn(move || fill(t * share, chunk));
            }
        });
    }
    let summary = summarise(grid, &points, reference);
    WorkspaceMap { grid: *grid, points, summary }
}

/// The largest value r of `dist` such that every point with `dist` <= r is reachable and r <=
/// `extent` (the grid's own bound): the largest distance of a reachable point below the
/// nearest unreachable one.
fn extent(points: &[GridPoint], dist: impl Fn(&GridPoint) -> f64, extent: f64) -> Extent {
    let nearest_out = points.iter().filter(|p| !p.reachable).map(&dist).fold(f64::INFINITY, f64::min);
    // Strictly nearer than the nearest unreachable point, beyond rounding of the grid values.
    let below =
        if nearest_out.is_finite() { nearest_out - GRID_SLACK * (1.0 + nearest_out) } else { f64::INFINITY };
    let size = points
        .iter()
        .filter(|p| p.reachable)
        .map(&dist)
        .filter(|&d| d < below && d <= extent * (1.0 + GRID_SLACK))
        .fold(0.0_f64, f64::max);
    Extent { size, limited_by_grid: !(nearest_out <= extent * (1.0 + GRID_SLACK)) }
}

/// How far the axis reaches from `c` in both directions (0 when `c` is outside it).
fn half_extent(a: &Axis, c: f64) -> f64 {
    (c - a.min).min(a.last() - c).max(0.0)
}

fn summarise(grid: &Grid, points: &[GridPoint], reference: &Pose) -> Summary {
    let reachable = points.iter().filter(|p| p.reachable).count();
    let axes: Vec<Axis> = match grid {
        Grid::Positions { x, y, z, .. } => vec![*x, *y, *z],
        Grid::Tilts { tilt, azimuth, .. } => vec![*tilt, *azimuth],
    };
    let varying: Vec<usize> = (0..axes.len()).filter(|&k| axes[k].count() > 1).collect();
    let cell: f64 = varying.iter().map(|&k| axes[k].step).product();
    let mut s = Summary {
        points: points.len(),
        reachable,
        dimension: varying.len(),
        measure: reachable as f64 * cell,
        cube: None,
        cylinder: None,
        cone: None,
    };
    match grid {
        Grid::Positions { .. } => {
            let c = [reference[0], reference[1], reference[2]];
            let bound = varying.iter().map(|&k| half_extent(&axes[k], c[k])).fold(f64::INFINITY, f64::min);
            let bound = if bound.is_finite() { bound } else { 0.0 };
            let vary = |k: usize| varying.contains(&k);
            let d = |p: &GridPoint, k: usize| if vary(k) { (p.pose[k] - c[k]).abs() } else { 0.0 };
            s.cube = Some(extent(points, |p| d(p, 0).max(d(p, 1)).max(d(p, 2)), bound));
            s.cylinder = Some(extent(points, |p| d(p, 0).hypot(d(p, 1)).max(d(p, 2)), bound));
        }
        Grid::Tilts { tilt, .. } => {
            s.cone = Some(extent(points, |p| tilt_of(grid, p), tilt.last()));
        }
    }
    s
}

/// The tilt of a tilt-grid point, recovered from its index (exactly the gridded value).
fn tilt_of(grid: &Grid, p: &GridPoint) -> f64 {
    // The points of a tilt grid carry Euler angles; the tilt is the angle between the tilted
    // and the reference orientation's z axes only when the tilt axis is horizontal, which it
    // is: recover it from the rotation between them.
    let Grid::Tilts { orientation: o, .. } = grid else { return 0.0 };
    let r0 = rotation(o[0], o[1], o[2]);
    let r = rotation(p.pose[3], p.pose[4], p.pose[5]);
    let rel = r * r0.transpose();
    ((rel.trace() - 1.0) * 0.5).clamp(-1.0, 1.0).acos()
}
