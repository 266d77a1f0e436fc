//! The CSV forms of the plan and evaluate answers (`hexaslide plan --csv`,
//! `hexaslide evaluate --csv`, `POST /v1/plan` with `Accept: text/csv`): one row per sample,
//! one column per number, named alike in all of them. A column is named
//! `QUANTITY[_LEG]_UNIT`: the quantity, the leg 1..6 for per-leg numbers, and the SI unit
//! (`s`, `m`, `rad`, `N`, `m_per_s`, `m_per_s2`, `rad_per_s`, `rad_per_s2`, and for a robot with
//! drives `Nm`, `rpm`, `counts`), none for a pure number: `t_s`, `x_m`, `vpsi_rad_per_s`,
//! `slider_position_1_m`, `force_6_N`, `motor_torque_1_Nm`, `t1_condition`. Numbers are
//! written in Rust's shortest form that parses back to the same double; a plan's times as the
//! exact multiple of the period they are ([`time_text`]).

use std::io::{self, Write};

use super::evaluate::{EvaluateResponse, SampleOut};
use super::plan::{PlanResponse, PlanSampleOut};

pub use super::stream::time_text;

/// The per-leg columns of every CSV, with their units.
const PER_LEG: [(&str, &str); 4] = [
    ("slider_position", "m"),
    ("slider_velocity", "m_per_s"),
    ("slider_acceleration", "m_per_s2"),
    ("force", "N"),
];
/// The motor setpoints of a robot with drives, with their units.
const MOTOR: [(&str, &str); 3] =
    [("motor_torque", "Nm"), ("motor_speed", "rpm"), ("motor_position", "counts")];

/// The pose, its rates and their accelerations (a plan's `pose_state`), with their units.
const POSE_STATE: [(&str, &str); 18] = [
    ("x", "m"),
    ("y", "m"),
    ("z", "m"),
    ("psi", "rad"),
    ("theta", "rad"),
    ("phi", "rad"),
    ("vx", "m_per_s"),
    ("vy", "m_per_s"),
    ("vz", "m_per_s"),
    ("vpsi", "rad_per_s"),
    ("vtheta", "rad_per_s"),
    ("vphi", "rad_per_s"),
    ("ax", "m_per_s2"),
    ("ay", "m_per_s2"),
    ("az", "m_per_s2"),
    ("apsi", "rad_per_s2"),
    ("atheta", "rad_per_s2"),
    ("aphi", "rad_per_s2"),
];
const CONTRIBUTIONS: [&str; 8] = [
    "slider_inertia",
    "link_inertia",
    "platform",
    "gravity",
    "wrench",
    "slider_friction",
    "u_friction",
    "s_friction",
];

fn legs<W: Write + ?Sized>(out: &mut W, name: &str, unit: &str) -> io::Result<()> {
    for leg in 1..=6 {
        write!(out, ",{name}_{leg}_{unit}")?;
    }
    Ok(())
}

fn values<'a, W: Write + ?Sized>(out: &mut W, v: impl IntoIterator<Item = &'a f64>) -> io::Result<()> {
    for x in v {
        write!(out, ",{x}")?;
    }
    Ok(())
}

/// The plan's samples: `t_s`, the pose `x_m` .. `phi_rad`, its rates `vx_m_per_s` ..
/// `vphi_rad_per_s` and `ax_m_per_s2` .. `aphi_rad_per_s2` (with the `pose_state` group), then
/// `slider_position_1_m..6`, `slider_velocity_1_m_per_s..6`, `slider_acceleration_1_m_per_s2..6`,
/// `force_1_N..6`, and for a robot with drives `motor_torque_1_Nm..6`, `motor_speed_1_rpm..6`,
/// `motor_position_1_counts..6`.
pub fn write_plan<W: Write + ?Sized>(out: &mut W, resp: &PlanResponse) -> io::Result<()> {
    let pose_state = resp.samples.first().is_some_and(|s| s.pose.is_some());
    let motor = resp.samples.first().is_some_and(|s| s.motor_torque.is_some());
    write_plan_header(out, pose_state, motor)?;
    write_plan_rows(out, &resp.samples, 0, resp.samples.len(), resp.sample_period)
}

/// The header line of a plan's CSV ([`write_plan`]): with the pose state and the motor
/// setpoints as asked.
pub fn write_plan_header<W: Write + ?Sized>(out: &mut W, pose_state: bool, motor: bool) -> io::Result<()> {
    write!(out, "t_s")?;
    if pose_state {
        for (name, unit) in POSE_STATE {
            write!(out, ",{name}_{unit}")?;
        }
    }
    for (q, unit) in PER_LEG {
        legs(out, q, unit)?;
    }
    if motor {
        for (q, unit) in MOTOR {
            legs(out, q, unit)?;
        }
    }
    writeln!(out)
}

