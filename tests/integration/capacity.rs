//! Datasheet figures and workspace maps (issue 14), each checked against a computation written
//! here: a bisection on inverse kinematics for the travel, affine bounds on the forces of the
//! inverse dynamics for the load, statics by virtual work (Jacobian transpose, the Jacobian by
//! finite differences of inverse kinematics) for the tool force, the paper machine's
//! three-fold symmetry, and direct limit checks at random points for the reachable flags.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use hexaslide::capacity::workspace::{Grid, tilted};
use hexaslide::capacity::{
    Axis, CapacityOptions, Detail, Limit, datasheet, reachable_flags, workspace, workspace_summary,
    workspace_with,
};
use hexaslide::dynamics::{DynamicsOptions, inverse_dynamics};
use hexaslide::frames::rotation;
use hexaslide::kinematics::{LinkModel, PoseState, inverse_kinematics, inverse_kinematics_position};
use hexaslide::model::{MassProperties, PAPER_HOME_Z, Pose, Robot};

fn home() -> Pose {
    [0.0, 0.0, PAPER_HOME_Z, 0.0, 0.0, 0.0]
}

fn payload_5kg() -> MassProperties {
    MassProperties { mass: 5.0, cg: Vector3::new(0.0, 0.0, 0.05), inertia: Matrix3::zeros() }
}

/// The geometric limits at a pose, from inverse kinematics positions only: every margin in its
/// own unit (stroke m, joint angles rad, condition number), `None` where a leg cannot reach.
/// Order: stroke legs 0..5, U joints, S joints, condition (as the limit kinds below).
fn margins(robot: &Robot, pose: &Pose) -> Option<Vec<(Limit, Option<usize>, f64)>> {
    let (lambda, n) = inverse_kinematics_position(robot, pose).ok()?;
    let lim = robot.limits();
    let r = rotation(pose[3], pose[4], pose[5]);
    let c = Vector3::new(pose[0], pose[1], pose[2]);
    let g = c + r * robot.platform().cg;
    let angle = |u: &Vector3<f64>, v: &Vector3<f64>| u.cross(v).norm().atan2(u.dot(v));
    let mut out = Vec::new();
    for (i, leg) in robot.legs().iter().enumerate() {
        let m = lim.stroke_margin;
        out.push((Limit::Stroke, Some(i), (lambda[i] - m).min(leg.stroke - m - lambda[i])));
    }
    for (i, leg) in robot.legs().iter().enumerate() {
        out.push((Limit::UJoint, Some(i), lim.u_angle - angle(&n[i], &leg.home_dir)));
    }
    for (i, leg) in robot.legs().iter().enumerate() {
        out.push((
            Limit::SJoint,
            Some(i),
            lim.s_angle - angle(&(r.transpose() * n[i]), &leg.home_dir_platform),
        ));
    }
    // T1 (Eq. 26): columns [n_i ; GB_i x n_i].
    let t1 = Matrix6::from_fn(|row, col| {
        let b = c + r * robot.legs()[col].platform_joint;
        let m = (b - g).cross(&n[col]);
        if row < 3 { n[col][row] } else { m[row - 3] }
    });
    let sv = t1.singular_values();
    out.push((Limit::Singularity, None, lim.max_condition - sv.max() / sv.min()));
    Some(out)
}

fn feasible(robot: &Robot, pose: &Pose) -> bool {
    margins(robot, pose).is_some_and(|m| m.iter().all(|(_, _, v)| *v >= 0.0))
}

/// Travel along one coordinate by a fine scan (0.5 mm / 1 mrad) and bisection on `feasible`.
fn bisected_travel(robot: &Robot, reference: &Pose, k: usize, sign: f64) -> f64 {
    let step = if k < 3 { 5e-4 } else { 1e-3 };
    let at = |s: f64| {
        let mut p = *reference;
        p[k] += sign * s;
        p
    };
    let mut lo = 0.0;
    while feasible(robot, &at(lo + step)) {
        lo += step;
        assert!(lo < 2.0, "no limit found");
    }
    let mut hi = lo + step;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if feasible(robot, &at(mid)) { lo = mid } else { hi = mid }
    }
    lo
}

fn opts() -> CapacityOptions {
    CapacityOptions::default()
}

#[test]
fn capacity_travel_matches_a_bisection_on_inverse_kinematics_and_ends_on_its_binding_limit() {
    let robot = Robot::paper();
    let loaded = robot.with_payload(&payload_5kg()).unwrap();
    let off_centre = [0.03, -0.02, PAPER_HOME_Z + 0.02, 0.02, -0.03, 0.05];
    for (r, reference) in [(&robot, home()), (&loaded, off_centre)] {
        let sheet = datasheet(r, None, &reference, &opts()).unwrap();
        for k in 0..6 {
            for (sign, bound) in [(1.0, sheet.travel[k].plus), (-1.0, sheet.travel[k].minus)] {
                let expected = bisected_travel(r, &reference, k, sign);
                assert!(
                    (bound.value - expected).abs() <= 1e-6,
                    "coordinate {k} sign {sign}: travel {} vs bisection {expected}",
                    bound.value
                );
                let b = bound.binding.expect("a binding limit");
                let mut at = reference;
                at[k] += sign * bound.value;
                let m = margins(r, &at).expect("reachable at the travel");
                let active =
                    m.iter().find(|(l, leg, _)| *l == b.limit && *leg == b.leg).expect("the binding limit");
                let scale = if b.limit == Limit::Singularity { r.limits().max_condition } else { 1.0 };
                assert!(
                    active.2.abs() <= 1e-6 * scale,
                    "coordinate {k} sign {sign}: {b:?} margin {}",
                    active.2
                );
                let mut inside = reference;
                inside[k] += sign * (bound.value - 1e-6);
                assert!(feasible(r, &inside), "coordinate {k} sign {sign}: not feasible just inside");
            }
        }
    }
}

/// The holding forces at rest (N).
fn rest_force(robot: &Robot, pose: &Pose, d: &DynamicsOptions) -> [f64; 6] {
    let kin = inverse_kinematics(robot, &PoseState::at_rest(*pose), LinkModel::Slender).unwrap();
    inverse_dynamics(robot, &kin, d).unwrap().force
}

