//! `aml sweep` with the real binary: rows as CSV and JSON in the order of the runs, the
//! success rates, a failing or hanging run as a row, serial and pooled runs giving the same
//! rows, and bad options refused (exit 2).

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("..")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aml-sweep-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir.join(name)
}

fn sweep(args: &[&str]) -> (Option<i32>, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_aml"))
        .current_dir(repo())
        .env("NO_COLOR", "1")
        .arg("sweep")
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run aml: {e}"));
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (output.status.code(), text(&output.stdout), text(&output.stderr))
}

/// The rows without their wall times (the one column that differs between runs).
fn rows_of(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut rows: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    for row in &mut rows {
        row.as_object_mut().map(|r| r.remove("wall_time"));
    }
    rows
}

#[test]
fn rows_and_rates_the_same_serial_or_pooled() {
    let (pooled, serial) = (scratch("pooled.json"), scratch("serial.json"));
    let args =
        ["tests/sweep/reach.aml", "--jitter", "feeder", "0.3", "12", "--seeds", "0..1", "--metric", "z=QPOSITION(JZ)"];
    let (code, out, err) = sweep(&[&args[..], &["-j", "2", "--out", pooled.to_str().unwrap_or("")]].concat());
    assert_eq!(code, Some(0), "{err}");
    let (code, again, err) =
        sweep(&[&args[..], &["--backend", "serial", "--out", serial.to_str().unwrap_or("")]].concat());
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(out, again);
    let rows = rows_of(&pooled);
    assert_eq!(rows, rows_of(&serial));
    assert_eq!(rows.len(), 24);
    assert!(rows.iter().enumerate().all(|(i, r)| r["run"] == i), "in the order of the runs");
    let ok = rows.iter().filter(|r| r["outcome"] == "ok").count();
    assert!(out.starts_with(&format!("{ok} of 24 runs ok (")), "{out}");
    assert!(out.contains(&format!("{} abort", 24 - ok)) && out.contains("by jitter distance (in):"), "{out}");
    for row in &rows {
        let distance = row["dx"].as_f64().unwrap_or(0.0).hypot(row["dy"].as_f64().unwrap_or(0.0));
        let expected = if distance > 0.2 { "abort" } else { "ok" };
        assert_eq!(row["outcome"], expected, "{row}");
        assert!((row["offset"].as_f64().unwrap_or(-1.0) - distance).abs() < 1e-5, "{row}");
        let z = row["z"].as_f64().unwrap_or(0.0);
        assert_eq!((z - 18.0).abs() < 1e-6, expected == "ok", "{row}");
    }
}

#[test]
fn csv_rows_and_runs_that_fail_or_hang() {
    let program = scratch("loop.aml");
    std::fs::write(&program, "RESULT('started', <1, 'a'>);\nWHILE 1 DO X = 1;\n").unwrap_or_else(|e| panic!("{e}"));
    let csv = scratch("rows.csv");
    let kept = scratch("kept");
    let args = [
        program.to_str().unwrap_or(""),
        "--seeds",
        "3,5",
        "--timeout",
        "0.3",
        "--out",
        csv.to_str().unwrap_or(""),
        "--trace-failures",
        kept.to_str().unwrap_or(""),
    ];
    let (code, out, err) = sweep(&args);
    assert_eq!(code, Some(0), "a hanging run is a row, not a failed sweep: {err}");
    assert!(out.starts_with("0 of 2 runs ok (0.0 %); 2 timeout"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "run,world,seed,jitter,dx,dy,outcome,kind,message,sim_time,wall_time,trace,started");
    assert_eq!(lines.len(), 3);
    assert!(lines[1].starts_with("0,workcell,3,,0.0,0.0,timeout,TIMEOUT,the run passed its time limit"), "{text}");
    assert!(lines[2].starts_with("1,workcell,5,"), "{text}");
    assert!(lines[1].ends_with(",\"<1, 'a'>\""), "{text}");
    assert!(kept.join("run-00000.mcap").exists() && kept.join("run-00001.mcap").exists());
}

#[test]
fn bad_options_are_refused() {
    for (args, says) in [
        (vec!["tests/sweep/reach.aml", "--backend", "gpu"], "--backend is serial, process or ray"),
        (vec!["tests/sweep/reach.aml", "--jitter", "feeder", "x", "3"], "'x' is not a distance"),
        (vec!["tests/sweep/reach.aml", "--jitter", "feeder", "0.1", "0"], "a count of 1 or more"),
        (vec!["tests/sweep/reach.aml", "--seeds", "a..b"], "not a range of seeds"),
        (vec!["tests/sweep/reach.aml", "--out", "rows.txt"], "--out is a .csv, .json or .parquet"),
        (vec!["tests/sweep/reach.aml", "--timeout", "0"], "--timeout is a number of seconds above 0"),
        (vec!["no/such.aml"], "cannot read the program no/such.aml"),
        (vec!["tests/sweep/reach.aml", "-j", "0"], "--workers is 1 or more"),
        (vec!["tests/sweep/reach.aml", "--metric", "z"], "--metric is NAME=AML expression"),
    ] {
        let (code, _, err) = sweep(&args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    let (code, out, err) = sweep(&["tests/sweep/reach.aml", "--worlds", "workcell,tests/worlds/no_such.toml"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.starts_with("1 of 2 runs ok (50.0 %); 1 error") && out.contains("by world:"), "{out}");
}
