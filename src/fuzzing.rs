//! The fuzz targets' entry points (`fuzz/`, cargo-fuzz; README "Fuzzing"). Each takes the raw
//! bytes a fuzzer made and runs them through the same path as a request: parsing, validation,
//! the computation and the answer's encoding. They return nothing: an error answer is a normal
//! outcome, only a panic (or a hang) is a finding. `cargo test` replays the committed corpora
//! and every past crash through these same functions (tests/integration/fuzz.rs).

use crate::api::gcode::{TranslateRequest, translate};
use crate::api::plan::{PlanRequest, run_plan};
use crate::api::{EvaluateRequest, RobotFile, Robots, evaluate, from_json};
use crate::service::convert;
use hexaslide_proto::v1 as pb;
use prost::Message;

/// Samples of one fuzzed request at most (the fuzzer should look for bugs, not wait).
pub const MAX_SAMPLES: usize = 2_000;

/// Waypoints of one fuzzed plan at most.
pub const MAX_WAYPOINTS: usize = 64;

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// Evaluates a request; an answer must encode as JSON.
fn run_evaluate(req: &EvaluateRequest) {
    if req.samples.len() > MAX_SAMPLES {
        return;
    }
    if let Ok(r) = evaluate(&Robots::builtin(), req, MAX_SAMPLES) {
        serde_json::to_string(&r).expect("an evaluate answer encodes as JSON");
    }
}

/// Plans a request; an answer must encode as JSON.
fn run_plan_request(req: &PlanRequest) {
    if req.waypoints.as_ref().is_some_and(|w| w.len() > MAX_WAYPOINTS) {
        return;
    }
    if let Ok(r) = run_plan(&Robots::builtin(), req, MAX_SAMPLES) {
        serde_json::to_string(&r).expect("a plan answer encodes as JSON");
    }
}

/// `POST /v1/evaluate`'s body.
pub fn evaluate_json(data: &[u8]) {
    let Some(t) = text(data) else { return };
    // serde_json's request (parsed_as_serde_json checks from_json reads the same).
    let req = parsed_as_serde_json::<EvaluateRequest>(t);
    let reference = req.as_ref().map(|r| serde_json::to_string(r).expect("encodes"));
    // The parse in pieces of a long request (`api::bulk`), cut here however short the text:
    // where it answers, the request serde_json reads, on 2 and 3 threads.
    for threads in [2, 3] {
        if let Some(cut) = crate::api::bulk::parse_in_pieces_any_length(t, threads) {
            assert_eq!(
                reference.as_deref(),
                Some(serde_json::to_string(&cut).expect("encodes").as_str()),
                "the parse in pieces on {threads} threads reads another request than serde_json"
            );
        }
    }
    if let Some(req) = req {
        run_evaluate(&req);
    }
}

/// [`from_json`] (sonic-rs first), checked against serde_json, the reference: both accept or
/// both refuse, and an accepted request re-encodes to the same text (every bit of every number,
/// the sign of zero included).
fn parsed_as_serde_json<T: serde::de::DeserializeOwned + serde::Serialize>(t: &str) -> Option<T> {
    let fast = from_json::<T>(t).ok();
    let reference = serde_json::from_str::<T>(t).ok();
    assert_eq!(fast.is_some(), reference.is_some(), "from_json and serde_json disagree on acceptance");
    if let (Some(a), Some(b)) = (&fast, &reference) {
        assert_eq!(
            serde_json::to_string(a).expect("encodes"),
            serde_json::to_string(b).expect("encodes"),
            "from_json and serde_json parse different values"
        );
    }
    fast
}

/// `POST /v1/plan`'s body (waypoints or a G-code program).
pub fn plan_json(data: &[u8]) {
    if let Some(req) = text(data).and_then(parsed_as_serde_json::<PlanRequest>) {
        run_plan_request(&req);
    }
}

/// A robot file, read as TOML and as JSON; a robot that is accepted must survive the round
/// trip through its file form.
pub fn robot_file(data: &[u8]) {
    let Some(t) = text(data) else { return };
    for file in [RobotFile::from_toml_str(t), RobotFile::from_json_str(t)].into_iter().flatten() {
        if let Ok(robot) = file.to_robot() {
            let again = RobotFile::from_spec(robot.spec());
            let back = again.to_robot().expect("a robot's own file is accepted");
            assert_eq!(back.spec(), robot.spec(), "the file form round-trips");
            toml::to_string(&again).expect("a robot file encodes as TOML");
        }
    }
}

/// A gRPC request message: the first byte picks EvaluateRequest, PlanRequest or
/// TranslateGcodeRequest, the rest is its protobuf encoding; decoded, converted
/// (`service::convert`) and run like the service does.
pub fn grpc_request(data: &[u8]) {
    let Some((&which, bytes)) = data.split_first() else { return };
    match which % 3 {
        0 => {
            if let Ok(m) = pb::EvaluateRequest::decode(bytes)
                && let Ok(req) = convert::evaluate_request(&m)
            {
                run_evaluate(&req);
            }
        }
        1 => {
            if let Ok(m) = pb::PlanRequest::decode(bytes)
                && let Ok(req) = convert::plan_request(&m)
            {
                run_plan_request(&req);
            }
        }
        _ => {
            if let Ok(m) = pb::TranslateGcodeRequest::decode(bytes)
                && let Ok(req) = convert::translate_request(&m)
            {
                run_translate(&req);
            }
        }
    }
}

fn run_translate(req: &TranslateRequest) {
    if let Ok(r) = translate(&Robots::builtin(), req, None) {
        serde_json::to_string(&r).expect("a translation encodes as JSON");
    }
}

/// A G-code program (the whole input), translated for the built-in machine with default
/// options, then with millimetres assumed.
pub fn gcode(data: &[u8]) {
    let Some(t) = text(data) else { return };
    let mut req = TranslateRequest { robot: Default::default(), gcode: t.to_string(), gcode_options: None };
    run_translate(&req);
    req.gcode_options = from_json(r#"{"units":"mm"}"#).ok();
    run_translate(&req);
}

/// A fuzz target's entry point.
pub type Target = fn(&[u8]);

/// The targets by name (the fuzz crate's binaries and the corpus folders), for the replay.
pub const TARGETS: [(&str, Target); 5] = [
    ("evaluate_json", evaluate_json),
    ("plan_json", plan_json),
    ("robot_file", robot_file),
    ("grpc_request", grpc_request),
    ("gcode", gcode),
];