fn max_abs(f: &[f64; 6]) -> f64 {
    f.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

#[test]
fn capacity_payload_mass_is_linear_and_reaches_the_force_limit() {
    let robot = Robot::paper();
    let f_max = robot.limits().force;
    for (payload, pose) in [
        (None, home()),
        (Some(payload_5kg()), home()),
        (
            Some(MassProperties {
                mass: 2.0,
                cg: Vector3::new(0.04, -0.03, 0.08),
                inertia: Matrix3::identity() * 0.01,
            }),
            [0.05, 0.04, PAPER_HOME_Z - 0.03, 0.03, 0.0, -0.1],
        ),
    ] {
        let sheet = datasheet(&robot, payload.as_ref(), &pose, &opts()).unwrap();
        let m = sheet.load.mass.value;
        assert!(m.is_finite() && m > 0.0);
        let shape = |mass: f64| match &payload {
            Some(p) => MassProperties { mass, cg: p.cg, inertia: p.inertia * (mass / p.mass) },
            None => MassProperties { mass, cg: Vector3::zeros(), inertia: Matrix3::zeros() },
        };
        let d = DynamicsOptions::default();
        let f = |mass: f64| rest_force(&robot.with_payload(&shape(mass)).unwrap(), &pose, &d);
        let (f0, fh, f1) = (f(1e-9), f(0.5 * m), f(m));
        for i in 0..6 {
            assert!((fh[i] - 0.5 * (f0[i] + f1[i])).abs() <= 1e-9 * f_max, "not linear in mass, leg {i}");
        }
        assert!((max_abs(&f1) - f_max).abs() <= 1e-6, "at the found mass {m}: max |tau| {}", max_abs(&f1));
        let leg = sheet.load.mass.binding.unwrap().leg.unwrap();
        assert!((f1[leg].abs() - f_max).abs() <= 1e-6);
        assert!(max_abs(&f(m * (1.0 - 1e-6))) < f_max);
    }
}

/// E such that the platform's angular velocity is E [psidot, thetadot, phidot], by finite
/// differences of the rotation: omega^x = Rdot Rᵀ.
fn euler_rate_columns(pose: &Pose) -> Matrix3<f64> {
    let h = 1e-6;
    let mut e = Matrix3::zeros();
    for k in 0..3 {
        let mut p = *pose;
        let mut q = *pose;
        p[3 + k] += h;
        q[3 + k] -= h;
        let r = rotation(pose[3], pose[4], pose[5]);
        let dr = (rotation(p[3], p[4], p[5]) - rotation(q[3], q[4], q[5])) / (2.0 * h);
        let w = dr * r.transpose();
        e.set_column(k, &Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]));
    }
    e
}

#[test]
fn capacity_tool_force_matches_statics_by_virtual_work() {
    let robot = Robot::paper();
    let payload = payload_5kg();
    let loaded = robot.with_payload(&payload).unwrap();
    let f_max = robot.limits().force;
    for pose in [home(), [0.04, -0.05, PAPER_HOME_Z + 0.03, -0.04, 0.05, 0.1]] {
        let sheet = datasheet(&robot, Some(&payload), &pose, &opts()).unwrap();
        // J = d lambda / d X by central differences of inverse kinematics.
        let h = 1e-6;
        let j = Matrix6::from_fn(|_, _| 0.0);
        let mut j = j;
        for k in 0..6 {
            let (mut p, mut q) = (pose, pose);
            p[k] += h;
            q[k] -= h;
            let (lp, _) = inverse_kinematics_position(&loaded, &p).unwrap();
            let (lq, _) = inverse_kinematics_position(&loaded, &q).unwrap();
            for i in 0..6 {
                j[(i, k)] = (lp[i] - lq[i]) / (2.0 * h);
            }
        }
        let e = euler_rate_columns(&pose);
        let c = rest_force(&loaded, &pose, &DynamicsOptions::default());
        // Virtual work: tauᵀ dlambda + f·dC + M·(E dangles) = 0, so Jᵀ tau_w = -[f ; Eᵀ M].
        let jt = j.transpose().lu();
        for moment in [false, true] {
            for axis in 0..3 {
                let mut q = Vector6::zeros();
                if moment {
                    let m = Vector3::ith(axis, 1.0);
                    q.fixed_rows_mut::<3>(3).copy_from(&(e.transpose() * m));
                } else {
                    q[axis] = 1.0;
                }
                let t = jt.solve(&(-q)).unwrap();
                for (sign, bound) in if moment {
                    [(1.0, sheet.load.moment[axis].plus), (-1.0, sheet.load.moment[axis].minus)]
                } else {
                    [(1.0, sheet.load.force[axis].plus), (-1.0, sheet.load.force[axis].minus)]
                } {
                    // The largest s with |c_i + sign s t_i| <= F for every leg.
                    let mut best = f64::INFINITY;
                    for i in 0..6 {
                        let a = sign * t[i];
                        let s = if a > 0.0 { (f_max - c[i]) / a } else { (f_max + c[i]) / -a };
                        best = best.min(s);
                    }
                    assert!(
                        (bound.value - best).abs() <= 1e-5 * best,
                        "moment {moment} axis {axis} sign {sign}: {} vs virtual work {best}",
                        bound.value
                    );
                }
            }
        }
    }
}

#[test]
fn capacity_speed_and_acceleration_meet_their_limits_on_the_named_leg() {
    let robot = Robot::paper();
    let payload = payload_5kg();
    let loaded = robot.with_payload(&payload).unwrap();
    let pose = [0.02, 0.03, PAPER_HOME_Z - 0.02, 0.01, 0.02, -0.03];
    let sheet = datasheet(&robot, Some(&payload), &pose, &opts()).unwrap();
    let lim = robot.limits();
    for k in 0..6 {
        // Speed: the slider speeds of that pose rate, from inverse kinematics.
        let v = sheet.speed[k].value;
        let mut vel = [0.0; 6];
        vel[k] = v;
        let st = PoseState { pose, velocity: vel, acceleration: [0.0; 6] };
        let kin = inverse_kinematics(&loaded, &st, LinkModel::Slender).unwrap();
        let leg = sheet.speed[k].binding.unwrap().leg.unwrap();
        assert!((kin.legs[leg].lambda_dot.abs() - lim.slider_speed).abs() <= 1e-9);
        assert!(kin.legs.iter().all(|l| l.lambda_dot.abs() <= lim.slider_speed * (1.0 + 1e-12)));
        // Acceleration from rest: the binding limit is met, every other one kept.
        for (sign, b) in [(1.0, sheet.acceleration[k].plus), (-1.0, sheet.acceleration[k].minus)] {
            let mut acc = [0.0; 6];
            acc[k] = sign * b.value;
            let st = PoseState { pose, velocity: [0.0; 6], acceleration: acc };
            let kin = inverse_kinematics(&loaded, &st, LinkModel::Slender).unwrap();
            let f = inverse_dynamics(&loaded, &kin, &DynamicsOptions::default()).unwrap().force;
            let bind = b.binding.unwrap();
            let leg = bind.leg.unwrap();
            match bind.limit {
                Limit::Force => assert!((f[leg].abs() - lim.force).abs() <= 1e-6),
                Limit::SliderAcceleration => {
                    assert!((kin.legs[leg].lambda_ddot.abs() - lim.slider_acceleration).abs() <= 1e-9)
                }
                other => panic!("unexpected binding {other:?}"),
            }
            assert!(max_abs(&f) <= lim.force + 1e-6);
            assert!(kin.legs.iter().all(|l| l.lambda_ddot.abs() <= lim.slider_acceleration + 1e-9));
        }
    }
}

