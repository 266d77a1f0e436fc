//! The OpenAPI 3.1 document served at `GET /openapi.json`. Its paths are generated from
//! [`super::routes::ROUTES`], the router's own route list, and every route must have an
//! operation here (a test fetches the document and calls every documented operation). The
//! schemas are written by hand from the JSON contract's types in `crate::api`; a test checks the
//! documented response properties against live answers.

use serde_json::{Map, Value, json};

mod calibration;

use super::routes::ROUTES;
use crate::planner::types::{MAX_COORDINATE, MAX_DWELL, MAX_LIMIT};

/// The codes of G-code warnings.
const GCODE_WARNINGS: [&str; 7] = [
    "ignored_word",
    "plain_g64",
    "g64_q_ignored",
    "zero_length_move",
    "rotary_feed",
    "no_program_end",
    "after_program_end",
];

fn number(description: &str) -> Value {
    json!({ "type": "number", "description": description })
}

/// A number > 0.
fn positive(description: &str) -> Value {
    json!({ "type": "number", "exclusiveMinimum": 0, "description": description })
}

/// `n` limits, each > 0 and at most 1e12.
fn positive_numbers(n: usize, description: &str) -> Value {
    json!({ "type": "array", "items": { "type": "number", "exclusiveMinimum": 0, "maximum": MAX_LIMIT }, "minItems": n, "maxItems": n, "description": description })
}

/// A number >= 0.
fn non_negative(description: &str) -> Value {
    json!({ "type": "number", "minimum": 0, "description": description })
}

/// A number > 0 and at most the planner's largest limit (1e12: anything larger is a unit
/// mistake).
fn limit(description: &str) -> Value {
    json!({ "type": "number", "exclusiveMinimum": 0, "maximum": MAX_LIMIT, "description": description })
}

/// A number > 0 and at most 1e6 (a tolerance in m).
fn bounded_positive(description: &str) -> Value {
    json!({ "type": "number", "exclusiveMinimum": 0, "maximum": MAX_COORDINATE, "description": description })
}

/// `n` numbers, each of magnitude at most the planner's largest coordinate (1e6).
fn coordinates(n: usize, description: &str) -> Value {
    json!({ "type": "array", "items": { "type": "number", "minimum": -MAX_COORDINATE, "maximum": MAX_COORDINATE }, "minItems": n, "maxItems": n, "description": description })
}

fn numbers(n: usize, description: &str) -> Value {
    json!({ "type": "array", "items": { "type": "number" }, "minItems": n, "maxItems": n, "description": description })
}

/// Six 3-vectors, one per leg.
fn per_leg_vectors(description: &str) -> Value {
    json!({
        "type": "array", "minItems": 6, "maxItems": 6, "description": description,
        "items": { "type": "array", "items": { "type": "number" }, "minItems": 3, "maxItems": 3 }
    })
}

fn reference(name: &str) -> Value {
    json!({ "$ref": format!("#/components/schemas/{name}") })
}

fn object(description: &str, required: &[&str], properties: Value, closed: bool) -> Value {
    let mut o = json!({ "type": "object", "description": description, "required": required, "properties": properties });
    if closed {
        o["additionalProperties"] = json!(false);
    }
    o
}

/// The schemas of waypoints and G-code (a second `json!`: one is too deep for the macro).
fn waypoint_and_gcode_schemas() -> Value {
    json!({
        "Waypoint": object("One waypoint (also the form of a G-code translation's waypoints). center, normal, turns and radius_tolerance belong to \"move\": \"arc\" only, which needs center (400 otherwise). Checked across fields (422): a feed on the first waypoint or on a rapid move, a radius_tolerance on the first waypoint, a blend_tolerance > 0 with a dwell, an arc whose start and end are not on one circle about the axis (or a zero normal).", &["pose"], json!({
                "pose": coordinates(6, "[x, y, z, psi, theta, phi] (m, rad)"),
                "move": { "type": "string", "enum": ["linear", "arc", "rapid"], "default": "linear", "description": "the move that reaches this waypoint" },
                "center": coordinates(3, "arc only: centre of the circle of C (base frame, m)"),
                "normal": numbers(3, "arc only: normal of the arc's plane; default [0, 0, 1]"),
                "turns": { "type": "integer", "minimum": 0, "maximum": u32::MAX, "description": "arc only: extra full turns" },
                "radius_tolerance": bounded_positive("arc only: radius tolerance t (m) of LinuxCNC's rule; the start and end radii may differ by at most t, or by at most 100 t and 0.1% of the radius (the radius then varies linearly with the angle); default 2.83e-5"),
                "feed": limit("feed (m/s) of the linear or arc move that reaches this waypoint, in place of limits.feed; not on the first waypoint nor on a rapid move"),
                "blend_tolerance": { "type": "number", "minimum": 0, "maximum": MAX_COORDINATE, "description": "corner tolerance (m) at this waypoint, in place of the request's blend_tolerance; must be 0 or absent with a dwell" },
                "dwell": { "type": "number", "minimum": 0, "maximum": MAX_DWELL, "default": 0, "description": "rest here (s) before the next move: an exact stop" }
        }), true),
        "GcodeOptions": object("How a G-code program is read (README \"G-code\").", &[], json!({
            "units": { "type": "string", "enum": ["mm", "inch"], "description": "units of a program that sets neither G20 nor G21 before its first length word; without it such a program is refused" },
            "start": numbers(6, "pose before the first line (base frame); default the robot's home"),
            "work_origin": numbers(3, "base-frame position (m) of program X0 Y0 Z0; default the home pose's tool point"),
            "work_rotation": { "type": "array", "minItems": 3, "maxItems": 3, "items": numbers(3, "row"), "description": "the program axes in the base frame, three rows of three (column k = program axis k): base position = work_origin + W (X, Y, Z); orthonormal within 1e-9 and right-handed (determinant +1; checked as a whole: 422). Default: program +Z against the robot's gravity, X along base x projected, right-handed (the paper machine: [[1,0,0],[0,-1,0],[0,0,-1]])" },
            "angles": { "type": "string", "enum": ["direct", "linuxcnc_rpy", "pi_uvw"], "default": "direct", "description": "A/B/C (degrees) to the pose angles: direct psi = A, theta = B, phi = C; linuxcnc_rpy R = Rz(C) Ry(B) Rx(A); pi_uvw R = Rx(A) Ry(B) Rz(C)" },
            "rapid": { "type": "string", "enum": ["linear", "slider"], "default": "linear", "description": "G0: the tool point on a straight line without feed cap, or a per-slider rapid move" },
            "plain_g64_tolerance": { "type": "number", "minimum": 0, "description": "corner tolerance (m) of a G64 without P; default 0 (exact stops) with a warning" }
        }), true),
        "TranslateRequest": object("A G-code program to translate (the input of `hexaslide gcode`).", &["gcode"], json!({
            "robot": reference("RobotRef"),
            "gcode": { "type": "string", "description": "the program text" },
            "gcode_options": reference("GcodeOptions")
        }), true),
        "GcodeWarning": object("Accepted but not planned as written; once per kind (and word) with its first place and a count.", &["code", "line", "column", "count", "message"], json!({
            "code": { "type": "string", "enum": GCODE_WARNINGS },
            "line": { "type": "integer", "minimum": 1 },
            "column": { "type": "integer", "minimum": 1 },
            "count": { "type": "integer", "minimum": 1 },
            "message": { "type": "string" }
        }), false),
        "TranslateResponse": object("A translated program (the output of `hexaslide gcode`).", &["waypoints", "warnings", "source_map", "work_rotation"], json!({
            "waypoints": { "type": "array", "items": reference("Waypoint"), "description": "waypoint 0 is the start pose; each later one ends one move" },
            "warnings": { "type": "array", "items": reference("GcodeWarning") },
            "source_map": { "type": "array", "description": "waypoint -> program line, in program order", "items": object("Where a waypoint's move, or a dwell at it, comes from.", &["waypoint", "line", "n", "kind"], json!({
                "waypoint": { "type": "integer", "minimum": 0 },
                "line": { "type": "integer", "minimum": 1 },
                "n": { "type": ["number", "null"], "description": "the line's N number" },
                "kind": { "type": "string", "enum": ["move", "dwell"] },
                "seconds": number("the dwell (s), for kind dwell")
            }), false) },
            "work_rotation": { "type": "array", "minItems": 3, "maxItems": 3, "items": numbers(3, "row"), "description": "the work rotation the program was read in (gcode_options.work_rotation or the default), rows" }
        }), false),
        "Block": object("One program line's time span in a G-code plan.", &["line", "n", "t_start", "t_end"], json!({
            "line": { "type": "integer", "minimum": 1 },
            "n": { "type": ["number", "null"], "description": "the line's N number" },
            "t_start": number("s"),
            "t_end": number("s")
        }), false)
    })
}

