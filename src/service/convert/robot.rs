//! The robot on the wire: a protobuf `Robot` <-> a robot file (`crate::api::RobotFile`),
//! its drives included.

use hexaslide_proto::v1 as pb;

use super::{body, body_out, fixed, inertia, inertia_out, join, required};
use crate::api::model_file::{DriveFile, FrictionFile, LegFile, LimitsFile, LinkFile, SliderFile};
use crate::api::{ApiError, RobotFile};

/// A protobuf robot as a robot file (validated later, by `RobotFile::to_robot`).
pub fn robot_file(r: &pb::Robot, field: &str) -> Result<RobotFile, ApiError> {
    let legs = r
        .legs
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let f = join(field, &format!("legs[{i}]"));
            Ok(LegFile {
                rail_start: fixed(&l.rail_start, &join(&f, "rail_start"))?,
                rail_end: fixed(&l.rail_end, &join(&f, "rail_end"))?,
                platform_joint: fixed(&l.platform_joint, &join(&f, "platform_joint"))?,
                u_axis: if l.u_axis.is_empty() { None } else { Some(fixed(&l.u_axis, &join(&f, "u_axis"))?) },
                zero: l.zero.unwrap_or(0.0),
                link_length: l.link_length,
                drive: l.drive.as_ref().map(drive_file),
            })
        })
        .collect::<Result<Vec<_>, ApiError>>()?;
    let link = required(&r.link, field, "link")?;
    let slider = required(&r.slider, field, "slider")?;
    let platform = required(&r.platform, field, "platform")?;
    let fd = FrictionFile::default();
    let friction = match &r.friction {
        None => fd,
        Some(f) => FrictionFile {
            slider_viscous: f.slider_viscous.unwrap_or(fd.slider_viscous),
            slider_coulomb: f.slider_coulomb.unwrap_or(fd.slider_coulomb),
            screw_torque: f.screw_torque.unwrap_or(fd.screw_torque),
            screw_lead: f.screw_lead,
            u_viscous: f.u_viscous.unwrap_or(fd.u_viscous),
            u_coulomb: f.u_coulomb.unwrap_or(fd.u_coulomb),
            s_viscous: f.s_viscous.unwrap_or(fd.s_viscous),
            s_coulomb: f.s_coulomb.unwrap_or(fd.s_coulomb),
        },
    };
    let ld = LimitsFile::default();
    let limits = match &r.limits {
        None => ld,
        Some(l) => LimitsFile {
            stroke_margin: l.stroke_margin.unwrap_or(ld.stroke_margin),
            slider_speed: l.slider_speed.unwrap_or(ld.slider_speed),
            slider_acceleration: l.slider_acceleration.unwrap_or(ld.slider_acceleration),
            slider_jerk: l.slider_jerk.unwrap_or(ld.slider_jerk),
            force: l.force.unwrap_or(ld.force),
            u_angle: l.u_angle.unwrap_or(ld.u_angle),
            s_angle: l.s_angle.unwrap_or(ld.s_angle),
            max_condition: l.max_condition.unwrap_or(ld.max_condition),
        },
    };
    Ok(RobotFile {
        name: r.name.clone(),
        legs,
        link: LinkFile {
            length: link.length,
            mass: link.mass,
            inertia: inertia(&link.inertia, &join(field, "link.inertia"))?,
        },
        slider: SliderFile { mass: slider.mass },
        platform: body(platform, &join(field, "platform"))?,
        tool: match &r.tool {
            Some(t) => Some(body(t, &join(field, "tool"))?),
            None => None,
        },
        gravity: fixed(&r.gravity, &join(field, "gravity"))?,
        home: fixed(&r.home, &join(field, "home"))?,
        friction,
        limits,
        drive: r.drive.as_ref().map(drive_file),
    })
}

fn drive_file(d: &pb::Drive) -> DriveFile {
    DriveFile {
        screw_lead: d.screw_lead,
        efficiency: d.efficiency,
        motor_inertia: d.motor_inertia,
        screw_inertia: d.screw_inertia,
        gear_ratio: d.gear_ratio,
        encoder_counts: d.encoder_counts,
    }
}

fn drive_out(d: &DriveFile) -> pb::Drive {
    pb::Drive {
        screw_lead: d.screw_lead,
        efficiency: d.efficiency,
        motor_inertia: d.motor_inertia,
        screw_inertia: d.screw_inertia,
        gear_ratio: d.gear_ratio,
        encoder_counts: d.encoder_counts,
    }
}

/// A robot file as a protobuf robot (every friction and limit field present).
pub fn robot_out(f: &RobotFile) -> pb::Robot {
    let fr = &f.friction;
    let l = &f.limits;
    pb::Robot {
        name: f.name.clone(),
        legs: f
            .legs
            .iter()
            .map(|l| pb::Leg {
                rail_start: l.rail_start.to_vec(),
                rail_end: l.rail_end.to_vec(),
                platform_joint: l.platform_joint.to_vec(),
                u_axis: l.u_axis.map(|a| a.to_vec()).unwrap_or_default(),
                zero: (l.zero != 0.0).then_some(l.zero),
                link_length: l.link_length,
                drive: l.drive.as_ref().map(drive_out),
            })
            .collect(),
        link: Some(pb::Link {
            length: f.link.length,
            mass: f.link.mass,
            inertia: inertia_out(&f.link.inertia),
        }),
        slider: Some(pb::Slider { mass: f.slider.mass }),
        platform: Some(body_out(&f.platform)),
        tool: f.tool.as_ref().map(body_out),
        gravity: f.gravity.to_vec(),
        home: f.home.to_vec(),
        friction: Some(pb::Friction {
            slider_viscous: Some(fr.slider_viscous),
            slider_coulomb: Some(fr.slider_coulomb),
            screw_torque: Some(fr.screw_torque),
            screw_lead: fr.screw_lead,
            u_viscous: Some(fr.u_viscous),
            u_coulomb: Some(fr.u_coulomb),
            s_viscous: Some(fr.s_viscous),
            s_coulomb: Some(fr.s_coulomb),
        }),
        limits: Some(pb::Limits {
            stroke_margin: Some(l.stroke_margin),
            slider_speed: Some(l.slider_speed),
            slider_acceleration: Some(l.slider_acceleration),
            slider_jerk: Some(l.slider_jerk),
            force: Some(l.force),
            u_angle: Some(l.u_angle),
            s_angle: Some(l.s_angle),
            max_condition: Some(l.max_condition),
        }),
        drive: f.drive.as_ref().map(drive_out),
    }
}
