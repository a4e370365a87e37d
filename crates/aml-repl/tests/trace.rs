//! Traces written by the real `aml` binary, read back with our reader and with the mcap
//! crate: every channel of TRACE.md, counts against the tick count, time order, every exit
//! path finishing the file, a killed process losing under 100 ms, and determinism.

use aml_sim::trace::{Channel, Encoding, TraceFile};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aml-trace-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir.join(name)
}

/// Runs `aml run --trace FILE args...` from the repository; returns the exit code and the
/// trace read back.
fn traced(name: &str, args: &[&str]) -> (Option<i32>, TraceFile, PathBuf) {
    let path = scratch(name);
    let output = Command::new(env!("CARGO_BIN_EXE_aml"))
        .current_dir(repo())
        .env("NO_COLOR", "1")
        .arg("run")
        .arg("--trace")
        .arg(&path)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run aml: {e}"));
    let trace = TraceFile::open(&path).unwrap_or_else(|e| {
        panic!(
            "{e}\nstdout:\n{}\nstderr:\n{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        )
    });
    (output.status.code(), trace, path)
}

fn ticks(trace: &TraceFile) -> u64 {
    trace.end_ns / 1_000_000
}

/// What every finished trace must satisfy.
fn check_complete(trace: &TraceFile, what: &str) {
    assert_eq!(trace.cut_short, None, "{what}");
    let count = |topic: &str| trace.counts.get(topic).copied().unwrap_or(0);
    // One state per tick plus the state at the start.
    for topic in Channel::ALL.into_iter().filter(|c| c.per_tick()).map(Channel::topic) {
        assert_eq!(count(topic), ticks(trace) + 1, "{what}: {topic} against {} ticks", ticks(trace));
    }
    for topic in Channel::ALL.into_iter().filter(|c| c.once()).map(Channel::topic) {
        assert_eq!(count(topic), 1, "{what}: {topic}");
    }
    // /tf at 100 Hz, at most, and before events: fewer than a tenth of the ticks and the
    // events, more than none when anything moved.
    let events: u64 = ["/program", "/motion", "/monitor", "/log"].into_iter().map(count).sum();
    assert!(
        count("/tf") <= ticks(trace) / 10 + 1 + events + 1,
        "{what}: {} /tf for {} ticks",
        count("/tf"),
        ticks(trace)
    );
    assert!(trace.joints.windows(2).all(|w| w[0].t_ns + 1_000_000 == w[1].t_ns), "{what}: a tick is missing");
    assert!(trace.program.windows(2).all(|w| w[0].t_ns <= w[1].t_ns), "{what}: program events out of order");
    for key in ["aml_version", "trace_format", "seed", "control_period_s", "command_line", "sources"] {
        assert!(trace.metadata.contains_key(key), "{what}: no metadata {key}");
    }
    assert!(trace.attachments.contains_key("robot.urdf") && trace.attachments.contains_key("world.toml"), "{what}");
}

#[test]
fn the_insertion_trace_has_every_channel() {
    let (code, trace, _) = traced("insert.mcap", &["scripts/insert.aml"]);
    assert_eq!(code, Some(0));
    check_complete(&trace, "insert");
    for topic in Channel::ALL.map(Channel::topic) {
        assert!(trace.counts.get(topic).copied().unwrap_or(0) > 0, "no {topic} messages: {:?}", trace.counts);
    }
    assert_eq!(trace.sources().len(), 1);
    assert!(trace.sources()[0].1.contains("PICK();"));
    assert!(trace.attachments.contains_key("robot.toml"));
    // Statements start and end in pairs; calls and returns too.
    let n = |event: &str| trace.program.iter().filter(|p| p.event == event).count();
    assert_eq!(n("statement_start"), n("statement_end"));
    assert_eq!(n("call"), n("return"));
    assert!(trace.program.iter().any(|p| p.event == "call" && p.subr == "GRASP"));
    // Every move that started ended; the grasp's pinch monitor and the descent's FZ tripped.
    let starts = trace.motions.iter().filter(|m| m.event == "start").count();
    assert_eq!(starts, trace.motions.iter().filter(|m| m.event == "end").count());
    assert!(trace.trips.iter().any(|t| t.sensor == "SLP" || t.sensor == "SRP"), "{:?}", trace.trips);
    assert!(trace.trips.iter().any(|t| t.sensor == "FZ"), "{:?}", trace.trips);
    // The DISPLAY lines, at the statements that printed them.
    let said: Vec<&str> = trace.log.iter().map(|l| l.message.as_str()).collect();
    assert!(said.iter().any(|l| l.starts_with("grasped the bolt on try 1")), "{said:?}");
    assert!(trace.log.iter().all(|l| l.level == 2 && l.file == "scripts/insert.aml" && l.line > 0));
    // Joints and sensors by name, in the robot's order.
    assert_eq!(trace.joint_names, ["JX", "JY", "JZ", "JYAW", "JPITCH", "JROLL", "GRIPPER"]);
    assert_eq!(trace.sensor_names.first().map(String::as_str), Some("SLP"));
}

/// `--tf-rate` sets how often `/tf` has the moving frames: at 1000 Hz every tick the arm
/// moved (the metadata says every 1 tick), at the default 100 Hz a tenth as many; a rate
/// that is not a positive number of Hz is refused before anything runs.
#[test]
fn tf_rate_sets_how_often_tf_is_written() {
    let program = scratch("tf_rate.aml");
    std::fs::write(&program, "DMOVE(<JX, JY>, <3, 2>);\n").unwrap_or_else(|e| panic!("{e}"));
    let program = program.to_string_lossy().into_owned();
    let (code, every_tick, _) = traced("tf_every_tick.mcap", &["--tf-rate", "1000", &program]);
    assert_eq!(code, Some(0));
    let (code, default, _) = traced("tf_default.mcap", &[&program]);
    assert_eq!(code, Some(0));
    let tf = |trace: &TraceFile| trace.counts.get("/tf").copied().unwrap_or(0);
    assert_eq!(every_tick.metadata.get("tf_every_ticks").map(String::as_str), Some("1"));
    assert_eq!(default.metadata.get("tf_every_ticks").map(String::as_str), Some("10"));
    assert!(tf(&every_tick) > 9 * tf(&default) && tf(&default) > 5, "{} against {}", tf(&every_tick), tf(&default));
    for bad in ["0", "-5", "nan", "fast"] {
        let output = Command::new(env!("CARGO_BIN_EXE_aml"))
            .current_dir(repo())
            .args(["run", "--tf-rate", bad, &program])
            .output()
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(output.status.code(), Some(2), "--tf-rate {bad}");
        assert!(String::from_utf8_lossy(&output.stderr).contains("--tf-rate"), "--tf-rate {bad}: {output:?}");
    }
    // A replay serves the trace's own.
    let output = Command::new(env!("CARGO_BIN_EXE_aml"))
        .current_dir(repo())
        .args(["replay", "--tf-rate", "10", "x.mcap"])
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--tf-rate go with aml run"), "{output:?}");
}

#[test]
fn every_exit_path_finishes_the_trace() {
    let error_line = |trace: &TraceFile| trace.log.last().filter(|l| l.level == 4).map(|l| l.message.clone());
    let cases: [(&str, Vec<&str>, i32, &str); 6] = [
        ("abort.mcap", vec!["--world", "tests/worlds/no_bolt.toml", "scripts/insert.aml"], 1, "no bolt in the feeder"),
        ("error.mcap", vec!["crates/aml-repl/tests/trace/stops_on_error.aml"], 3, "division by zero"),
        ("collision.mcap", vec!["crates/aml-repl/tests/trace/collides.aml"], 3, "COLLISION"),
        ("limit.mcap", vec!["crates/aml-repl/tests/trace/refused.aml"], 3, "LIMIT"),
        ("timeout.mcap", vec!["--max-time", "0.5", "crates/aml-repl/tests/trace/runs_forever.aml"], 4, "TIMEOUT"),
        (
            "syntax.mcap",
            vec!["crates/aml-repl/tests/trace/does_not_parse.aml"],
            2,
            "syntax errors in crates/aml-repl/tests/trace/does_not_parse.aml: nothing of it ran\n[SYNTAX]",
        ),
    ];
    for (name, args, status, says) in cases {
        let (code, trace, _) = traced(name, &args);
        assert_eq!(code, Some(status), "{name}");
        check_complete(&trace, name);
        let last = error_line(&trace)
            .unwrap_or_else(|| panic!("{name}: the trace does not end with the error: {:?}", trace.log.last()));
        assert!(last.contains(says), "{name}: {last}");
    }
    let (_, collision, _) = traced("collision2.mcap", &["crates/aml-repl/tests/trace/collides.aml"]);
    assert!(collision.motions.iter().any(|m| m.reason.as_deref() == Some("collision")), "{:?}", collision.motions);
    let (_, limit, _) = traced("limit2.mcap", &["crates/aml-repl/tests/trace/refused.aml"]);
    assert!(limit.motions.iter().any(|m| m.event == "refused" && m.reason.as_deref() == Some("limit")));
    // The uncaught error in its parts: in /program, and from `aml replay --json --error`.
    let (_, errored, path) = traced("error2.mcap", &["crates/aml-repl/tests/trace/stops_on_error.aml"]);
    let event = errored.program.iter().rev().find(|s| s.event == "error").unwrap_or_else(|| panic!("no error event"));
    assert_eq!((event.kind.as_deref(), event.line, event.column), (Some("ARITH"), 4, 5), "{event:?}");
    assert_eq!(event.file, "crates/aml-repl/tests/trace/stops_on_error.aml");
    let (code, json, _) = replay(&[&path.display().to_string(), "--json", "--error"], "");
    assert_eq!(code, Some(0), "{json}");
    let value: serde_json::Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"));
    let detail = &value["error_detail"];
    assert_eq!(detail["kind"], "ARITH", "{json}");
    assert!(detail["message"].as_str().is_some_and(|m| m.contains("division by zero")), "{json}");
    assert_eq!((detail["line"].as_u64(), detail["column"].as_u64()), (Some(4), Some(5)), "{json}");
    assert_eq!(
        (detail["subr"].as_str(), detail["stack"].as_array().map(Vec::len)),
        (Some("<top level>"), Some(0)),
        "{json}"
    );
    assert!(value["error"].as_str().is_some_and(|e| e.contains("[ARITH]")), "{json}");
}

/// Starts `runs_forever.aml` traced to `path`, with its standard output to read.
fn run_forever(path: &Path) -> (std::process::Child, std::process::ChildStdout) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_aml"))
        .current_dir(repo())
        .args(["run", "--trace"])
        .arg(path)
        .arg("crates/aml-repl/tests/trace/runs_forever.aml")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run aml: {e}"));
    let stdout = child.stdout.take().unwrap_or_else(|| panic!("no stdout"));
    (child, stdout)
}