/// The schemas of `/v1/capacity` and `/v1/workspace` (issue 14).
fn capacity_schemas() -> Value {
    let common = |extra: Value| {
        let mut p = json!({
            "robot": reference("RobotRef"),
            "link_model": { "type": "string", "enum": ["slender", "exact"], "default": "slender" },
            "friction": { "type": "boolean", "default": true, "description": "joint friction (zero at rest: no figure changes)" },
            "link_inertia": { "type": "boolean", "default": true },
            "friction_tolerance": { "type": "number", "exclusiveMinimum": 0, "default": 1e-10 },
            "payload": reference("Payload"),
            "reference": coordinates(6, "reference pose [x, y, z, psi, theta, phi] (m, rad); default the robot's home")
        });
        if let (Some(p), Value::Object(e)) = (p.as_object_mut(), extra) {
            p.extend(e);
        }
        p
    };
    let bound = object(
        "One figure: its value (null when no limit bounds it), the limit that ends it and its leg (0-based; absent for singularity and search_range).",
        &["value", "limit"],
        json!({
            "value": { "type": ["number", "null"], "description": "m, rad, m/s, rad/s, m/s², rad/s², kg, N or N·m" },
            "limit": { "type": ["string", "null"], "enum": ["stroke", "u_joint", "s_joint", "singularity", "unreachable", "u_joint_locked", "slider_speed", "slider_acceleration", "force", "search_range", null] },
            "leg": { "type": "integer", "minimum": 0, "maximum": 5 }
        }),
        false,
    );
    let range = object(
        "Figures along + and - (magnitudes).",
        &["plus", "minus"],
        json!({ "plus": reference("CapacityBound"), "minus": reference("CapacityBound") }),
        false,
    );
    let per = |what: &str, item: &str| {
        let props: Map<String, Value> =
            ["x", "y", "z", "psi", "theta", "phi"].iter().map(|k| (k.to_string(), reference(item))).collect();
        object(what, &["x", "y", "z", "psi", "theta", "phi"], Value::Object(props), false)
    };
    let per_axis = |what: &str| {
        let props: Map<String, Value> =
            ["x", "y", "z"].iter().map(|k| (k.to_string(), reference("CapacityRange"))).collect();
        object(what, &["x", "y", "z"], Value::Object(props), false)
    };
    let axis = |what: &str| {
        object(
            what,
            &["min", "max", "step"],
            json!({
                "min": coordinates(1, "")["items"].clone(),
                "max": coordinates(1, "")["items"].clone(),
                "step": bounded_positive("spacing (> 0); at most 100000 values along one direction")
            }),
            true,
        )
    };
    let extent = |what: &str| {
        object(
            what,
            &["size", "limited_by"],
            json!({
                "size": non_negative("m or rad"),
                "limited_by": { "type": "string", "enum": ["unreachable", "grid"] }
            }),
            false,
        )
    };
    json!({
        "CapacityRequest": object("A datasheet request (the input of `hexaslide capacity`).", &[], Value::Object(common(json!({})).as_object().cloned().unwrap_or_default()), true),
        "CapacityBound": bound,
        "CapacityRange": range,
        "CapacityResponse": object("The datasheet (the output of `hexaslide capacity`).", &["robot", "reference", "payload_mass", "holding_force", "travel", "speed", "acceleration", "load"], json!({
            "robot": { "type": "string" },
            "reference": numbers(6, "the reference pose"),
            "payload_mass": non_negative("kg"),
            "holding_force": numbers(6, "actuator forces holding the reference at rest (N)"),
            "travel": per("Travel from the reference along ± each coordinate, the other five held (m, rad), to 1e-6.", "CapacityRange"),
            "speed": per("Largest pose rate along each coordinate by the slider speed limit (m/s, rad/s).", "CapacityBound"),
            "acceleration": per("Largest acceleration from rest along ± each coordinate (m/s², rad/s²) by the force and slider acceleration limits.", "CapacityRange"),
            "load": object("Load capacity at rest, within the force limit.", &["mass", "force", "moment"], json!({
                "mass": reference("CapacityBound"),
                "force": per_axis("Largest external force at C along ± x, y, z (N)."),
                "moment": per_axis("Largest external moment about ± x, y, z (N·m).")
            }), false)
        }), false),
        "GridAxis": axis("Evenly spaced values min, min + step, ... <= max."),
        "WorkspaceGrid": object("What is gridded: slice (the default kind; needs x, y; height optional), box (needs x, y, z) or tilt (needs tilt; azimuth optional). A missing field or a field of another kind is refused (400).", &[], json!({
            "kind": { "type": "string", "enum": ["slice", "box", "tilt"], "default": "slice" },
            "x": reference("GridAxis"),
            "y": reference("GridAxis"),
            "z": reference("GridAxis"),
            "height": coordinates(1, "")["items"].clone(),
            "tilt": reference("GridAxis"),
            "azimuth": reference("GridAxis")
        }), true),
        "WorkspaceRequest": object("A workspace map request (the input of `hexaslide workspace`). Over limits.max_samples grid points: 413.", &["grid"], Value::Object(common(json!({
            "grid": reference("WorkspaceGrid"),
            "heatmap": { "type": "string", "enum": ["stroke_margin", "joint_angle", "t1_condition", "force_ratio"], "description": "include an SVG heat map of this measure (slice or tilt grids; not with points false)" },
            "points": { "type": "boolean", "default": true, "description": "include the points; false: the summary only, from reachability checks alone" }
        })).as_object().cloned().unwrap_or_default()), true),
        "WorkspaceExtent": extent("A region about the reference whose grid points are all reachable."),
        "WorkspaceResponse": object("A workspace map (the output of `hexaslide workspace`).", &["robot", "reference", "kind", "dims", "summary", "points"], json!({
            "robot": { "type": "string" },
            "reference": numbers(6, "the reference pose"),
            "kind": { "type": "string", "enum": ["slice", "box", "tilt"] },
            "dims": { "type": "array", "items": { "type": "integer", "minimum": 1 }, "minItems": 3, "maxItems": 3, "description": "values along the grid directions; points list the first fastest" },
            "summary": object("Summaries.", &["points", "reachable"], json!({
                "points": { "type": "integer", "minimum": 1 },
                "reachable": { "type": "integer", "minimum": 0 },
                "area": non_negative("slice: reachable area (m²)"),
                "volume": non_negative("box: reachable volume (m³)"),
                "cube": reference("WorkspaceExtent"),
                "cylinder": reference("WorkspaceExtent"),
                "cone": reference("WorkspaceExtent")
            }), false),
            "points": { "type": "array", "items": object("One grid point.", &["pose", "reachable", "limit", "stroke_margin", "joint_angle", "t1_condition", "force_ratio"], json!({
                "pose": numbers(6, "[x, y, z, psi, theta, phi]"),
                "reachable": { "type": "boolean" },
                "limit": { "type": ["string", "null"], "enum": ["stroke", "u_joint", "s_joint", "singularity", "unreachable", "u_joint_locked", null] },
                "leg": { "type": "integer", "minimum": 0, "maximum": 5 },
                "stroke_margin": { "type": ["number", "null"], "description": "least stroke margin (m)" },
                "joint_angle": { "type": ["number", "null"], "description": "largest joint deflection (rad)" },
                "t1_condition": { "type": ["number", "null"] },
                "force_ratio": { "type": ["number", "null"], "description": "max |tau| / force limit at rest" }
            }), false) },
            "svg": { "type": "string", "description": "the SVG heat map, when asked for" }
        }), false)
    })
}

