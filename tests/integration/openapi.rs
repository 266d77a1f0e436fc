//! The OpenAPI document (`GET /openapi.json`) states every check of one field the server makes
//! (issue 11 item 8). A small JSON Schema checker (the subset of 2020-12 the document uses; an
//! unknown keyword fails the test, so nothing the document says goes unchecked) validates the
//! README's example requests and one request per error class against the document: a 400 is
//! a request the document refuses (or a G-code program's grammar, field `gcode`), a 422 one it
//! accepts. Then requests generated from the document's schemas go to the real server on
//! loopback: none gets a 400 or a 5xx, and every answer matches its documented schema.

use proptest::test_runner::{Config as PropConfig, TestRunner};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::{Value, json};

use super::service::{get, post, readme_curls, start, start_default};
use hexaslide::service::Config;

// ---------------------------------------------------------------------------------------------
// A JSON Schema checker (the document's subset)
// ---------------------------------------------------------------------------------------------

/// Keywords that say nothing about validity.
const ANNOTATIONS: [&str; 4] = ["description", "default", "title", "examples"];

pub(crate) struct Schemas<'a> {
    doc: &'a Value,
}

impl<'a> Schemas<'a> {
    pub(crate) fn new(doc: &'a Value) -> Self {
        Self { doc }
    }

    fn resolve(&self, s: &'a Value) -> &'a Value {
        match s.get("$ref").and_then(Value::as_str) {
            Some(r) => {
                let name = r.strip_prefix("#/components/schemas/").unwrap_or_else(|| panic!("$ref {r}"));
                self.resolve(&self.doc["components"]["schemas"][name])
            }
            None => s,
        }
    }

    /// The schema of a component.
    pub(crate) fn component(&self, name: &str) -> &'a Value {
        let s = &self.doc["components"]["schemas"][name];
        assert!(s.is_object(), "no schema {name}");
        s
    }

