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
    "src/capacity",
    "src/calibration",
    "src/frames.rs",
    "src/linalg.rs",
    "src/checks.rs",
    "src/cancel.rs",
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

/// The module a source file is: its path under `src/` without `.rs`, `mod.rs` naming its folder
/// (`src/planner/timing/mod.rs` is `planner::timing`); `lib.rs` and `main.rs` are the root.
fn module_of(root: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(root).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        parts.pop();
    }
    parts
}

/// The modules a file's code (comments left out) names through `crate::a::b` and `super::x`,
/// as absolute paths of at most `depth(prefix) + 1` segments.
fn references(module: &[String], code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let ident =
        |s: &str| s.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect::<String>();
    for line in code.lines() {
        let line = line.trim_start();
        if line.starts_with("//") {
            continue;
        }
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + 7..];
            let mut path = Vec::new();
            let mut r = rest;
            for _ in 0..3 {
                let id = ident(r);
                if id.is_empty() {
                    break;
                }
                r = &r[id.len()..];
                path.push(id);
                match r.strip_prefix("::") {
                    Some(x) => r = x,
                    None => break,
                }
            }
            out.push(path);
        }
        let mut rest = line;
        while let Some(i) = rest.find("super::") {
            rest = &rest[i + 7..];
            // `super` of a folder's mod.rs is its parent; of a file, the file's folder module.
            let mut base: Vec<String> = module.to_vec();
            base.pop();
            let mut r = rest;
            // super::super::...
            while let Some(x) = r.strip_prefix("super::") {
                base.pop();
                r = x;
            }
            let id = ident(r);
            if !id.is_empty() {
                base.push(id);
                let r2 = &r[base.last().unwrap().len()..];
                if let Some(x) = r2.strip_prefix("::") {
                    let id2 = ident(x);
                    if !id2.is_empty() {
                        base.push(id2);
                    }
                }
                out.push(base);
            }
        }
    }
    out
}

/// No two sibling modules import each other (directly or through a longer circle among
/// siblings): the model does not use the kinematics, the planner's geometry and timings do not
/// use its assembly, the router and the API description share a route list rather than each
/// other. A reader can then take the modules in one order.
#[test]
fn sibling_modules_import_each_other_in_no_circle() {
    use std::collections::{BTreeMap, BTreeSet};
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/src"));
    let mut files = Vec::new();
    rust_files(root, &mut files);
    // Edges between siblings: (parent, from child, to child).
    let mut edges: BTreeMap<Vec<String>, BTreeSet<(String, String)>> = BTreeMap::new();
    for f in &files {
        let module = module_of(root, f);
        if module.is_empty() {
            continue;
        }
        let code = std::fs::read_to_string(f).unwrap();
        // Code under `#[cfg(test)]` is the module's own tests: left out.
        let code = code.split("#[cfg(test)]").next().unwrap_or("");
        for target in references(&module, code) {
            // The deepest common parent of the two, and the children of it they sit in.
            let common = module.iter().zip(&target).take_while(|(a, b)| a == b).count();
            if common >= module.len() || common >= target.len() {
                continue; // a module naming its own descendant or ancestor
            }
            let parent = module[..common].to_vec();
            edges.entry(parent).or_default().insert((module[common].clone(), target[common].clone()));
        }
    }
    // A circle among siblings: depth-first search for a back edge.
    type Graph = BTreeMap<String, Vec<String>>;
    fn visit(
        n: &str,
        g: &Graph,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        path.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            match state.get(m) {
                Some(1) => {
                    let at = path.iter().position(|p| p == m).unwrap();
                    let mut c = path[at..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                Some(_) => {}
                None => {
                    if let Some(c) = visit(m, g, state, path) {
                        return Some(c);
                    }
                }
            }
        }
        path.pop();
        state.insert(n.to_string(), 2);
        None
    }
    for (parent, es) in &edges {
        let mut g = Graph::new();
        for (a, b) in es {
            g.entry(a.clone()).or_default().push(b.clone());
        }
        let mut state = BTreeMap::new();
        for n in g.keys() {
            if !state.contains_key(n)
                && let Some(c) = visit(n, &g, &mut state, &mut Vec::new())
            {
                panic!(
                    "modules of `{}` import each other in a circle: {}",
                    parent.join("::"),
                    c.join(" -> ")
                );
            }
        }
    }
}
