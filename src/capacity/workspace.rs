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

impl GridPoint {
    /// An unreachable point at `pose` with no measure and no binding limit yet.
    fn unmeasured(pose: Pose) -> Self {
        Self {
            pose,
            reachable: false,
            binding: None,
            stroke_margin: None,
            joint_angle: None,
            t1_condition: None,
            force_ratio: None,
        }
    }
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

/// Eq. 8 for one leg with C at `c` and R CB'_i = `rcb`: the slider position lambda and the unit
/// link direction n, or `None` where the link cannot reach (discriminant <= MIN_DISCRIMINANT).
/// Every reachability check of a map goes through this one function, so the fast summary
/// path and the per-point path compute bit-identical numbers.
#[inline(always)]
fn leg_position(
    leg: &crate::model::Leg,
    c: &Vector3<f64>,
    rcb: &Vector3<f64>,
) -> Option<(f64, Vector3<f64>)> {
    let d = c + rcb - leg.lambda_origin;
    let ad = leg.rail_axis.dot(&d);
    let k = ad * ad - d.dot(&d) + leg.link_length * leg.link_length;
    if !(k > MIN_DISCRIMINANT) {
        return None;
    }
    let lambda = ad - k.sqrt();
    Some((lambda, (d - lambda * leg.rail_axis) / leg.link_length))
}

/// The reachability of one pose ([`Detail::Reachability`]): the positions of Eq. 8 from the
/// precomputed orientation, then the limits in the order of [`super::PoseMeasures::margins`],
/// stopping at the first broken. Fills `stroke_margin` where the legs reach, and
/// `t1_condition` where the 1-norm bound does not decide the condition limit.
pub fn grid_point_reachability(robot: &Robot, pose: &Pose, o: &Oriented) -> GridPoint {
    let mut p = GridPoint::unmeasured(*pose);
    let legs = robot.legs();
    let c = Vector3::new(pose[0], pose[1], pose[2]);
    let mut lambda = [0.0; LEGS];
    let mut n = [Vector3::zeros(); LEGS];
    let mut bad = None;
    for i in 0..LEGS {
        match leg_position(&legs[i], &c, &o.rcb[i]) {
            Some((l, u)) => (lambda[i], n[i]) = (l, u),
            None => {
                bad.get_or_insert(i);
            }
        }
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
    let margins: [f64; LEGS] = std::array::from_fn(|i| legs[i].stroke_margin(m, lambda[i]));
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
        Err(b) => GridPoint { binding: Some(b), ..GridPoint::unmeasured(*pose) },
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
    let mut points = vec![GridPoint::unmeasured([0.0; 6]); grid.len()];
    // A grid of positions has one orientation: its rotations are computed once.
    let fixed = match grid {
        Grid::Positions { orientation, .. } => Some(Oriented::new(robot, orientation)),
        Grid::Tilts { .. } => None,
    };
    for_blocks(
        &mut points,
        threads,
        || (Kinematics::default(), Dynamics::default()),
        |(kin, dynamics), start, out| {
            for (k, p) in out.iter_mut().enumerate() {
                // A full point costs some µs: the token is asked every 128 of them.
                if k % 128 == 0 && opts.cancel.is_cancelled() {
                    return;
                }
                let pose = grid.pose(start + k);
                *p = match detail {
                    Detail::Full => grid_point(robot, &pose, opts, kin, dynamics),
                    Detail::Reachability => {
                        let o = fixed.unwrap_or_else(|| Oriented::new(robot, &[pose[3], pose[4], pose[5]]));
                        grid_point_reachability(robot, &pose, &o)
                    }
                };
            }
        },
    );
    let flags: Vec<bool> = points.iter().map(|p| p.reachable).collect();
    let summary = summarise(grid, &flags, reference);
    WorkspaceMap { grid: *grid, points, summary }
}

/// The summary of the map of `grid` ([`WorkspaceMap::summary`], equal to that of
/// [`workspace`] and [`workspace_with`]) from [`reachable_flags`] alone: no point is stored
/// but one flag, so a box of millions of points takes a byte each.
pub fn workspace_summary(robot: &Robot, grid: &Grid, reference: &Pose, threads: usize) -> Summary {
    summarise(grid, &reachable_flags(robot, grid, threads), reference)
}

/// Points a thread takes at a time. The threads take the blocks in turn until none is left,
/// so a thread that meets cheap points (an unreachable point is decided by one leg) takes more
/// of them; the answer does not depend on which thread computes which block.
const BLOCK: usize = 2048;

/// `work(state, start, block)` over consecutive blocks of `out` (`start`: the index of the
/// block's first element) on at most `threads` threads (the calling thread alone when one, or
/// when there is one block), each with its own `state` from `init`.
fn for_blocks<T: Send, S>(
    out: &mut [T],
    threads: usize,
    init: impl Fn() -> S + Sync,
    work: impl Fn(&mut S, usize, &mut [T]) + Sync,
) {
    let threads = threads.clamp(1, 64).min(out.len().div_ceil(BLOCK).max(1));
    if threads == 1 {
        let mut state = init();
        for (b, chunk) in out.chunks_mut(BLOCK).enumerate() {
            work(&mut state, b * BLOCK, chunk);
        }
        return;
    }
    let blocks = std::sync::Mutex::new(out.chunks_mut(BLOCK).enumerate());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                let mut state = init();
                loop {
                    // The lock is held only to take the next block (a poisoned lock still
                    // hands out blocks: a panicking worker propagates through the scope).
                    let next = blocks.lock().unwrap_or_else(|e| e.into_inner()).next();
                    let Some((b, chunk)) = next else { break };
                    work(&mut state, b * BLOCK, chunk);
                }
            });
        }
    });
}