fn schemas() -> Value {
    let mut all = base_schemas();
    if let (Some(all), Value::Object(more)) = (all.as_object_mut(), waypoint_and_gcode_schemas()) {
        all.extend(more);
    }
    if let (Some(all), Value::Object(more)) = (all.as_object_mut(), capacity_schemas()) {
        all.extend(more);
    }
    if let (Some(all), Value::Object(more)) = (all.as_object_mut(), calibration::schemas()) {
        all.extend(more);
    }
    cross_field_rules(&mut all);
    all
}

/// The presence rules that tie one field to another, stated with `if` / `oneOf` /
/// `dependentRequired` (the server answers 400 when one is broken, naming the field).
fn cross_field_rules(all: &mut Value) {
    let arc_only = ["center", "normal", "turns", "radius_tolerance"].map(|f| json!({ "required": [f] }));
    let w = &mut all["Waypoint"];
    w["if"] = json!({ "required": ["move"], "properties": { "move": { "const": "arc" } } });
    w["then"] = json!({ "required": ["center"] });
    w["else"] = json!({ "not": { "anyOf": arc_only } });
    all["EvaluateRequest"]["not"] = json!({ "required": ["contributions", "include"] });
    let p = &mut all["PlanRequest"];
    p["oneOf"] = json!([{ "required": ["waypoints"] }, { "required": ["gcode"] }]);
    p["dependentRequired"] = json!({ "gcode_options": ["gcode"] });
    p["if"] = json!({ "required": ["timing"], "properties": { "timing": { "const": "coordinate" } } });
    p["then"] = json!({ "required": ["limits"], "properties": { "limits": { "required": ["velocity", "acceleration"] } } });
    // A grid's fields by kind (the default kind is slice): what it needs, what it refuses.
    let none_of = |fields: &[&str]| json!({ "not": { "anyOf": fields.iter().map(|f| json!({ "required": [f] })).collect::<Vec<_>>() } });
    let kind = |k: &str, required: &[&str], refused: &[&str]| {
        let mut b = none_of(refused);
        b["properties"] = json!({ "kind": { "const": k } });
        b["required"] = json!(required);
        b
    };
    all["WorkspaceGrid"]["oneOf"] = json!([
        kind("slice", &["x", "y"], &["z", "tilt", "azimuth"]),
        kind("box", &["kind", "x", "y", "z"], &["height", "tilt", "azimuth"]),
        kind("tilt", &["kind", "tilt"], &["x", "y", "z", "height"])
    ]);
    // A tilt grid's tilts lie in [0, pi].
    all["WorkspaceGrid"]["oneOf"][2]["properties"]["tilt"] = json!({
        "properties": { "min": { "minimum": 0 }, "max": { "maximum": std::f64::consts::PI } }
    });
    // A pose selection's targets belong to kind points, its ball bar to kind ball_bar.
    let only = |field: &str, k: &str| json!({ "if": { "required": [field] }, "then": { "required": ["kind"], "properties": { "kind": { "const": k } } } });
    all["PosesRequest"]["allOf"] = json!([only("targets", "points"), only("ball_bar", "ball_bar")]);
}