fn rot120(p: &Pose, turns: f64) -> Pose {
    let a = turns * 2.0 * std::f64::consts::PI / 3.0;
    let (s, c) = a.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2], p[3], p[4], p[5]]
}

/// The paper machine is three-fold symmetric about the base z axis (to its 4-digit data): a
/// slice map at zero orientation is unchanged by a turn of 120° about z.
#[test]
fn capacity_slice_maps_of_the_paper_machine_are_three_fold_symmetric() {
    let robot = Robot::paper();
    let a = Axis { min: -0.5, max: 0.5, step: 0.025 };
    let slice = |z: f64| Grid::Positions { x: a, y: a, z: Axis::single(z), orientation: [0.0; 3] };
    let grid = slice(PAPER_HOME_Z);
    let map = workspace(&robot, &grid, &home(), &opts(), 2);
    assert!(map.summary.reachable > 100 && map.summary.reachable < map.summary.points, "{:?}", map.summary);
    let mut compared = 0;
    for p in &map.points {
        for turns in [1.0, 2.0] {
            let q = rot120(&p.pose, turns);
            let one = Grid::Positions {
                x: Axis::single(q[0]),
                y: Axis::single(q[1]),
                z: Axis::single(q[2]),
                orientation: [0.0; 3],
            };
            let r = &workspace(&robot, &one, &home(), &opts(), 1).points[0];
            let near = |x: Option<f64>, y: Option<f64>, tol: f64| match (x, y) {
                (Some(x), Some(y)) => (x - y).abs() <= tol * (1.0 + x.abs()),
                (None, None) => true,
                _ => false,
            };
            // The geometry is symmetric to about 1e-4 m: the measures agree to that.
            assert!(near(p.stroke_margin, r.stroke_margin, 5e-4), "{:?} vs {:?}", p, r);
            assert!(near(p.joint_angle, r.joint_angle, 2e-3), "{:?} vs {:?}", p, r);
            assert!(near(p.force_ratio, r.force_ratio, 5e-3), "{:?} vs {:?}", p, r);
            assert!(near(p.t1_condition, r.t1_condition, 2e-2), "{:?} vs {:?}", p, r);
            // The flag where no margin is within the data's asymmetry of its limit.
            let clear = margins(&robot, &p.pose).is_none_or(|m| {
                m.iter().all(|(l, _, v)| v.abs() > if *l == Limit::Singularity { 5.0 } else { 2e-3 })
            });
            if clear {
                assert_eq!(p.reachable, r.reachable, "{:?} vs {:?}", p, r);
                compared += 1;
            }
        }
    }
    assert!(compared > 1000, "only {compared} points compared");
    // A tilt map about the vertical through C: azimuths 120° apart give the same map.
    let tilts = Grid::Tilts {
        position: [0.0, 0.0, PAPER_HOME_Z],
        orientation: [0.0; 3],
        tilt: Axis { min: 0.0, max: 0.6, step: 0.02 },
        azimuth: Axis {
            min: 0.0,
            max: 2.0 * std::f64::consts::PI * (1.0 - 1.0 / 36.0),
            step: std::f64::consts::PI / 18.0,
        },
    };
    let t = workspace(&robot, &tilts, &home(), &opts(), 2);
    let [n0, n1, _] = tilts.dims();
    assert_eq!(n1, 36);
    for j in 0..n1 {
        for i in 0..n0 {
            let (p, q) = (&t.points[i + n0 * j], &t.points[i + n0 * ((j + 12) % n1)]);
            let (a, b) = (p.stroke_margin.unwrap_or(-1.0), q.stroke_margin.unwrap_or(-1.0));
            assert!((a - b).abs() <= 5e-4, "tilt {i} azimuth {j}: {a} vs {b}");
        }
    }
}

#[test]
fn capacity_reachable_flags_match_direct_limit_checks_at_random_points() {
    let robot = Robot::paper().with_payload(&payload_5kg()).unwrap();
    let mut rng = StdRng::seed_from_u64(14);
    let mut agree = 0;
    for _ in 0..400 {
        let pose: Pose = [
            rng.random_range(-0.35..0.35),
            rng.random_range(-0.35..0.35),
            PAPER_HOME_Z + rng.random_range(-0.25..0.25),
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.5..0.5),
        ];
        let grid = Grid::Positions {
            x: Axis::single(pose[0]),
            y: Axis::single(pose[1]),
            z: Axis::single(pose[2]),
            orientation: [pose[3], pose[4], pose[5]],
        };
        let p = workspace(&robot, &grid, &home(), &opts(), 1).points[0];
        assert_eq!(p.reachable, feasible(&robot, &pose), "at {pose:?}: {p:?}");
        if let Some(m) = margins(&robot, &pose) {
            let least =
                m.iter().filter(|(l, _, _)| *l == Limit::Stroke).map(|x| x.2).fold(f64::INFINITY, f64::min);
            assert!((p.stroke_margin.unwrap() - least).abs() <= 1e-12);
            if !p.reachable {
                let b = p.binding.unwrap();
                let first = m.iter().find(|(_, _, v)| *v < 0.0).unwrap();
                assert_eq!((b.limit, b.leg), (first.0, first.1));
            }
        } else {
            assert!(matches!(p.binding.unwrap().limit, Limit::Unreachable | Limit::UJointLocked));
        }
        agree += 1;
    }
    assert_eq!(agree, 400);
}

