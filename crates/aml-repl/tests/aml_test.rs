//! `aml test` with the real binary on `aml-test/suite/`: passing tests, a deliberately
//! broken one (its assertion shown with both values and a caret into the source), runtime
//! errors, expected errors, a bad directive; the JUnit report; the traces of failures; the
//! same results serial and parallel, run after run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("aml-test")
}

fn aml_test(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_aml"))
        .arg("test")
        .args(args)
        .env("NO_COLOR", "1")
        .current_dir(dir())
        .output()
        .unwrap_or_else(|e| panic!("cannot run aml: {e}"))
}

/// Wall times (`0.18 s` at the end of a line, `time="0.183"`) replaced by `T`: everything
/// else in the report is the same from run to run.
fn normalize(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let mut line = line.to_string();
        if let Some(body) = line.strip_suffix(" s")
            && let Some(cut) = body.rfind(' ')
            && body[cut + 1..].parse::<f64>().is_ok()
        {
            line = format!("{} T s", &body[..cut]);
        }
        while let Some(start) = line.find("time=\"") {
            let Some(len) = line[start + 6..].find('"') else { break };
            if &line[start + 6..start + 6 + len] == "T" {
                break;
            }
            line.replace_range(start + 6..start + 6 + len, "T");
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

fn golden(name: &str, actual: &str) {
    let mut golden = aml_golden::Golden::new("cargo test -p aml-repl --test aml_test");
    golden.check(&dir().join(name), actual);
    golden.finish(1);
}

fn scratch(name: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("aml-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&path);
    std::fs::create_dir_all(&path).unwrap_or_else(|e| panic!("cannot make {}: {e}", path.display()));
    path
}

#[test]
fn the_suite_reports_failures_with_values_and_source() {
    let tmp = scratch("suite");
    let junit = tmp.join("junit.xml");
    let traces = tmp.join("traces");
    let (junit_arg, traces_arg) = (junit.display().to_string(), traces.display().to_string());
    let run = aml_test(&["suite", "-j", "2", "--junit", &junit_arg, "--trace-failures", &traces_arg]);
    let stdout = String::from_utf8_lossy(&run.stdout).replace(&traces_arg, "TRACES");
    golden("suite.golden", &format!("exit: {:?}\n{}", run.status.code(), normalize(&stdout)));
    assert_eq!(run.status.code(), Some(1), "failures make the status 1");
    // The broken assertion shows both values and points at its line.
    assert!(stdout.contains("one and one: X EQ 3 (left 2, right 3)"), "{stdout}");
    assert!(stdout.contains("6 │   ASSERT(X EQ 3, 'one and one');"), "{stdout}");

    // JUnit XML that parses, with the counts of the run.
    let xml = std::fs::read_to_string(&junit).unwrap_or_else(|e| panic!("no JUnit report: {e}"));
    let doc = roxmltree::Document::parse(&xml).unwrap_or_else(|e| panic!("the JUnit report is not XML: {e}\n{xml}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "testsuites");
    assert_eq!(
        (root.attribute("tests"), root.attribute("failures"), root.attribute("errors")),
        (Some("12"), Some("2"), Some("4"))
    );
    let cases: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("testcase")).collect();
    assert_eq!(cases.len(), 12);
    let failure = cases
        .iter()
        .find(|c| c.attribute("name") == Some("TEST_A_BROKEN_ASSERTION"))
        .and_then(|c| c.children().find(|n| n.has_tag_name("failure")))
        .unwrap_or_else(|| panic!("no failure element for the broken assertion\n{xml}"));
    assert_eq!(failure.attribute("type"), Some("ASSERT"));
    assert!(failure.text().is_some_and(|t| t.contains("ASSERT(X EQ 3, 'one and one');")));
    golden("suite.junit.golden", &normalize(&xml.replace(&traces_arg, "TRACES")));

    // A trace for each test that failed or erred once its world was built; none for passes.
    let mut kept: Vec<String> = std::fs::read_dir(&traces)
        .map(|entries| entries.filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().to_string())).collect())
        .unwrap_or_default();
    kept.sort();
    assert_eq!(
        kept,
        [
            "broken-TEST_AN_EXPECTED_ERROR_THAT_DOES_NOT_COME.mcap",
            "broken-TEST_A_BROKEN_ASSERTION.mcap",
            "broken-TEST_A_RUNTIME_ERROR.mcap",
        ]
    );
    let replay = Command::new(env!("CARGO_BIN_EXE_aml"))
        .args(["replay", "--error"])
        .arg(traces.join("broken-TEST_A_BROKEN_ASSERTION.mcap"))
        .env("NO_COLOR", "1")
        .output()
        .unwrap_or_else(|e| panic!("cannot run aml replay: {e}"));
    let shown = String::from_utf8_lossy(&replay.stdout);
    assert_eq!(replay.status.code(), Some(0), "{shown}");
    assert!(shown.contains("one and one"), "{shown}");
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn serial_and_parallel_runs_give_the_same_report() {
    let serial = aml_test(&["suite", "-j", "1"]);
    let parallel = aml_test(&["suite", "-j", "3"]);
    let again = aml_test(&["suite", "-j", "3"]);
    let text = |o: &Output| {
        normalize(&String::from_utf8_lossy(&o.stdout))
            .replace(" 1 at a time", " N at a time")
            .replace(" 3 at a time", " N at a time")
    };
    assert_eq!(text(&serial), text(&parallel));
    assert_eq!(text(&parallel), text(&again));
    assert_eq!(serial.status.code(), parallel.status.code());
}

#[test]
fn passing_tests_exit_0_and_leave_no_traces() {
    let tmp = scratch("pass");
    let traces = tmp.join("traces");
    let run = aml_test(&["suite/arithmetic.aml", "--trace-failures", &traces.display().to_string()]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert_eq!(run.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("4 passed, 0 failed, 0 errors"), "{stdout}");
    assert_eq!(std::fs::read_dir(&traces).map(|d| d.count()).unwrap_or(99), 0);
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn filters_and_empty_selections() {
    let run = aml_test(&["suite", "-k", "twice"]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("TEST_TWICE_DOUBLES") && !stdout.contains("TEST_A_BROKEN"), "{stdout}");
    // The bad directive is reported whatever the filter.
    assert_eq!(run.status.code(), Some(1), "{stdout}");
    let none = aml_test(&["suite/not_a_test.aml"]);
    assert_eq!(none.status.code(), Some(1), "a file named on the command line without tests is an error");
    let missing = aml_test(&["no-such-dir"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("cannot read no-such-dir"));
}

#[test]
fn ctrl_c_stops_the_running_test_finishes_its_trace_and_starts_no_more() {
    let tmp = scratch("interrupt");
    let traces = tmp.join("traces");
    let child = Command::new(env!("CARGO_BIN_EXE_aml"))
        .args(["test", "slow", "-j", "1", "--trace-failures"])
        .arg(&traces)
        .env("NO_COLOR", "1")
        .current_dir(dir())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run aml: {e}"));
    // Wait until the endless test is running (its trace file exists), then interrupt.
    let trace = traces.join("forever-TEST_RUNS_FOREVER.mcap");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while !trace.exists() && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let status = Command::new("kill").arg("-INT").arg(child.id().to_string()).status();
    assert!(status.is_ok_and(|s| s.success()));
    let output = child.wait_with_output().unwrap_or_else(|e| panic!("aml test: {e}"));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(output.status.code(), Some(130), "{stdout}");
    assert!(stdout.contains("ERROR TEST_RUNS_FOREVER"), "{stdout}");
    assert!(stdout.contains("[INTERRUPT]"), "{stdout}");
    assert!(stdout.contains("not run: aml test was interrupted"), "{stdout}");
    let recorded = aml_sim::trace::TraceFile::open(&trace).unwrap_or_else(|e| panic!("{e}"));
    assert!(recorded.cut_short.is_none(), "the interrupted test's trace is finished");
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn list_shows_every_case_and_runs_nothing() {
    let run = aml_test(&["suite", "--list", "-k", "afresh"]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert_eq!(run.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("  TEST_EVERY_RUN_STARTS_AFRESH [seed=4]"), "{stdout}");
    assert!(stdout.contains("(will be an error: suite/bad_directive.aml:1: unknown directive 'wrold'"), "{stdout}");
    assert!(!stdout.contains("passed"), "nothing ran: {stdout}");
}