fn base_schemas() -> Value {
    let inertia = json!({
        "description": "kg·m²: [Ixx, Iyy, Izz] or three rows of three numbers",
        "oneOf": [
            { "type": "array", "items": { "type": "number", "minimum": 0 }, "minItems": 3, "maxItems": 3, "description": "diagonal: principal moments, each >= 0" },
            { "type": "array", "minItems": 3, "maxItems": 3, "items": numbers(3, "row"), "description": "full matrix; symmetric and positive semi-definite (checked as a whole: 422)" }
        ]
    });
    json!({
        "RobotRef": {
            "description": "A robot name (\"paper\" is built in) or a whole robot file inline. Default \"paper\".",
            "oneOf": [{ "type": "string" }, reference("RobotFile")]
        },
        "RobotFile": object("A robot file (README, Robot files). Checked across fields (422, an inconsistent robot): each rail longer than twice limits.stroke_margin (and not of zero length), every leg reaching the home pose, each u_axis (given or defaulted) not zero and not along its link at home, a full inertia matrix symmetric and positive semi-definite.", &["name", "legs", "link", "slider", "platform", "gravity", "home"], json!({
            "name": { "type": "string", "minLength": 1, "pattern": "\\S", "description": "not blank" },
            "legs": { "type": "array", "items": reference("Leg"), "minItems": 6, "maxItems": 6 },
            "link": object("The links.", &["length", "mass", "inertia"], json!({
                "length": positive("joint to joint (m)"), "mass": positive("kg"), "inertia": inertia.clone()
            }), true),
            "slider": object("The sliders.", &["mass"], json!({ "mass": positive("equivalent moving mass (kg)") }), true),
            "platform": reference("Body"),
            "tool": reference("Payload"),
            "gravity": numbers(3, "base frame (m/s²)"),
            "home": numbers(6, "home pose [x, y, z, psi, theta, phi]"),
            "drive": reference("Drive"),
            "friction": object("Every field defaults to 0 except screw_lead (the drive's screw_lead, else 0.01).", &[], json!({
                "slider_viscous": non_negative("c_s (N·s/m)"), "slider_coulomb": non_negative("mu_s"),
                "screw_torque": non_negative("tau_b (N·m)"), "screw_lead": positive("m/rev"),
                "u_viscous": non_negative("c_u (N·m·s/rad)"), "u_coulomb": non_negative("k_u (m)"),
                "s_viscous": non_negative("c_p (N·m·s/rad)"), "s_coulomb": non_negative("k_p (m)")
            }), true),
            "limits": object("Every field defaults to the built-in machine's value.", &[], json!({
                "stroke_margin": non_negative("m; less than half of every rail's length (422 otherwise)"), "slider_speed": positive("m/s"), "slider_acceleration": positive("m/s²"),
                "slider_jerk": positive("m/s³"), "force": positive("N"), "u_angle": positive("rad"), "s_angle": positive("rad"),
                "max_condition": { "type": "number", "minimum": 1, "description": "largest condition number of T1" }
            }), true)
        }), true),
        "Leg": object("One leg.", &["rail_start", "rail_end", "platform_joint"], json!({
            "rail_start": numbers(3, "A0, base frame (m): the stroke's start"),
            "rail_end": numbers(3, "A1, base frame (m)"),
            "platform_joint": numbers(3, "CB', platform frame (m)"),
            "u_axis": numbers(3, "universal joint's fixed axis; default unit(a x n) at home"),
            "zero": number("encoder zero: where lambda = 0 lies, m from rail_start towards rail_end (default 0); the allowed lambda range is [margin - zero, |A1 - A0| - zero - margin]"),
            "link_length": positive("m, this leg's link length (default link.length)"),
            "drive": reference("Drive")
        }), true),
        "Drive": object("A servo drive on a ball screw: the robot's `drive` for every leg, a leg's `drive` replacing its fields one by one. After that merge every leg needs efficiency, motor_inertia, screw_inertia and encoder_counts (400 naming the field otherwise); with drives on some legs only and no robot `drive`, 422. screw_lead must equal friction.screw_lead (422 otherwise).", &[], json!({
            "screw_lead": { "type": "number", "minimum": 1e-6, "maximum": 10, "description": "m per screw revolution; default friction.screw_lead (then held to this range)" },
            "efficiency": { "type": "number", "minimum": 0.01, "maximum": 1, "description": "screw efficiency eta: the load's torque F lead / (2 pi n) is divided by it when the motor drives (F lambdadot >= 0), multiplied by it when back-driven (F lambdadot < 0)" },
            "motor_inertia": { "type": "number", "minimum": 0, "maximum": 1000, "description": "rotor inertia J_m on the motor shaft (kg·m²)" },
            "screw_inertia": { "type": "number", "minimum": 0, "maximum": 1000, "description": "screw inertia J_s, screw side of the gear (kg·m²)" },
            "gear_ratio": { "type": "number", "minimum": 0.001, "maximum": 1e6, "description": "motor revolutions per screw revolution; default 1" },
            "encoder_counts": { "type": "number", "exclusiveMinimum": 0, "maximum": 1e12, "description": "counts per motor revolution" }
        }), true),
        "Body": object("A rigid body: the platform.", &["mass", "cg", "inertia"], json!({
            "mass": positive("kg"),
            "cg": numbers(3, "centre of gravity, platform frame, from C (m)"),
            "inertia": inertia.clone()
        }), true),
        "Payload": object("A tool or workpiece added to the platform for a request (a body of zero mass adds nothing).", &["mass", "cg", "inertia"], json!({
            "mass": non_negative("kg"),
            "cg": numbers(3, "centre of gravity, platform frame, from C (m)"),
            "inertia": inertia
        }), true),
        "Wrench": object("External wrench on the platform, base frame; the force acts at C.", &[], json!({
            "force": numbers(3, "N; default zero"), "moment": numbers(3, "N·m; default zero")
        }), true),
        "EvaluateRequest": object("Platform samples to evaluate (the input of `hexaslide evaluate`).", &["samples"], json!({
            "robot": reference("RobotRef"),
            "link_model": { "type": "string", "enum": ["slender", "exact"], "default": "slender" },
            "friction": { "type": "boolean", "default": true },
            "link_inertia": { "type": "boolean", "default": true },
            "contributions": { "type": "boolean", "default": true, "description": "the split of the forces by source; not together with include" },
            "include": { "type": "array", "items": { "type": "string", "enum": ["reactions", "friction", "contributions", "links", "angles", "stroke_margin", "singularity", "violations"] },
                "description": "the optional groups of each sample's answer; absent: every group (contributions as `contributions` says, friction when on); []: only t, the slider motion and force. \"friction\" with friction off is refused (422)" },
            "friction_tolerance": { "type": "number", "exclusiveMinimum": 0, "default": 1e-10 },
            "wrench": reference("Wrench"),
            "payload": reference("Payload"),
            "samples": { "type": "array", "items": reference("SampleIn"), "minItems": 1 }
        }), true),
        "SampleIn": object("One instant of platform motion.", &["pose"], json!({
            "t": number("s, echoed; default 0"),
            "pose": numbers(6, "[x, y, z, psi, theta, phi] (m, rad)"),
            "velocity": numbers(6, "time derivative of pose; default zero"),
            "acceleration": numbers(6, "second time derivative; default zero"),
            "wrench": reference("Wrench")
        }), true),
        "EvaluateResponse": object("The output of `hexaslide evaluate`.",
            &["robot", "link_model", "friction", "link_inertia", "samples"], json!({
            "robot": { "type": "string" },
            "link_model": { "type": "string", "enum": ["slender", "exact"] },
            "friction": { "type": "boolean" },
            "link_inertia": { "type": "boolean" },
            "ok": { "type": "boolean", "description": "no sample broke a limit (absent without the violations group)" },
            "violation_count": { "type": "integer", "minimum": 0, "description": "absent without the violations group" },
            "samples": { "type": "array", "items": reference("SampleOut") }
        }), false),
        "SampleOut": object("One evaluated sample; legs in order. The groups not included are absent.",
            &["t", "slider_position", "slider_velocity", "slider_acceleration", "force"], json!({
            "t": number("s"),
            "slider_position": numbers(6, "lambda (m)"),
            "slider_velocity": numbers(6, "m/s"),
            "slider_acceleration": numbers(6, "m/s²"),
            "force": numbers(6, "actuator forces tau_i (N)"),
            "motor_torque": numbers(6, "with a drive: motor torque feedforward tau_m = k F lead / (2 pi n) + (J_m + J_s / n²) 2 pi n lambdaddot / lead (N·m), k = 1 / eta when the motor drives (F lambdadot >= 0), eta when back-driven; absent without"),
            "motor_speed": numbers(6, "with a drive: motor speed 60 n lambdadot / lead (rpm); absent without"),
            "motor_position": numbers(6, "with a drive: motor position counts n lambda / lead (encoder counts from lambda = 0, not rounded); absent without"),
            "reactions": object("Joint reactions, base frame.", &["f_a", "f_b", "normal", "u_moment"], json!({
                "f_a": per_leg_vectors("slider on link at A (N)"), "f_b": per_leg_vectors("platform on link at B (N)"),
                "normal": per_leg_vectors("guide on slider (N)"), "u_moment": per_leg_vectors("U-joint constraint moment (N·m)")
            }), false),
            "friction": object("Absent when friction is off.", &["slider", "u_joint", "s_joint", "iterations", "change", "method"], json!({
                "slider": numbers(6, "f_s along +a (N)"), "u_joint": per_leg_vectors("f_u (N·m)"),
                "s_joint": per_leg_vectors("f_p (N·m)"),
                "iterations": { "type": "integer", "description": "friction evaluations: fixed-point steps, plus Newton steps where it stalled" },
                "change": number("max |g(x) - x| at the answer (N)"),
                "method": { "type": "string", "enum": ["fixed_point", "newton", "continuation"], "description": "which solve found the friction" }
            }), false),
            "contributions": object("Absent when not asked for; the parts add up to force.",
                &["slider_inertia", "link_inertia", "platform", "gravity", "wrench", "slider_friction", "u_friction", "s_friction"], json!({
                "slider_inertia": numbers(6, "N"), "link_inertia": numbers(6, "N"), "platform": numbers(6, "N"),
                "gravity": numbers(6, "N"), "wrench": numbers(6, "N"), "slider_friction": numbers(6, "N"),
                "u_friction": numbers(6, "N"), "s_friction": numbers(6, "N")
            }), false),
            "links": object("Link motion, base frame.", &["direction", "angular_velocity", "angular_acceleration"], json!({
                "direction": per_leg_vectors("unit n from A to B"),
                "angular_velocity": per_leg_vectors("rad/s"),
                "angular_acceleration": per_leg_vectors("rad/s²")
            }), false),
            "u_angle": numbers(6, "rad"),
            "s_angle": numbers(6, "rad"),
            "stroke_margin": numbers(6, "m; negative outside the stroke"),
            "singularity": reference("Singularity"),
            "violations": { "type": "array", "items": reference("Violation") }
        }), false),
        "Singularity": object("Singularity measures.", &["t1_condition", "min_transmission", "min_transmission_leg"], json!({
            "t1_condition": { "type": ["number", "null"], "description": "condition number of T1; null when singular" },
            "min_transmission": number("smallest |n_i·a_i|"),
            "min_transmission_leg": { "type": "integer", "minimum": 0, "maximum": 5 }
        }), false),
        "Violation": object("A broken limit.", &["kind", "value", "limit"], json!({
            "kind": { "type": "string", "enum": ["stroke", "slider_speed", "slider_acceleration", "force", "u_joint", "s_joint", "singularity"] },
            "leg": { "type": "integer", "minimum": 0, "maximum": 5, "description": "absent for singularity" },
            "value": { "type": ["number", "null"] },
            "limit": { "type": "number" }
        }), false),
        "FkRequest": object("The input of `hexaslide fk`.", &["slider_position"], json!({
            "robot": reference("RobotRef"),
            "slider_position": numbers(6, "lambda_i (m)"),
            "initial": numbers(6, "starting guess; default the home pose"),
            "tolerance": { "type": "number", "exclusiveMinimum": 0, "default": 1e-12, "description": "m" },
            "max_iterations": { "type": "integer", "minimum": 1, "maximum": 1000, "default": 50 }
        }), true),
        "FkResponse": object("The output of `hexaslide fk`.", &["robot", "pose", "iterations", "residual", "singularity"], json!({
            "robot": { "type": "string" },
            "pose": numbers(6, "[x, y, z, psi, theta, phi]"),
            "iterations": { "type": "integer" },
            "residual": number("m"),
            "singularity": reference("Singularity")
        }), false),
        "PlanRequest": object("Waypoints to plan through, or a G-code program (exactly one of waypoints and gcode; the input of `hexaslide plan`).", &[], json!({
            "robot": reference("RobotRef"),
            "gcode": { "type": "string", "minLength": 1, "description": "a G-code program (RS274/NGC, LinuxCNC dialect; README \"G-code\") in place of waypoints; an error in it is 400 with field \"gcode\", line and column. limits.feed then caps every F (a feed move runs at min(F, limits.feed)) and no G0" },
            "gcode_options": reference("GcodeOptions"),
            "waypoints": { "type": "array", "minItems": 2, "description": "exactly one of waypoints and gcode", "items": reference("Waypoint") },
            "timing": {
                "type": "string", "enum": ["machine", "coordinate"], "default": "machine",
                "description": "how the path is timed. \"machine\": time-optimal under the machine's own limits (slider speed, slider acceleration, actuator force from the full inverse dynamics), plus the feed and any coordinate limits given; the plan keeps those limits by construction. \"coordinate\": time-optimal under limits.velocity and limits.acceleration (then required) and the feed; the machine's limits are only checked afterwards"
            },
            "limits": object("Pose-coordinate limits: required with \"timing\": \"coordinate\" (velocity and acceleration too); optional with \"timing\": \"machine\", where an absent velocity or acceleration means no limit on any coordinate and given values are extra limits.", &[], json!({
                "velocity": positive_numbers(6, "m/s, rad/s; required with \"timing\": \"coordinate\""),
                "acceleration": positive_numbers(6, "m/s², rad/s²; required with \"timing\": \"coordinate\""),
                "jerk": positive_numbers(6, "m/s³, rad/s³; selects jerk-limited profiles; with \"timing\": \"coordinate\" only (422 with machine timing)"),
                "feed": limit("path speed of C for linear and arc moves (m/s)")
            }), true),
            "slider_limits": object("Slider limits; default the robot's (slider_speed, slider_acceleration, force, no jerk limit). Each may only tighten the robot's own limit (a larger value is refused, 422). With \"timing\": \"machine\" they bound every move by construction; with \"timing\": \"coordinate\" they time rapid moves (stretched until their forces keep slider_limits.force) and the checks of every move judge against them (on_violation applies).", &[], json!({
                "velocity": limit("m/s; at most the robot's slider_speed under machine timing (422 otherwise)"),
                "acceleration": limit("m/s²; at most the robot's slider_acceleration under machine timing (422 otherwise)"),
                "jerk": limit("m/s³; selects jerk-limited profiles: for rapid moves, and under machine timing for every move"),
                "force": limit("actuator force limit (N) of machine timing; at most the robot's force limit (422 otherwise)")
            }), true),
            "blend_tolerance": { "type": "number", "minimum": 0, "maximum": MAX_COORDINATE, "default": 0, "description": "corner tolerance (m) between consecutive linear moves: the largest distance of the blended path from the programmed polyline (LinuxCNC's G64 P), at every waypoint that sets none of its own; 0: exact stop" },
            "sample_period": { "type": "number", "exclusiveMinimum": 0, "default": 0.001, "description": "s" },
            "on_violation": { "type": "string", "enum": ["report", "reject", "slow_down"], "default": "report" },
            "link_model": { "type": "string", "enum": ["slender", "exact"], "default": "slender" },
            "friction": { "type": "boolean", "default": true },
            "link_inertia": { "type": "boolean", "default": true },
            "wrench": reference("Wrench"),
            "payload": reference("Payload"),
            "friction_tolerance": { "type": "number", "exclusiveMinimum": 0, "default": 1e-10 },
            "include": { "type": "array", "items": { "type": "string", "enum": ["pose_state"] },
                "description": "the optional groups of each sample: [\"pose_state\"] (absent: the default) or [] (only t, the slider motion and force)" }
        }), true),
        "PlanResponse": object("The output of `hexaslide plan`.",
            &["robot", "timing", "duration", "sample_period", "sample_count", "samples", "checks", "trajectory", "warnings"], json!({
            "robot": { "type": "string" },
            "timing": { "type": "string", "enum": ["machine", "coordinate"], "description": "the timing used" },
            "duration": number("s"),
            "sample_period": number("s"),
            "sample_count": { "type": "integer", "minimum": 0 },
            "samples": { "type": "array", "items": object("One sample.",
                &["t", "slider_position", "slider_velocity", "slider_acceleration", "force"], json!({
                "t": number("s"),
                "pose": numbers(6, "[x, y, z, psi, theta, phi] (the pose_state group)"),
                "velocity": numbers(6, "d pose / dt (the pose_state group)"),
                "acceleration": numbers(6, "d² pose / dt² (the pose_state group)"),
                "slider_position": numbers(6, "lambda (m)"),
                "slider_velocity": numbers(6, "m/s"),
                "slider_acceleration": numbers(6, "m/s²"),
                "force": numbers(6, "feedforward forces (N)"),
                "motor_torque": numbers(6, "with a drive: motor torque feedforward (N·m), as the evaluate answer's; absent without"),
                "motor_speed": numbers(6, "with a drive: motor speed (rpm); absent without"),
                "motor_position": numbers(6, "with a drive: motor position (encoder counts); absent without")
            }), false) },
            "checks": object("Limit checks over the whole trajectory.",
                &["ok", "violations", "peak_slider_speed", "peak_force", "min_stroke_margin", "max_condition"], json!({
                "ok": { "type": "boolean" },
                "violations": { "type": "array", "items": reference("TrajectoryViolation") },
                "peak_slider_speed": numbers(6, "m/s"),
                "peak_force": numbers(6, "N"),
                "min_stroke_margin": numbers(6, "m"),
                "max_condition": { "type": ["number", "null"] }
            }), false),
            "trajectory": object("The trajectory's description, to re-evaluate it at another rate.", &["pieces", "time_scale"], json!({
                "pieces": { "type": "array", "items": reference("Piece") },
                "time_scale": { "type": "array", "items": { "type": "number" } }
            }), false),
            "warnings": { "type": "array", "description": "what the planner changed in the request; empty when nothing; in a G-code plan first the translation's warnings (field gcode)", "items": object("A change the planner made, or a G-code warning.", &["code", "field", "message"], json!({
                "code": { "type": "string", "description": "duplicate_waypoint: a waypoint equal to the previous one was dropped (its dwell added to the previous one); not_jerk_limited: a piece that limits.jerk does not bound (coordinate timing: a blended chain, or a rapid move without slider_limits.jerk); or a G-code warning's code" },
                "field": { "type": "string", "description": "e.g. waypoints[3]; gcode for a G-code warning" },
                "message": { "type": "string" },
                "line": { "type": "integer", "minimum": 1, "description": "G-code warnings: the first line" },
                "column": { "type": "integer", "minimum": 1, "description": "G-code warnings: its column" },
                "count": { "type": "integer", "minimum": 1, "description": "G-code warnings: occurrences" }
            }), false) },
            "blocks": { "type": "array", "items": reference("Block"), "description": "G-code plans only: every program line that moves or dwells, with its time span; the spans tile [0, duration]" }
        }), false),
        "Piece": object("An independently timed piece (starts and ends at rest).",
            &["index", "kind", "t_start", "t_end", "first_waypoint", "last_waypoint", "time_scale", "jerk_limited", "phases"], json!({
            "index": { "type": "integer", "minimum": 0 },
            "kind": { "type": "string", "enum": ["linear", "arc", "rapid", "blended", "dwell"] },
            "t_start": number("s"),
            "t_end": number("s"),
            "first_waypoint": { "type": "integer", "minimum": 0 },
            "last_waypoint": { "type": "integer", "minimum": 0 },
            "time_scale": { "type": "number", "minimum": 1, "description": "time stretch (1 = time-optimal)" },
            "jerk_limited": { "type": "boolean" },
            "phases": { "type": "array", "items": object("One phase of the piece's timing.", &["t_start", "t_end", "kind", "binding"], json!({
                "t_start": number("s"),
                "t_end": number("s"),
                "kind": { "type": "string", "enum": ["accelerate", "cruise", "decelerate", "dwell"] },
                "binding": { "oneOf": [{ "type": "null" }, reference("Binding")], "description": "the limit that bounds the phase; null when none does" }
            }), false) }
        }), false),
        "Binding": object("The limit that bounds a phase.", &["source", "index", "limit"], json!({
            "source": { "type": "string", "enum": ["coordinate", "feed", "slider"], "description": "a pose coordinate's limit, the feed, or a slider's (leg's) limit" },
            "index": { "type": ["integer", "null"], "minimum": 0, "maximum": 5, "description": "the coordinate (0..5: x, y, z, psi, theta, phi) or the slider (leg, 0-based); null for the feed" },
            "limit": { "type": "string", "enum": ["velocity", "acceleration", "jerk", "force"], "description": "\"force\" only with \"source\": \"slider\" (the actuator force limit of machine timing)" }
        }), false),
        "TrajectoryViolation": object("A broken limit over the trajectory.", &["kind", "first_time", "worst_time", "worst_value", "limit", "limit_source"], json!({
            "kind": { "type": "string", "enum": ["stroke", "slider_speed", "slider_acceleration", "slider_jerk", "force", "u_joint", "s_joint", "singularity"], "description": "\"slider_jerk\" on jerk-limited pieces of a plan with a slider jerk limit" },
            "leg": { "type": "integer", "minimum": 0, "maximum": 5 },
            "first_time": number("s"),
            "worst_time": number("s"),
            "worst_value": { "type": ["number", "null"] },
            "limit": { "type": "number" },
            "limit_source": { "type": "string", "enum": ["robot", "slider_limits"], "description": "whose limit: the robot file's, or the request's slider_limits where tighter" }
        }), false),
        "RobotList": object("The robots the server knows.", &["robots"], json!({
            "robots": { "type": "array", "items": { "type": "string" } }
        }), false),
        "Status": object("Liveness or readiness.", &["status"], json!({ "status": { "type": "string" } }), false),
        "Problem": object("RFC 9457 problem details, plus the request field concerned.", &["type", "title", "status", "detail", "field"], json!({
            "type": { "type": "string", "description": "urn:hexaslide:problem:invalid-input, not-found, infeasible, too-large, timeout, overloaded, no-route, method-not-allowed, unauthenticated, forbidden, rate-limited" },
            "title": { "type": "string" },
            "status": { "type": "integer" },
            "detail": { "type": "string", "description": "FIELD: MESSAGE, as the CLI prints it" },
            "field": { "type": "string", "description": "path of the offending field, e.g. samples[0].pose; empty for the body as a whole" },
            "details": { "description": "structured detail where there is some: the violations (TrajectoryViolation) of a plan rejected under on_violation \"reject\"" },
            "line": { "type": "integer", "minimum": 1, "description": "G-code: the program line of the error (field gcode), or of the block the waypoint named by field came from" },
            "column": { "type": "integer", "minimum": 1, "description": "G-code: the column" }
        }), false)
    })
}

