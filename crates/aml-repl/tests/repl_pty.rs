//! The interactive REPL driven through a pseudo-terminal, as a user would: the statements
//! of LANGUAGE.md section 1 typed one by one, `:where`, a subroutine typed over several
//! lines, Tab completion, an error fixed by redefinition and `:retry`, Ctrl-C during a long
//! move, and history kept between two sessions.

use expectrl::{ControlCode, Expect, Session};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

type Pty = expectrl::session::OsSession;

fn history_file(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aml-repl-pty-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir.join(name)
}

fn start(history: &Path) -> Pty {
    start_with(history, &[])
}

/// `aml` with these arguments (a robot, a world) at the prompt.
fn start_with(history: &Path, args: &[&str]) -> Pty {
    spawn(history, args, READY)
}

/// `aml` with these arguments, once it shows the prompt `ready`.
fn spawn(history: &Path, args: &[&str], ready: &str) -> Pty {
    let mut command = Command::new(env!("CARGO_BIN_EXE_aml"));
    command.args(args).env("AML_HISTORY", history).env("NO_COLOR", "1").env("TERM", "xterm");
    let mut session = Session::spawn(command).unwrap_or_else(|e| panic!("cannot start aml in a pty: {e}"));
    session.set_expect_timeout(Some(Duration::from_secs(30)));
    expect(&mut session, ready);
    session
}

fn expect(session: &mut Pty, text: &str) -> String {
    match session.expect(text) {
        Ok(found) => String::from_utf8_lossy(found.before()).into_owned(),
        Err(e) => panic!("waiting for {text:?}: {e}"),
    }
}

/// A fresh, empty prompt as the editor draws it (the prompt is also redrawn, followed by
/// the text, as each key is echoed; that is not a sign the REPL is ready).
const READY: &str = "aml> \r\x1b[5C";
/// The same for the paused program's prompt.
const PAUSED: &str = "aml (paused)> \r\x1b[14C";

/// JX as `:where` shows it.
fn jx_of(out: &str) -> f64 {
    out.split("JX ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no JX in {out}"))
}

/// Types a line and waits for the prompt `ready` (what comes back before it is returned),
/// so that the next line is not typed while a statement is still running.
fn enter(session: &mut Pty, line: &str, ready: &str) -> String {
    session.send_line(line).unwrap_or_else(|e| panic!("{e}"));
    expect(session, ready)
}

#[test]
fn section_one_typed_line_by_line() {
    let mut s = start(&history_file("section1"));
    // Every statement of LANGUAGE.md section 1, as the CLI case has them, typed one by one.
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cli/run_section1_on_the_arm.aml");
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{e}"));
    let mut last = String::new();
    for line in text.lines().filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with("--")) {
        last = enter(&mut s, line, READY);
        assert!(!last.contains("Error"), "{line}: {last}");
    }
    assert!(last.contains("<10.0, 15.0, 23.0, 20.0, 0.0, 5.0, 2.5> 0"), "{last}");
    let out = enter(&mut s, ":where", READY);
    assert!(out.contains("JX 10 in") && out.contains("JZ 23 in") && out.contains("GRIPPER 2.5 in"), "{out}");
    let out = enter(&mut s, "beam_bore(1);", READY);
    assert!(out.contains("<18.0, 15.0, 3.0>"), "{out}");
    enter(&mut s, ":reset", READY);
    enter(&mut s, "X = <1, 2, 3> * 2;", READY);
    assert!(enter(&mut s, "X;", READY).contains("<2, 4, 6>"));
    enter(&mut s, "MOVE(<JX, JY, JZ>, <10, 15, 23>);", READY);
    let out = enter(&mut s, "QPOSITION(<JX, JY, JZ>);", READY);
    assert!(out.contains("<10.0, 15.0, 23.0>"), "{out}");
    let out = enter(&mut s, ":where", READY);
    assert!(out.contains("JX 10 in") && out.contains("JZ 23 in"), "{out}");
    assert!(enter(&mut s, ":help MOVE", READY).contains("MOVE("));
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