/// The motor setpoints of a sample, when it has them.
fn motor_values<W: Write + ?Sized>(
    out: &mut W,
    torque: &Option<[f64; 6]>,
    speed: &Option<[f64; 6]>,
    position: &Option<[f64; 6]>,
) -> io::Result<()> {
    if let (Some(t), Some(s), Some(p)) = (torque, speed, position) {
        values(out, t.iter().chain(s).chain(p))?;
    }
    Ok(())
}

/// The rows of a plan's samples `first..` of `count` (the plan's), at `period`.
pub fn write_plan_rows<W: Write + ?Sized>(
    out: &mut W,
    samples: &[PlanSampleOut],
    first: usize,
    count: usize,
    period: f64,
) -> io::Result<()> {
    for (i, s) in samples.iter().enumerate() {
        write!(out, "{}", time_text(first + i, count, period, s.t))?;
        if let (Some(p), Some(v), Some(a)) = (&s.pose, &s.velocity, &s.acceleration) {
            values(out, p.iter().chain(v).chain(a))?;
        }
        values(
            out,
            s.slider_position.iter().chain(&s.slider_velocity).chain(&s.slider_acceleration).chain(&s.force),
        )?;
        motor_values(out, &s.motor_torque, &s.motor_speed, &s.motor_position)?;
        writeln!(out)?;
    }
    Ok(())
}

/// The evaluate answer's samples: `t_s`, `slider_position_1_m..6`, `slider_velocity_1_m_per_s..6`,
/// `slider_acceleration_1_m_per_s2..6`, `force_1_N..6`, for a robot with drives
/// `motor_torque_1_Nm..6`, `motor_speed_1_rpm..6`, `motor_position_1_counts..6`, then the per-leg
/// numbers of the included
/// groups: `stroke_margin_1_m..6`; `u_angle_1_rad..6`, `s_angle_1_rad..6`; `t1_condition` (empty
/// when T1 is singular), `min_transmission`, `min_transmission_leg`; `violations` (the
/// count at the sample); and `contributions` as `slider_inertia_1_N..6` .. `s_friction_1_N..6`. The vector
/// groups (reactions, friction, links) stay in the JSON answer.
pub fn write_evaluate<W: Write + ?Sized>(out: &mut W, resp: &EvaluateResponse) -> io::Result<()> {
    let Some(first) = resp.samples.first() else { return writeln!(out, "t_s") };
    let has = |f: fn(&SampleOut) -> bool| f(first);
    write!(out, "t_s")?;
    for (q, unit) in PER_LEG {
        legs(out, q, unit)?;
    }
    if has(|s| s.motor_torque.is_some()) {
        for (q, unit) in MOTOR {
            legs(out, q, unit)?;
        }
    }
    if has(|s| s.stroke_margin.is_some()) {
        legs(out, "stroke_margin", "m")?;
    }
    if has(|s| s.u_angle.is_some()) {
        legs(out, "u_angle", "rad")?;
        legs(out, "s_angle", "rad")?;
    }
    if has(|s| s.singularity.is_some()) {
        write!(out, ",t1_condition,min_transmission,min_transmission_leg")?;
    }
    if has(|s| s.violations.is_some()) {
        write!(out, ",violations")?;
    }
    if has(|s| s.contributions.is_some()) {
        for q in CONTRIBUTIONS {
            legs(out, q, "N")?;
        }
    }
    writeln!(out)?;
    for s in &resp.samples {
        write!(out, "{}", s.t)?;
        values(
            out,
            s.slider_position.iter().chain(&s.slider_velocity).chain(&s.slider_acceleration).chain(&s.force),
        )?;
        motor_values(out, &s.motor_torque, &s.motor_speed, &s.motor_position)?;
        if let Some(m) = &s.stroke_margin {
            values(out, m)?;
        }
        if let (Some(u), Some(sa)) = (&s.u_angle, &s.s_angle) {
            values(out, u.iter().chain(sa))?;
        }
        if let Some(g) = &s.singularity {
            match g.t1_condition {
                Some(c) => write!(out, ",{c}")?,
                None => write!(out, ",")?,
            }
            write!(out, ",{},{}", g.min_transmission, g.min_transmission_leg)?;
        }
        if let Some(v) = &s.violations {
            write!(out, ",{}", v.len())?;
        }
        if let Some(c) = &s.contributions {
            values(
                out,
                c.slider_inertia
                    .iter()
                    .chain(&c.link_inertia)
                    .chain(&c.platform)
                    .chain(&c.gravity)
                    .chain(&c.wrench)
                    .chain(&c.slider_friction)
                    .chain(&c.u_friction)
                    .chain(&c.s_friction),
            )?;
        }
        writeln!(out)?;
    }
    Ok(())
}
