//! The OpenAPI schemas of `POST /v1/calibrate` (issue 22), written from
//! `crate::api::calibration`'s types (see [`super`]).

use serde_json::{Value, json};

use super::{number, numbers, object, positive, reference};
use crate::api::calibration::{MAX_CALIBRATION_ITERATIONS, MAX_MEASUREMENTS, MAX_POINTS};
use crate::api::calibration_poses::{MAX_CANDIDATES, MAX_POSE_COUNT};

fn measurements(description: &str, min: usize) -> Value {
    json!({ "type": "array", "items": reference("CalibrationMeasurement"), "minItems": min, "maxItems": MAX_MEASUREMENTS, "description": description })
}

fn stats() -> Value {
    object(
        "RMS and largest of an error.",
        &["rms", "max", "count"],
        json!({
            "rms": number("root mean square (m or rad)"),
            "max": number("largest (m or rad)"),
            "count": { "type": "integer", "minimum": 1 }
        }),
        false,
    )
}

/// The schemas, by name.
pub(super) fn schemas() -> Value {
    let mut all = calibrate_schemas();
    if let (Some(all), Value::Object(more)) = (all.as_object_mut(), poses_schemas()) {
        all.extend(more);
    }
    all
}

fn poses_schemas() -> Value {
    json!({
        "PosesRequest": object("A pose-selection request (the input of `hexaslide calibration-poses`). targets belongs to kind points, ball_bar to kind ball_bar (400 otherwise).", &["count"], json!({
            "robot": reference("RobotRef"),
            "count": { "type": "integer", "minimum": 1, "maximum": MAX_POSE_COUNT, "description": "poses wanted" },
            "kind": { "type": "string", "enum": ["pose", "points", "ball_bar"], "default": "pose", "description": "what will be measured at each pose" },
            "region": object("A box of the six pose coordinates; default the home pose ± [0.08, 0.08, 0.04, 0.12, 0.12, 0.12]. Too few random poses in it within every limit: 422.", &["min", "max"], json!({
                "min": numbers(6, "lower corner [x, y, z, psi, theta, phi]"),
                "max": numbers(6, "upper corner, >= min")
            }), true),
            "targets": { "type": "array", "minItems": 1, "items": numbers(3, "platform frame (m)"), "description": "kind points: the targets; default the platform joints of legs 1, 3 and 5" },
            "ball_bar": object("Kind ball_bar: the bar; default base 0.4 m below home's C, platform ball at C.", &["base", "platform"], json!({
                "base": numbers(3, "base frame (m)"),
                "platform": numbers(3, "platform frame (m)")
            }), true),
            "noise": reference("CalibrationNoise"),
            "parameters": { "type": "array", "minItems": 1, "uniqueItems": true, "description": "the groups the calibration will fit; default all four", "items": { "type": "string", "enum": ["rails", "zeros", "platform_joints", "link_lengths"] } },
            "candidates": { "type": "integer", "minimum": 1, "maximum": MAX_CANDIDATES, "description": "random candidates within every limit to choose from, at least count; default max(300, count)" },
            "seed": { "type": "integer", "minimum": 0, "description": "seed of the candidates; default 0" }
        }), true),
        "PosesResponse": object("The chosen poses (the output of `hexaslide calibration-poses`).", &["robot", "kind", "poses", "condition", "rank", "random_condition", "random_rank"], json!({
            "robot": { "type": "string" },
            "kind": { "type": "string", "enum": ["pose", "points", "ball_bar"] },
            "poses": { "type": "array", "items": numbers(6, "[x, y, z, psi, theta, phi]") },
            "condition": number("condition number of the identification with these poses (what calibrate reports for them)"),
            "rank": { "type": "integer", "minimum": 0 },
            "random_condition": number("the same with count random poses of the region within every limit"),
            "random_rank": { "type": "integer", "minimum": 0 }
        }), false)
    })
}