#[test]
fn a_subroutine_over_several_lines_and_completion() {
    let mut s = start(&history_file("multiline"));
    // Enter inside an open SUBR continues the entry on a new line instead of running it.
    s.send_line("TWICE: SUBR(N);").unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(100));
    s.send_line("  RETURN(2 * N);").unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(100));
    let out = enter(&mut s, "END;", READY);
    assert!(!out.contains("Error"), "{out}");
    assert!(enter(&mut s, "TWICE(21);", READY).contains("42"));
    // Tab completes a subroutine defined here, and a builtin.
    s.send("TWI").unwrap_or_else(|e| panic!("{e}"));
    s.send("\t").unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(100));
    assert!(enter(&mut s, "(4) + 1000;", READY).contains("1008"));
    s.send("QPOSIT").unwrap_or_else(|e| panic!("{e}"));
    s.send("\t").unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(100));
    assert!(enter(&mut s, "(JZ) + 1000;", READY).contains("1020.0"));
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

#[test]
fn an_error_fixed_by_redefinition_then_retry() {
    let mut s = start(&history_file("retry"));
    enter(&mut s, "STEP: SUBR; RETURN(1 / 0); END;", READY);
    let out = enter(&mut s, "Y = 5 + STEP();", PAUSED);
    assert!(out.contains("division by zero") && out.contains("paused"), "{out}");
    // The paused program's state is there to look at and change.
    enter(&mut s, "STEP: SUBR; RETURN(37); END;", PAUSED);
    let out = enter(&mut s, ":retry", READY);
    assert!(!out.contains("Error"), "{out}");
    assert!(enter(&mut s, "Y + 1000;", READY).contains("1042"));
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

/// AL at the prompt (`aml --lang al`): an error pauses the program as AML's do, an AL
/// procedure redefined at the paused prompt is what `:retry` calls, and `:lang aml` reads
/// AML on the same session.
#[test]
fn al_at_the_prompt_pauses_and_retries() {
    const AL_READY: &str = "al> \r\x1b[4C";
    const AL_PAUSED: &str = "al (paused)> \r\x1b[13C";
    let mut s = spawn(&history_file("al"), &["--lang", "al"], AL_READY);
    enter(&mut s, "PROCEDURE part(SCALAR n); RETURN 10/n;", AL_READY);
    let out = enter(&mut s, "r ← 5 + part(0);", AL_PAUSED);
    assert!(out.contains("division by zero") && out.contains("paused"), "{out}");
    enter(&mut s, "PROCEDURE part(SCALAR n); RETURN 37;", AL_PAUSED);
    let out = enter(&mut s, ":retry", AL_READY);
    assert!(!out.contains("Error"), "{out}");
    assert!(enter(&mut s, "PRINT(r + 1000);", AL_READY).contains("1042"));
    enter(&mut s, ":lang aml", READY);
    assert!(enter(&mut s, "DISPLAY(R * 2);", READY).contains("84"));
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

/// An error in a COBEGIN branch pauses at the COBEGIN; after the fix, `:retry` runs the whole
/// COBEGIN again, both branches.
#[test]
fn a_failed_branch_fixed_then_the_cobegin_retried() {
    let mut s = start(&history_file("retry-cobegin"));
    enter(&mut s, "STEP: SUBR; RETURN(1 / 0); END; RUNS = 0;", READY);
    let out = enter(&mut s, "COBEGIN BEGIN MOVE(GRIPPER, 2); RUNS = RUNS + 1; END; Y = STEP(); COEND;", PAUSED);
    assert!(out.contains("division by zero") && out.contains("paused"), "{out}");
    enter(&mut s, "STEP: SUBR; RETURN(37); END;", PAUSED);
    let out = enter(&mut s, ":retry", READY);
    assert!(!out.contains("Error"), "{out}");
    // The first run's gripper branch was stopped by the error before it counted.
    assert!(enter(&mut s, "DISPLAY(Y + 1000, RUNS);", READY).contains("1037 1"));
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

/// At the paused prompt, expressions see the paused frame's names; `:stack` lists the calls
/// with their lines; `:up`, `:down` and `:frame N` choose the frame expressions and `:vars`
/// see; a local changed there is what the program carries on with.
#[test]
fn a_paused_program_shows_its_stack_and_frames() {
    let mut s = start(&history_file("frames"));
    enter(&mut s, "INNER: SUBR(N); TWICE: NEW 2 * N; X: NEW N / 0; RETURN(TWICE); END;", READY);
    enter(&mut s, "OUTER: SUBR(M); COUNT: STATIC 5; RETURN(INNER(M + 1)); END;", READY);
    let out = enter(&mut s, "Y = OUTER(2);", PAUSED);
    assert!(out.contains("division by zero") && out.contains("Expressions see INNER's names"), "{out}");
    let out = enter(&mut s, ":stack", PAUSED);
    assert!(out.contains("> 0  INNER at <repl 1>:1"), "{out}");
    assert!(out.contains("  1  OUTER at <repl 2>:1") && out.contains("  2  <top level> at <repl 3>:1"), "{out}");
    assert!(enter(&mut s, "N * 100;", PAUSED).contains("300"));
    let out = enter(&mut s, ":vars", PAUSED);
    assert!(out.contains("in INNER (frame 0)") && out.contains("N = 3") && out.contains("TWICE = 6"), "{out}");
    assert!(out.contains("X = (not set yet)"), "{out}");
    let out = enter(&mut s, ":up", PAUSED);
    assert!(out.contains("> 1  OUTER at <repl 2>:1") && out.contains("INNER(M + 1)"), "{out}");
    assert!(enter(&mut s, "<M, COUNT>;", PAUSED).contains("<2, 5>"));
    let out = enter(&mut s, ":vars", PAUSED);
    assert!(out.contains("M = 2") && out.contains("COUNT = 5") && !out.contains("TWICE"), "{out}");
    let out = enter(&mut s, ":frame 2", PAUSED);
    assert!(out.contains("> 2  <top level>"), "{out}");
    assert!(enter(&mut s, "M;", PAUSED).contains("unknown name M"));
    assert!(enter(&mut s, ":up", PAUSED).contains("already at the top level"));
    assert!(enter(&mut s, ":frame 7", PAUSED).contains("there is no frame 7"));
    assert!(enter(&mut s, ":down", PAUSED).contains("> 1  OUTER"));
    assert!(enter(&mut s, ":down", PAUSED).contains("> 0  INNER"));
    assert!(enter(&mut s, ":down", PAUSED).contains("already at the frame that stopped"));
    // The local changed here is what INNER returns once the failed statement is skipped.
    enter(&mut s, "TWICE = 50;", PAUSED);
    let out = enter(&mut s, ":skip", READY);
    assert!(!out.contains("Error"), "{out}");
    assert!(enter(&mut s, "Y + 1000;", READY).contains("1050"));
    // Not paused, the frame commands say so, and names are the top level's again.
    assert!(enter(&mut s, ":stack", READY).contains("no program is paused"));
    let out = enter(&mut s, "N;", PAUSED);
    assert!(out.contains("unknown name N") && !out.contains("Expressions see"), "{out}");
    enter(&mut s, ":abort", READY);
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

/// Enters `line` (a slow move of JX from 20 to 0), presses Ctrl-C, and checks that the
/// program paused interrupted with JX part way; then aborts it.
fn interrupt_part_way(s: &mut Pty, line: &str) {
    s.send_line(line).unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(150));
    s.send(ControlCode::EndOfText).unwrap_or_else(|e| panic!("{e}"));
    let out = expect(s, PAUSED);
    assert!(out.contains("interrupted"), "{out}");
    let out = enter(s, ":where", PAUSED);
    let jx = jx_of(&out);
    assert!(jx > 0.0 && jx < 20.0, "the arm stopped part way: JX {jx}\n{out}");
    enter(s, ":abort", READY);
}

#[test]
fn ctrl_c_stops_a_long_move_and_pauses() {
    let mut s = start(&history_file("ctrlc"));
    // 20 in at 0.5 in/s: 40 s of simulated time, a few seconds of wall time at most.
    interrupt_part_way(&mut s, "MOVE(JX, 0, <0.5, 10, 10>);");
    // Ctrl-C at the prompt clears the line; Ctrl-D leaves.
    s.send("DISPLAY(99").unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(100));
    s.send(ControlCode::EndOfText).unwrap_or_else(|e| panic!("{e}"));
    expect(&mut s, READY);
    assert!(enter(&mut s, "DISPLAY(77 + 1000);", READY).contains("1077"));
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    if let Err(e) = s.expect(expectrl::Eof) {
        panic!("aml did not leave on Ctrl-D: {e}");
    }
}

/// Ctrl-C during COBEGIN stops every branch (each move part way, a waiting branch too) and
/// pauses at the COBEGIN; after `:abort` the session goes on with its variables.
#[test]
fn ctrl_c_stops_every_branch_of_cobegin() {
    let mut s = start(&history_file("ctrlc-cobegin"));
    enter(&mut s, "KEPT = 41; EVENT('NEVER');", READY);
    // 40 s and 5 s of simulated time: a few seconds of wall time at most.
    interrupt_part_way(
        &mut s,
        "COBEGIN MOVE(JX, 0, <0.5, 10, 10>); MOVE(GRIPPER, 0.5, <0.5, 10, 10>); WAIT('NEVER', 1000); COEND;",
    );
    let out = enter(&mut s, "DISPLAY(KEPT + 1, QPOSITION(GRIPPER) GT 0.5);", READY);
    assert!(out.contains("42 1"), "the variables are back and the gripper stopped short: {out}");
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

#[test]
fn history_is_kept_between_sessions() {
    let history = history_file("history");
    let _ = std::fs::remove_file(&history);
    let mut s = start(&history);
    assert!(enter(&mut s, "DISPLAY(123456 + 1);", READY).contains("123457"));
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
    let mut s = start(&history);
    // Up arrow brings the last line back; Enter runs it.
    s.send("\x1b[A").unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(100));
    assert!(enter(&mut s, "", READY).contains("123457"));
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

#[test]
fn commands_show_the_cell_load_files_and_record_a_trace() {
    let mut s = start(&history_file("commands"));
    let out = enter(&mut s, ":objects", READY);
    assert!(out.contains("bolt") && out.contains("at <25, 20, 0> in") && out.contains("beam"), "{out}");
    enter(&mut s, "A = 5;", READY);
    assert!(enter(&mut s, ":vars", READY).contains("A = 5"));
    assert!(enter(&mut s, ":subrs", READY).contains("GRASP(WIDTH, FORCE, SPEED)"));
    assert!(enter(&mut s, ":sensors", READY).contains("FZ"));
    assert!(enter(&mut s, ":help", READY).contains(":retry"));
    assert!(enter(&mut s, ":nonsense", READY).contains("unknown command"));
    let library = history_file("library.aml");
    std::fs::write(&library, "HALF: SUBR(X); RETURN(X / 2); END;\nDISPLAY('loaded');\n")
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(enter(&mut s, &format!(":load {}", library.display()), READY).contains("loaded"));
    assert!(enter(&mut s, "HALF(2084);", READY).contains("1042"));
    let trace = history_file("session.mcap");
    assert!(enter(&mut s, &format!(":trace {}", trace.display()), READY).contains("recording to"));
    enter(&mut s, "MOVE(JZ, 15);", READY);
    assert!(enter(&mut s, ":trace off", READY).contains("wrote"));
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
    let recorded = aml_sim::trace::TraceFile::open(&trace).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(recorded.cut_short, None);
    assert!(recorded.sources().iter().any(|(_, text)| text.contains("MOVE(JZ, 15);")), "{:?}", recorded.sources());
    assert!(recorded.motions.iter().any(|m| m.event == "end" && m.reason.as_deref() == Some("done")));
    assert!(recorded.program.iter().any(|p| p.text.contains("MOVE(JZ, 15);")));
}

/// `:jog` with real key presses: a joint a step at a time, the step made finer, the tool
/// along Z, Esc back to the prompt; then `:teach` stores where the jogging left the arm, and
/// the speed the session had is back.
#[test]
fn jogging_with_keys_then_teaching_the_point() {
    let mut s = start(&history_file("jog"));
    enter(&mut s, "MOVE(<JX, JY, JZ>, <10, 15, 18>);", READY);
    s.send_line(":jog").unwrap_or_else(|e| panic!("{e}"));
    expect(&mut s, "Esc or q leaves");
    expect(&mut s, "JX, step 1 in, speed 50 %");
    // JX: two steps forward, one back with the arrow key, then a finer step.
    for key in ["+", "+", "\x1b[D", "[", "+"] {
        s.send(key).unwrap_or_else(|e| panic!("{e}"));
        std::thread::sleep(Duration::from_millis(150));
    }
    expect(&mut s, "JX, step 0.1 in, speed 50 % | JX 11.1 ");
    // The tool down along Z, a step of 0.1 in.
    s.send("z").unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(150));
    s.send("-").unwrap_or_else(|e| panic!("{e}"));
    expect(&mut s, "tool along Z, step 0.1 in");
    std::thread::sleep(Duration::from_millis(300));
    s.send("\x1b").unwrap_or_else(|e| panic!("{e}"));
    expect(&mut s, READY);
    let out = enter(&mut s, ":teach JOGGED joints", READY);
    assert!(out.contains("JOGGED = <11.1, 15, 17.9,"), "{out}");
    let out = enter(&mut s, "SPEED();", READY);
    assert!(out.contains('1'), "the session's speed should be back: {out}");
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

/// The pendant on the two-arm robot: `a` goes to arm 2, whose joints the number keys then
/// choose and whose tool the axis keys move.
#[test]
fn jogging_the_second_arm() {
    let dual = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/dual/");
    let (robot, world) = (format!("{dual}dual.toml"), format!("{dual}workcell.toml"));
    let mut s = start_with(&history_file("jog2"), &["--robot", &robot, "--world", &world]);
    s.send_line(":jog").unwrap_or_else(|e| panic!("{e}"));
    expect(&mut s, "a the next arm");
    expect(&mut s, "JX, step 1 in, speed 50 % | JX 6 ");
    for key in ["a", "+", "y", "+", "+"] {
        s.send(key).unwrap_or_else(|e| panic!("{e}"));
        std::thread::sleep(Duration::from_millis(150));
    }
    expect(&mut s, "tool 2 along Y, step 1 in, speed 50 % | JX2 35 JY2 17 ");
    s.send("\x1b").unwrap_or_else(|e| panic!("{e}"));
    expect(&mut s, READY);
    let out = enter(&mut s, "DISPLAY(QPOSITION(<JX, JX2, JY2>), QFRAME(2)(1));", READY);
    assert!(out.contains("<6.0, 35.0, 17.0> <35.0, 17.0, 15.0>"), "{out}");
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}

#[test]
fn a_live_view_and_the_pace_at_the_prompt_and_ctrl_c_while_paced() {
    let mut s = start(&history_file("live"));
    let out = enter(&mut s, ":live 127.0.0.1:0", READY);
    assert!(out.contains("live view on ws://127.0.0.1:"), "{out}");
    assert!(out.contains("simulated time at real time while the view runs"), "{out}");
    assert!(enter(&mut s, ":pace 4", READY).contains("simulated time at 4 times real time"));
    assert!(enter(&mut s, ":pace fast", READY).contains("a pace is a rate of real time"));
    enter(&mut s, ":live off", READY);
    assert!(enter(&mut s, ":live off", READY).contains("no live view is running"));
    assert!(enter(&mut s, ":live nowhere", READY).contains("'nowhere' is not an address"));
    // Ctrl-C stops a paced move as it stops any: the arm decelerates and the program pauses.
    // 15 in at 1 in/s is 15 s at real time (a fraction of a second unpaced).
    enter(&mut s, ":pace 1", READY);
    s.send_line("MOVE(JX, 5, <1, 10, 10>);").unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(500));
    s.send(ControlCode::EndOfText).unwrap_or_else(|e| panic!("{e}"));
    let out = expect(&mut s, PAUSED);
    assert!(out.contains("interrupted"), "{out}");
    let out = enter(&mut s, ":where", PAUSED);
    let jx = jx_of(&out);
    assert!(jx > 17.0 && jx < 20.0, "at real time the arm had moved a little when stopped: JX {jx}");
    enter(&mut s, ":abort", READY);
    s.send(ControlCode::EndOfTransmission).unwrap_or_else(|e| panic!("{e}"));
    let _ = s.expect(expectrl::Eof);
}
