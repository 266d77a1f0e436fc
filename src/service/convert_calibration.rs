//! protobuf (`hexaslide.v1`) <-> the JSON contract of `POST /v1/calibrate` (issue 22), as in
//! [`super::convert`]: a gRPC request becomes the JSON's request type and runs through the
//! same library call. Errors name the field with the JSON's path.

use hexaslide_proto::v1 as pb;

use super::convert::{fixed, robot_out, robot_ref};
use crate::api::ApiError;
use crate::api::calibration::{
    BallBarIn, CalibrateRequest, CalibrateResponse, GroupIn, KindErrorsOut, MeasurementIn, NoiseIn, PointIn,
    StatsOut,
};
use crate::api::calibration_poses::{BallBarSetup, KindIn, PosesRequest, PosesResponse, RegionIn};

fn measurement(m: &pb::CalibrationMeasurement, at: &str) -> Result<MeasurementIn, ApiError> {
    let points = if m.points.is_empty() {
        None
    } else {
        let list = m.points.iter().enumerate().map(|(k, p)| {
            Ok(PointIn {
                target: fixed(&p.target, &format!("{at}.points[{k}].target"))?,
                position: fixed(&p.position, &format!("{at}.points[{k}].position"))?,
            })
        });
        Some(list.collect::<Result<Vec<_>, ApiError>>()?)
    };
    let ball_bar = match &m.ball_bar {
        None => None,
        Some(b) => Some(BallBarIn {
            base: fixed(&b.base, &format!("{at}.ball_bar.base"))?,
            platform: fixed(&b.platform, &format!("{at}.ball_bar.platform"))?,
            length: b.length,
        }),
    };
    Ok(MeasurementIn {
        slider_position: fixed(&m.slider_position, &format!("{at}.slider_position"))?,
        pose: if m.pose.is_empty() { None } else { Some(fixed(&m.pose, &format!("{at}.pose"))?) },
        points,
        ball_bar,
    })
}

fn measurements(ms: &[pb::CalibrationMeasurement], set: &str) -> Result<Vec<MeasurementIn>, ApiError> {
    ms.iter().enumerate().map(|(i, m)| measurement(m, &format!("{set}[{i}]"))).collect()
}

fn parameter_groups(parameters: &[i32]) -> Result<Option<Vec<GroupIn>>, ApiError> {
    Ok(if parameters.is_empty() {
        None
    } else {
        let list = parameters.iter().enumerate().map(|(k, &g)| match pb::CalibrationGroup::try_from(g) {
            Ok(pb::CalibrationGroup::Rails) => Ok(GroupIn::Rails),
            Ok(pb::CalibrationGroup::Zeros) => Ok(GroupIn::Zeros),
            Ok(pb::CalibrationGroup::PlatformJoints) => Ok(GroupIn::PlatformJoints),
            Ok(pb::CalibrationGroup::LinkLengths) => Ok(GroupIn::LinkLengths),
            _ => Err(ApiError::invalid(
                format!("parameters[{k}]"),
                format!(
                    "unknown parameter group {g}; expected rails, zeros, platform_joints or link_lengths"
                ),
            )),
        });
        Some(list.collect::<Result<Vec<_>, ApiError>>()?)
    })
}

fn noise(n: &Option<pb::CalibrationNoise>) -> NoiseIn {
    n.as_ref().map_or_else(NoiseIn::default, |n| NoiseIn {
        position: n.position,
        orientation: n.orientation,
        length: n.length,
        slider: n.slider,
    })
}

/// A Calibrate request as the JSON contract's request.
pub fn calibrate_request(r: &pb::CalibrateRequest) -> Result<CalibrateRequest, ApiError> {
    Ok(CalibrateRequest {
        robot: robot_ref(&r.robot)?,
        measurements: measurements(&r.measurements, "measurements")?,
        noise: noise(&r.noise),
        validation: measurements(&r.validation, "validation")?,
        parameters: parameter_groups(&r.parameters)?,
        name: r.name.clone(),
        max_iterations: r.max_iterations.map(|v| v as usize),
    })
}

fn stats(s: &Option<StatsOut>) -> Option<pb::ErrorStats> {
    s.map(|s| pb::ErrorStats { rms: s.rms, max: s.max, count: s.count as u64 })
}

