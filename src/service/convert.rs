//! protobuf (`hexaslide.v1`) <-> the JSON contract's types (`crate::api`). gRPC requests are
//! converted to the same request types the JSON decodes into and run through the same library
//! calls, so both wires give the same numbers. Errors name the field with the JSON's path
//! (`samples[3].pose`, `robot.legs[2].rail_end`) and, where serde has a message for the same
//! mistake, its words.

use hexaslide_proto::v1 as pb;

use crate::api::evaluate::{
    ContributionsOut, FrictionOut, Group, LinkModelDto, LinksOut, ReactionsOut, SampleIn, SampleOut,
    SingularityOut, ViolationOut, WrenchDto,
};
use crate::api::gcode::{
    AnglesDto, GcodeOptionsDto, RapidDto, TranslateRequest, TranslateResponse, UnitsDto,
};
use crate::api::model_file::{BodyFile, InertiaFile};
use crate::api::plan::{
    LimitsDto, MoveDto, OnViolationDto, PlanRequest, PlanResponse, SliderLimitsDto, TimingDto, WaypointDto,
};
use crate::api::{ApiError, EvaluateRequest, EvaluateResponse, FkRequest, FkResponse, RobotRef};

mod robot;

pub use robot::{robot_file, robot_out};

fn join(parent: &str, field: &str) -> String {
    if parent.is_empty() { field.to_string() } else { format!("{parent}.{field}") }
}

/// Exactly `N` numbers.
pub(super) fn fixed<const N: usize>(v: &[f64], field: &str) -> Result<[f64; N], ApiError> {
    v.try_into().map_err(|_| {
        ApiError::invalid(field, format!("invalid length {}, expected an array of length {N}", v.len()))
    })
}

/// `N` numbers, or none for zero.
fn fixed_or_zero<const N: usize>(v: &[f64], field: &str) -> Result<[f64; N], ApiError> {
    if v.is_empty() { Ok([0.0; N]) } else { fixed(v, field) }
}

fn required<'a, T>(v: &'a Option<T>, parent: &str, name: &str) -> Result<&'a T, ApiError> {
    v.as_ref().ok_or_else(|| ApiError::invalid(parent, format!("missing field `{name}`")))
}

fn link_model(v: i32, field: &str) -> Result<LinkModelDto, ApiError> {
    match pb::LinkModel::try_from(v) {
        Ok(pb::LinkModel::Unspecified | pb::LinkModel::Slender) => Ok(LinkModelDto::Slender),
        Ok(pb::LinkModel::Exact) => Ok(LinkModelDto::Exact),
        Err(_) => Err(ApiError::invalid(field, format!("unknown link model {v}"))),
    }
}

fn inertia(v: &[f64], field: &str) -> Result<InertiaFile, ApiError> {
    match v.len() {
        3 => Ok(InertiaFile::Diagonal([v[0], v[1], v[2]])),
        9 => Ok(InertiaFile::Full([[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]])),
        n => Err(ApiError::invalid(
            field,
            format!("invalid length {n}, expected 3 numbers (the diagonal) or 9 (the rows of the matrix)"),
        )),
    }
}

fn inertia_out(i: &InertiaFile) -> Vec<f64> {
    match i {
        InertiaFile::Diagonal(d) => d.to_vec(),
        InertiaFile::Full(rows) => rows.iter().flatten().copied().collect(),
    }
}

fn wrench(w: &pb::Wrench, field: &str) -> Result<WrenchDto, ApiError> {
    Ok(WrenchDto {
        force: fixed_or_zero(&w.force, &join(field, "force"))?,
        moment: fixed_or_zero(&w.moment, &join(field, "moment"))?,
    })
}

fn body(b: &pb::Body, field: &str) -> Result<BodyFile, ApiError> {
    Ok(BodyFile {
        mass: b.mass,
        cg: fixed(&b.cg, &join(field, "cg"))?,
        inertia: inertia(&b.inertia, &join(field, "inertia"))?,
    })
}

fn body_out(b: &BodyFile) -> pb::Body {
    pb::Body { mass: b.mass, cg: b.cg.to_vec(), inertia: inertia_out(&b.inertia) }
}

/// A request's `robot`.
pub fn robot_ref(r: &Option<pb::RobotRef>) -> Result<RobotRef, ApiError> {
    match r.as_ref().and_then(|r| r.robot.as_ref()) {
        None => Ok(RobotRef::default()),
        Some(pb::robot_ref::Robot::Name(name)) => Ok(RobotRef::Name(name.clone())),
        Some(pb::robot_ref::Robot::Inline(robot)) => {
            Ok(RobotRef::Inline(Box::new(robot_file(robot, "robot")?)))
        }
    }
}