/// Starts `runs_forever.aml` traced, waits until it has printed a time past `after` seconds,
/// then sends `signal`; returns the last time it printed, its exit code and the trace path.
fn stop_midway(name: &str, signal: &str, after: f64) -> (f64, Option<i32>, PathBuf) {
    let path = scratch(name);
    let (mut child, stdout) = run_forever(&path);
    let mut printed = 0.0;
    let started = Instant::now();
    for line in BufReader::new(stdout).lines() {
        let line = line.unwrap_or_default();
        printed = line.trim_start_matches('t').trim().parse().unwrap_or(printed);
        if printed >= after || started.elapsed() > Duration::from_secs(60) {
            break;
        }
    }
    let _ = Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status();
    let code = child.wait().map(|s| s.code()).unwrap_or(None);
    (printed, code, path)
}

#[test]
fn ctrl_c_finishes_the_trace() {
    let (printed, code, path) = stop_midway("interrupted.mcap", "INT", 2.0);
    assert_eq!(code, Some(130));
    let trace = TraceFile::open(&path).unwrap_or_else(|e| panic!("{e}"));
    check_complete(&trace, "Ctrl-C");
    assert!(trace.end_ns as f64 * 1e-9 >= printed);
    assert!(
        trace.log.last().is_some_and(|l| l.level == 4 && l.message.contains("INTERRUPT")),
        "{:?}",
        trace.log.last()
    );
}