/// Whether each point of `grid` is reachable, first direction fastest: exactly
/// `grid_point_reachability(..).reachable` (and [`GridPoint::reachable`] of [`workspace`]),
/// computed with the shortcuts of `ReachCheck`.
pub fn reachable_flags(robot: &Robot, grid: &Grid, threads: usize) -> Vec<bool> {
    let mut flags = vec![false; grid.len()];
    let [nx, ny, _] = grid.dims();
    for_blocks(
        &mut flags,
        threads,
        || ReachCheck::new(robot, grid),
        |check, start, out| match grid {
            Grid::Positions { x, y, z, .. } => {
                let [mut i, mut j, mut k] = grid.indices(start);
                let (mut yv, mut zv) = (y.value(j), z.value(k));
                for f in out.iter_mut() {
                    *f = check.reachable(&Vector3::new(x.value(i), yv, zv));
                    i += 1;
                    if i == nx {
                        i = 0;
                        j += 1;
                        if j == ny {
                            j = 0;
                            k += 1;
                            zv = z.value(k);
                        }
                        yv = y.value(j);
                    }
                }
            }
            Grid::Tilts { .. } => {
                for (k, f) in out.iter_mut().enumerate() {
                    let pose = grid.pose(start + k);
                    check.orient(robot, &[pose[3], pose[4], pose[5]]);
                    *f = check.reachable(&Vector3::new(pose[0], pose[1], pose[2]));
                }
            }
        },
    );
    flags
}

/// The reachability of one pose after another, with the same numbers as
/// [`grid_point_reachability`] (the slider positions and link directions of
/// [`leg_position`], the same comparisons) but two shortcuts that cannot change a flag:
///
/// * only the flag is wanted, so the legs are checked one at a time, every limit of a leg
///   (reach, stroke, locked U joint, U and S deflection) before the next, and the first broken
///   limit ends the check; the leg that ended the last check is checked first (neighbouring
///   points mostly break the same limit of the same leg);
/// * the T1 condition limit is first tried by [`certainly_within`], a certificate from the
///   Gram matrix T1ᵀT1 (about 880 instructions against 1,500 for the LU bound of
///   [`condition_within`]); it only answers "within" where cond₂(T1) is at most the limit
///   times (1 - [`slack`]), far beyond the rounding of either computation, where the direct
///   check says "within" too
///   (6 cond₁ <= limit, or cond₁/6 <= cond₂ <= limit and the SVD agrees). Elsewhere the direct
///   check decides.
struct ReachCheck<'a> {
    robot: &'a Robot,
    o: Oriented,
    /// cos of the U and S deflection limits.
    cu: f64,
    cs: f64,
    /// The leg that broke a limit last.
    first: usize,
}