    /// The request body schema of an operation.
    fn request(&self, method: &str, path: &str) -> &'a Value {
        let s = &self.doc["paths"][path][method.to_lowercase()]["requestBody"]["content"]["application/json"]
            ["schema"];
        assert!(s.is_object(), "{method} {path} has no JSON request body");
        s
    }

    /// The schema of an operation's answer with `status`, and its media type; panics if the
    /// status is not documented.
    fn response(&self, method: &str, path: &str, status: u16) -> Option<(&'a str, &'a Value)> {
        let r = &self.doc["paths"][path][method.to_lowercase()]["responses"][status.to_string()];
        assert!(r.is_object(), "{method} {path}: status {status} is not documented");
        let (media, c) = r["content"].as_object()?.iter().next()?;
        c.get("schema").map(|s| (media.as_str(), s))
    }

    /// Where `v` breaks `schema` (empty: valid).
    pub(crate) fn errors(&self, schema: &Value, v: &Value) -> Vec<String> {
        let mut out = Vec::new();
        self.check(schema, v, "", &mut out);
        out
    }

    fn valid(&self, schema: &Value, v: &Value) -> bool {
        self.errors(schema, v).is_empty()
    }

    fn check(&self, schema: &Value, v: &Value, at: &str, out: &mut Vec<String>) {
        let Some(s) = schema.as_object() else { panic!("not a schema at {at}: {schema}") };
        let mut fail = |m: String| out.push(format!("{}: {m}", if at.is_empty() { "." } else { at }));
        let mut nested = Vec::new();
        for (k, want) in s {
            match k.as_str() {
                "$ref" => self.check(self.resolve(schema), v, at, &mut nested),
                "type" => {
                    let types: Vec<&str> = match want {
                        Value::String(t) => vec![t.as_str()],
                        Value::Array(a) => a.iter().map(|t| t.as_str().unwrap()).collect(),
                        _ => panic!("type {want}"),
                    };
                    if !types.iter().any(|t| is_type(t, v)) {
                        fail(format!("not of type {want}: {v}"));
                    }
                }
                "enum" if !want.as_array().unwrap().contains(v) => fail(format!("{v} is not one of {want}")),
                "const" if want != v => fail(format!("{v} is not {want}")),
                "minimum" | "maximum" | "exclusiveMinimum" | "exclusiveMaximum" => {
                    if let Some(x) = v.as_f64() {
                        let b = want.as_f64().unwrap();
                        let ok = match k.as_str() {
                            "minimum" => x >= b,
                            "maximum" => x <= b,
                            "exclusiveMinimum" => x > b,
                            _ => x < b,
                        };
                        if !ok {
                            fail(format!("{x} breaks {k} {b}"));
                        }
                    }
                }
                "minItems" | "maxItems" => {
                    if let Some(a) = v.as_array() {
                        let n = want.as_u64().unwrap() as usize;
                        if (k == "minItems" && a.len() < n) || (k == "maxItems" && a.len() > n) {
                            fail(format!("{} items break {k} {n}", a.len()));
                        }
                    }
                }
                "items" => {
                    if let Some(a) = v.as_array() {
                        for (i, x) in a.iter().enumerate() {
                            self.check(want, x, &format!("{at}[{i}]"), &mut nested);
                        }
                    }
                }
                "minLength" => {
                    if let Some(t) = v.as_str()
                        && t.chars().count() < want.as_u64().unwrap() as usize
                    {
                        fail(format!("{t:?} is shorter than {want}"));
                    }
                }
                "pattern" => {
                    // The one pattern the document uses: not blank.
                    assert_eq!(want, "\\S", "unsupported pattern {want}");
                    if let Some(t) = v.as_str()
                        && t.trim().is_empty()
                    {
                        fail(format!("{t:?} is blank"));
                    }
                }
                "required" => {
                    if let Some(o) = v.as_object() {
                        for f in want.as_array().unwrap() {
                            if !o.contains_key(f.as_str().unwrap()) {
                                fail(format!("missing {f}"));
                            }
                        }
                    }
                }
                "properties" => {
                    if let Some(o) = v.as_object() {
                        for (name, sub) in want.as_object().unwrap() {
                            if let Some(x) = o.get(name) {
                                self.check(sub, x, &format!("{at}.{name}"), &mut nested);
                            }
                        }
                    }
                }
                "additionalProperties" => {
                    assert_eq!(want, &json!(false), "additionalProperties");
                    if let Some(o) = v.as_object() {
                        let known = s.get("properties").and_then(Value::as_object);
                        for name in o.keys() {
                            if !known.is_some_and(|p| p.contains_key(name)) {
                                fail(format!("unknown field {name}"));
                            }
                        }
                    }
                }
                "dependentRequired" => {
                    if let Some(o) = v.as_object() {
                        for (name, needs) in want.as_object().unwrap() {
                            for n in needs.as_array().unwrap() {
                                if o.contains_key(name) && !o.contains_key(n.as_str().unwrap()) {
                                    fail(format!("{name} needs {n}"));
                                }
                            }
                        }
                    }
                }
                "oneOf" | "anyOf" | "allOf" => {
                    let n = want.as_array().unwrap().iter().filter(|b| self.valid(b, v)).count();
                    let len = want.as_array().unwrap().len();
                    let ok = match k.as_str() {
                        "oneOf" => n == 1,
                        "anyOf" => n >= 1,
                        _ => n == len,
                    };
                    if !ok {
                        fail(format!("{n} of {len} branches of {k} hold"));
                    }
                }
                "not" if self.valid(want, v) => fail(format!("matches the schema of not: {want}")),
                "if" => {
                    let branch = if self.valid(want, v) { s.get("then") } else { s.get("else") };
                    if let Some(b) = branch {
                        self.check(b, v, at, &mut nested);
                    }
                }
                "then" | "else" | "enum" | "const" | "not" => {}
                k if ANNOTATIONS.contains(&k) => {}
                k => panic!("the checker does not know the keyword {k} (at {at})"),
            }
        }
        out.extend(nested);
    }
}