/// An evaluate request as the JSON contract's request.
pub fn evaluate_request(r: &pb::EvaluateRequest) -> Result<EvaluateRequest, ApiError> {
    if let Some(c) = &r.sample_columns {
        if !r.samples.is_empty() {
            return Err(ApiError::invalid(
                "sample_columns",
                "give either samples or sample_columns, not both",
            ));
        }
        let samples = samples_from_columns(c)?;
        return evaluate_options(r, samples);
    }
    let samples = r
        .samples
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let f = format!("samples[{i}]");
            Ok(SampleIn {
                t: s.t,
                pose: fixed(&s.pose, &join(&f, "pose"))?,
                velocity: fixed_or_zero(&s.velocity, &join(&f, "velocity"))?,
                acceleration: fixed_or_zero(&s.acceleration, &join(&f, "acceleration"))?,
                wrench: s.wrench.as_ref().map(|w| wrench(w, &join(&f, "wrench"))).transpose()?,
            })
        })
        .collect::<Result<Vec<_>, ApiError>>()?;
    evaluate_options(r, samples)
}

/// The samples of `sample_columns`, with errors naming the column.
fn samples_from_columns(c: &pb::SampleInColumns) -> Result<Vec<SampleIn>, ApiError> {
    let n = c.t.len();
    for (name, col, optional) in
        [("pose", &c.pose, false), ("velocity", &c.velocity, true), ("acceleration", &c.acceleration, true)]
    {
        if col.len() != 6 * n && !(optional && col.is_empty()) {
            return Err(ApiError::invalid(
                format!("sample_columns.{name}"),
                format!("{} numbers for {n} samples (6 per sample, from the length of t)", col.len()),
            ));
        }
    }
    let six = |col: &[f64], k: usize| -> [f64; 6] {
        if col.is_empty() { [0.0; 6] } else { std::array::from_fn(|j| col[6 * k + j]) }
    };
    Ok((0..n)
        .map(|k| SampleIn {
            t: c.t[k],
            pose: six(&c.pose, k),
            velocity: six(&c.velocity, k),
            acceleration: six(&c.acceleration, k),
            wrench: None,
        })
        .collect())
}

fn evaluate_options(r: &pb::EvaluateRequest, samples: Vec<SampleIn>) -> Result<EvaluateRequest, ApiError> {
    Ok(EvaluateRequest {
        robot: robot_ref(&r.robot)?,
        link_model: link_model(r.link_model, "link_model")?,
        friction: r.friction.unwrap_or(true),
        link_inertia: r.link_inertia.unwrap_or(true),
        wrench: r.wrench.as_ref().map(|w| wrench(w, "wrench")).transpose()?,
        payload: r.payload.as_ref().map(|b| body(b, "payload")).transpose()?,
        contributions: r.contributions,
        include: r.include.as_ref().map(|g| groups(&g.groups, "include")).transpose()?,
        friction_tolerance: r.friction_tolerance,
        samples,
    })
}

/// `include` groups by their JSON names, with errors naming `field[i]`.
pub fn groups(names: &[String], field: &str) -> Result<Vec<Group>, ApiError> {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            Group::ALL.into_iter().find(|g| g.as_str() == n).ok_or_else(|| {
                let known: Vec<_> = Group::ALL.iter().map(|g| g.as_str()).collect();
                ApiError::invalid(
                    format!("{field}[{i}]"),
                    format!("unknown group {n:?}, expected one of {}", known.join(", ")),
                )
            })
        })
        .collect()
}

