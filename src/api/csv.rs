//! The CSV forms of the plan and evaluate answers (`hexaslide plan --csv`,
//! `hexaslide evaluate --csv`): one row per sample, one column per number, named alike in both
//! (`t`, `slider_position_1` .. `force_6`). Numbers are written in Rust's shortest form that
//! parses back to the same double.

use std::io::{self, Write};

use super::evaluate::{EvaluateResponse, SampleOut};
use super::plan::PlanResponse;

const PER_LEG: [&str; 4] = ["slider_position", "slider_velocity", "slider_acceleration", "force"];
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

fn legs<W: Write + ?Sized>(out: &mut W, name: &str) -> io::Result<()> {
    for leg in 1..=6 {
        write!(out, ",{name}_{leg}")?;
    }
    Ok(())
}

fn values<'a, W: Write + ?Sized>(out: &mut W, v: impl IntoIterator<Item = &'a f64>) -> io::Result<()> {
    for x in v {
        write!(out, ",{x}")?;
    }
    Ok(())
}

/// The plan's samples: `t`, the pose `x` .. `phi`, its rates `vx` .. `vphi` and `ax` .. `aphi`
/// (with the `pose_state` group), then `slider_position_1..6`, `slider_velocity_1..6`, `slider_acceleration_1..6`,
/// `force_1..6`.
pub fn write_plan<W: Write + ?Sized>(out: &mut W, resp: &PlanResponse) -> io::Result<()> {
    let pose_state = resp.samples.first().is_some_and(|s| s.pose.is_some());
    write!(out, "t")?;
    if pose_state {
        for name in ["x", "y", "z", "psi", "theta", "phi"] {
            write!(out, ",{name}")?;
        }
        for name in ["vx", "vy", "vz", "vpsi", "vtheta", "vphi", "ax", "ay", "az", "apsi", "atheta", "aphi"] {
            write!(out, ",{name}")?;
        }
    }
    for q in PER_LEG {
        legs(out, q)?;
    }
    writeln!(out)?;
    for s in &resp.samples {
        write!(out, "{}", s.t)?;
        if let (Some(p), Some(v), Some(a)) = (&s.pose, &s.velocity, &s.acceleration) {
            values(out, p.iter().chain(v).chain(a))?;
        }
        values(
            out,
            s.slider_position.iter().chain(&s.slider_velocity).chain(&s.slider_acceleration).chain(&s.force),
        )?;
        writeln!(out)?;
    }
    Ok(())
}

/// The evaluate answer's samples: `t`, `slider_position_1..6`, `slider_velocity_1..6`,
/// `slider_acceleration_1..6`, `force_1..6`, then the per-leg numbers of the included groups:
/// `stroke_margin_1..6`; `u_angle_1..6`, `s_angle_1..6`; `t1_condition` (empty when T1 is
/// singular), `min_transmission`, `min_transmission_leg`; `violations` (the count at the
/// sample); and `contributions` as `slider_inertia_1..6` .. `s_friction_1..6`. The vector
/// groups (reactions, friction, links) stay in the JSON answer.
pub fn write_evaluate<W: Write + ?Sized>(out: &mut W, resp: &EvaluateResponse) -> io::Result<()> {
    let Some(first) = resp.samples.first() else { return writeln!(out, "t") };
    let has = |f: fn(&SampleOut) -> bool| f(first);
    write!(out, "t")?;
    for q in PER_LEG {
        legs(out, q)?;
    }
    if has(|s| s.stroke_margin.is_some()) {
        legs(out, "stroke_margin")?;
    }
    if has(|s| s.u_angle.is_some()) {
        legs(out, "u_angle")?;
        legs(out, "s_angle")?;
    }
    if has(|s| s.singularity.is_some()) {
        write!(out, ",t1_condition,min_transmission,min_transmission_leg")?;
    }
    if has(|s| s.violations.is_some()) {
        write!(out, ",violations")?;
    }
    if has(|s| s.contributions.is_some()) {
        for q in CONTRIBUTIONS {
            legs(out, q)?;
        }
    }
    writeln!(out)?;
    for s in &resp.samples {
        write!(out, "{}", s.t)?;
        values(
            out,
            s.slider_position.iter().chain(&s.slider_velocity).chain(&s.slider_acceleration).chain(&s.force),
        )?;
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