fn is_type(t: &str, v: &Value) -> bool {
    match t {
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "boolean" => v.is_boolean(),
        "null" => v.is_null(),
        "number" => v.is_number(),
        "integer" => v.is_i64() || v.is_u64() || v.as_f64().is_some_and(|x| x.fract() == 0.0),
        _ => panic!("type {t}"),
    }
}

#[test]
fn the_checker_applies_each_keyword() {
    let doc = json!({ "components": { "schemas": { "N": { "type": "number", "exclusiveMinimum": 0 } } } });
    let s = Schemas::new(&doc);
    let obj = json!({
        "type": "object", "required": ["a"], "additionalProperties": false,
        "properties": { "a": { "$ref": "#/components/schemas/N" }, "b": { "type": "string", "minLength": 1, "pattern": "\\S" },
            "c": { "type": "array", "items": { "type": "integer", "minimum": 0, "maximum": 3 }, "minItems": 1, "maxItems": 2 } },
        "dependentRequired": { "b": ["c"] },
        "if": { "required": ["b"], "properties": { "b": { "const": "x" } } }, "then": { "properties": { "c": { "minItems": 2 } } },
        "oneOf": [{ "required": ["a"] }, { "required": ["z"] }]
    });
    assert!(s.valid(&obj, &json!({ "a": 1 })));
    assert!(s.valid(&obj, &json!({ "a": 1, "b": "y", "c": [3] })));
    for bad in [
        json!({}),
        json!({ "a": 0 }),
        json!({ "a": 1, "q": 1 }),
        json!({ "a": 1, "b": " ", "c": [1] }),
        json!({ "a": 1, "b": "y" }),
        json!({ "a": 1, "b": "x", "c": [1] }),
        json!({ "a": 1, "c": [4] }),
        json!({ "a": 1, "c": [1.5] }),
        json!({ "a": 1, "c": [] }),
        json!({ "a": 1, "c": [1, 2, 3] }),
    ] {
        assert!(!s.valid(&obj, &bad), "{bad} passed");
    }
}

// ---------------------------------------------------------------------------------------------
// The README's examples and the error classes
// ---------------------------------------------------------------------------------------------

/// The README's JSON block that follows `marker`.
fn readme_json(marker: &str) -> Value {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let at = readme.find(marker).unwrap_or_else(|| panic!("README: no {marker:?}"));
    let start = at + readme[at..].find("```json\n").expect("a JSON block") + 8;
    let end = start + readme[start..].find("```").unwrap();
    serde_json::from_str(&readme[start..end]).unwrap_or_else(|e| panic!("README block after {marker:?}: {e}"))
}

/// Sends a request, checks the answer's status is documented and its body matches the
/// documented schema; returns the status and the body.
async fn call(
    s: &super::service::Running,
    schemas: &Schemas<'_>,
    method: &str,
    path: &str,
    body: Option<&str>,
) -> (u16, Value) {
    let reply = match body {
        Some(b) => post(&s.url(path), b).await,
        None => get(&s.url(path)).await,
    };
    let template = if path.starts_with("/v1/robots/") { "/v1/robots/{name}" } else { path };
    let answer = match schemas.response(method, template, reply.status) {
        Some((media, schema)) if media.ends_with("json") => {
            let v = reply.json();
            let errs = schemas.errors(schema, &v);
            assert!(
                errs.is_empty(),
                "{method} {path} -> {}: the answer breaks its schema: {errs:?}",
                reply.status
            );
            v
        }
        _ => Value::Null,
    };
    (reply.status, answer)
}

