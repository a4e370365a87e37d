//! The language benchmark: three workloads in AML and the same algorithms in CPython (and
//! numpy for frames), run side by side in one process run, reported as ratios.
//!
//! Run with `scripts/bench-lang` (which makes a virtual environment with numpy), or
//! `AML_BENCH_PYTHON=python3 cargo bench -p aml-core --bench lang`.
//! Each figure is the median of `AML_BENCH_RUNS` runs (default 5); `AML_BENCH_ONLY=TEXT` runs
//! only the workloads whose name contains TEXT (for profiling one).

use aml_core::eval::Interpreter;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

struct Workload {
    name: &'static str,
    aml: &'static str,
    python: &'static str,
    peer: &'static str,
}

const WORKLOADS: &[Workload] = &[
    Workload {
        name: "fib(25), recursive",
        aml: "FIB: SUBR(N); IF N LT 2 THEN RETURN(N); RETURN(FIB(N - 1) + FIB(N - 2)); END;\nX = FIB(25);",
        python: "fib.py",
        peer: "CPython",
    },
    Workload {
        name: "1e6 x aggregate arithmetic",
        aml: "V = <0, 0, 0>;\nI = 0;\nWHILE I LT 1000000 DO BEGIN V = V + <1, 2, 3> * 0.5; I = I + 1; END;",
        python: "loop.py",
        peer: "CPython",
    },
    Workload {
        name: "1e5 x DOT(F, <p, EULERROT(a)>)",
        aml: "F = <<0, 0, 0>, EULERROT(<0, 0, 0>)>;\n\
              FOR I = 1 TO 100000 DO F = DOT(F, <<0.001, 0, 0>, EULERROT(<0.01, 0.02, 0.03>)>);",
        python: "frames.py",
        peer: "numpy",
    },
];

fn median(mut samples: Vec<f64>) -> f64 {
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

fn time_aml(source: &str) -> f64 {
    let mut interp = Interpreter::new();
    let unit = match interp.compile("<bench>", source) {
        Ok(unit) => unit,
        Err(errors) => panic!("benchmark program does not compile: {errors:?}"),
    };
    let start = Instant::now();
    if let Err(error) = interp.run(&unit) {
        panic!("benchmark program failed: {error}");
    }
    start.elapsed().as_secs_f64()
}

/// Runs a Python script that prints its own elapsed seconds (so interpreter start-up and
/// imports are not counted, as they are not for AML).
fn time_python(python: &str, script: &Path) -> Option<f64> {
    let output = Command::new(python).arg(script).output().ok()?;
    if !output.status.success() {
        eprintln!("{} failed: {}", script.display(), String::from_utf8_lossy(&output.stderr));
        return None;
    }
    String::from_utf8_lossy(&output.stdout).trim().parse().ok()
}

fn main() {
    let runs: usize = std::env::var("AML_BENCH_RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(5).max(1);
    let python = std::env::var("AML_BENCH_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches").join("python");
    let version = Command::new(&python)
        .args(["-c", "import sys, platform; import numpy; print(platform.python_implementation(), sys.version.split()[0], 'numpy', numpy.__version__)"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    println!("aml language benchmark: median of {runs} runs; peer {python} ({version})");
    println!("{:<34} {:>12} {:>12} {:>10}  peer", "workload", "aml (ms)", "peer (ms)", "speed-up");
    let only = std::env::var("AML_BENCH_ONLY").unwrap_or_default();
    for workload in WORKLOADS.iter().filter(|w| w.name.contains(only.as_str())) {
        let aml = median((0..runs).map(|_| time_aml(workload.aml)).collect());
        let peer: Vec<f64> = (0..runs).filter_map(|_| time_python(&python, &scripts.join(workload.python))).collect();
        let (peer_ms, ratio) = if peer.is_empty() {
            ("n/a".to_string(), "n/a".to_string())
        } else {
            let peer = median(peer);
            (format!("{:.1}", peer * 1e3), format!("{:.2}x", peer / aml))
        };
        println!("{:<34} {:>12.1} {:>12} {:>10}  {}", workload.name, aml * 1e3, peer_ms, ratio, workload.peer);
    }
}
