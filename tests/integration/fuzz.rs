//! The fuzz corpora (`fuzz/corpus/TARGET/`) and every crash a fuzzer found
//! (`tests/data/fuzz/TARGET/`, kept as regression inputs) replayed through the fuzz targets'
//! own entry points (`hexaslide::fuzzing`), so the stable `cargo test` covers them.

use std::path::Path;

fn replay(dir: &Path, run: fn(&[u8])) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    let mut n = 0;
    for e in entries {
        let path = e.unwrap().path();
        if path.is_file() {
            let data = std::fs::read(&path).unwrap();
            // A panic names the file.
            let r = std::panic::catch_unwind(|| run(&data));
            assert!(r.is_ok(), "{} panics", path.display());
            n += 1;
        }
    }
    n
}

#[test]
fn every_corpus_and_regression_input_runs_without_a_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, run) in hexaslide::fuzzing::TARGETS {
        let corpus = replay(&root.join("fuzz/corpus").join(name), run);
        assert!(corpus >= 2, "fuzz/corpus/{name} holds {corpus} inputs");
        replay(&root.join("tests/data/fuzz").join(name), run);
        assert!(root.join(format!("fuzz/fuzz_targets/{name}.rs")).exists(), "no fuzz target {name}");
    }
}

#[test]
fn the_seeds_reach_the_computation() {
    // The corpora are worth their place only if some seeds get past parsing: the first seed
    // of each JSON target is a request the library answers.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    let text = std::fs::read_to_string(root.join("evaluate_json/seed00.json")).unwrap();
    let req: hexaslide::api::EvaluateRequest = hexaslide::api::from_json(&text).unwrap();
    hexaslide::api::evaluate(&hexaslide::api::Robots::builtin(), &req, 10).unwrap();
    let text = std::fs::read_to_string(root.join("plan_json/seed00.json")).unwrap();
    let req: hexaslide::api::plan::PlanRequest = hexaslide::api::from_json(&text).unwrap();
    hexaslide::api::plan::run_plan(&hexaslide::api::Robots::builtin(), &req, 100_000).unwrap();
    let text = std::fs::read_to_string(root.join("robot_file/demo-hexaglide.toml")).unwrap();
    hexaslide::api::RobotFile::from_toml_str(&text).unwrap().to_robot().unwrap();
}

#[test]
fn a_tiny_sample_period_is_refused_by_the_sample_cap_not_an_overflow() {
    // Found by the grpc_request target: sample_period 1e-300 made the sample count
    // usize::MAX + 1 (a panic with overflow checks, a wrap to 0 samples without them).
    let text =
        r#"{"waypoints":[{"pose":[0,0,0.93,0,0,0]},{"pose":[0.01,0,0.93,0,0,0]}],"sample_period":1e-300}"#;
    let req: hexaslide::api::plan::PlanRequest = hexaslide::api::from_json(text).unwrap();
    let e = hexaslide::api::plan::run_plan(&hexaslide::api::Robots::builtin(), &req, 1000).unwrap_err();
    assert_eq!(e.field, "sample_period", "{e}");
    assert_eq!(hexaslide::planner::plan::sample_count(1.0, 1e-300), usize::MAX);
    hexaslide::fuzzing::plan_json(text.as_bytes());
}
