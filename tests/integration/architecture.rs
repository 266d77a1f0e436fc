//! The math core stays free of I/O, async and wire types: a reader finds the equations in the
//! core and the plumbing elsewhere. This test reads the core's sources and fails on any
//! mention of a serialisation, async or I/O facility.

use std::path::{Path, PathBuf};

/// Files and folders that form the math core.
const CORE: &[&str] = &[
    "src/model",
    "src/kinematics",
    "src/dynamics",
    "src/planner",
    "src/gcode",
    "src/linalg.rs",
    "src/checks.rs",
    "src/study.rs",
    "src/trajectories.rs",
];

/// Words that must not appear in core code.
const FORBIDDEN: &[&str] = &[
    "serde",
    "tokio",
    "tonic",
    "axum",
    "prost",
    "std::fs",
    "std::io",
    "std::net",
    "println!",
    "eprintln!",
    "print!",
    "async ",
    ".await",
    "crate::api",
];

fn rust_files(p: &Path, out: &mut Vec<PathBuf>) {
    if p.is_dir() {
        for e in std::fs::read_dir(p).unwrap() {
            rust_files(&e.unwrap().path(), out);
        }
    } else if p.extension().is_some_and(|e| e == "rs") {
        out.push(p.to_path_buf());
    }
}

#[test]
fn core_has_no_io_async_or_wire_types() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for c in CORE {
        let p = root.join(c);
        assert!(p.exists(), "core path {c} is missing: update CORE in this test");
        rust_files(&p, &mut files);
    }
    assert!(files.len() >= 8, "found only {} core files", files.len());
    let mut offences = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for word in FORBIDDEN {
                if code.contains(word) {
                    offences.push(format!("{}:{}: `{word}` in: {}", f.display(), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        offences.is_empty(),
        "the math core must not use I/O, async or wire types:\n{}",
        offences.join("\n")
    );
}

#[test]
fn ci_runs_the_readme_test_command() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let ci = std::fs::read_to_string(root.join(".ci/run")).unwrap();
    // The README's test command is the line after "# Run every test".
    let cmd = readme
        .lines()
        .skip_while(|l| !l.starts_with("# Run every test"))
        .nth(1)
        .expect("README.md has a '# Run every test' line followed by the command")
        .trim();
    assert!(cmd.starts_with("cargo test"), "unexpected README test command: {cmd}");
    assert!(ci.lines().any(|l| l.trim() == cmd), ".ci/run does not run the README's test command `{cmd}`");
}