/// SIGTERM (what CI systems and `timeout` send first) and SIGHUP (a closed terminal) finish
/// the trace as Ctrl-C does, with the status a shell gives a process the signal ended: 143
/// and 129. Before, SIGTERM killed the run with its trace unfinished.
#[test]
fn sigterm_and_sighup_finish_the_trace() {
    for (signal, status) in [("TERM", 143), ("HUP", 129)] {
        let (printed, code, path) = stop_midway(&format!("{signal}.mcap"), signal, 1.0);
        assert_eq!(code, Some(status), "SIG{signal}");
        let trace = TraceFile::open(&path).unwrap_or_else(|e| panic!("{e}"));
        check_complete(&trace, &format!("SIG{signal}"));
        assert!(trace.end_ns as f64 * 1e-9 >= printed);
        assert!(
            trace.log.last().is_some_and(|l| l.message.contains("the process was told to end")),
            "SIG{signal}: {:?}",
            trace.log.last()
        );
    }
}

/// Two runs asked to write one trace path at once: the second is refused (exit 2, nothing
/// written) while the first still writes, so the path holds one whole trace. Before, both
/// exited 0 and left a corrupt file.
#[test]
fn a_second_run_cannot_write_a_trace_another_is_writing() {
    let path = scratch("shared.mcap");
    let (mut first, stdout) = run_forever(&path);
    // Once it prints, its trace is open.
    let mut lines = BufReader::new(stdout).lines();
    let _ = lines.next();
    let second = Command::new(env!("CARGO_BIN_EXE_aml"))
        .current_dir(repo())
        .args(["run", "--trace"])
        .arg(&path)
        .arg("scripts/frames.aml")
        .output()
        .unwrap_or_else(|e| panic!("cannot run aml: {e}"));
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("another run is writing a trace to it now"), "{stderr}");
    let _ = Command::new("kill").arg("-TERM").arg(first.id().to_string()).status();
    drop(lines);
    assert_eq!(first.wait().map(|s| s.code()).unwrap_or(None), Some(143));
    let trace = TraceFile::open(&path).unwrap_or_else(|e| panic!("{e}"));
    check_complete(&trace, "the first run's trace");
    assert!(trace.metadata.get("sources").is_some_and(|s| s.contains("runs_forever.aml")));
}