impl<'a> ReachCheck<'a> {
    fn new(robot: &'a Robot, grid: &Grid) -> Self {
        let o = match grid {
            Grid::Positions { orientation, .. } | Grid::Tilts { orientation, .. } => orientation,
        };
        let lim = robot.limits();
        Self {
            robot,
            o: Oriented::new(robot, o),
            cu: cos_limit(lim.u_angle),
            cs: cos_limit(lim.s_angle),
            first: 0,
        }
    }

    /// Turns the platform to `o` (tilt grids).
    fn orient(&mut self, robot: &Robot, o: &[f64; 3]) {
        self.o = Oriented::new(robot, o);
    }

    /// Whether C at `c` (at the current orientation) keeps every geometric limit.
    #[inline]
    fn reachable(&mut self, c: &Vector3<f64>) -> bool {
        let legs = self.robot.legs();
        let m = self.robot.limits().stroke_margin;
        let mut n = [Vector3::zeros(); LEGS];
        let mut i = self.first;
        for _ in 0..LEGS {
            let leg = &legs[i];
            let ok = match leg_position(leg, c, &self.o.rcb[i]) {
                Some((lambda, u)) => {
                    n[i] = u;
                    leg.stroke_margin(m, lambda) >= 0.0
                        && u.cross(&leg.u_axis).norm_squared() > MIN_U_JOINT_SINE * MIN_U_JOINT_SINE
                        && u.dot(&leg.home_dir) >= self.cu
                        && u.dot(&self.o.home_s[i]) >= self.cs
                }
                None => false,
            };
            if !ok {
                self.first = i;
                return false;
            }
            i = if i + 1 == LEGS { 0 } else { i + 1 };
        }
        let limit = self.robot.limits().max_condition;
        certainly_within(&n, &self.o.gb, limit) || condition_within(&t1_matrix(&n, &self.o.gb), limit).0
    }
}

/// The relative margin below the condition limit that [`certainly_within`] keeps: far more
/// than the relative rounding of a 2-norm condition number up to `limit` computed by an SVD or
/// bounded through an LU factorisation (a small multiple of 1e-16 times the limit).
fn slack(limit: f64) -> f64 {
    (1e-6 + 1e-10 * limit).min(1.0)
}