#[test]
fn capacity_box_summaries_bound_a_cube_and_cylinder_of_reachable_points() {
    let robot = Robot::paper();
    let a = Axis { min: -0.2, max: 0.2, step: 0.02 };
    let z = Axis { min: PAPER_HOME_Z - 0.2, max: PAPER_HOME_Z + 0.2, step: 0.02 };
    let grid = Grid::Positions { x: a, y: a, z, orientation: [0.0; 3] };
    let map = workspace(&robot, &grid, &home(), &opts(), 2);
    let one = workspace(&robot, &grid, &home(), &opts(), 1);
    assert_eq!(map, one, "two threads and one give the same map");
    // The reachability-only map has the same flags, bindings and summaries.
    let quick = hexaslide::capacity::workspace_with(
        &robot,
        &grid,
        &home(),
        &opts(),
        2,
        hexaslide::capacity::Detail::Reachability,
    );
    assert_eq!(quick.summary, map.summary);
    for (q, p) in quick.points.iter().zip(&map.points) {
        assert_eq!((q.reachable, q.binding), (p.reachable, p.binding), "{p:?}");
        if p.stroke_margin.is_some() {
            assert_eq!(q.stroke_margin, p.stroke_margin);
        }
        if let Some(c) = q.t1_condition {
            assert!((c - p.t1_condition.unwrap()).abs() <= 1e-12 * c);
        }
        assert_eq!(q.joint_angle, None);
    }
    let s = map.summary;
    assert_eq!(s.dimension, 3);
    assert!((s.measure - s.reachable as f64 * 0.02f64.powi(3)).abs() < 1e-15);
    let cube = s.cube.unwrap();
    let cyl = s.cylinder.unwrap();
    assert!(cube.size > 0.0 && cyl.size > 0.0);
    let c = home();
    for p in &map.points {
        let d = [p.pose[0] - c[0], p.pose[1] - c[1], p.pose[2] - c[2]];
        if d.iter().all(|x| x.abs() <= cube.size + 1e-12) {
            assert!(p.reachable, "inside the cube but unreachable: {p:?}");
        }
        if d[0].hypot(d[1]) <= cyl.size + 1e-12 && d[2].abs() <= cyl.size + 1e-12 {
            assert!(p.reachable, "inside the cylinder but unreachable: {p:?}");
        }
    }
    // One step further out there is an unreachable point, or the grid ends.
    let next = cube.size + 0.02 + 1e-9;
    let blocked = map.points.iter().any(|p| !p.reachable && (0..3).all(|k| (p.pose[k] - c[k]).abs() <= next));
    assert!(blocked || cube.limited_by_grid);
    // The tilted orientation of a tilt grid is the reference turned about a horizontal axis.
    let e = tilted(&[0.0, 0.0, 0.3], 0.2, 1.0);
    let r = rotation(e[0], e[1], e[2]) * rotation(0.0, 0.0, 0.3).transpose();
    let axis = Vector3::new(1.0f64.cos(), 1.0f64.sin(), 0.0);
    assert!((r * axis - axis).norm() < 1e-12);
    assert!((((r.trace() - 1.0) / 2.0).acos() - 0.2).abs() < 1e-12);
}

#[test]
fn capacity_fast_reachable_flags_and_summaries_equal_the_per_point_checks() {
    // `reachable_flags` (legs one at a time, a Gram-matrix certificate for the T1 condition)
    // and `workspace_summary` against the per-point maps, on grids reaching past every limit:
    // a box beyond the travel ranges at zero and at a tilted orientation, the same box and a
    // slice on a machine whose condition limit binds inside them (the certificate fails near
    // the limit and the direct check decides), a slice and a tilt grid.
    let paper = Robot::paper().with_payload(&payload_5kg()).unwrap();
    let mut lim = paper.limits().clone();
    lim.max_condition = 15.0;
    let tight = paper.with_limits(lim).unwrap();
    let h = PAPER_HOME_Z;
    let boxed = |step: f64, o: [f64; 3]| Grid::Positions {
        x: Axis { min: -0.56, max: 0.56, step },
        y: Axis { min: -0.56, max: 0.62, step },
        z: Axis { min: h - 0.56, max: h + 0.34, step },
        orientation: o,
    };
    let plane = |z: f64, orientation: [f64; 3]| Grid::Positions {
        x: Axis { min: -0.55, max: 0.55, step: 0.01 },
        y: Axis { min: -0.55, max: 0.55, step: 0.01 },
        z: Axis::single(z),
        orientation,
    };
    let slice = plane(h + 0.1, [0.0, 0.0, 0.2]);
    let tilts = Grid::Tilts {
        position: [0.05, -0.02, h + 0.03],
        orientation: [0.0; 3],
        tilt: Axis { min: 0.0, max: 0.9, step: 0.03 },
        azimuth: Axis { min: 0.0, max: 6.2, step: 0.2 },
    };
    let cases = [
        ("box", &paper, boxed(0.04, [0.0; 3])),
        ("tilted box", &paper, boxed(0.04, [0.15, -0.1, 0.3])),
        ("box, condition limit 15", &tight, boxed(0.04, [0.0; 3])),
        ("slice", &paper, slice),
        ("slice at home height, condition limit 15", &tight, plane(h, [0.0; 3])),
        ("tilts", &paper, tilts),
    ];
    let mut seen = std::collections::BTreeSet::new();
    for (name, robot, grid) in &cases {
        let direct = workspace_with(robot, grid, &home(), &opts(), 1, Detail::Reachability);
        for threads in [1, 2] {
            let flags = reachable_flags(robot, grid, threads);
            assert_eq!(flags.len(), direct.points.len());
            for (f, p) in flags.iter().zip(&direct.points) {
                assert_eq!(*f, p.reachable, "{name}, {threads} thread(s): {p:?}");
            }
            assert_eq!(workspace_summary(robot, grid, &home(), threads), direct.summary, "{name}");
        }
        let reachable = direct.points.iter().filter(|p| p.reachable).count();
        assert!(reachable > 0 && reachable < direct.points.len(), "{name}: {reachable} reachable");
        seen.extend(direct.points.iter().filter_map(|p| p.binding.map(|b| b.limit)));
    }
    // Every limit of the flag checks is met somewhere, the condition limit included.
    for l in [Limit::Stroke, Limit::UJoint, Limit::SJoint, Limit::Singularity, Limit::Unreachable] {
        assert!(seen.contains(&l), "no point binds on {l:?}: {seen:?}");
    }
    // The per-point map with every measure has the same flags and summary (the slice).
    let full = workspace(&paper, &slice, &home(), &opts(), 2);
    let direct = workspace_with(&paper, &slice, &home(), &opts(), 1, Detail::Reachability);
    assert_eq!(full.summary, direct.summary);
    assert!(full.points.iter().zip(&direct.points).all(|(a, b)| a.reachable == b.reachable));
}