fn json_content(schema: &str) -> Value {
    json!({ "application/json": { "schema": reference(schema) } })
}

fn problem(description: &str) -> Value {
    json!({ "description": description, "content": { "application/problem+json": { "schema": reference("Problem") } } })
}

fn ok(description: &str, schema: &str) -> Value {
    json!({ "description": description, "content": json_content(schema) })
}

/// The error answers every computing call can give.
fn compute_errors(responses: &mut Map<String, Value>) {
    for (code, text) in [
        (
            "400",
            "invalid input: a request the schema refuses (malformed JSON, a wrong type, length, bound or enum value, a missing or unknown field, a presence rule of oneOf / if / dependentRequired); `field` names it (`gcode` with `line` and `column` for an error in a G-code program)",
        ),
        ("404", "unknown robot"),
        ("408", "the body did not arrive within limits.body_read_timeout_ms"),
        (
            "413",
            "body over the size limit, more samples (or moves: limits.max_moves; a G-code program's with the `line` and `column` of its first move beyond it) than the server's limit, or an answer larger than limits.answer_memory_bytes",
        ),
        ("415", "without tokens: a body not sent as application/json (`field` content-type)"),
        ("421", "without tokens: a Host that is not a loopback name nor in allowed_hosts (`field` host)"),
        (
            "422",
            "valid by the schema but refused by a check across fields or against the machine: an unreachable or singular pose; an inconsistent robot (RobotFile: rails, stroke margin, home pose, u_axis, inertia matrix); slider_limits above the robot's; a waypoint option misplaced for its move (Waypoint), an arc that is not one, limits.jerk with machine timing, waypoints that never move; machine timing finding no admissible motion; a plan rejected under on_violation \"reject\" (`details`: the violations)",
        ),
        (
            "503",
            "overloaded: limits.max_pending requests admitted, or no room for the answer in limits.answer_memory_bytes in time (Retry-After)",
        ),
        ("504", "over the per-request time budget"),
    ] {
        responses.insert(code.into(), problem(text));
    }
}

