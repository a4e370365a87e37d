//! The language benchmark: four workloads in AML and the same algorithms in CPython (numpy
//! for frames) and in Lua 5.4, run side by side in one process run, reported as ratios.
//!
//! Run with `scripts/bench-lang` (which makes a virtual environment with numpy and installs
//! Debian's `lua5.4` if it is missing), or `AML_BENCH_PYTHON=python3 AML_BENCH_LUA=lua5.4
//! cargo bench -p aml-core --bench lang`; a peer that cannot run is reported as n/a.
//! Each figure is the median of `AML_BENCH_RUNS` runs (default 5), AML and its peers taking
//! turns run by run, each run in a process of its own (AML's: this program again, told the
//! workload by `AML_BENCH_CHILD`), since how fast a process runs the same code varies from
//! process to process on a VM (by 1.7x for `fib` on the 2-core one this was written on),
//! and a peer's runs are processes of their own too. `AML_BENCH_ONLY=TEXT` runs only the
//! workloads whose name contains TEXT, `AML_BENCH_IN_PROCESS=1` runs AML in this process
//! (for profiling one), and `AML_BENCH_NO_TREE=1` leaves out the tree-walker's rows (so a
//! profile holds the register code alone).

use aml_core::eval::Interpreter;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

struct Workload {
    name: &'static str,
    aml: &'static str,
    /// Each peer and its script (in `benches/python` or `benches/lua`).
    peers: &'static [(Peer, &'static str)],
}

#[derive(Clone, Copy)]
enum Peer {
    CPython,
    Numpy,
    Lua,
}

impl Peer {
    fn name(self) -> &'static str {
        match self {
            Peer::CPython => "CPython",
            Peer::Numpy => "numpy",
            Peer::Lua => "Lua",
        }
    }
}

const WORKLOADS: &[Workload] = &[
    Workload {
        name: "fib(25), recursive",
        aml: "FIB: SUBR(N); IF N LT 2 THEN RETURN(N); RETURN(FIB(N - 1) + FIB(N - 2)); END;\nX = FIB(25);",
        peers: &[(Peer::CPython, "fib.py"), (Peer::Lua, "fib.lua")],
    },
    Workload {
        name: "1e6 x FOR in a subroutine",
        aml: "TOTAL: SUBR(N); S: NEW 0; FOR I = 1 TO N DO S = S + I * 2; RETURN(S); END;\nX = TOTAL(1000000);",
        peers: &[(Peer::CPython, "for.py"), (Peer::Lua, "for.lua")],
    },
    Workload {
        name: "1e6 x aggregate arithmetic",
        aml: "V = <0, 0, 0>;\nI = 0;\nWHILE I LT 1000000 DO BEGIN V = V + <1, 2, 3> * 0.5; I = I + 1; END;",
        peers: &[(Peer::CPython, "loop.py"), (Peer::Lua, "loop.lua")],
    },
    Workload {
        name: "1e5 x DOT(F, <p, EULERROT(a)>)",
        aml: "F = <<0, 0, 0>, EULERROT(<0, 0, 0>)>;\n\
              FOR I = 1 TO 100000 DO F = DOT(F, <<0.001, 0, 0>, EULERROT(<0.01, 0.02, 0.03>)>);",
        peers: &[(Peer::Numpy, "frames.py"), (Peer::Lua, "frames.lua")],
    },
];