/// A run killed outright (SIGKILL) keeps all but the last 100 ms of simulated time
/// (`MAX_LOSS_NS`), however far the writer had fallen behind: the arm moves in free space,
/// whose ticks are quicker than the writer's, and is killed where it stands still in a known
/// place (`killed_at.aml`: blocked printing to a pipe nobody reads, at the simulated time it
/// printed first). Before, such a run lost up to 1.9 s.
#[test]
fn a_killed_run_loses_under_100_ms() {
    for (k, kill_at) in [2.0, 3.5].into_iter().enumerate() {
        let path = scratch(&format!("killed{k}.mcap"));
        let when = scratch(&format!("kill_at{k}.aml"));
        std::fs::write(&when, format!("KILL_AT = {kill_at};\n")).unwrap_or_else(|e| panic!("{e}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_aml"))
            .current_dir(repo())
            .args(["run", "--trace"])
            .arg(&path)
            .arg(&when)
            .arg("crates/aml-repl/tests/trace/killed_at.aml")
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot run aml: {e}"));
        let mut stdout = child.stdout.take().unwrap_or_else(|| panic!("no stdout"));
        let mut head = [0u8; 40];
        stdout.read_exact(&mut head).unwrap_or_else(|e| panic!("{e}"));
        let _ = Command::new("kill").arg("-KILL").arg(child.id().to_string()).status();
        assert_eq!(child.wait().map(|s| s.code()).unwrap_or(Some(0)), None, "killed by a signal");
        let head = String::from_utf8_lossy(&head);
        let killed: f64 = head
            .trim_start_matches("at")
            .split_whitespace()
            .next()
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("no time in {head:?}"));
        let trace = TraceFile::open(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(trace.cut_short.is_some(), "the reader should say the trace was cut short");
        let recovered = trace.joints.last().map_or(0.0, |j| j.t_ns as f64 * 1e-9);
        assert!(killed >= kill_at && killed - recovered < 0.1, "killed at {killed} s, the trace ends at {recovered} s");
        assert!(trace.joints.windows(2).all(|w| w[0].t_ns + 1_000_000 == w[1].t_ns));
        // The standard reader (the mcap crate) reads the same messages, without a summary.
        let bytes = std::fs::read(&path).unwrap_or_default();
        let read = mcap::MessageStream::new(&bytes).map(|s| s.take_while(Result::is_ok).count()).unwrap_or(0);
        let counted: u64 = trace.counts.values().sum();
        assert_eq!(read as u64, counted);
    }
}

/// Every message of a trace: topic, log time, bytes.
fn messages(path: &Path) -> Vec<(String, u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap_or_default();
    mcap::MessageStream::new(&bytes)
        .unwrap_or_else(|e| panic!("{e}"))
        .map(|m| m.unwrap_or_else(|e| panic!("{e}")))
        .map(|m| (m.channel.topic.clone(), m.log_time, m.data.into_owned()))
        .collect()
}