fn operation(method: &str, path: &str) -> Option<Value> {
    let post = |summary: &str, request: &str, response: &str| {
        let mut responses = Map::new();
        responses.insert("200".into(), ok("the answer", response));
        compute_errors(&mut responses);
        json!({
            "summary": summary,
            "requestBody": { "required": true, "content": json_content(request) },
            "responses": responses
        })
    };
    // Plan and evaluate also draw their answer: the figure of `--svg` (README "Figures").
    let drawn = |mut op: Value| {
        op["responses"]["200"]["content"]["image/svg+xml"] = json!({
            "schema": { "type": "string", "description": "the answer's figure (SVG): stacked panels of slider position, speed, acceleration and force per leg, limit lines, violation bands (markup: README \"Figures\")" }
        });
        op["responses"]["200"]["description"] = json!(
            "the answer: JSON, or its figure with `Accept: image/svg+xml` (errors stay application/problem+json)"
        );
        op
    };
    Some(match (method, path) {
        ("POST", "/v1/evaluate") => drawn(post(
            "Inverse kinematics and Newton-Euler inverse dynamics of platform samples (the JSON of `hexaslide evaluate`; with `Accept: image/svg+xml` the figure of `evaluate --svg`)",
            "EvaluateRequest",
            "EvaluateResponse",
        )),
        ("POST", "/v1/fk") => post(
            "Forward kinematics: slider positions to platform pose (the JSON of `hexaslide fk`)",
            "FkRequest",
            "FkResponse",
        ),
        ("POST", "/v1/plan") => {
            let mut op = drawn(post(
                "Plan a time-parametrised trajectory through waypoints, with slider motion, feedforward forces and limit checks (the JSON of `hexaslide plan`; with `Accept: image/svg+xml` the figure of `plan --svg`; with `Accept: text/csv` the `plan --csv` CSV, with `Accept: application/x-ndjson` a header line and one sample per line, both streamed: capped by limits.max_stream_samples, not limits.max_samples)",
                "PlanRequest",
                "PlanResponse",
            ));
            let content = &mut op["responses"]["200"]["content"];
            content["text/csv"] = json!({
                "schema": { "type": "string", "description": "streamed: a header line (t_s, the pose state's columns with units, slider_position_1_m .. force_6_N), then one row per sample" }
            });
            content["application/x-ndjson"] = json!({
                "schema": { "type": "string", "description": "streamed: the PlanResponse without samples (sample_count given) on the first line, then one PlanSample per line; a failure while sampling ends it with a line {\"error\": problem} and a cut body" }
            });
            op["responses"]["406"] = problem(
                "none of the Accept header's media types can be given (field accept; the detail names them and the four this endpoint gives)",
            );
            op
        }
        ("POST", "/v1/gcode/translate") => post(
            "Translate a G-code program into waypoints (the plan request's form), warnings and a source map, without planning (the JSON of `hexaslide gcode`)",
            "TranslateRequest",
            "TranslateResponse",
        ),
        ("POST", "/v1/capacity") => post(
            "The datasheet at a reference pose with a payload: travel, speed, acceleration and load capacity, each with its binding limit and leg (the JSON of `hexaslide capacity`)",
            "CapacityRequest",
            "CapacityResponse",
        ),
        ("POST", "/v1/workspace") => post(
            "A workspace map over a slice, a box or a grid of tilts, with per-point limit measures and summaries (the JSON of `hexaslide workspace`)",
            "WorkspaceRequest",
            "WorkspaceResponse",
        ),
        ("POST", "/v1/calibrate") => post(
            "The robot's geometry fitted to measurements of the real machine: tracker poses, target points or ball-bar lengths with the encoder readings (the JSON of `hexaslide calibrate`). 422: a measurement the nominal robot cannot reach or explain, fewer measurement equations than parameters, a fit that does not converge",
            "CalibrateRequest",
            "CalibrateResponse",
        ),
        ("POST", "/v1/calibration/poses") => post(
            "Poses to measure for a calibration: count poses of a region that keep every limit and make the identification well conditioned, with the condition number reached and that of random poses (the JSON of `hexaslide calibration-poses`). 422: a region where too few random poses keep every limit",
            "PosesRequest",
            "PosesResponse",
        ),
        ("GET", "/v1/robots") => json!({
            "summary": "The names of the robots the server knows",
            "responses": { "200": ok("sorted names", "RobotList") }
        }),
        ("GET", "/v1/robots/{name}") => json!({
            "summary": "A robot as a robot file (the JSON of `hexaslide robot NAME --format json`)",
            "parameters": [{ "name": "name", "in": "path", "required": true, "schema": { "type": "string" } }],
            "responses": { "200": ok("the robot file", "RobotFile"), "404": problem("unknown robot") }
        }),
        ("GET", "/openapi.json") => json!({
            "summary": "This document",
            "responses": { "200": { "description": "OpenAPI 3.1", "content": { "application/json": {} } } }
        }),
        ("GET", "/healthz") => json!({
            "summary": "Liveness: the process answers",
            "responses": { "200": ok("alive", "Status") }
        }),
        ("GET", "/readyz") => json!({
            "summary": "Readiness: 200 while serving, 503 while draining on shutdown or while every worker is stuck past its deadline",
            "responses": { "200": ok("ready", "Status"), "503": ok("draining or stuck", "Status") }
        }),
        ("GET", "/metrics") => json!({
            "summary": "Prometheus metrics: requests by route and status, latency histograms, samples, violations",
            "responses": { "200": { "description": "Prometheus text format", "content": { "text/plain": {} } } }
        }),
        ("GET", "/") => json!({
            "summary": "The page: edit a plan request, plan it, see its figure with a time cursor, the violations, downloads (README \"The page\"); offline, Content-Security-Policy: default-src 'self'",
            "responses": { "200": { "description": "HTML", "content": { "text/html": {} } }, "304": { "description": "unchanged (If-None-Match)" } }
        }),
        ("GET", "/app.js") => json!({
            "summary": "The page's script",
            "responses": { "200": { "description": "JavaScript", "content": { "text/javascript": {} } }, "304": { "description": "unchanged (If-None-Match)" } }
        }),
        ("GET", "/app.css") => json!({
            "summary": "The page's style sheet",
            "responses": { "200": { "description": "CSS", "content": { "text/css": {} } }, "304": { "description": "unchanged (If-None-Match)" } }
        }),
        _ => return None,
    })
}