/// True only when cond₂(T1) <= `limit` (1 - `slack(limit)`), T1 = [`t1_matrix`]`(n, gb)` as
/// computed. With G the computed Gram matrix T1ᵀT1 and tr its trace: every eigenvalue of
/// T1ᵀT1 is at most `upper`, Gershgorin's bound max_i sum_j |G_ij| (rounded up, plus
/// 1e-12 tr for the rounding of G); and a Cholesky factorisation of G - mu I that runs to the
/// end with positive pivots shows that the least eigenvalue is above mu - 1e-12 tr (the
/// backward error of Cholesky, Higham Thm 10.3, and that of G are below 1e-14 tr). With mu =
/// upper / (limit (1 - slack))² + 1e-12 tr: sigma_max² / sigma_min² <= (limit (1 - slack))².
pub fn certainly_within(n: &[Vector3<f64>; LEGS], gb: &[Vector3<f64>; LEGS], limit: f64) -> bool {
    let keep = limit * (1.0 - slack(limit));
    if !(keep > 0.0) {
        return false;
    }
    // The columns of T1: [n_i; GB_i x n_i] (the cross product as t1_matrix computes it).
    let m: [Vector3<f64>; LEGS] = std::array::from_fn(|i| gb[i].cross(&n[i]));
    let g: [[f64; LEGS]; LEGS] =
        std::array::from_fn(|i| std::array::from_fn(|j| n[i].dot(&n[j]) + m[i].dot(&m[j])));
    let mut g = g;
    let trace = ((g[0][0] + g[1][1]) + (g[2][2] + g[3][3])) + (g[4][4] + g[5][5]);
    let rows = g.map(|r| ((r[0].abs() + r[1].abs()) + (r[2].abs() + r[3].abs())) + (r[4].abs() + r[5].abs()));
    let gershgorin = rows[0].max(rows[1]).max(rows[2].max(rows[3])).max(rows[4].max(rows[5]));
    let rounding = 1e-12 * trace;
    let upper = gershgorin * (1.0 + 1e-12) + rounding;
    let mu = upper / (keep * keep) + rounding;
    if !(mu.is_finite() && trace.is_finite()) {
        return false;
    }
    // Cholesky of G - mu I, lower triangle in place, a column at a time (constant bounds: the
    // loops unroll).
    cholesky_column::<0>(&mut g, mu)
        && cholesky_column::<1>(&mut g, mu)
        && cholesky_column::<2>(&mut g, mu)
        && cholesky_column::<3>(&mut g, mu)
        && cholesky_column::<4>(&mut g, mu)
        && cholesky_column::<5>(&mut g, mu)
}

/// Column `K` of the Cholesky factorisation of G - mu I (columns before `K` done, held in the
/// lower triangle of `g`): false when its pivot is not positive.
#[inline(always)]
fn cholesky_column<const K: usize>(g: &mut [[f64; LEGS]; LEGS], mu: f64) -> bool {
    let mut d = g[K][K] - mu;
    for &v in &g[K][..K] {
        d -= v * v;
    }
    if !(d > 0.0) {
        return false;
    }
    let r = d.sqrt();
    g[K][K] = r;
    for i in K + 1..LEGS {
        let mut v = g[i][K];
        for (a, b) in g[i][..K].iter().zip(&g[K][..K]) {
            v -= a * b;
        }
        g[i][K] = v / r;
    }
    true
}

/// The summary of `grid` whose point `i` is reachable when `flags[i]`, about `reference`.
fn summarise(grid: &Grid, flags: &[bool], reference: &Pose) -> Summary {
    let reachable = flags.iter().filter(|&&f| f).count();
    let axes: Vec<Axis> = match grid {
        Grid::Positions { x, y, z, .. } => vec![*x, *y, *z],
        Grid::Tilts { tilt, azimuth, .. } => vec![*tilt, *azimuth],
    };
    let varying: Vec<usize> = (0..axes.len()).filter(|&k| axes[k].count() > 1).collect();
    let cell: f64 = varying.iter().map(|&k| axes[k].step).product();
    let mut s = Summary {
        points: flags.len(),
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
            // Distances from the reference along each axis, per grid value.
            let d: [Vec<f64>; 3] = std::array::from_fn(|k| {
                let vary = varying.contains(&k);
                (0..axes[k].count())
                    .map(|i| if vary { (axes[k].value(i) - c[k]).abs() } else { 0.0 })
                    .collect()
            });
            let nx = d[0].len();
            let cube = |i: usize, j: usize, k: usize| d[0][i].max(d[1][j]).max(d[2][k]);
            let radial: Vec<f64> =
                d[1].iter().flat_map(|&dy| d[0].iter().map(move |&dx| dx.hypot(dy))).collect();
            let cylinder = |i: usize, j: usize, k: usize| radial[j * nx + i].max(d[2][k]);
            s.cube = Some(positions_extent(flags, &d, cube, bound));
            s.cylinder = Some(positions_extent(flags, &d, cylinder, bound));
        }
        Grid::Tilts { tilt, .. } => {
            let tilts: Vec<f64> = (0..flags.len()).map(|i| tilt_of(grid, &grid.pose(i))).collect();
            let all = || flags.iter().copied().zip(tilts.iter().copied());
            s.cone = Some(extent(all, tilt.last()));
        }
    }
    s
}

