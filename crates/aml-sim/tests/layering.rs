//! The crate's layering, checked on its sources: the simulation (and everything below it)
//! knows no consumer of its ticks. `trace/`, `session.rs` and `sweep.rs` (a run on a session)
//! depend on `sim`, never the other way, so a live view or any other observer attaches
//! without touching the simulator.

use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, found: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()));
    for path in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        if path.is_dir() {
            sources(&path, found);
        } else if path.extension().is_some_and(|x| x == "rs") {
            found.push(path);
        }
    }
}

#[test]
fn the_simulator_knows_no_trace_and_no_session() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let consumers = ["trace/", "session.rs", "sweep.rs", "lib.rs"];
    let lower: Vec<&PathBuf> = files
        .iter()
        .filter(|f| {
            let relative = f.strip_prefix(&src).map(|r| r.to_string_lossy().into_owned()).unwrap_or_default();
            !consumers.iter().any(|c| relative.starts_with(c))
        })
        .collect();
    assert!(lower.len() >= 10, "the simulator's files: {lower:?}");
    let mut found = Vec::new();
    for file in lower {
        let text = std::fs::read_to_string(file).unwrap_or_default();
        for (number, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if ["crate::trace", "crate::session", "super::trace", "Recorder"].iter().any(|name| code.contains(name)) {
                found.push(format!("{}:{}: {}", file.display(), number + 1, line.trim()));
            }
        }
    }
    assert!(found.is_empty(), "the simulator reaches up to its consumers:\n{}", found.join("\n"));
}