fn flat3(v: &[[f64; 3]; 6]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

fn link_model_out(m: LinkModelDto) -> i32 {
    match m {
        LinkModelDto::Slender => pb::LinkModel::Slender as i32,
        LinkModelDto::Exact => pb::LinkModel::Exact as i32,
    }
}

fn singularity_out(s: &SingularityOut) -> pb::Singularity {
    pb::Singularity {
        t1_condition: s.t1_condition,
        min_transmission: s.min_transmission,
        min_transmission_leg: s.min_transmission_leg as u32,
    }
}

fn violation_out(v: &ViolationOut) -> pb::Violation {
    pb::Violation { kind: v.kind.clone(), leg: v.leg.map(|l| l as u32), value: v.value, limit: v.limit }
}

fn sample_out(s: &SampleOut) -> pb::SampleOut {
    pb::SampleOut {
        t: s.t,
        slider_position: s.slider_position.to_vec(),
        slider_velocity: s.slider_velocity.to_vec(),
        slider_acceleration: s.slider_acceleration.to_vec(),
        force: s.force.to_vec(),
        reactions: s.reactions.as_deref().map(|ReactionsOut { f_a, f_b, normal, u_moment }| pb::Reactions {
            f_a: flat3(f_a),
            f_b: flat3(f_b),
            normal: flat3(normal),
            u_moment: flat3(u_moment),
        }),
        friction: s.friction.as_deref().map(|f: &FrictionOut| pb::FrictionOut {
            slider: f.slider.to_vec(),
            u_joint: flat3(&f.u_joint),
            s_joint: flat3(&f.s_joint),
            iterations: f.iterations,
            change: f.change,
            method: f.method.clone(),
        }),
        contributions: s.contributions.as_deref().map(|c: &ContributionsOut| pb::Contributions {
            slider_inertia: c.slider_inertia.to_vec(),
            link_inertia: c.link_inertia.to_vec(),
            platform: c.platform.to_vec(),
            gravity: c.gravity.to_vec(),
            wrench: c.wrench.to_vec(),
            slider_friction: c.slider_friction.to_vec(),
            u_friction: c.u_friction.to_vec(),
            s_friction: c.s_friction.to_vec(),
        }),
        links: s.links.as_deref().map(|LinksOut { direction, angular_velocity, angular_acceleration }| {
            pb::Links {
                direction: flat3(direction),
                angular_velocity: flat3(angular_velocity),
                angular_acceleration: flat3(angular_acceleration),
            }
        }),
        u_angle: s.u_angle.map_or_else(Vec::new, |v| v.to_vec()),
        s_angle: s.s_angle.map_or_else(Vec::new, |v| v.to_vec()),
        stroke_margin: s.stroke_margin.map_or_else(Vec::new, |v| v.to_vec()),
        singularity: s.singularity.as_ref().map(singularity_out),
        violations: s.violations.iter().flatten().map(violation_out).collect(),
        motor_torque: s.motor_torque.map_or_else(Vec::new, |v| v.to_vec()),
        motor_speed: s.motor_speed.map_or_else(Vec::new, |v| v.to_vec()),
        motor_position: s.motor_position.map_or_else(Vec::new, |v| v.to_vec()),
    }
}

/// An evaluate answer as protobuf, its samples column-oriented (the answer to
/// `sample_columns`).
pub fn evaluate_columns_response(r: &EvaluateResponse) -> pb::EvaluateResponse {
    let s = &r.samples;
    let n = s.len();
    let mut c = pb::EvaluateColumns { t: s.iter().map(|x| x.t).collect(), ..Default::default() };
    fn put<const K: usize>(col: &mut Vec<f64>, v: &[f64; K]) {
        col.extend_from_slice(v);
    }
    fn put3(col: &mut Vec<f64>, v: &[[f64; 3]; 6]) {
        col.extend(v.iter().flatten());
    }
    for (col, n_per) in [
        (&mut c.slider_position, 6),
        (&mut c.slider_velocity, 6),
        (&mut c.slider_acceleration, 6),
        (&mut c.force, 6),
    ] {
        col.reserve(n * n_per);
    }
    for (k, x) in s.iter().enumerate() {
        put(&mut c.slider_position, &x.slider_position);
        put(&mut c.slider_velocity, &x.slider_velocity);
        put(&mut c.slider_acceleration, &x.slider_acceleration);
        put(&mut c.force, &x.force);
        if let Some(r) = &x.reactions {
            put3(&mut c.f_a, &r.f_a);
            put3(&mut c.f_b, &r.f_b);
            put3(&mut c.normal, &r.normal);
            put3(&mut c.u_moment, &r.u_moment);
        }
        if let Some(f) = &x.friction {
            put(&mut c.friction_slider, &f.slider);
            put3(&mut c.friction_u_joint, &f.u_joint);
            put3(&mut c.friction_s_joint, &f.s_joint);
            c.friction_iterations.push(f.iterations);
            c.friction_change.push(f.change);
            c.friction_method.push(f.method.clone());
        }
        if let Some(q) = &x.contributions {
            put(&mut c.slider_inertia, &q.slider_inertia);
            put(&mut c.link_inertia, &q.link_inertia);
            put(&mut c.platform, &q.platform);
            put(&mut c.gravity, &q.gravity);
            put(&mut c.wrench, &q.wrench);
            put(&mut c.slider_friction, &q.slider_friction);
            put(&mut c.u_friction, &q.u_friction);
            put(&mut c.s_friction, &q.s_friction);
        }
        if let Some(l) = &x.links {
            put3(&mut c.link_direction, &l.direction);
            put3(&mut c.link_angular_velocity, &l.angular_velocity);
            put3(&mut c.link_angular_acceleration, &l.angular_acceleration);
        }
        if let (Some(u), Some(sa)) = (&x.u_angle, &x.s_angle) {
            put(&mut c.u_angle, u);
            put(&mut c.s_angle, sa);
        }
        if let Some(m) = &x.stroke_margin {
            put(&mut c.stroke_margin, m);
        }
        if let Some(g) = &x.singularity {
            c.t1_condition.push(g.t1_condition.unwrap_or(f64::INFINITY));
            c.min_transmission.push(g.min_transmission);
            c.min_transmission_leg.push(g.min_transmission_leg as u32);
        }
        for v in x.violations.iter().flatten() {
            c.violations.push(violation_out(v));
            c.violation_sample.push(k as u64);
        }
        for (col, v) in [
            (&mut c.motor_torque, &x.motor_torque),
            (&mut c.motor_speed, &x.motor_speed),
            (&mut c.motor_position, &x.motor_position),
        ] {
            if let Some(v) = v {
                put(col, v);
            }
        }
    }
    pb::EvaluateResponse {
        robot: r.robot.clone(),
        link_model: link_model_out(r.link_model),
        friction: r.friction,
        link_inertia: r.link_inertia,
        ok: r.ok,
        violation_count: r.violation_count.map(|n| n as u64),
        samples: Vec::new(),
        columns: Some(c),
    }
}

/// An evaluate answer as protobuf.
pub fn evaluate_response(r: &EvaluateResponse) -> pb::EvaluateResponse {
    pb::EvaluateResponse {
        robot: r.robot.clone(),
        link_model: link_model_out(r.link_model),
        friction: r.friction,
        link_inertia: r.link_inertia,
        ok: r.ok,
        violation_count: r.violation_count.map(|n| n as u64),
        samples: r.samples.iter().map(sample_out).collect(),
        columns: None,
    }
}

/// A forward-kinematics request as the JSON contract's request.
pub fn fk_request(r: &pb::FkRequest) -> Result<FkRequest, ApiError> {
    Ok(FkRequest {
        robot: robot_ref(&r.robot)?,
        slider_position: fixed(&r.slider_position, "slider_position")?,
        initial: if r.initial.is_empty() { None } else { Some(fixed(&r.initial, "initial")?) },
        tolerance: r.tolerance,
        max_iterations: r.max_iterations.map(|n| n as usize),
    })
}

/// A forward-kinematics answer as protobuf.
pub fn fk_response(r: &FkResponse) -> pb::FkResponse {
    pb::FkResponse {
        robot: r.robot.clone(),
        pose: r.pose.to_vec(),
        iterations: r.iterations as u64,
        residual: r.residual,
        singularity: Some(singularity_out(&r.singularity)),
    }
}

fn optional_fixed<const N: usize>(v: &[f64], field: &str) -> Result<Option<[f64; N]>, ApiError> {
    if v.is_empty() { Ok(None) } else { fixed(v, field).map(Some) }
}

/// A plan request as the JSON contract's request.
pub fn plan_request(r: &pb::PlanRequest) -> Result<PlanRequest, ApiError> {
    let waypoints = r
        .waypoints
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let f = format!("waypoints[{i}]");
            let motion = match pb::Move::try_from(w.r#move) {
                Ok(pb::Move::Unspecified | pb::Move::Linear) => MoveDto::Linear,
                Ok(pb::Move::Arc) => MoveDto::Arc,
                Ok(pb::Move::Rapid) => MoveDto::Rapid,
                Err(_) => {
                    return Err(ApiError::invalid(join(&f, "move"), format!("unknown move {}", w.r#move)));
                }
            };
            Ok(WaypointDto {
                pose: fixed(&w.pose, &join(&f, "pose"))?,
                motion,
                center: optional_fixed(&w.center, &join(&f, "center"))?,
                normal: optional_fixed(&w.normal, &join(&f, "normal"))?,
                turns: w.turns,
                radius_tolerance: w.radius_tolerance,
                feed: w.feed,
                blend_tolerance: w.blend_tolerance,
                dwell: w.dwell,
            })
        })
        .collect::<Result<Vec<_>, ApiError>>()?;
    let timing = match pb::Timing::try_from(r.timing) {
        Ok(pb::Timing::Unspecified | pb::Timing::Machine) => TimingDto::Machine,
        Ok(pb::Timing::Coordinate) => TimingDto::Coordinate,
        Err(_) => return Err(ApiError::invalid("timing", format!("unknown timing {}", r.timing))),
    };
    let limits = r
        .limits
        .as_ref()
        .map(|l| {
            Ok::<_, ApiError>(LimitsDto {
                velocity: optional_fixed(&l.velocity, "limits.velocity")?,
                acceleration: optional_fixed(&l.acceleration, "limits.acceleration")?,
                jerk: optional_fixed(&l.jerk, "limits.jerk")?,
                feed: l.feed,
            })
        })
        .transpose()?;
    let on_violation = match pb::OnViolation::try_from(r.on_violation) {
        Ok(pb::OnViolation::Unspecified | pb::OnViolation::Report) => OnViolationDto::Report,
        Ok(pb::OnViolation::Reject) => OnViolationDto::Reject,
        Ok(pb::OnViolation::SlowDown) => OnViolationDto::SlowDown,
        Err(_) => {
            return Err(ApiError::invalid("on_violation", format!("unknown policy {}", r.on_violation)));
        }
    };
    // Exactly one of waypoints and gcode (the JSON's rule): no waypoints with a program is none.
    let waypoints = if r.gcode.is_some() && waypoints.is_empty() { None } else { Some(waypoints) };
    Ok(PlanRequest {
        robot: robot_ref(&r.robot)?,
        waypoints,
        gcode: r.gcode.clone(),
        gcode_options: r.gcode_options.as_ref().map(gcode_options).transpose()?,
        timing,
        limits,
        slider_limits: r.slider_limits.as_ref().map(|s| SliderLimitsDto {
            velocity: s.velocity,
            acceleration: s.acceleration,
            jerk: s.jerk,
            force: s.force,
        }),
        blend_tolerance: r.blend_tolerance.unwrap_or(0.0),
        sample_period: r.sample_period,
        on_violation,
        link_model: link_model(r.link_model, "link_model")?,
        friction: r.friction.unwrap_or(true),
        link_inertia: r.link_inertia.unwrap_or(true),
        wrench: r.wrench.as_ref().map(|w| wrench(w, "wrench")).transpose()?,
        payload: r.payload.as_ref().map(|b| body(b, "payload")).transpose()?,
        friction_tolerance: r.friction_tolerance,
        include: r.include.as_ref().map(|g| groups(&g.groups, "include")).transpose()?,
    })
}

/// Samples `range` of a plan answer, column-oriented.
pub fn plan_columns(samples: &[crate::api::plan::PlanSampleOut], first_index: usize) -> pb::SampleColumns {
    let n = samples.len();
    let mut c = pb::SampleColumns {
        first_index: first_index as u64,
        t: Vec::with_capacity(n),
        pose: Vec::with_capacity(6 * n),
        velocity: Vec::with_capacity(6 * n),
        acceleration: Vec::with_capacity(6 * n),
        slider_position: Vec::with_capacity(6 * n),
        slider_velocity: Vec::with_capacity(6 * n),
        slider_acceleration: Vec::with_capacity(6 * n),
        force: Vec::with_capacity(6 * n),
        ..Default::default()
    };
    for s in samples {
        c.t.push(s.t);
        for (col, v) in
            [(&mut c.pose, &s.pose), (&mut c.velocity, &s.velocity), (&mut c.acceleration, &s.acceleration)]
        {
            if let Some(v) = v {
                col.extend_from_slice(v);
            }
        }
        c.slider_position.extend_from_slice(&s.slider_position);
        c.slider_velocity.extend_from_slice(&s.slider_velocity);
        c.slider_acceleration.extend_from_slice(&s.slider_acceleration);
        c.force.extend_from_slice(&s.force);
        for (col, v) in [
            (&mut c.motor_torque, &s.motor_torque),
            (&mut c.motor_speed, &s.motor_speed),
            (&mut c.motor_position, &s.motor_position),
        ] {
            if let Some(v) = v {
                col.extend_from_slice(v);
            }
        }
    }
    c
}

fn plan_checks(r: &PlanResponse) -> pb::PlanChecks {
    let c = &r.checks;
    pb::PlanChecks {
        ok: c.ok,
        violations: c
            .violations
            .iter()
            .map(|v| pb::PlanViolation {
                kind: v.kind.clone(),
                leg: v.leg.map(|l| l as u32),
                first_time: v.first_time,
                worst_time: v.worst_time,
                worst_value: v.worst_value,
                limit: v.limit,
                limit_source: v.limit_source.clone(),
            })
            .collect(),
        peak_slider_speed: c.peak_slider_speed.to_vec(),
        peak_force: c.peak_force.to_vec(),
        min_stroke_margin: c.min_stroke_margin.to_vec(),
        max_condition: c.max_condition,
    }
}

fn timing_out(t: TimingDto) -> i32 {
    match t {
        TimingDto::Machine => pb::Timing::Machine as i32,
        TimingDto::Coordinate => pb::Timing::Coordinate as i32,
    }
}

fn plan_trajectory(r: &PlanResponse) -> pb::PlanTrajectory {
    pb::PlanTrajectory {
        pieces_json: serde_json::to_string(&r.trajectory.pieces).unwrap_or_default(),
        time_scale: r.trajectory.time_scale.clone(),
    }
}

fn plan_warnings(r: &PlanResponse) -> Vec<pb::PlanWarning> {
    r.warnings
        .iter()
        .map(|w| pb::PlanWarning {
            code: w.code.clone(),
            field: w.field.clone(),
            message: w.message.clone(),
            line: w.line.map(|l| l as u32),
            column: w.column.map(|c| c as u32),
            count: w.count.map(|c| c as u32),
        })
        .collect()
}

fn number_out(n: &Option<serde_json::Number>) -> Option<f64> {
    n.as_ref().and_then(serde_json::Number::as_f64)
}

fn plan_blocks(r: &PlanResponse) -> Vec<pb::Block> {
    r.blocks
        .iter()
        .flatten()
        .map(|b| pb::Block { line: b.line as u32, n: number_out(&b.n), t_start: b.t_start, t_end: b.t_end })
        .collect()
}

/// `gcode_options` as the JSON contract's.
pub fn gcode_options(o: &pb::GcodeOptions) -> Result<GcodeOptionsDto, ApiError> {
    let f = "gcode_options";
    Ok(GcodeOptionsDto {
        units: match pb::GcodeUnits::try_from(o.units) {
            Ok(pb::GcodeUnits::Unspecified) => None,
            Ok(pb::GcodeUnits::Mm) => Some(UnitsDto::Mm),
            Ok(pb::GcodeUnits::Inch) => Some(UnitsDto::Inch),
            Err(_) => return Err(ApiError::invalid(join(f, "units"), format!("unknown units {}", o.units))),
        },
        start: optional_fixed(&o.start, &join(f, "start"))?,
        work_origin: optional_fixed(&o.work_origin, &join(f, "work_origin"))?,
        work_rotation: match o.work_rotation.len() {
            0 => None,
            9 => {
                let v = &o.work_rotation;
                Some([[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]])
            }
            n => {
                return Err(ApiError::invalid(
                    join(f, "work_rotation"),
                    format!("invalid length {n}, expected 9 numbers (the rows of the 3x3 matrix)"),
                ));
            }
        },
        angles: match pb::GcodeAngles::try_from(o.angles) {
            Ok(pb::GcodeAngles::Unspecified | pb::GcodeAngles::Direct) => AnglesDto::Direct,
            Ok(pb::GcodeAngles::LinuxcncRpy) => AnglesDto::LinuxcncRpy,
            Ok(pb::GcodeAngles::PiUvw) => AnglesDto::PiUvw,
            Err(_) => {
                return Err(ApiError::invalid(join(f, "angles"), format!("unknown angles {}", o.angles)));
            }
        },
        rapid: match pb::GcodeRapid::try_from(o.rapid) {
            Ok(pb::GcodeRapid::Unspecified | pb::GcodeRapid::Linear) => RapidDto::Linear,
            Ok(pb::GcodeRapid::Slider) => RapidDto::Slider,
            Err(_) => return Err(ApiError::invalid(join(f, "rapid"), format!("unknown rapid {}", o.rapid))),
        },
        plain_g64_tolerance: o.plain_g64_tolerance,
    })
}

/// A TranslateGcode request as the JSON contract's.
pub fn translate_request(r: &pb::TranslateGcodeRequest) -> Result<TranslateRequest, ApiError> {
    Ok(TranslateRequest {
        robot: robot_ref(&r.robot)?,
        gcode: r.gcode.clone(),
        gcode_options: r.gcode_options.as_ref().map(gcode_options).transpose()?,
    })
}

fn waypoint_out(w: &WaypointDto) -> pb::Waypoint {
    pb::Waypoint {
        pose: w.pose.to_vec(),
        r#move: match w.motion {
            MoveDto::Linear => pb::Move::Linear,
            MoveDto::Arc => pb::Move::Arc,
            MoveDto::Rapid => pb::Move::Rapid,
        } as i32,
        center: w.center.map(|c| c.to_vec()).unwrap_or_default(),
        normal: w.normal.map(|c| c.to_vec()).unwrap_or_default(),
        turns: w.turns,
        radius_tolerance: w.radius_tolerance,
        feed: w.feed,
        blend_tolerance: w.blend_tolerance,
        dwell: w.dwell,
    }
}

/// A translation as the TranslateGcode answer.
pub fn translate_response(r: &TranslateResponse) -> pb::TranslateGcodeResponse {
    pb::TranslateGcodeResponse {
        waypoints: r.waypoints.iter().map(waypoint_out).collect(),
        warnings: r
            .warnings
            .iter()
            .map(|w| pb::GcodeWarning {
                code: w.code.clone(),
                line: w.line as u32,
                column: w.column as u32,
                count: w.count as u32,
                message: w.message.clone(),
            })
            .collect(),
        source_map: r
            .source_map
            .iter()
            .map(|e| pb::SourceEntry {
                waypoint: e.waypoint as u32,
                line: e.line as u32,
                n: number_out(&e.n),
                kind: e.kind.clone(),
                seconds: e.seconds,
            })
            .collect(),
        work_rotation: r.work_rotation.iter().flatten().copied().collect(),
    }
}

/// A plan answer as one protobuf message.
pub fn plan_response(r: &PlanResponse) -> pb::PlanResponse {
    pb::PlanResponse {
        robot: r.robot.clone(),
        duration: r.duration,
        sample_period: r.sample_period,
        sample_count: r.sample_count as u64,
        samples: Some(plan_columns(&r.samples, 0)),
        checks: Some(plan_checks(r)),
        trajectory: Some(plan_trajectory(r)),
        timing: timing_out(r.timing),
        warnings: plan_warnings(r),
        blocks: plan_blocks(r),
    }
}

/// The header of a PlanStream.
pub fn plan_header(r: &PlanResponse) -> pb::PlanHeader {
    pb::PlanHeader {
        robot: r.robot.clone(),
        duration: r.duration,
        sample_period: r.sample_period,
        sample_count: r.sample_count as u64,
        checks: Some(plan_checks(r)),
        trajectory: Some(plan_trajectory(r)),
        timing: timing_out(r.timing),
        warnings: plan_warnings(r),
        blocks: plan_blocks(r),
    }
}

// ---------------------------------------------------------------------------------------------
// Capacity and workspace (issue 14)

fn reference(v: &[f64]) -> Result<Option<[f64; 6]>, ApiError> {
    optional_fixed(v, "reference")
}

/// A capacity request as the JSON contract's request.
pub fn capacity_request(r: &pb::CapacityRequest) -> Result<crate::api::capacity::CapacityRequest, ApiError> {
    Ok(crate::api::capacity::CapacityRequest {
        robot: robot_ref(&r.robot)?,
        link_model: link_model(r.link_model, "link_model")?,
        friction: r.friction.unwrap_or(true),
        link_inertia: r.link_inertia.unwrap_or(true),
        payload: r.payload.as_ref().map(|b| body(b, "payload")).transpose()?,
        friction_tolerance: r.friction_tolerance,
        reference: reference(&r.reference)?,
    })
}

fn bound_out(b: &crate::api::capacity::BoundOut) -> pb::CapacityBound {
    pb::CapacityBound { value: b.value, limit: b.limit.clone(), leg: b.leg.map(|l| l as u32) }
}

fn range_out(r: &crate::api::capacity::RangeOut) -> pb::CapacityRange {
    pb::CapacityRange { plus: Some(bound_out(&r.plus)), minus: Some(bound_out(&r.minus)) }
}

fn per_coordinate<T, U>(p: &crate::api::capacity::PerCoordinate<T>, f: impl Fn(&T) -> U) -> Vec<U> {
    [&p.x, &p.y, &p.z, &p.psi, &p.theta, &p.phi].into_iter().map(f).collect()
}

/// A datasheet as the Capacity answer.
pub fn capacity_response(r: &crate::api::capacity::CapacityResponse) -> pb::CapacityResponse {
    let axes = |a: &crate::api::capacity::PerAxis<crate::api::capacity::RangeOut>| {
        [&a.x, &a.y, &a.z].into_iter().map(range_out).collect()
    };
    pb::CapacityResponse {
        robot: r.robot.clone(),
        reference: r.reference.to_vec(),
        payload_mass: r.payload_mass,
        holding_force: r.holding_force.to_vec(),
        travel: per_coordinate(&r.travel, range_out),
        speed: per_coordinate(&r.speed, bound_out),
        acceleration: per_coordinate(&r.acceleration, range_out),
        load_mass: Some(bound_out(&r.load.mass)),
        load_force: axes(&r.load.force),
        load_moment: axes(&r.load.moment),
    }
}

fn grid_axis(a: &Option<pb::GridAxis>) -> Option<crate::api::capacity::AxisDto> {
    a.as_ref().map(|a| crate::api::capacity::AxisDto { min: a.min, max: a.max, step: a.step })
}

/// A workspace request as the JSON contract's request.
pub fn workspace_request(
    r: &pb::WorkspaceRequest,
) -> Result<crate::api::capacity::WorkspaceRequest, ApiError> {
    use crate::api::capacity::{GridDto, GridKind, HeatValueDto};
    let g = required(&r.grid, "", "grid")?;
    let kind = match pb::GridKind::try_from(g.kind) {
        Ok(pb::GridKind::Unspecified | pb::GridKind::Slice) => GridKind::Slice,
        Ok(pb::GridKind::Box) => GridKind::Box,
        Ok(pb::GridKind::Tilt) => GridKind::Tilt,
        Err(_) => return Err(ApiError::invalid("grid.kind", format!("unknown grid kind {}", g.kind))),
    };
    let heatmap = match pb::HeatValue::try_from(r.heatmap) {
        Ok(pb::HeatValue::Unspecified) => None,
        Ok(pb::HeatValue::StrokeMargin) => Some(HeatValueDto::StrokeMargin),
        Ok(pb::HeatValue::JointAngle) => Some(HeatValueDto::JointAngle),
        Ok(pb::HeatValue::T1Condition) => Some(HeatValueDto::T1Condition),
        Ok(pb::HeatValue::ForceRatio) => Some(HeatValueDto::ForceRatio),
        Err(_) => {
            return Err(ApiError::invalid("heatmap", format!("unknown heat map measure {}", r.heatmap)));
        }
    };
    Ok(crate::api::capacity::WorkspaceRequest {
        robot: robot_ref(&r.robot)?,
        link_model: link_model(r.link_model, "link_model")?,
        friction: r.friction.unwrap_or(true),
        link_inertia: r.link_inertia.unwrap_or(true),
        payload: r.payload.as_ref().map(|b| body(b, "payload")).transpose()?,
        friction_tolerance: r.friction_tolerance,
        reference: reference(&r.reference)?,
        grid: GridDto {
            kind,
            x: grid_axis(&g.x),
            y: grid_axis(&g.y),
            z: grid_axis(&g.z),
            height: g.height,
            tilt: grid_axis(&g.tilt),
            azimuth: grid_axis(&g.azimuth),
        },
        heatmap,
        points: r.points.unwrap_or(true),
    })
}

/// A workspace map as the Workspace answer (points column-oriented, absent values NaN).
pub fn workspace_response(r: &crate::api::capacity::WorkspaceResponse) -> pb::WorkspaceResponse {
    use crate::api::capacity::{ExtentOut, GridKind};
    let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let extent = |e: &Option<ExtentOut>| {
        e.as_ref().map(|e| pb::WorkspaceExtent { size: e.size, limited_by: e.limited_by.clone() })
    };
    let p = &r.points;
    pb::WorkspaceResponse {
        robot: r.robot.clone(),
        reference: r.reference.to_vec(),
        kind: match r.kind {
            GridKind::Slice => pb::GridKind::Slice,
            GridKind::Box => pb::GridKind::Box,
            GridKind::Tilt => pb::GridKind::Tilt,
        } as i32,
        dims: r.dims.iter().map(|&n| n as u32).collect(),
        summary: Some(pb::WorkspaceSummary {
            points: r.summary.points as u64,
            reachable: r.summary.reachable as u64,
            area: r.summary.area,
            volume: r.summary.volume,
            cube: extent(&r.summary.cube),
            cylinder: extent(&r.summary.cylinder),
            cone: extent(&r.summary.cone),
        }),
        points: Some(pb::WorkspacePoints {
            pose: p.iter().flat_map(|q| q.pose).collect(),
            reachable: p.iter().map(|q| q.reachable).collect(),
            limit: p.iter().map(|q| q.limit.clone().unwrap_or_default()).collect(),
            leg: p.iter().map(|q| q.leg.map_or(-1, |l| l as i32)).collect(),
            stroke_margin: p.iter().map(|q| nan(q.stroke_margin)).collect(),
            joint_angle: p.iter().map(|q| nan(q.joint_angle)).collect(),
            t1_condition: p.iter().map(|q| nan(q.t1_condition)).collect(),
            force_ratio: p.iter().map(|q| nan(q.force_ratio)).collect(),
        }),
        svg: r.svg.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::RobotFile;
    use crate::model::paper_spec;

    #[test]
    fn robot_file_round_trips_through_protobuf() {
        let file = RobotFile::from_spec(&paper_spec());
        let back = robot_file(&robot_out(&file), "robot").unwrap();
        assert_eq!(back, file);
    }

    #[test]
    fn plan_timing_limits_and_force_map_onto_the_json_request() {
        let waypoint = pb::Waypoint { pose: vec![0.0; 6], ..Default::default() };
        let req = pb::PlanRequest { waypoints: vec![waypoint.clone(), waypoint], ..Default::default() };
        let json = plan_request(&req).unwrap();
        assert_eq!((json.timing, json.limits, json.slider_limits), (TimingDto::Machine, None, None));
        let req = pb::PlanRequest {
            timing: pb::Timing::Coordinate as i32,
            limits: Some(pb::PoseLimits { acceleration: vec![2.0; 6], ..Default::default() }),
            slider_limits: Some(pb::SliderLimits { force: Some(300.0), ..Default::default() }),
            ..req
        };
        let json = plan_request(&req).unwrap();
        assert_eq!(json.timing, TimingDto::Coordinate);
        assert_eq!(json.limits, Some(LimitsDto { acceleration: Some([2.0; 6]), ..Default::default() }));
        assert_eq!(json.slider_limits, Some(SliderLimitsDto { force: Some(300.0), ..Default::default() }));
        let req = pb::PlanRequest { timing: pb::Timing::Machine as i32, ..req };
        assert_eq!(plan_request(&req).unwrap().timing, TimingDto::Machine);
        let e = plan_request(&pb::PlanRequest { timing: 3, ..req }).unwrap_err();
        assert_eq!((e.field.as_str(), e.message.as_str()), ("timing", "unknown timing 3"));
    }

    #[test]
    fn wrong_lengths_name_the_json_path() {
        let req = pb::EvaluateRequest {
            samples: vec![pb::SampleIn { pose: vec![0.0; 5], ..Default::default() }],
            ..Default::default()
        };
        let e = evaluate_request(&req).unwrap_err();
        assert_eq!(e.field, "samples[0].pose");
        assert_eq!(e.message, "invalid length 5, expected an array of length 6");
    }
}