fn median(mut samples: Vec<f64>) -> f64 {
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

/// One run of `source`; `register_code` false runs subroutines on the tree-walker.
fn time_aml(source: &str, register_code: bool) -> f64 {
    let mut interp = Interpreter::new();
    interp.set_register_code(register_code);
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

/// One run of workload `index` (`register_code` as for `time_aml`) in a process of its own:
/// this program again, which runs it and prints its seconds.
fn time_aml_apart(index: usize, register_code: bool) -> f64 {
    if std::env::var_os("AML_BENCH_IN_PROCESS").is_some() {
        return time_aml(WORKLOADS[index].aml, register_code);
    }
    let exe = std::env::current_exe().expect("the benchmark's own path");
    let output = Command::new(exe)
        .env("AML_BENCH_CHILD", format!("{index} {register_code}"))
        .output()
        .expect("the benchmark runs itself");
    let seconds = String::from_utf8_lossy(&output.stdout).trim().parse().ok();
    match (output.status.success(), seconds) {
        (true, Some(seconds)) => seconds,
        _ => panic!("a run of {} failed: {}", WORKLOADS[index].name, String::from_utf8_lossy(&output.stderr)),
    }
}

/// Runs a peer's script that prints its own elapsed seconds (so interpreter start-up and
/// imports are not counted, as they are not for AML).
fn time_peer(interpreter: &str, script: &Path) -> Option<f64> {
    let output = Command::new(interpreter).arg(script).output().ok()?;
    if !output.status.success() {
        eprintln!("{} failed: {}", script.display(), String::from_utf8_lossy(&output.stderr));
        return None;
    }
    String::from_utf8_lossy(&output.stdout).trim().parse().ok()
}

fn main() {
    // A run of one workload for the benchmark that started this process (`time_aml_apart`).
    if let Ok(child) = std::env::var("AML_BENCH_CHILD") {
        let (index, register_code) = child.split_once(' ').expect("AML_BENCH_CHILD is 'INDEX REGISTER_CODE'");
        let index: usize = index.parse().expect("a workload's index");
        println!("{}", time_aml(WORKLOADS[index].aml, register_code == "true"));
        return;
    }
    let runs: usize = std::env::var("AML_BENCH_RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(5).max(1);
    let python = std::env::var("AML_BENCH_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let lua = std::env::var("AML_BENCH_LUA").unwrap_or_else(|_| "lua5.4".to_string());
    let benches = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches");
    let version = |program: &str, args: &[&str]| {
        Command::new(program)
            .args(args)
            .output()
            .map(|o| {
                String::from_utf8_lossy(if o.stdout.is_empty() { &o.stderr } else { &o.stdout }).trim().to_string()
            })
            .unwrap_or_else(|_| "not found".to_string())
    };
    let python_version = version(
        &python,
        &[
            "-c",
            "import sys, platform; import numpy; print(platform.python_implementation(), sys.version.split()[0], 'numpy', numpy.__version__)",
        ],
    );
    let lua_version = version(&lua, &["-v"]);
    println!("aml language benchmark: median of {runs} runs; peers {python} ({python_version}), {lua} ({lua_version})");
    println!("{:<34} {:>12} {:>12} {:>10}  peer", "workload", "aml (ms)", "peer (ms)", "speed-up");
    let only = std::env::var("AML_BENCH_ONLY").unwrap_or_default();
    for (index, workload) in WORKLOADS.iter().enumerate().filter(|(_, w)| w.name.contains(only.as_str())) {
        // The tree-walker (a peer: what the register code gains) and the peers run in turn
        // with AML, run by run, so a change of the machine's speed meets them all alike.
        let walk = workload.aml.contains("SUBR") && std::env::var_os("AML_BENCH_NO_TREE").is_none();
        let mut aml = Vec::with_capacity(runs);
        let mut walked = Vec::with_capacity(runs);
        let mut peers: Vec<Vec<f64>> = vec![Vec::with_capacity(runs); workload.peers.len()];
        for _ in 0..runs {
            aml.push(time_aml_apart(index, true));
            if walk {
                walked.push(time_aml_apart(index, false));
            }
            for (times, &(peer, script)) in peers.iter_mut().zip(workload.peers) {
                let (interpreter, dir) = match peer {
                    Peer::CPython | Peer::Numpy => (&python, "python"),
                    Peer::Lua => (&lua, "lua"),
                };
                times.extend(time_peer(interpreter, &benches.join(dir).join(script)));
            }
        }
        let aml = median(aml);
        if walk {
            let walked = median(walked);
            let (name, ms, ratio) = (workload.name, aml * 1e3, walked / aml);
            println!("{name:<34} {ms:>12.1} {:>12.1} {:>10}  tree-walker", walked * 1e3, format!("{ratio:.2}x"));
        }
        for (times, &(peer, _)) in peers.into_iter().zip(workload.peers) {
            let (peer_ms, ratio) = if times.is_empty() {
                ("n/a".to_string(), "n/a".to_string())
            } else {
                let took = median(times);
                (format!("{:.1}", took * 1e3), format!("{:.2}x", took / aml))
            };
            println!("{:<34} {:>12.1} {:>12} {:>10}  {}", workload.name, aml * 1e3, peer_ms, ratio, peer.name());
        }
    }
}