/// A run traced in protobuf (the default) and in JSON reads back the same, and the protobuf
/// trace is the smaller (by a tenth here); each says its encoding in its channels and metadata.
#[test]
fn both_encodings_record_the_same_run() {
    let (code, proto, proto_path) = traced("encoding-protobuf.mcap", &["scripts/insert.aml"]);
    assert_eq!(code, Some(0));
    let (code, json, json_path) = traced("encoding-json.mcap", &["--trace-encoding", "json", "scripts/insert.aml"]);
    assert_eq!(code, Some(0));
    assert_eq!((proto.encoding, json.encoding), (Encoding::Protobuf, Encoding::Json));
    assert_eq!(proto.metadata.get("message_encoding").map(String::as_str), Some("protobuf"));
    assert_eq!(
        (proto.joint_names.clone(), proto.sensor_names.clone()),
        (json.joint_names.clone(), json.sensor_names.clone())
    );
    fn same<T: PartialEq + std::fmt::Debug>(what: &str, a: &[T], b: &[T]) {
        assert_eq!(a.len(), b.len(), "{what}");
        if let Some((x, y)) = a.iter().zip(b).find(|(x, y)| x != y) {
            panic!("{what} differ:\n{x:?}\n{y:?}");
        }
    }
    same("joints", &proto.joints, &json.joints);
    same("sensors", &proto.sensors, &json.sensors);
    same("program", &proto.program, &json.program);
    same("motions", &proto.motions, &json.motions);
    same("trips", &proto.trips, &json.trips);
    same("log", &proto.log, &json.log);
    assert_eq!((proto.counts.clone(), proto.end_ns), (json.counts.clone(), json.end_ns));
    assert!(!proto.motions.is_empty() && !proto.log.is_empty());
    let size = |path: &Path| std::fs::metadata(path).map_or(0, |m| m.len());
    assert!(size(&proto_path) < size(&json_path), "{} against {}", size(&proto_path), size(&json_path));
    let bytes = std::fs::read(&proto_path).unwrap_or_default();
    let summary = mcap::Summary::read(&bytes).ok().flatten().unwrap_or_else(|| panic!("no summary"));
    for channel in summary.channels.values() {
        let expected = if channel.topic == "/robot_description" { "json" } else { "protobuf" };
        assert_eq!(channel.message_encoding, expected, "{}", channel.topic);
        let schema = channel.schema.as_ref().map_or("", |s| s.encoding.as_str());
        assert_eq!(schema, if expected == "json" { "jsonschema" } else { "protobuf" }, "{}", channel.topic);
    }
}

#[test]
fn two_runs_give_identical_messages() {
    let (_, _, first) = traced("same1.mcap", &["scripts/insert.aml"]);
    let (_, _, second) = traced("same2.mcap", &["scripts/insert.aml"]);
    let (a, b) = (messages(&first), messages(&second));
    assert_eq!(a.len(), b.len());
    assert!(a == b, "the two traces' messages differ");
}

/// A concurrent program is as deterministic as a sequential one: two traced runs of a
/// COBEGIN give the same messages, and `/program` says which branch ran each statement.
#[test]
fn cobegin_runs_are_identical_and_record_their_branches() {
    let program = scratch("cobegin.aml");
    let source = "EVENT('OPEN');\nCOBEGIN\n  BEGIN MOVE(GRIPPER, 2.5); SIGNAL('OPEN'); END;\n  BEGIN MOVE(<JX, JY>, <25, 20>); WAIT('OPEN'); MOVE(JZ, 9); END;\nCOEND;\nMOVE(JX, 20);\n";
    std::fs::write(&program, source).unwrap_or_else(|e| panic!("{e}"));
    let file = program.to_string_lossy().into_owned();
    let (code, trace, first) = traced("cobegin1.mcap", &[&file]);
    assert_eq!(code, Some(0));
    let (_, _, second) = traced("cobegin2.mcap", &[&file]);
    assert!(messages(&first) == messages(&second), "the two traces' messages differ");
    let starts: Vec<(u32, &str)> =
        trace.program.iter().filter(|s| s.event == "statement_start").map(|s| (s.branch, s.text.as_str())).collect();
    assert_eq!(
        starts,
        [
            (0, "EVENT('OPEN');"),
            (0, starts[1].1),
            (1, "BEGIN MOVE(GRIPPER, 2.5); SIGNAL('OPEN'); END;"),
            (1, "MOVE(GRIPPER, 2.5);"),
            (2, "BEGIN MOVE(<JX, JY>, <25, 20>); WAIT('OPEN'); MOVE(JZ, 9); END;"),
            (2, "MOVE(<JX, JY>, <25, 20>);"),
            (1, "SIGNAL('OPEN');"),
            (2, "WAIT('OPEN');"),
            (2, "MOVE(JZ, 9);"),
            (0, "MOVE(JX, 20);"),
        ]
    );
    // Both moves of the branches ran at once: the second started before the first ended.
    let motion: Vec<(&str, u64)> = trace.motions.iter().map(|m| (m.event.as_str(), m.t_ns)).collect();
    assert_eq!(motion.iter().filter(|(e, _)| *e == "start").count(), 4, "{motion:?}");
    assert!(motion[1].0 == "start" && motion[1].1 == motion[0].1, "{motion:?}");
}