/// The OpenAPI document of a server with this guard: its security (bearer with the scope per
/// operation when tokens are on, none when off) and its 429 answers (when rate limited) are
/// the guard's. Panics if a route has no documented operation (a test calls it).
pub fn document(guard: &super::guard::Guard) -> Value {
    let mut paths = Map::new();
    for &(method, path) in ROUTES {
        let op =
            operation(method, path).unwrap_or_else(|| panic!("{method} {path} is served but not documented"));
        let op = secure(op, path, guard);
        let entry = paths.entry(path.to_string()).or_insert_with(|| json!({}));
        entry[method.to_ascii_lowercase()] = op;
    }
    let mut components = json!({ "schemas": schemas() });
    if guard.has_tokens() {
        components["securitySchemes"] = json!({
            "bearer": {
                "type": "http",
                "scheme": "bearer",
                "description": "An access token of the server's [auth] tokens_file (`hexaslide token` mints one); `x-hexaslide-scope` of an operation names the scope it needs"
            }
        });
    }
    json!({
        "openapi": "3.1.0",
        "info": {
            "title": "hexaslide",
            "version": env!("CARGO_PKG_VERSION"),
            "description": "Kinematics and Newton-Euler inverse dynamics of 6-DOF PUS HexaSlide machines over HTTP/JSON. The same calls are on gRPC (hexaslide.v1.Hexaslide). SI units throughout; poses are [x, y, z, psi, theta, phi]."
        },
        "paths": paths,
        "components": components
    })
}

/// An operation with what this guard enforces (its table): with tokens, `security` (empty for
/// open routes), `x-hexaslide-scope` and the 401 / 403 answers; without, no security at all;
/// the 429 answer when rate limited.
fn secure(mut op: Value, path: &str, guard: &super::guard::Guard) -> Value {
    use super::auth::Access;
    let responses = op["responses"].as_object_mut().expect("every operation has responses");
    if guard.has_rate_limit() {
        responses
            .insert("429".into(), problem("over the rate limit (limits.rate_per_s); Retry-After: seconds"));
    }
    if !guard.has_tokens() {
        return op;
    }
    let scope = match guard.http_access(path) {
        Access::Open => {
            op["security"] = json!([]);
            return op;
        }
        Access::Authenticated => "any",
        Access::Scope(s) => s.as_str(),
    };
    let responses = op["responses"].as_object_mut().expect("every operation has responses");
    responses.insert("401".into(), problem("no token, or an unknown one; WWW-Authenticate: Bearer"));
    if scope != "any" {
        responses.insert("403".into(), problem("the token does not have the scope in x-hexaslide-scope"));
    }
    op["security"] = json!([{ "bearer": [] }]);
    op["x-hexaslide-scope"] = json!(scope);
    op
}