#[test]
fn capacity_condition_certificate_never_passes_a_pose_over_the_limit() {
    // `certainly_within` (the Gram-matrix certificate of the fast reachability check) against
    // the condition number by nalgebra's SVD of T1 built here, at random poses over and beyond
    // the workspace, towards singular ones, and at several limits: whenever it passes a pose,
    // the SVD's condition number is within the limit; and it passes every pose whose
    // condition number is a tenth of the limit or less.
    use hexaslide::capacity::workspace::certainly_within;
    let robot = Robot::paper().with_payload(&payload_5kg()).unwrap();
    let mut rng = StdRng::seed_from_u64(1414);
    let (mut passed, mut well) = (0, 0);
    for t in 0..4000 {
        let s = if t % 2 == 0 { 0.3 } else { 0.6 };
        let pose: Pose = [
            rng.random_range(-s..s),
            rng.random_range(-s..s),
            PAPER_HOME_Z + rng.random_range(-s..s),
            rng.random_range(-s..s),
            rng.random_range(-s..s),
            rng.random_range(-2.0 * s..2.0 * s),
        ];
        let Ok((_, n)) = inverse_kinematics_position(&robot, &pose) else { continue };
        let r = rotation(pose[3], pose[4], pose[5]);
        let gb: [Vector3<f64>; 6] =
            std::array::from_fn(|i| r * (robot.legs()[i].platform_joint - robot.platform().cg));
        let t1 =
            Matrix6::from_fn(|row, col| if row < 3 { n[col][row] } else { gb[col].cross(&n[col])[row - 3] });
        let sv = t1.singular_values();
        let cond = sv.max() / sv.min();
        for limit in [2.0, 15.0, 20.0, 30.0, 100.0, 1000.0, 1e6] {
            if certainly_within(&n, &gb, limit) {
                assert!(cond <= limit, "{pose:?}: condition {cond} passed at limit {limit}");
                passed += 1;
            }
            if cond <= limit / 10.0 {
                well += 1;
                assert!(certainly_within(&n, &gb, limit), "{pose:?}: condition {cond} not passed at {limit}");
            }
        }
    }
    assert!(passed > 1000 && well > 1000, "{passed} passed, {well} well conditioned");
}

// ---------------------------------------------------------------------------------------------
// The command line: `hexaslide capacity`, `hexaslide workspace`
// ---------------------------------------------------------------------------------------------

