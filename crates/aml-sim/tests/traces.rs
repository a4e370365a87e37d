//! Traces at the library level: a panic inside a run still leaves a finished file, and
//! every kind of bad trace file is a clear error (or a trace marked cut short), never a
//! panic: not MCAP, truncated anywhere, damaged bytes, a newer format, not an aml trace.

use aml_core::eval::DiscardOutput;
use aml_sim::session::Role;
use aml_sim::trace::{TraceError, TraceFile, TraceInfo};
use aml_sim::{RobotModel, Session, SimOptions, SimRobot, World};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aml-sim-traces-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir.join(name)
}

fn robot() -> SimRobot {
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    SimRobot::new(&model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// A short traced run: a few moves, a display.
fn record(path: &Path) {
    let robot = robot();
    let program = "MOVE(JZ, 18); DISPLAY('down'); MOVE(<JX, JY>, <10, 10>); DELAY(0.2);";
    let info = TraceInfo { sources: vec![("p.aml".into(), program.into())], ..TraceInfo::default() };
    let mut session = Session::new(robot, Box::new(DiscardOutput)).unwrap_or_else(|e| panic!("{e}"));
    session.start_trace(path, &info).unwrap_or_else(|e| panic!("{e}"));
    let unit = session.compile("p.aml", program, Role::Program).unwrap_or_else(|e| panic!("{e:?}"));
    session.run(&unit).unwrap_or_else(|e| panic!("{e:?}"));
    let summary = session.finish_trace().unwrap_or_else(|| panic!("no trace")).unwrap_or_else(|e| panic!("{e}"));
    assert!(summary.messages > 0);
}

#[test]
fn a_panic_inside_a_run_still_finishes_the_trace() {
    let path = scratch("panic.mcap");
    let result = std::panic::catch_unwind(|| {
        let robot = robot();
        aml_sim::trace::start(&mut robot.lock(), &path, &TraceInfo::default()).unwrap_or_else(|e| panic!("{e}"));
        let stop = aml_core::robot::StopFlag::default();
        robot.lock().delay(0.3, &stop).unwrap_or_else(|e| panic!("{e}"));
        let _held = robot.lock();
        panic!("a bug in the middle of a run");
    });
    assert!(result.is_err());
    let trace = TraceFile::open(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(trace.cut_short, None, "the summary was written as the simulation unwound");
    assert_eq!(trace.joints.len(), 301);
}

#[test]
fn bad_trace_files_are_clear_errors_never_panics() {
    let path = scratch("good.mcap");
    record(&path);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{e}"));
    let good = TraceFile::from_bytes(&bytes, "good.mcap").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(good.cut_short, None);

    // Not MCAP at all.
    let not = TraceFile::from_bytes(b"MOVE(JZ, 4);\n", "prog.aml");
    assert_eq!(not.err(), Some(TraceError::NotMcap { path: "prog.aml".into() }));
    assert!(matches!(TraceFile::from_bytes(&[], "empty"), Err(TraceError::NotMcap { .. })));

    // Cut anywhere: an error or a trace that says it was cut short, with what was before.
    let step = (bytes.len() / 300).max(1);
    for cut in (9..bytes.len()).step_by(step) {
        match TraceFile::from_bytes(&bytes[..cut], "cut.mcap") {
            Ok(trace) => {
                assert!(trace.cut_short.is_some(), "cut at {cut} of {} not noticed", bytes.len());
                assert!(trace.joints.len() <= good.joints.len());
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
    // Damaged bytes in the middle.
    for at in (64..bytes.len()).step_by((bytes.len() / 50).max(1)) {
        let mut damaged = bytes.clone();
        damaged[at] ^= 0x5a;
        let _ = TraceFile::from_bytes(&damaged, "damaged.mcap");
    }
}

/// An MCAP file with the given `aml` metadata (or none), a channel and one message.
fn mcap_with(metadata: Option<(&str, &str)>) -> Vec<u8> {
    let mut buffer = std::io::Cursor::new(Vec::new());
    {
        let mut writer = mcap::Writer::new(&mut buffer).unwrap_or_else(|e| panic!("{e}"));
        if let Some((key, value)) = metadata {
            let metadata = std::collections::BTreeMap::from([(key.to_string(), value.to_string())]);
            writer
                .write_metadata(&mcap::records::Metadata { name: "aml".into(), metadata })
                .unwrap_or_else(|e| panic!("{e}"));
        }
        let channel = writer.add_channel(0, "/chatter", "json", &Default::default()).unwrap_or_else(|e| panic!("{e}"));
        let header = mcap::records::MessageHeader { channel_id: channel, sequence: 0, log_time: 0, publish_time: 0 };
        writer.write_to_known_channel(&header, b"{}").unwrap_or_else(|e| panic!("{e}"));
        writer.finish().unwrap_or_else(|e| panic!("{e}"));
    }
    buffer.into_inner()
}

#[test]
fn a_newer_trace_or_someone_elses_mcap_is_refused() {
    let newer = TraceFile::from_bytes(&mcap_with(Some(("trace_format", "99"))), "newer.mcap");
    assert_eq!(newer.err(), Some(TraceError::Newer { path: "newer.mcap".into(), found: "99".into() }));
    let other = TraceFile::from_bytes(&mcap_with(None), "other.mcap");
    assert_eq!(other.err(), Some(TraceError::NotATrace { path: "other.mcap".into() }));
    let message = TraceError::Newer { path: "t.mcap".into(), found: "2".into() }.to_string();
    assert!(message.contains("newer aml"), "{message}");
    // aml metadata without a format, or with one that is not a number, is damaged (it said
    // "format , newer than this aml reads").
    let damaged = |reason: &str| Some(TraceError::Damaged { path: "t.mcap".into(), reason: reason.into() });
    let unversioned = TraceFile::from_bytes(&mcap_with(Some(("seed", "0"))), "t.mcap");
    assert_eq!(unversioned.err(), damaged("its aml metadata has no trace_format"));
    let bad = TraceFile::from_bytes(&mcap_with(Some(("trace_format", "one"))), "t.mcap");
    assert_eq!(bad.err(), damaged("its trace_format 'one' is not a version number"));
}

/// A trace damaged in its first chunk (before its metadata) is damaged, not "not an aml
/// trace".
#[test]
fn a_trace_damaged_before_its_metadata_says_so() {
    let path = scratch("first_chunk.mcap");
    record(&path);
    let mut bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{e}"));
    // The metadata follows the first chunk (the schemas and channels): damage its middle.
    let metadata = bytes.windows(12).position(|w| w == b"trace_format").unwrap_or_else(|| panic!("no metadata"));
    bytes[metadata / 2] ^= 0x5a;
    match TraceFile::from_bytes(&bytes, "first_chunk.mcap") {
        Err(TraceError::Damaged { reason, .. }) => assert!(reason.contains("before its aml metadata"), "{reason}"),
        other => panic!("{:?}", other.map(|t| t.cut_short)),
    }
}

/// A chunk that claims far more than any aml chunk holds (a damaged length, or a zstd bomb:
/// an inserted 1 GiB chunk took 12.5 s to reject) cuts the trace short there, read no
/// further and decompressed not at all: what comes before it is shown.
#[test]
fn a_chunk_claiming_a_gigabyte_cuts_the_trace_short_there() {
    let path = scratch("bomb.mcap");
    record(&path);
    let mut bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{e}"));
    let good = TraceFile::from_bytes(&bytes, "good.mcap").unwrap_or_else(|e| panic!("{e}"));
    // The top-level records: an opcode, a length, the content; chunks are opcode 6.
    let mut chunks = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap_or([0; 8])) as usize;
        if bytes[at] == 0x06 {
            chunks.push(at);
        }
        at += 9 + len;
    }
    assert!(chunks.len() >= 2, "{} chunks", chunks.len());
    let last = chunks[chunks.len() - 1];
    bytes[last + 25..last + 33].copy_from_slice(&(1u64 << 30).to_le_bytes());
    let trace = TraceFile::from_bytes(&bytes, "bomb.mcap").unwrap_or_else(|e| panic!("{e}"));
    let why = trace.cut_short.clone().unwrap_or_default();
    assert!(why.contains(&format!("damaged after {last} bytes (a chunk claims 1073741824 bytes")), "{why}");
    assert!(!trace.joints.is_empty() && trace.joints.len() < good.joints.len());
}

/// An uncompressed chunk whose record runs past the chunk's end (found by `scripts/fuzz`):
/// the mcap crate's reader subtracted past zero on it, a panic in a debug build (the tests',
/// Python's development build). Now the trace is damaged there, said where and why.
#[test]
fn a_record_running_past_its_chunk_is_damage_not_a_panic() {
    let found = concat!(env!("CARGO_MANIFEST_DIR"), "/../aml-fuzz/found/trace_file/chunk_record_past_its_end");
    let bytes = std::fs::read(found).unwrap_or_else(|e| panic!("{e}"));
    match TraceFile::from_bytes(&bytes, "found.mcap") {
        Err(TraceError::Damaged { reason, .. }) => {
            assert!(reason.contains("a record in a chunk runs past the chunk's end"), "{reason}");
        }
        other => panic!("{:?}", other.map(|t| t.cut_short)),
    }
}