/// Table 9.7 (AL) traced: two runs give the same messages; the trace holds the AL source, and
/// its `/program` records the AL statements at their lines as written, with the AL
/// runtime's own statements beneath them; the grasp's pinch monitor tripped.
#[test]
fn an_al_run_records_its_al_lines() {
    let args = ["--world", "robots/al_insertion.toml", "scripts/table_9_7.al"];
    let (code, trace, first) = traced("table_9_7_1.mcap", &args);
    assert_eq!(code, Some(0));
    check_complete(&trace, "table 9.7");
    let (_, _, second) = traced("table_9_7_2.mcap", &args);
    assert!(messages(&first) == messages(&second), "the two traces' messages differ");
    assert!(
        trace.sources().iter().any(|(name, text)| name == "scripts/table_9_7.al" && text.contains("BEGIN insertion"))
    );
    let al: Vec<(u32, &str)> = trace
        .program
        .iter()
        .filter(|p| p.event == "statement_start" && p.file == "scripts/table_9_7.al")
        .map(|p| (p.line, p.text.as_str()))
        .collect();
    assert_eq!(al.first(), Some(&(1, al[0].1)), "{al:?}");
    assert!(al.contains(&(4, "bolt_diameter ← 0.5*inches")), "{al:?}");
    assert!(al.contains(&(32, "CLOSE bhand TO 0.9*bolt_diameter")), "{al:?}");
    assert!(al.iter().any(|(line, text)| *line == 57 && text.starts_with("MOVE barm TO beam_bore DIRECTLY")), "{al:?}");
    // The runtime's statements run inside the AL statements, deeper.
    assert!(trace.program.iter().any(|p| p.file == "<AL runtime>" && p.depth >= 1 && p.subr == "AL_MOVE"));
    assert!(trace.trips.iter().any(|t| t.sensor == "SLP" || t.sensor == "SRP"), "{:?}", trace.trips);
}

/// The two-arm hand-over (scripts/handover.aml on robots/dual): two traced runs give the same
/// messages; the trace has both arms' joints and sensors, moves of both arms overlap, and
/// the statements of the two branches interleave.
#[test]
fn handover_runs_are_identical_and_record_both_arms() {
    let args = ["--robot", "robots/dual/dual.toml", "--world", "robots/dual/workcell.toml", "scripts/handover.aml"];
    let (code, trace, first) = traced("handover1.mcap", &args);
    assert_eq!(code, Some(0));
    let (_, _, second) = traced("handover2.mcap", &args);
    assert!(messages(&first) == messages(&second), "the two traces' messages differ");
    assert_eq!(trace.joint_names.len(), 14);
    assert_eq!(trace.joint_names[7], "JX2");
    assert!(trace.sensor_names.iter().any(|s| s == "FZ2"));
    let last = trace.joints.last().map(|j| j.position.clone()).unwrap_or_default();
    assert!(last.len() == 14 && last[7] > 25.0, "arm 2 ended over the beam: {last:?}");
    // A move of arm 1 (JX) and one of arm 2 (JX2) running at the same time.
    let mut running: Vec<(u32, bool)> = Vec::new();
    let mut overlapped = false;
    for motion in &trace.motions {
        let arm2 = motion.joints.iter().any(|j| j.ends_with('2'));
        match motion.event.as_str() {
            "start" => {
                overlapped |= running.iter().any(|&(_, other)| other != arm2);
                running.push((motion.number, arm2));
            }
            "end" => running.retain(|&(n, _)| n != motion.number),
            _ => {}
        }
    }
    assert!(overlapped, "the arms never moved at once");
    let branches: Vec<u32> = trace.program.iter().map(|s| s.branch).collect();
    let switches = branches.windows(2).filter(|w| w[0] != w[1] && w[0] != 0 && w[1] != 0).count();
    assert!(switches >= 4, "the branches interleaved {switches} times");
}

/// Runs `aml replay args...` with `input` on standard input.
fn replay(args: &[&str], input: &str) -> (Option<i32>, String, String) {
    aml_with_input(&[&["replay"], args].concat(), input)
}