/// The largest value r of the distance such that every point with distance <= r is reachable
/// and r <= `extent` (the grid's own bound): the largest distance of a reachable point below
/// the nearest unreachable one. `points()` yields (reachable, distance) for every point.
fn extent<I: Iterator<Item = (bool, f64)>>(points: impl Fn() -> I, extent: f64) -> Extent {
    let nearest_out = points().filter(|p| !p.0).map(|p| p.1).fold(f64::INFINITY, f64::min);
    let below = below(nearest_out);
    let size = points()
        .filter(|p| p.0)
        .map(|p| p.1)
        .filter(|&d| d < below && d <= extent * (1.0 + GRID_SLACK))
        .fold(0.0_f64, f64::max);
    Extent { size, limited_by_grid: !(nearest_out <= extent * (1.0 + GRID_SLACK)) }
}

/// Strictly nearer than the nearest unreachable point, beyond rounding of the grid values.
fn below(nearest_out: f64) -> f64 {
    if nearest_out.is_finite() { nearest_out - GRID_SLACK * (1.0 + nearest_out) } else { f64::INFINITY }
}

/// [`extent`] on a grid of positions, `dist(i, j, k)` the distance of point (i, j, k) and `d`
/// the distances along each axis (each at most `dist`: the cube's and the cylinder's are).
/// The second pass, for the largest reachable distance below the nearest unreachable point,
/// visits only the points with every axis distance below it.
fn positions_extent(
    flags: &[bool],
    d: &[Vec<f64>; 3],
    dist: impl Fn(usize, usize, usize) -> f64,
    extent: f64,
) -> Extent {
    let (nx, ny) = (d[0].len(), d[1].len());
    let mut nearest_out = f64::INFINITY;
    for (r, row) in flags.chunks(nx).enumerate() {
        let (j, k) = (r % ny, r / ny);
        for (i, &f) in row.iter().enumerate() {
            if !f {
                nearest_out = nearest_out.min(dist(i, j, k));
            }
        }
    }
    let below = below(nearest_out);
    let within = extent * (1.0 + GRID_SLACK);
    let near =
        |a: &[f64]| -> Vec<usize> { (0..a.len()).filter(|&i| a[i] < below && a[i] <= within).collect() };
    let (ix, iy, iz) = (near(&d[0]), near(&d[1]), near(&d[2]));
    let mut size = 0.0_f64;
    for &k in &iz {
        for &j in &iy {
            for &i in &ix {
                let v = dist(i, j, k);
                if flags[(k * ny + j) * nx + i] && v < below && v <= within {
                    size = size.max(v);
                }
            }
        }
    }
    Extent { size, limited_by_grid: !(nearest_out <= within) }
}

/// How far the axis reaches from `c` in both directions (0 when `c` is outside it).
fn half_extent(a: &Axis, c: f64) -> f64 {
    (c - a.min).min(a.last() - c).max(0.0)
}

/// The tilt of a tilt-grid pose from the reference orientation.
fn tilt_of(grid: &Grid, pose: &Pose) -> f64 {
    // The points of a tilt grid carry Euler angles; the tilt is the angle between the tilted
    // and the reference orientation's z axes only when the tilt axis is horizontal, which it
    // is: recover it from the rotation between them.
    let Grid::Tilts { orientation: o, .. } = grid else { return 0.0 };
    let r0 = rotation(o[0], o[1], o[2]);
    let r = rotation(pose[3], pose[4], pose[5]);
    let rel = r * r0.transpose();
    ((rel.trace() - 1.0) * 0.5).clamp(-1.0, 1.0).acos()
}