fn errors(k: &KindErrorsOut) -> pb::CalibrationErrors {
    pb::CalibrationErrors {
        position: stats(&k.position),
        orientation: stats(&k.orientation),
        point: stats(&k.point),
        ball_bar: stats(&k.ball_bar),
        per_measurement: k.per_measurement.clone(),
    }
}

/// A calibration answer as the Calibrate answer.
pub fn calibrate_response(r: &CalibrateResponse) -> pb::CalibrateResponse {
    pb::CalibrateResponse {
        robot: Some(robot_out(&r.robot)),
        parameters: r
            .parameters
            .iter()
            .map(|p| pb::CalibrationParameter {
                name: p.name.clone(),
                unit: p.unit.clone(),
                nominal: p.nominal,
                calibrated: p.calibrated,
                std: p.std,
                identifiable: p.identifiable,
                fitted: p.fitted,
            })
            .collect(),
        fit_before: Some(errors(&r.residual.fit.before)),
        fit_after: Some(errors(&r.residual.fit.after)),
        validation_before: r.residual.validation.as_ref().map(|v| errors(&v.before)),
        validation_after: r.residual.validation.as_ref().map(|v| errors(&v.after)),
        rank: r.rank as u32,
        condition: r.condition,
        iterations: r.iterations as u32,
        unidentifiable: r
            .unidentifiable
            .iter()
            .map(|c| pb::CalibrationCombination {
                terms: c
                    .terms
                    .iter()
                    .map(|t| pb::CalibrationTerm { name: t.name.clone(), coefficient: t.coefficient })
                    .collect(),
            })
            .collect(),
        weighted_rms_before: r.weighted_rms.before,
        weighted_rms_after: r.weighted_rms.after,
    }
}

/// Two fixed-length arrays.
type Pair<const N: usize> = ([f64; N], [f64; N]);

/// Both corners, or neither; `N` numbers each.
fn pair<const N: usize>(a: &[f64], b: &[f64], fields: (&str, &str)) -> Result<Option<Pair<N>>, ApiError> {
    if a.is_empty() && b.is_empty() {
        return Ok(None);
    }
    Ok(Some((fixed(a, fields.0)?, fixed(b, fields.1)?)))
}

/// A CalibrationPoses request as the JSON contract's request.
pub fn poses_request(r: &pb::CalibrationPosesRequest) -> Result<PosesRequest, ApiError> {
    let kind = match pb::CalibrationKind::try_from(r.kind) {
        Ok(pb::CalibrationKind::Unspecified | pb::CalibrationKind::Pose) => KindIn::Pose,
        Ok(pb::CalibrationKind::Points) => KindIn::Points,
        Ok(pb::CalibrationKind::BallBar) => KindIn::BallBar,
        Err(_) => return Err(ApiError::invalid("kind", format!("unknown measurement kind {}", r.kind))),
    };
    let targets = if r.targets.is_empty() {
        None
    } else if !r.targets.len().is_multiple_of(3) {
        return Err(ApiError::invalid(
            "targets",
            format!("invalid length {}, expected 3 numbers per target", r.targets.len()),
        ));
    } else {
        Some(r.targets.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
    };
    Ok(PosesRequest {
        robot: robot_ref(&r.robot)?,
        count: r.count as usize,
        kind,
        region: pair::<6>(&r.region_min, &r.region_max, ("region.min", "region.max"))?
            .map(|(min, max)| RegionIn { min, max }),
        targets,
        ball_bar: pair::<3>(&r.ball_bar_base, &r.ball_bar_platform, ("ball_bar.base", "ball_bar.platform"))?
            .map(|(base, platform)| BallBarSetup { base, platform }),
        noise: noise(&r.noise),
        parameters: parameter_groups(&r.parameters)?,
        candidates: r.candidates.map(|c| c as usize),
        seed: r.seed,
    })
}

/// The chosen poses as the CalibrationPoses answer.
pub fn poses_response(r: &PosesResponse) -> pb::CalibrationPosesResponse {
    pb::CalibrationPosesResponse {
        robot: r.robot.clone(),
        kind: match r.kind {
            KindIn::Pose => pb::CalibrationKind::Pose,
            KindIn::Points => pb::CalibrationKind::Points,
            KindIn::BallBar => pb::CalibrationKind::BallBar,
        } as i32,
        poses: r.poses.iter().flatten().copied().collect(),
        condition: r.condition,
        rank: r.rank as u32,
        random_condition: r.random_condition,
        random_rank: r.random_rank as u32,
    }
}