fn stderr_of(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn fails(what: &str, o: &std::process::Output, code: i32, needles: &[&str]) {
    let err = stderr_of(o);
    assert!(!err.contains("panicked"), "{what}: panicked: {err}");
    assert_eq!(o.status.code(), Some(code), "{what}: {err}");
    assert!(o.stdout.is_empty(), "{what}: partial answer");
    for n in needles {
        assert!(err.contains(n), "{what}: {err:?} does not mention {n:?}");
    }
}

#[test]
fn capacity_cli_prints_the_library_datasheet() {
    let req = r#"{"payload": {"mass": 5, "cg": [0, 0, 0.05], "inertia": [0, 0, 0]}}"#;
    let o = crate::cli::run(&["capacity", "--input", "-"], req);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let sheet = datasheet(&Robot::paper(), Some(&payload_5kg()), &home(), &opts()).unwrap();
    assert_eq!(v["payload_mass"], 5.0);
    let names = ["x", "y", "z", "psi", "theta", "phi"];
    for (k, name) in names.iter().enumerate() {
        let t = &v["travel"][name]["plus"];
        assert_eq!(t["value"].as_f64().unwrap(), sheet.travel[k].plus.value, "{name}");
        let b = sheet.travel[k].plus.binding.unwrap();
        assert_eq!(t["limit"], b.limit.as_str());
        assert_eq!(t["leg"].as_u64().map(|l| l as usize), b.leg);
        assert_eq!(v["speed"][name]["value"].as_f64().unwrap(), sheet.speed[k].value);
        assert_eq!(
            v["acceleration"][name]["minus"]["value"].as_f64().unwrap(),
            sheet.acceleration[k].minus.value
        );
    }
    assert_eq!(v["load"]["mass"]["value"].as_f64().unwrap(), sheet.load.mass.value);
    assert_eq!(v["load"]["force"]["z"]["minus"]["value"].as_f64().unwrap(), sheet.load.force[2].minus.value);
    assert_eq!(v["load"]["moment"]["y"]["plus"]["value"].as_f64().unwrap(), sheet.load.moment[1].plus.value);
    assert_eq!(v["load"]["mass"]["limit"], "force");
}

#[test]
fn capacity_cli_refuses_bad_requests_naming_the_field() {
    let run = |args: &[&str], req: &str| crate::cli::run(args, req);
    let cap = ["capacity", "--input", "-"];
    fails("NaN reference", &run(&cap, r#"{"reference": [0, 0, 1e999, 0, 0, 0]}"#), 2, &["error: "]);
    fails("unknown field", &run(&cap, r#"{"referense": [0, 0, 0.9, 0, 0, 0]}"#), 2, &["referense"]);
    fails(
        "reference outside",
        &run(&cap, r#"{"reference": [0, 0, 0.3, 0, 0, 0]}"#),
        3,
        &["reference: the reference pose breaks a limit"],
    );
    fails(
        "negative payload",
        &run(&cap, r#"{"payload": {"mass": -1, "cg": [0, 0, 0], "inertia": [0, 0, 0]}}"#),
        2,
        &["payload.mass"],
    );
    fails(
        "too heavy to hold",
        &run(&cap, r#"{"payload": {"mass": 400, "cg": [0, 0, 0], "inertia": [0, 0, 0]}}"#),
        3,
        &["reference: holding the reference pose at rest takes", "over the force limit 400 N"],
    );
    let ws = ["workspace", "--input", "-"];
    let slice = |x: &str| {
        format!(r#"{{"grid": {{"kind": "slice", "x": {x}, "y": {{"min": 0, "max": 0.1, "step": 0.05}}}}}}"#)
    };
    fails(
        "zero step",
        &run(&ws, &slice(r#"{"min": 0, "max": 1, "step": 0}"#)),
        2,
        &["grid.x.step: must be > 0"],
    );
    fails(
        "max < min",
        &run(&ws, &slice(r#"{"min": 1, "max": 0, "step": 0.1}"#)),
        2,
        &["grid.x.max: must be >= min"],
    );
    fails(
        "too many values along one direction",
        &run(&ws, &slice(r#"{"min": 0, "max": 1, "step": 1e-5}"#)),
        2,
        &["grid.x.step: 100001 values from 0 to 1", "more than 100000 along one direction"],
    );
    fails(
        "too many points",
        &run(
            &ws,
            r#"{"grid": {"x": {"min": 0, "max": 0.5, "step": 1e-5}, "y": {"min": 0, "max": 0.1, "step": 1e-5}}}"#,
        ),
        2,
        &["grid: 50001 x 10001 x 1 = 500060001 grid points exceed the limit of 1000000 per request"],
    );
    fails(
        "missing y",
        &run(&ws, r#"{"grid": {"kind": "box", "x": {"min": 0, "max": 1, "step": 0.5}}}"#),
        2,
        &["grid.y: required"],
    );
    fails(
        "z on a slice",
        &run(
            &ws,
            r#"{"grid": {"x": {"min": 0, "max": 1, "step": 0.5}, "y": {"min": 0, "max": 1, "step": 0.5}, "z": {"min": 0, "max": 1, "step": 0.5}}}"#,
        ),
        2,
        &["grid.z: not a field of a slice grid"],
    );
    fails(
        "tilt range",
        &run(&ws, r#"{"grid": {"kind": "tilt", "tilt": {"min": -0.1, "max": 0.5, "step": 0.1}}}"#),
        2,
        &["grid.tilt: must lie in [0, pi]"],
    );
}

#[test]
fn capacity_cli_workspace_answers_json_csv_and_svg() {
    let req = r#"{"grid": {"kind": "slice", "x": {"min": -0.4, "max": 0.4, "step": 0.1}, "y": {"min": -0.4, "max": 0.4, "step": 0.1}}}"#;
    let o = crate::cli::run(&["workspace", "--input", "-"], req);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["dims"], serde_json::json!([9, 9, 1]));
    assert_eq!(v["points"].as_array().unwrap().len(), 81);
    let reachable = v["points"].as_array().unwrap().iter().filter(|p| p["reachable"] == true).count();
    assert_eq!(v["summary"]["reachable"].as_u64().unwrap() as usize, reachable);
    assert!((v["summary"]["area"].as_f64().unwrap() - reachable as f64 * 0.01).abs() < 1e-12);
    let summary_only = req.replacen("{\"grid\"", "{\"points\": false, \"grid\"", 1);
    let o = crate::cli::run(&["workspace", "--input", "-"], &summary_only);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let q: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(q["points"], serde_json::json!([]));
    assert_eq!(q["summary"], v["summary"]);
    let csv = crate::cli::run(&["workspace", "--input", "-", "--csv"], req);
    assert!(csv.status.success());
    let text = String::from_utf8(csv.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x,y,z,psi,theta,phi,reachable,limit,leg,stroke_margin,joint_angle,t1_condition,force_ratio"
    );
    assert_eq!(lines.count(), 81);
    let svg = crate::cli::run(&["workspace", "--input", "-", "--svg", "force-ratio"], req);
    assert!(svg.status.success());
    let text = String::from_utf8(svg.stdout).unwrap();
    assert!(text.starts_with("<svg ") && text.trim_end().ends_with("</svg>"));
    assert!(text.contains("static force ratio") && text.contains("unreachable"));
    let boxed = r#"{"grid": {"kind": "box", "x": {"min": 0, "max": 0.1, "step": 0.1}, "y": {"min": 0, "max": 0.1, "step": 0.1}, "z": {"min": 0.9, "max": 1.0, "step": 0.1}}}"#;
    fails(
        "svg of a box",
        &crate::cli::run(&["workspace", "--input", "-", "--svg", "stroke-margin"], boxed),
        2,
        &["heatmap"],
    );
}

// ---------------------------------------------------------------------------------------------
// The service: POST /v1/capacity, POST /v1/workspace, gRPC Capacity and Workspace
// ---------------------------------------------------------------------------------------------

mod service {
    use hexaslide::api::capacity::{
        CapacityRequest, DEFAULT_MAX_POINTS, WorkspaceRequest, capacity, default_threads, run_workspace,
    };
    use hexaslide::api::{Robots, from_json};
    use hexaslide::service::Config;
    use hexaslide_client::{Code, pb};

    use crate::service::{post, start, start_default};

    const CAPACITY: &str = r#"{"payload": {"mass": 5, "cg": [0, 0, 0.05], "inertia": [0, 0, 0]}}"#;
    const SLICE: &str = r#"{"grid": {"kind": "slice", "x": {"min": -0.3, "max": 0.3, "step": 0.1}, "y": {"min": -0.3, "max": 0.3, "step": 0.1}}, "heatmap": "stroke_margin"}"#;

    fn cli_json<T: serde::Serialize>(v: &T) -> String {
        serde_json::to_string(v).unwrap() + "\n"
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn capacity_service_answers_the_cli_json_on_http_and_the_same_numbers_on_grpc() {
        let s = start_default().await;
        let robots = Robots::builtin();
        // HTTP: the CLI's JSON byte for byte.
        let req: CapacityRequest = from_json(CAPACITY).unwrap();
        let want = capacity(&robots, &req).unwrap();
        let r = post(&s.url("/v1/capacity"), CAPACITY).await;
        assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
        assert_eq!(String::from_utf8(r.body.clone()).unwrap(), cli_json(&want));
        let ws: WorkspaceRequest = from_json(SLICE).unwrap();
        let want_ws = run_workspace(&robots, &ws, DEFAULT_MAX_POINTS, default_threads()).unwrap();
        let r = post(&s.url("/v1/workspace"), SLICE).await;
        assert_eq!(r.status, 200);
        assert_eq!(String::from_utf8(r.body.clone()).unwrap(), cli_json(&want_ws));
        assert!(r.json()["svg"].as_str().unwrap().starts_with("<svg "));
        // gRPC: the same numbers.
        let c = s.client().await;
        let g = c
            .capacity(pb::CapacityRequest {
                payload: Some(pb::Body { mass: 5.0, cg: vec![0.0, 0.0, 0.05], inertia: vec![0.0; 3] }),
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(g.travel.len(), 6);
        assert_eq!(g.travel[2].plus.as_ref().unwrap().value, want.travel.z.plus.value);
        assert_eq!(g.travel[2].plus.as_ref().unwrap().limit, want.travel.z.plus.limit);
        assert_eq!(g.speed[4].value, want.speed.theta.value);
        assert_eq!(g.acceleration[0].minus.as_ref().unwrap().value, want.acceleration.x.minus.value);
        assert_eq!(g.load_mass.as_ref().unwrap().value, want.load.mass.value);
        assert_eq!(
            g.load_moment[2].plus.as_ref().unwrap().leg,
            want.load.moment.z.plus.leg.map(|l| l as u32)
        );
        assert_eq!(g.holding_force, want.holding_force.to_vec());
        let axis = |min: f64, max: f64, step: f64| Some(pb::GridAxis { min, max, step });
        let w = c
            .workspace(pb::WorkspaceRequest {
                grid: Some(pb::WorkspaceGrid {
                    kind: pb::GridKind::Slice as i32,
                    x: axis(-0.3, 0.3, 0.1),
                    y: axis(-0.3, 0.3, 0.1),
                    ..Default::default()
                }),
                heatmap: pb::HeatValue::StrokeMargin as i32,
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(w.dims, vec![7, 7, 1]);
        let sum = w.summary.unwrap();
        assert_eq!(sum.reachable as usize, want_ws.summary.reachable);
        assert_eq!(sum.area, want_ws.summary.area);
        let pts = w.points.unwrap();
        assert_eq!(pts.reachable.len(), 49);
        for (i, p) in want_ws.points.iter().enumerate() {
            assert_eq!(pts.reachable[i], p.reachable);
            assert_eq!(pts.stroke_margin[i], p.stroke_margin.unwrap_or(f64::NAN));
            assert_eq!(pts.pose[6 * i..6 * i + 6], p.pose);
        }
        assert_eq!(w.svg, want_ws.svg);
        s.stop().await;
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn capacity_service_errors_name_the_field_on_both_wires() {
        let mut config = Config::default();
        config.limits.max_samples = 1000;
        let s = start(config).await;
        let c = s.client().await;
        // 413 / RESOURCE_EXHAUSTED over limits.max_samples grid points.
        let big = r#"{"grid": {"x": {"min": -0.5, "max": 0.5, "step": 0.01}, "y": {"min": -0.5, "max": 0.5, "step": 0.01}}}"#;
        let r = post(&s.url("/v1/workspace"), big).await;
        assert_eq!(r.status, 413);
        let p = r.problem();
        assert_eq!(p.field, "grid");
        assert!(
            p.detail.contains("101 x 101 x 1 = 10201 grid points exceed the limit of 1000"),
            "{}",
            p.detail
        );
        let axis = |min: f64, max: f64, step: f64| Some(pb::GridAxis { min, max, step });
        let e = c
            .workspace(pb::WorkspaceRequest {
                grid: Some(pb::WorkspaceGrid {
                    x: axis(-0.5, 0.5, 0.01),
                    y: axis(-0.5, 0.5, 0.01),
                    ..Default::default()
                }),
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::ResourceExhausted);
        // 400 / INVALID_ARGUMENT naming the field.
        let r = post(
            &s.url("/v1/workspace"),
            r#"{"grid": {"x": {"min": 0, "max": 1, "step": -1}, "y": {"min": 0, "max": 1, "step": 1}}}"#,
        )
        .await;
        assert_eq!(r.status, 400);
        assert_eq!(r.problem().field, "grid.x.step");
        let e = c
            .workspace(pb::WorkspaceRequest {
                grid: Some(pb::WorkspaceGrid {
                    x: axis(0.0, 1.0, 0.0),
                    y: axis(0.0, 1.0, 1.0),
                    ..Default::default()
                }),
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument);
        assert_eq!(hexaslide_client::bad_field(&e).as_deref(), Some("grid.x.step"));
        let r = post(&s.url("/v1/capacity"), r#"{"reference": [0, 0, 0.93]}"#).await;
        assert_eq!(r.status, 400);
        assert_eq!(r.problem().field, "reference");
        // 422 / FAILED_PRECONDITION: a reference pose out of reach, a payload too heavy to hold.
        let r = post(&s.url("/v1/capacity"), r#"{"reference": [0, 0, 0.3, 0, 0, 0]}"#).await;
        assert_eq!(r.status, 422);
        let p = r.problem();
        assert_eq!(p.field, "reference");
        assert!(p.detail.contains("the reference pose breaks a limit"), "{}", p.detail);
        let e = c
            .capacity(pb::CapacityRequest {
                payload: Some(pb::Body { mass: 400.0, cg: vec![0.0; 3], inertia: vec![0.0; 3] }),
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::FailedPrecondition);
        assert!(e.message().contains("over the force limit 400 N"), "{}", e.message());
        let e = c
            .capacity(pb::CapacityRequest { reference: vec![0.0; 5], ..Default::default() })
            .await
            .unwrap_err();
        assert_eq!(hexaslide_client::bad_field(&e).as_deref(), Some("reference"));
        s.stop().await;
    }
}

// ---------------------------------------------------------------------------------------------
// The README's datasheet and picture
// ---------------------------------------------------------------------------------------------

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap()
}

/// `"0.5095 m"` -> (0.5095, 4 decimals); `"unbounded"` -> None.
fn printed(cell: &str) -> Option<(f64, i32)> {
    let num = cell.split_whitespace().next()?;
    let v: f64 = num.parse().ok()?;
    let decimals = num.split('.').nth(1).map_or(0, |d| d.len() as i32);
    Some((v, decimals))
}

fn binding_text(b: &hexaslide::capacity::Bound) -> String {
    match b.binding {
        None => "none".into(),
        Some(x) => match x.leg {
            Some(l) => format!("{}, leg {l}", x.limit.as_str()),
            None => x.limit.as_str().to_string(),
        },
    }
}

#[test]
fn capacity_readme_datasheet_is_what_the_code_computes() {
    let robot = Robot::paper();
    let sheets = [
        datasheet(&robot, None, &home(), &opts()).unwrap(),
        datasheet(&robot, Some(&payload_5kg()), &home(), &opts()).unwrap(),
    ];
    let text = readme();
    let start =
        text.find("| figure | coordinate | direction | no payload |").expect("the README's datasheet");
    let rows: Vec<Vec<String>> = text[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    assert_eq!(rows.len(), 12 + 6 + 12 + 1 + 12, "rows of the datasheet");
    let coord = |c: &str| ["x", "y", "z", "psi", "theta", "phi"].iter().position(|n| *n == c);
    for row in &rows {
        let (fig, c, dir) = (row[0].as_str(), row[1].as_str(), row[2].as_str());
        for (k, sheet) in sheets.iter().enumerate() {
            let pick = |r: &hexaslide::capacity::Range| if dir == "+" { r.plus } else { r.minus };
            let b = match fig {
                "travel" => pick(&sheet.travel[coord(c).unwrap()]),
                "speed" => sheet.speed[coord(c).unwrap()],
                "acceleration" => pick(&sheet.acceleration[coord(c).unwrap()]),
                "payload mass" => sheet.load.mass,
                "tool force" => pick(&sheet.load.force[coord(c).unwrap()]),
                "tool moment" => pick(&sheet.load.moment[coord(c).unwrap()]),
                other => panic!("unknown row {other}"),
            };
            let (value, binding) = (&row[3 + 2 * k], &row[4 + 2 * k]);
            let (v, d) = printed(value).unwrap_or_else(|| panic!("{row:?}"));
            assert!((b.value - v).abs() <= 0.5 * 10f64.powi(-d) + 1e-12, "{row:?}: computed {}", b.value);
            assert_eq!(binding, &binding_text(&b), "{row:?}");
        }
    }
}

/// The README's request of the slice picture.
const README_SLICE: &str = r#"{"payload": {"mass": 5, "cg": [0, 0, 0.05], "inertia": [0, 0, 0]},
 "grid": {"kind": "slice", "x": {"min": -0.55, "max": 0.55, "step": 0.01}, "y": {"min": -0.55, "max": 0.55, "step": 0.01}},
 "heatmap": "stroke_margin"}"#;

#[test]
fn capacity_readme_slice_picture_is_current() {
    let text = readme();
    assert!(text.contains(README_SLICE), "the README shows the picture's request");
    let req: hexaslide::api::capacity::WorkspaceRequest = hexaslide::api::from_json(README_SLICE).unwrap();
    let resp =
        hexaslide::api::capacity::run_workspace(&hexaslide::api::Robots::builtin(), &req, 1_000_000, 2)
            .unwrap();
    let svg = resp.svg.unwrap();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/workspace-slice.svg");
    if std::env::var_os("UPDATE_PICTURES").is_some() {
        std::fs::write(path, &svg).unwrap();
    }
    let kept = std::fs::read_to_string(path)
        .expect("tests/fixtures/workspace-slice.svg (UPDATE_PICTURES=1 writes it)");
    assert!(
        kept == svg,
        "tests/fixtures/workspace-slice.svg is not what the code draws: run with UPDATE_PICTURES=1"
    );
}

/// The heat map's geometry, read back from its SVG: the cells tile the plot area with shared
/// edges (no seam), every label fits in the picture (7 px per character at 12 px, an upper
/// bound of the sans-serif advance), and the axes carry ticks at 1, 2 or 5 times a power of
/// ten, placed where the grid puts those values (cells centred on their grid values, computed
/// here from the request).
#[test]
fn capacity_heat_map_has_no_seams_no_clipped_labels_and_axis_ticks() {
    for (min, max, step) in [(-0.55f64, 0.55f64, 0.01f64), (-0.3, 0.25, 0.05), (-0.123, 0.2, 0.017)] {
        let text = format!(
            r#"{{"grid": {{"kind": "slice", "x": {{"min": {min}, "max": {max}, "step": {step}}}, "y": {{"min": {min}, "max": {max}, "step": {step}}}}}, "heatmap": "t1_condition"}}"#
        );
        let req: hexaslide::api::capacity::WorkspaceRequest = hexaslide::api::from_json(&text).unwrap();
        let resp =
            hexaslide::api::capacity::run_workspace(&hexaslide::api::Robots::builtin(), &req, 1_000_000, 2)
                .unwrap();
        let svg = resp.svg.unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let num = |n: &roxmltree::Node, a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
        let root = doc.root_element();
        let width = num(&root, "width");
        let frame = doc
            .descendants()
            .find(|n| n.has_tag_name("rect") && n.attribute("fill") == Some("none"))
            .expect("the plot frame");
        let (left, top, pw, ph) =
            (num(&frame, "x"), num(&frame, "y"), num(&frame, "width"), num(&frame, "height"));
        // Rows of cells: each row's runs abut exactly and span the frame; the rows stack exactly.
        let mut rows: std::collections::BTreeMap<i64, Vec<(f64, f64, f64)>> = Default::default();
        for c in doc.descendants().filter(|n| n.attribute("class") == Some("hx-cell")) {
            let y = num(&c, "y");
            rows.entry((y * 100.0).round() as i64).or_default().push((
                num(&c, "x"),
                num(&c, "width"),
                num(&c, "height"),
            ));
        }
        let n = ((max - min) / step + 1e-9).floor() as usize + 1;
        assert_eq!(rows.len(), n, "one row per grid value");
        let mut y_edges: Vec<(f64, f64)> = Vec::new();
        for (y, cells) in &rows {
            let mut cells = cells.clone();
            cells.sort_by(|a, b| a.0.total_cmp(&b.0));
            assert!((cells[0].0 - left).abs() < 1e-9, "a row starts at the frame");
            for w in cells.windows(2) {
                assert!((w[0].0 + w[0].1 - w[1].0).abs() < 1e-9, "a seam between {:?} and {:?}", w[0], w[1]);
            }
            let end = cells.last().unwrap();
            assert!((end.0 + end.1 - (left + pw)).abs() < 0.011, "a row ends at the frame: {end:?}");
            assert!(cells.iter().all(|c| c.2 == cells[0].2), "one height per row");
            y_edges.push((*y as f64 / 100.0, cells[0].2));
        }
        for w in y_edges.windows(2) {
            assert!((w[0].0 + w[0].1 - w[1].0).abs() < 1e-9, "a seam between rows {:?} and {:?}", w[0], w[1]);
        }
        assert!(
            (y_edges[0].0 - top).abs() < 0.011
                && (y_edges.last().unwrap().0 + y_edges.last().unwrap().1 - (top + ph)).abs() < 0.011
        );
        // Every label inside the picture.
        for t in doc.descendants().filter(|n| n.has_tag_name("text") && n.attribute("transform").is_none()) {
            let x = num(&t, "x");
            let len = 7.0 * t.text().unwrap_or("").chars().count() as f64;
            let (a, b) = match t.attribute("text-anchor").unwrap_or("start") {
                "end" => (x - len, x),
                "middle" => (x - len / 2.0, x + len / 2.0),
                _ => (x, x + len),
            };
            assert!(a >= 0.0 && b <= width, "label {:?} spans [{a}, {b}] of {width}", t.text());
        }
        // Ticks: nice values, evenly stepped, where the grid puts them.
        let (x0, x1) = (min - step / 2.0, min + (n - 1) as f64 * step + step / 2.0);
        for (class, horizontal) in [("hx-tick-x", true), ("hx-tick-y", false)] {
            let ticks: Vec<(f64, f64)> = doc
                .descendants()
                .filter(|t| t.attribute("class") == Some(class))
                .map(|t| (num(&t, "data-value"), if horizontal { num(&t, "x") } else { num(&t, "y") - 4.0 }))
                .collect();
            assert!(ticks.len() >= 3, "{class}: {ticks:?}");
            let d = ticks[1].0 - ticks[0].0;
            let mantissa = d / 10f64.powf(d.log10().floor());
            assert!([1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6), "{class} step {d}");
            for (k, &(v, pos)) in ticks.iter().enumerate() {
                assert!((v - (ticks[0].0 + k as f64 * d)).abs() < 1e-9 * d.max(1.0), "{class}: {ticks:?}");
                assert!(v >= x0 - 1e-12 && v <= x1 + 1e-12, "{class}: {v} outside [{x0}, {x1}]");
                let want = if horizontal {
                    left + (v - x0) / (x1 - x0) * pw
                } else {
                    top + ph - (v - x0) / (x1 - x0) * ph
                };
                assert!((pos - want).abs() < 0.011, "{class}: {v} at {pos}, expected {want}");
            }
        }
    }
}