/// A 400 must be refused by the document (unless it is a G-code program's grammar), anything
/// else accepted.
fn assert_document_agrees(schemas: &Schemas<'_>, path: &str, body: &str, status: u16, answer: &Value) {
    let Ok(v) = serde_json::from_str::<Value>(body) else {
        assert_eq!(status, 400, "{path} {body}: not JSON");
        return;
    };
    let errs = schemas.errors(schemas.request("POST", path), &v);
    // A G-code program's grammar error has its line.
    if status == 400 && answer.get("line").is_none() {
        assert!(!errs.is_empty(), "{path} {body}: 400 ({}) but the document accepts it", answer["detail"]);
    } else {
        assert!(
            errs.is_empty(),
            "{path} {body}: {status} ({}) but the document refuses it: {errs:?}",
            answer["detail"]
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_examples_and_every_error_class_agree_with_the_document() {
    let s = start_default().await;
    let doc = get(&s.url("/openapi.json")).await.json();
    let schemas = Schemas::new(&doc);
    // The README's request bodies.
    for (marker, name) in [
        ("Request (only `samples[].pose` is required):", "EvaluateRequest"),
        ("The JSON is the body of `POST /v1/plan`.", "PlanRequest"),
    ] {
        let errs = schemas.errors(schemas.component(name), &readme_json(marker));
        assert!(errs.is_empty(), "README {name}: {errs:?}");
    }
    let problem = readme_json("An error (the 5-number pose above)");
    assert!(schemas.errors(schemas.component("Problem"), &problem).is_empty());
    // The README's curl examples: their answers as documented, their bodies judged alike.
    for c in readme_curls() {
        let (status, answer) = call(&s, &schemas, &c.method, &c.path, c.body.as_deref()).await;
        assert_eq!(status, c.status, "README curl {} {}", c.method, c.path);
        if let Some(b) = &c.body {
            assert_document_agrees(&schemas, &c.path, b, status, &answer);
        }
    }
    // One request per error class (and per kind of check).
    let robot = get(&s.url("/v1/robots/paper")).await.json();
    let with = |pointer: &str, value: Value| {
        let mut r = robot.clone();
        let (parent, key) = pointer.rsplit_once('/').unwrap();
        r.pointer_mut(parent).unwrap_or_else(|| panic!("{pointer}"))[key] = value;
        json!({ "robot": r, "samples": [{ "pose": [0, 0, 0.93, 0, 0, 0] }] }).to_string()
    };
    let wp = |extra: &str| {
        format!(r#"{{"waypoints":[{{"pose":[0,0,0.93,0,0,0]}},{{"pose":[0.01,0,0.93,0,0,0]{extra}}}]}}"#)
    };
    let cases: Vec<(&str, String, u16)> = vec![
        ("/v1/evaluate", with("/name", json!("")), 400),
        ("/v1/evaluate", with("/name", json!("  ")), 400),
        ("/v1/evaluate", with("/link/length", json!(0)), 400),
        ("/v1/evaluate", with("/slider/mass", json!(0)), 400),
        ("/v1/evaluate", with("/platform/mass", json!(0)), 400),
        ("/v1/evaluate", with("/limits/slider_speed", json!(0)), 400),
        ("/v1/evaluate", with("/limits/stroke_margin", json!(-0.1)), 400),
        ("/v1/evaluate", with("/limits/max_condition", json!(0.5)), 400),
        ("/v1/evaluate", with("/friction/slider_viscous", json!(-1)), 400),
        ("/v1/evaluate", with("/friction/screw_lead", json!(0)), 400),
        ("/v1/evaluate", with("/link/inertia", json!([-1, 0.1, 0.1])), 400),
        ("/v1/evaluate", with("/legs", json!([])), 400),
        ("/v1/evaluate", with("/drive", json!({"motor_inertia": 5e-5, "screw_inertia": 2e-4, "encoder_counts": 131072, "efficiency": 1.5})), 400),
        ("/v1/evaluate", with("/drive", json!({"motor_inertia": 5e-5, "screw_inertia": 2e-4, "encoder_counts": 131072, "efficiency": 0.9, "screw_lead": 0.005})), 422),
        ("/v1/evaluate", with("/drive", json!({"efficiency": 0.9, "motor_inertia": 5e-5, "screw_inertia": 2e-4, "encoder_counts": 131072})), 200),
        ("/v1/evaluate", with("/limits/stroke_margin", json!(10)), 422),
        ("/v1/evaluate", with("/home", json!([0, 0, 5, 0, 0, 0])), 422),
        ("/v1/evaluate", with("/legs/0/rail_end", robot["legs"][0]["rail_start"].clone()), 422),
        ("/v1/evaluate", with("/legs/0/u_axis", json!([0, 0, 0])), 422),
        ("/v1/evaluate", with("/link/inertia", json!([[1, 2, 0], [0, 1, 0], [0, 0, 1]])), 422),
        ("/v1/evaluate", with("/platform/inertia", json!([[1, 0, 0], [0, 1, 0], [0, 0, -1]])), 422),
        ("/v1/evaluate", r#"{"samples":[{"pose":[0,0,0.93,0,0,0]}],"payload":{"mass":-1,"cg":[0,0,0],"inertia":[0,0,0]}}"#.into(), 400),
        ("/v1/evaluate", r#"{"samples":[{"pose":[0,0,0.93,0,0,0]}],"payload":{"mass":0,"cg":[0,0,0],"inertia":[0,0,0]}}"#.into(), 200),
        ("/v1/evaluate", r#"{"samples":[{"pose":[0,0,0.93,0,0,0]}],"friction_tolerance":0}"#.into(), 400),
        ("/v1/evaluate", r#"{"samples":[{"pose":[0,0,0.93,0,0,0]}],"link_model":"thin"}"#.into(), 400),
        ("/v1/evaluate", r#"{"samples":[]}"#.into(), 400),
        ("/v1/evaluate", r#"{"samples":[{"pose":[0,0,0.93,0,0,0]}],"robot":"nope"}"#.into(), 404),
        ("/v1/fk", r#"{"slider_position":[0.35,0.35,0.35,0.35,0.35,0.35],"max_iterations":1001}"#.into(), 400),
        ("/v1/fk", r#"{"slider_position":[0.35,0.35,0.35,0.35,0.35,0.35],"tolerance":0}"#.into(), 400),
        ("/v1/fk", r#"{"slider_position":[5,5,5,5,5,5]}"#.into(), 422),
        ("/v1/plan", wp(""), 200),
        ("/v1/plan", r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]}]}"#.into(), 400),
        ("/v1/plan", r#"{}"#.into(), 400),
        ("/v1/plan", format!(r#"{{"gcode":"G21 G1 X1 F600","waypoints":{}}}"#, &wp("")[13..wp("").len() - 1]), 400),
        ("/v1/plan", wp(r#","move":"arc""#), 400),
        ("/v1/plan", wp(r#","center":[0,0,0.93]"#), 400),
        ("/v1/plan", wp(r#","turns":-1,"move":"arc","center":[0,0,0.93]"#), 400),
        ("/v1/plan", wp(r#","dwell":2e6"#), 400),
        ("/v1/plan", wp(r#","feed":0"#), 400),
        ("/v1/plan", wp(r#","feed":2e12"#), 400),
        ("/v1/plan", wp(r#","blend_tolerance":-1"#), 400),
        ("/v1/plan", r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[2e6,0,0.93,0,0,0]}]}"#.into(), 400),
        ("/v1/plan", format!(r#"{}, "gcode_options":{{"units":"mm"}}}}"#, &wp("")[..wp("").len() - 1]), 400),
        ("/v1/plan", format!(r#"{}, "timing":"coordinate"}}"#, &wp("")[..wp("").len() - 1]), 400),
        ("/v1/plan", format!(r#"{}, "timing":"coordinate","limits":{{"velocity":[1,1,1,1,1,1]}}}}"#, &wp("")[..wp("").len() - 1]), 400),
        ("/v1/plan", format!(r#"{}, "limits":{{"velocity":[0,1,1,1,1,1]}}}}"#, &wp("")[..wp("").len() - 1]), 400),
        ("/v1/plan", format!(r#"{}, "slider_limits":{{"force":0}}}}"#, &wp("")[..wp("").len() - 1]), 400),
        ("/v1/plan", format!(r#"{}, "sample_period":0}}"#, &wp("")[..wp("").len() - 1]), 400),
        ("/v1/plan", format!(r#"{}, "on_violation":"ignore"}}"#, &wp("")[..wp("").len() - 1]), 400),
        ("/v1/plan", format!(r#"{}, "slider_limits":{{"force":500}}}}"#, &wp("")[..wp("").len() - 1]), 422),
        ("/v1/plan", format!(r#"{}, "limits":{{"jerk":[1,1,1,1,1,1]}}}}"#, &wp("")[..wp("").len() - 1]), 422),
        ("/v1/plan", r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0],"feed":0.1},{"pose":[0.01,0,0.93,0,0,0]}]}"#.into(), 422),
        ("/v1/plan", wp(r#","move":"rapid","feed":0.1"#), 422),
        ("/v1/plan", r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0],"dwell":1,"blend_tolerance":0.001},{"pose":[0.02,0,0.93,0,0,0]}]}"#.into(), 422),
        ("/v1/plan", wp(r#","move":"arc","center":[0.3,0,0.93]"#), 422),
        ("/v1/plan", r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,0.93,0,0,0]}]}"#.into(), 422),
        ("/v1/plan", r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0,0,3,0,0,0]}]}"#.into(), 422),
        ("/v1/plan", r#"{"gcode":"G21 G1 X1 F600\nG28"}"#.into(), 400),
        ("/v1/plan", r#"{"gcode":""}"#.into(), 400),
        ("/v1/gcode/translate", r#"{"gcode":""}"#.into(), 200),
        ("/v1/workspace", r#"{"grid":{}}"#.into(), 400),
        ("/v1/workspace", r#"{"grid":{"x":{"min":0,"max":0.01,"step":0.01}}}"#.into(), 400),
        ("/v1/workspace", r#"{"grid":{"kind":"slice","x":{"min":0,"max":0.01,"step":0.01},"y":{"min":0,"max":0.01,"step":0.01}}}"#.into(), 200),
        ("/v1/workspace", r#"{"grid":{"x":{"min":0,"max":0.01,"step":0.01},"y":{"min":0,"max":0.01,"step":0.01},"height":0.93}}"#.into(), 200),
        ("/v1/workspace", r#"{"grid":{"x":{"min":0,"max":0.01,"step":0.01},"y":{"min":0,"max":0.01,"step":0.01},"z":{"min":0.9,"max":0.91,"step":0.01}}}"#.into(), 400),
        ("/v1/workspace", r#"{"grid":{"kind":"box","x":{"min":0,"max":0.01,"step":0.01},"y":{"min":0,"max":0.01,"step":0.01}}}"#.into(), 400),
        ("/v1/workspace", r#"{"grid":{"kind":"box","x":{"min":0,"max":0.01,"step":0.01},"y":{"min":0,"max":0.01,"step":0.01},"z":{"min":0.9,"max":0.91,"step":0.01}}}"#.into(), 200),
        ("/v1/workspace", r#"{"grid":{"kind":"box","x":{"min":0,"max":0.01,"step":0.01},"y":{"min":0,"max":0.01,"step":0.01},"z":{"min":0.9,"max":0.91,"step":0.01},"height":0.93}}"#.into(), 400),
        ("/v1/workspace", r#"{"grid":{"kind":"tilt"}}"#.into(), 400),
        ("/v1/workspace", r#"{"grid":{"kind":"tilt","tilt":{"min":-0.1,"max":0.1,"step":0.1}}}"#.into(), 400),
        ("/v1/workspace", r#"{"grid":{"kind":"tilt","tilt":{"min":0,"max":3.2,"step":0.8}}}"#.into(), 400),
        ("/v1/workspace", r#"{"grid":{"kind":"tilt","tilt":{"min":0,"max":3.1,"step":1.0}}}"#.into(), 200),
        ("/v1/calibration/poses", r#"{"count":3,"candidates":10,"ball_bar":{"base":[0,0,0.5],"platform":[0,0,0]}}"#.into(), 400),
        ("/v1/calibration/poses", r#"{"count":3,"candidates":10,"kind":"points","ball_bar":{"base":[0,0,0.5],"platform":[0,0,0]}}"#.into(), 400),
        ("/v1/calibration/poses", r#"{"count":3,"candidates":10,"kind":"pose","targets":[[0,0,0]]}"#.into(), 400),
        ("/v1/calibration/poses", r#"{"count":3,"candidates":10,"kind":"points","targets":[[0,0,0],[0.1,0,0],[0,0.1,0]]}"#.into(), 200),
        ("/v1/workspace", r#"{"grid":{"kind":"tilt","tilt":{"min":0,"max":0.1,"step":0.1}}}"#.into(), 200),
        ("/v1/workspace", r#"{"grid":{"kind":"tilt","tilt":{"min":0,"max":0.1,"step":0.1},"x":{"min":0,"max":0.01,"step":0.01}}}"#.into(), 400),
        ("/v1/gcode/translate", r#"{"gcode":"G21 G1 X1 F600","gcode_options":{"plain_g64_tolerance":-1}}"#.into(), 400),
        ("/v1/gcode/translate", r#"{"gcode":"G21 G1 X1 F600","gcode_options":{"angles":"euler"}}"#.into(), 400),
    ];
    for (path, body, want) in &cases {
        let (status, answer) = call(&s, &schemas, "POST", path, Some(body)).await;
        assert_eq!(status, *want, "{path} {body}: {answer}");
        assert_document_agrees(&schemas, path, body, status, &answer);
    }
    s.stop().await;
}

// ---------------------------------------------------------------------------------------------
// Requests generated from the document
// ---------------------------------------------------------------------------------------------

/// Small G-code programs (the grammar is not the schema's: a program is only `type: string`).
const PROGRAMS: [&str; 3] = ["G21 G1 X1 F600\nM2", "G21 G0 Z-1\nG1 X2 F300\nM30", "G20 G4 P0.1\nM2"];

/// A random value that `schema` accepts (rejection sampling for `if`, `oneOf`, `not` and
/// `dependentRequired`). `name` is the property's name: poses are drawn near the home pose
/// half of the time (else nearly every request would be an unreachable pose), robot names
/// are mostly "paper", programs come from [`PROGRAMS`].
fn generate(schemas: &Schemas<'_>, schema: &Value, name: &str, rng: &mut StdRng, depth: usize) -> Value {
    let schema = schemas.resolve(schema);
    for _ in 0..200 {
        let v = draw(schemas, schema, name, rng, depth);
        if schemas.valid(schema, &v) {
            return v;
        }
    }
    panic!("could not draw a valid value for {name}: {schema}")
}

fn draw(schemas: &Schemas<'_>, s: &Value, name: &str, rng: &mut StdRng, depth: usize) -> Value {
    if let Some(e) = s["enum"].as_array() {
        return e[rng.random_range(0..e.len())].clone();
    }
    if let Some(b) = s["oneOf"].as_array()
        && s.get("type").is_none()
    {
        return generate(schemas, &b[rng.random_range(0..b.len())], name, rng, depth);
    }
    let ty = match &s["type"] {
        Value::String(t) => t.as_str(),
        Value::Array(a) => a[rng.random_range(0..a.len())].as_str().unwrap(),
        other => panic!("no type for {name}: {other} in {s}"),
    };
    match ty {
        "object" => {
            let mut o = serde_json::Map::new();
            let required: Vec<&str> = s["required"]
                .as_array()
                .map(|r| r.iter().map(|x| x.as_str().unwrap()).collect())
                .unwrap_or_default();
            for (k, sub) in s["properties"].as_object().into_iter().flatten() {
                let deep = depth > 3 && sub.get("$ref").is_some();
                if required.contains(&k.as_str()) || (!deep && rng.random_bool(0.35)) {
                    o.insert(k.clone(), generate(schemas, sub, k, rng, depth + 1));
                }
            }
            Value::Object(o)
        }
        "array" => {
            let lo = s["minItems"].as_u64().unwrap_or(0) as usize;
            let hi = s["maxItems"].as_u64().map_or(lo + 3, |h| h as usize).min(lo + 3);
            if name == "pose" && rng.random_bool(0.5) {
                let home = [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0];
                return json!(home.map(|h| h + rng.random_range(-0.02..0.02)));
            }
            let n = rng.random_range(lo..=hi);
            Value::Array((0..n).map(|_| generate(schemas, &s["items"], name, rng, depth + 1)).collect())
        }
        "string" => match name {
            "gcode" => json!(PROGRAMS[rng.random_range(0..PROGRAMS.len())]),
            "robot" if rng.random_bool(0.8) => json!("paper"),
            _ => json!(["paper", "x", "a robot", "nope"][rng.random_range(0..4)]),
        },
        "boolean" => json!(rng.random_bool(0.5)),
        "null" => Value::Null,
        "integer" => {
            let lo = s["minimum"].as_i64().unwrap_or(-3);
            let hi = s["maximum"].as_i64().unwrap_or(lo + 5).min(lo + 5);
            json!(rng.random_range(lo..=hi))
        }
        "number" => json!(number(s, rng)),
        t => panic!("type {t}"),
    }
}

/// A number within the schema's bounds, often on a bound.
fn number(s: &Value, rng: &mut StdRng) -> f64 {
    let min = s["minimum"].as_f64();
    let xmin = s["exclusiveMinimum"].as_f64();
    let max = s["maximum"].as_f64();
    let pick = rng.random_range(0..10);
    match (min, xmin, max) {
        (Some(m), _, _) if pick == 0 => m,
        (_, _, Some(m)) if pick == 1 => m,
        (_, Some(x), _) if pick == 2 => x + 1e-9,
        (min, xmin, max) => {
            let lo = min.or(xmin).unwrap_or(-2.0);
            let hi = max.unwrap_or(lo.max(0.0) + 2.0).min(lo.max(0.0) + 1e3);
            let x = if rng.random_bool(0.5) {
                rng.random_range(lo..=hi)
            } else {
                // log-uniform magnitudes for wide ranges
                lo + (hi - lo) * 10f64.powf(rng.random_range(-6.0..0.0))
            };
            if xmin.is_some_and(|m| x <= m) { xmin.unwrap() + 1e-6 } else { x }
        }
    }
}

fn generated_requests_are_never_400_nor_5xx(path: &str, schema: &str, cases: u32) {
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let mut config = Config::default();
    config.limits.max_samples = 20_000;
    config.limits.timeout_ms = 120_000;
    let s = rt.block_on(start(config));
    let doc = rt.block_on(get(&s.url("/openapi.json"))).json();
    let schemas = Schemas::new(&doc);
    let mut runner =
        TestRunner::new(PropConfig { cases, failure_persistence: None, ..PropConfig::default() });
    let seen = std::cell::RefCell::new(std::collections::BTreeMap::<u16, usize>::new());
    let result = runner.run(&proptest::num::u64::ANY, |seed| {
        let mut rng = StdRng::seed_from_u64(seed);
        let req = generate(&schemas, schemas.component(schema), "", &mut rng, 0);
        let body = req.to_string();
        let (status, answer) = rt.block_on(call(&s, &schemas, "POST", path, Some(&body)));
        *seen.borrow_mut().entry(status).or_default() += 1;
        proptest::prop_assert!([200, 404, 413, 422].contains(&status), "{path} {body} -> {status}: {answer}");
        Ok(())
    });
    rt.block_on(s.stop());
    eprintln!("{path}: statuses {:?}", seen.borrow());
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn evaluate_requests_generated_from_the_document_are_accepted_or_infeasible() {
    generated_requests_are_never_400_nor_5xx("/v1/evaluate", "EvaluateRequest", 150);
}

#[test]
fn plan_requests_generated_from_the_document_are_accepted_or_infeasible() {
    generated_requests_are_never_400_nor_5xx("/v1/plan", "PlanRequest", 100);
}

#[test]
fn capacity_requests_generated_from_the_document_are_accepted_or_infeasible() {
    generated_requests_are_never_400_nor_5xx("/v1/capacity", "CapacityRequest", 40);
}