fn calibrate_schemas() -> Value {
    json!({
        "CalibrationMeasurement": {
            "type": "object",
            "description": "Six encoder readings and exactly one of pose, points or ball_bar (400 otherwise). A pose the nominal robot cannot reach, or a reading more than 0.05 m from what it predicts: 422.",
            "required": ["slider_position"],
            "additionalProperties": false,
            "properties": {
                "slider_position": numbers(6, "the six slider positions the encoders read (m)"),
                "pose": numbers(6, "the measured pose of C, [x, y, z, psi, theta, phi] (m, rad): a tracker with a 6-DOF probe"),
                "points": { "type": "array", "minItems": 1, "maxItems": MAX_POINTS, "description": "reflectors on the platform", "items": object("A target point.", &["target", "position"], json!({
                    "target": numbers(3, "platform frame (m, from C); at most the machine's reach from C"),
                    "position": numbers(3, "where it was measured, base frame (m)")
                }), true) },
                "ball_bar": object("A telescopic ball bar between a base point and a platform point.", &["base", "platform", "length"], json!({
                    "base": numbers(3, "base-side ball, base frame (m)"),
                    "platform": numbers(3, "platform-side ball, platform frame (m, from C)"),
                    "length": positive("measured distance of the ball centres (m)")
                }), true)
            },
            "oneOf": [
                { "required": ["pose"] },
                { "required": ["points"] },
                { "required": ["ball_bar"] }
            ]
        },
        "CalibrationNoise": object("Standard deviations of the noise: they weight the fit and scale the reported std.", &[], json!({
            "position": positive("tracker position, per axis (m); default 1e-5"),
            "orientation": positive("tracker orientation, per axis (rad); default 2e-5"),
            "length": positive("ball-bar length (m); default 1e-6"),
            "slider": positive("encoders, per slider (m); default 1e-6")
        }), true),
        "CalibrateRequest": object("A calibration request (the input of `hexaslide calibrate`). Fewer measurement equations (6 per pose, 3 per point, 1 per ball bar) than fitted parameters: 422.", &["measurements"], json!({
            "robot": reference("RobotRef"),
            "measurements": measurements("the measurements the fit uses", 1),
            "noise": reference("CalibrationNoise"),
            "validation": measurements("held-out measurements, never used in the fit: their errors before and after", 0),
            "parameters": { "type": "array", "minItems": 1, "uniqueItems": true, "description": "the parameter groups to fit; default all four", "items": { "type": "string", "enum": ["rails", "zeros", "platform_joints", "link_lengths"] } },
            "name": { "type": "string", "pattern": "\\S", "description": "the calibrated robot's name; default NOMINAL-calibrated" },
            "max_iterations": { "type": "integer", "minimum": 1, "maximum": MAX_CALIBRATION_ITERATIONS, "description": "iteration budget; default 50" }
        }), true),
        "CalibrationStats": stats(),
        "CalibrationErrors": object("Errors of a set per kind, as the instruments see them (a kind absent from the set is absent).", &["per_measurement"], json!({
            "position": reference("CalibrationStats"),
            "orientation": reference("CalibrationStats"),
            "point": reference("CalibrationStats"),
            "ball_bar": reference("CalibrationStats"),
            "per_measurement": { "type": "array", "items": { "type": "number" }, "description": "per measurement, in order: a pose's position error, a point set's RMS point error, a ball bar's length error (m)" }
        }), false),
        "CalibrationBeforeAfter": object("With the nominal and with the calibrated robot.", &["before", "after"], json!({
            "before": reference("CalibrationErrors"),
            "after": reference("CalibrationErrors")
        }), false),
        "CalibrateResponse": object("A calibration (the output of `hexaslide calibrate`).", &["robot", "parameters", "residual", "rank", "condition", "iterations", "unidentifiable", "weighted_rms"], json!({
            "robot": reference("RobotFile"),
            "parameters": { "type": "array", "minItems": 54, "maxItems": 54, "description": "the 54 geometric parameters, 9 per leg", "items": object("One parameter.", &["name", "unit", "nominal", "calibrated", "std", "identifiable", "fitted"], json!({
                "name": { "type": "string", "description": "e.g. legs[2].platform_joint[1]" },
                "unit": { "type": "string", "enum": ["m", "rad"] },
                "nominal": number("nominal value"),
                "calibrated": number("calibrated value"),
                "std": { "type": ["number", "null"], "description": "standard deviation from the covariance; null: not identifiable or not fitted" },
                "identifiable": { "type": "boolean" },
                "fitted": { "type": "boolean", "description": "its group was fitted" }
            }), false) },
            "residual": object("Errors before and after.", &["fit", "validation"], json!({
                "fit": reference("CalibrationBeforeAfter"),
                "validation": { "oneOf": [reference("CalibrationBeforeAfter"), { "type": "null" }], "description": "null without validation measurements" }
            }), false),
            "rank": { "type": "integer", "minimum": 0, "description": "numerical rank of the scaled weighted identification Jacobian" },
            "condition": number("its condition number on the identifiable part"),
            "iterations": { "type": "integer", "minimum": 0 },
            "unidentifiable": { "type": "array", "description": "parameter combinations the data cannot determine, kept at their nominal values", "items": object("A combination.", &["terms"], json!({
                "terms": { "type": "array", "items": object("A term.", &["name", "coefficient"], json!({
                    "name": { "type": "string" },
                    "coefficient": number("largest 1")
                }), false) }
            }), false) },
            "weighted_rms": object("RMS of the noise-weighted residuals (1: the noise level).", &["before", "after"], json!({
                "before": number("nominal robot"),
                "after": number("calibrated robot")
            }), false)
        }), false)
    })
}