/// Runs `aml args...` in the repository with `input` on standard input.
fn aml_with_input(args: &[&str], input: &str) -> (Option<i32>, String, String) {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_aml"))
        .current_dir(repo())
        .env("NO_COLOR", "1")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run aml: {e}"));
    if let Some(mut stdin) = child.stdin.take() {
        let _ = stdin.write_all(input.as_bytes());
    }
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn replay_answers_where_the_arm_was_when_the_monitor_tripped() {
    let (_, trace, path) = traced("replay.mcap", &["scripts/insert.aml"]);
    let file = path.to_string_lossy().into_owned();
    // One command: the trip of the guarded descent onto the beam (the second trip).
    let (code, text, _) = replay(&[&file, "--trip", "2"], "");
    assert_eq!(code, Some(0));
    assert!(text.starts_with("monitor trip 2 of 2: FZ read"), "{text}");
    assert!(text.contains("scripts/insert.aml:62:3  depth 1 in INSERT"), "{text}");
    assert!(text.contains("MOVE(ARM, target, <0.5, 40, 40>, feel);") && text.contains("JZ 8.04"), "{text}");
    // The same as JSON, with the positions the monitor recorded at the trip.
    let (code, json, _) = replay(&[&file, "--json", "--trip", "2"], "");
    assert_eq!(code, Some(0));
    let value: serde_json::Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"));
    assert_eq!(value["trip"]["sensor"], "FZ");
    assert_eq!(value["statement"]["line"], 62);
    let jz = value["joints"]["JZ"].as_f64().unwrap_or(f64::NAN);
    assert!((jz - trace.trips[1].positions[2]).abs() < 1e-12, "{json}");
    assert!(value["sensors"]["FZ"].as_f64().is_some_and(|fz| fz > 8.0), "{json}");
    // Stepping forward and back, jumping by time and line, from standard input.
    let (code, text, err) = replay(&[&file], "n 2\np\ntime 10.6\nline 62\nbogus\n");
    assert_eq!(code, Some(3), "an unknown command makes a scripted replay fail");
    assert!(text.starts_with("trace of scripts/insert.aml on rs1 in RS-1 workcell"), "{text}");
    assert!(text.contains("statement 3 of") && text.contains("statement 2 of"), "{text}");
    assert!(text.contains("t = 10.600 s"), "{text}");
    assert!(err.contains("unknown command 'bogus'"), "{err}");
    // The summary as JSON.
    let (_, json, _) = replay(&[&file, "--json"], "");
    let summary: serde_json::Value =
        serde_json::from_str(json.lines().next().unwrap_or("")).unwrap_or_else(|e| panic!("{e}: {json}"));
    assert_eq!(summary["ticks"], trace.joints.len() - 1);
    assert_eq!(summary["monitor_trips"].as_array().map(Vec::len), Some(2));
    assert_eq!(summary["cut_short"], serde_json::Value::Null);
}

#[test]
fn replay_works_on_a_copy_with_nothing_else_present() {
    let (_, _, path) = traced("copied.mcap", &["--world", "tests/worlds/no_bolt.toml", "scripts/insert.aml"]);
    let elsewhere = std::env::temp_dir().join(format!("aml-replay-elsewhere-{}", std::process::id()));
    std::fs::create_dir_all(&elsewhere).unwrap_or_else(|e| panic!("{e}"));
    std::fs::copy(&path, elsewhere.join("t.mcap")).unwrap_or_else(|e| panic!("{e}"));
    let out = Command::new(env!("CARGO_BIN_EXE_aml"))
        .current_dir(&elsewhere)
        .args(["replay", "t.mcap", "--error"])
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.contains("no bolt in the feeder") && text.contains("ABORT('no bolt in the feeder');"), "{text}");
    let out = Command::new(env!("CARGO_BIN_EXE_aml"))
        .current_dir(&elsewhere)
        .args(["replay", "t.mcap", "--line", "50"])
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("scripts/insert.aml:50:3"));
}

#[test]
fn replay_refuses_bad_files_and_says_when_a_trace_was_cut_short() {
    let not_a_trace = repo().join("scripts/insert.aml");
    let (code, _, err) = replay(&[&not_a_trace.to_string_lossy()], "");
    assert_eq!(code, Some(2));
    assert!(err.contains("is not an MCAP file"), "{err}");
    let (code, _, err) = replay(&["/no/such/trace.mcap"], "");
    assert_eq!(code, Some(2));
    assert!(err.contains("cannot read"), "{err}");
    let (_, _, path) = stop_midway("cut.mcap", "KILL", 1.0);
    let (code, text, _) = replay(&[&path.to_string_lossy()], "");
    assert_eq!(code, Some(0));
    assert!(text.contains("CUT SHORT"), "{text}");
}

#[test]
fn plot_draws_a_png_and_names_unknown_channels() {
    let (_, _, path) = traced("plot.mcap", &["scripts/insert.aml"]);
    let trace = path.to_string_lossy().into_owned();
    let png = scratch("plot.png");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_aml"))
            .current_dir(repo())
            .arg("plot")
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let out = run(&[&trace, "--out", &png.to_string_lossy()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("JZ") && said.contains("FZ"),
        "the defaults plot the joints that moved and the forces: {said}"
    );
    let bytes = std::fs::read(&png).unwrap_or_default();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    // PNG header: width and height, big-endian, at bytes 16..24.
    let width = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
    assert_eq!(width, 1400);
    let out = run(&[&trace, "--out", &png.to_string_lossy(), "-c", "fz", "-c", "JZ", "--from", "4", "--to", "11"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let out = run(&[&trace, "--out", &png.to_string_lossy(), "-c", "FQ"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no channel 'FQ'") && err.contains("FZ"), "{err}");
    let out = run(&["scripts/insert.aml", "--out", &png.to_string_lossy()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not an MCAP file"));
}

/// A session recorded at the REPL (here piped) replays under a name of its own, with counts
/// in the singular where there is one of a thing; replay and plot refuse the options of a cell.
#[test]
fn a_repl_session_replays_by_name_and_cell_options_are_refused() {
    let path = scratch("repl-session.mcap");
    let (code, _, err) = aml_with_input(&[], &format!(":trace {}\nMOVE(JZ, 18);\n:trace off\n", path.display()));
    assert_eq!(code, Some(0), "{err}");
    let file = path.display().to_string();
    let (code, text, _) = replay(&[&file], "");
    assert_eq!(code, Some(0), "{text}");
    assert!(text.starts_with("trace of a session of <stdin> on rs1 in RS-1 workcell"), "{text}");
    assert!(text.contains(", 1 statement, 1 move\n"), "{text}");
    for args in [vec!["replay", "--seed", "3", &file], vec!["plot", &file, "--out", "x.png", "--world", "w.toml"]] {
        let (code, _, err) = aml_with_input(&args, "");
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains("takes no --") && err.contains("the trace holds the robot, world and seed"), "{err}");
    }
}

/// Affixed frames hang from their object or link on `/tf_static`: the world's from the start,
/// one affixed during the run from when it was affixed.
#[test]
fn affixed_frames_are_on_tf_static() {
    // Read as JSON here; the protobuf trace is the same (`both_encodings_record_the_same_run`).
    let (code, _, path) =
        traced("affixes.mcap", &["--trace-encoding", "json", "crates/aml-repl/tests/trace/affixes.aml"]);
    assert_eq!(code, Some(0));
    let statics: Vec<(u64, serde_json::Value)> = messages(&path)
        .into_iter()
        .filter(|(topic, _, _)| topic == "/tf_static")
        .map(|(_, t, data)| (t, serde_json::from_slice(&data).unwrap_or_else(|e| panic!("{e}"))))
        .collect();
    let find = |message: &serde_json::Value, child: &str| {
        message["transforms"].as_array().and_then(|ts| ts.iter().find(|t| t["child_frame_id"] == child).cloned())
    };
    assert_eq!(statics.len(), 2, "{statics:?}");
    let bore = find(&statics[0].1, "beam_bore").unwrap_or_else(|| panic!("no beam_bore in {:?}", statics[0]));
    assert_eq!(bore["parent_frame_id"], "beam");
    // <0, 2, 3> in, in the beam's frame.
    assert!((bore["translation"]["y"].as_f64().unwrap_or(0.0) - 2.0 * 0.0254).abs() < 1e-9, "{bore}");
    assert_eq!(find(&statics[0].1, "bolt_tip").map(|t| t["parent_frame_id"].clone()), Some("bolt".into()));
    let (at, probe) = (&statics[1].0, find(&statics[1].1, "probe").unwrap_or_else(|| panic!("{:?}", statics[1])));
    assert_eq!(probe["parent_frame_id"], "tool");
    assert!((probe["translation"]["z"].as_f64().unwrap_or(0.0) - 2.0 * 0.0254).abs() < 1e-9);
    assert_eq!(*at, 500_000_000, "affixed 0.5 s in");
}
