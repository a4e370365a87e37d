//! Running the cases on a pool of threads, each in a fresh session on a fresh cell, with its
//! watchdog and its trace, and judging how each ended.

use super::Outcome;
use super::directives::Case;
use aml_core::diagnostics::{ErrorKind, RuntimeError};
use aml_core::eval::{CaptureOutput, Interpreter};
use aml_core::robot::StopFlag;
use aml_sim::session::{Role, Watchdog};
use aml_sim::{Session, SimRobot};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// How a case ended.
#[derive(Clone, Debug)]
pub(super) struct CaseResult {
    pub(super) outcome: Outcome,
    /// The error as rendered (with the source line and caret), or why the case failed.
    pub(super) message: String,
    /// The kind of the error, for the JUnit report.
    pub(super) kind: String,
    /// What the program displayed.
    pub(super) output: String,
    pub(super) wall: Duration,
    /// Simulated seconds the case ran.
    pub(super) sim_time: f64,
    /// The trace kept of a failure.
    pub(super) trace: Option<PathBuf>,
}

/// The cell a case runs in: its robot, its world with the jitter applied, its seed.
pub(super) fn cell_of(case: &Case) -> Result<SimRobot, String> {
    // `world: workcell` names the built-in one.
    let world_path = case.world.as_deref().filter(|p| *p != Path::new("workcell"));
    let shift = case
        .shift
        .as_ref()
        .map(|(objects, offset_in)| aml_sim::sweep::Shift { objects: objects.clone(), offset_in: *offset_in });
    aml_sim::sweep::cell(case.robot.as_deref(), world_path, case.seed, shift.as_ref())
}

/// Runs one case in a fresh interpreter, robot and world.
pub(super) fn run_case(case: &Case, trace_dir: Option<&Path>, interrupt: &StopFlag) -> CaseResult {
    let started = Instant::now();
    let error = |message: String| CaseResult::error("SETUP", message, started.elapsed());
    if let Some(problem) = &case.problem {
        return error(problem.clone());
    }
    let robot = match cell_of(case) {
        Ok(robot) => robot,
        Err(message) => return error(message),
    };
    let output = CaptureOutput::default();
    let mut session = match Session::new(robot.clone(), Box::new(output.clone())) {
        Ok(session) => session,
        Err(err) => return CaseResult::error("INTERNAL", err.to_string(), started.elapsed()),
    };
    let mut sources = Vec::new();
    for (path, _) in &case.loads {
        match aml_sim::files::read_text(path, aml_sim::files::FileKind::Text) {
            Ok(text) => sources.push((path.display().to_string(), text)),
            Err(err) => return error(format!("cannot read {}: {err}", path.display())),
        }
    }
    match aml_sim::files::read_text(&case.file, aml_sim::files::FileKind::Text) {
        Ok(text) => sources.push((case.file.display().to_string(), text)),
        Err(err) => return error(format!("cannot read {}: {err}", case.file.display())),
    }
    let trace_path = trace_dir.map(|dir| dir.join(case.trace_name()));
    if let Some(path) = &trace_path
        && let Err(err) = session.start_trace(path, &crate::host::trace_info(sources.clone()))
    {
        return error(format!("cannot record the trace: {err}"));
    }
    // The wall-time limit and Ctrl-C, until the case ends.
    let watchdog =
        Watchdog::start(session.stop_flag(), Some(Duration::from_secs_f64(case.timeout)), Some(interrupt.clone()));
    let roles: Vec<Option<Role>> = case.loads.iter().map(|(_, role)| Some(*role)).chain([None]).collect();
    let ran = session.host().guarded(|host| -> Result<(), Failure> {
        for ((name, text), role) in sources.iter().zip(&roles) {
            let lang = aml_core::eval::Lang::of_path(std::path::Path::new(name));
            let unit = host.compile_in(lang, name, text, role.unwrap_or(Role::Program)).map_err(|diagnostics| {
                Failure::Broken("SYNTAX", diagnostics.iter().map(|d| host.interp().render(d, false)).collect())
            })?;
            // A program under test failing is the test's outcome; anything else failing is
            // the test's setup going wrong.
            host.run(&unit)
                .map_err(|e| if *role == Some(Role::Program) { Failure::Test(e) } else { Failure::Setup(e) })?;
        }
        let Some(test) = host.interp().subroutine(&case.test) else {
            let problem = format!("{} is not a subroutine after the file ran", case.test);
            host.log_error(&problem);
            return Err(Failure::Broken("SETUP", problem));
        };
        host.call(&test, Vec::new()).map(|_| ()).map_err(Failure::Test)
    });
    drop(watchdog);
    let ran = ran.unwrap_or_else(|message| Err(Failure::Broken("INTERNAL", message)));
    let (outcome, kind, message) = judge(session.interp(), case, ran);
    let sim_time = robot.lock().time();
    let mut trace = None;
    if let Some(path) = trace_path {
        // An uncaught error, a syntax error and a panic were logged where they happened; a
        // verdict on an expected error was not.
        if kind == "EXPECT" {
            session.log_error(&message);
        }
        let finished = session.finish_trace();
        if outcome == Outcome::Pass {
            let _ = std::fs::remove_file(&path);
        } else if let Some(Ok(_)) = finished {
            trace = Some(path);
        }
    }
    CaseResult { outcome, message, kind, output: output.take(), wall: started.elapsed(), sim_time, trace }
}

impl CaseResult {
    /// A case that is an error before anything of it ran.
    pub(super) fn error(kind: &str, message: String, wall: Duration) -> CaseResult {
        CaseResult {
            outcome: Outcome::Error,
            message,
            kind: kind.to_string(),
            output: String::new(),
            wall,
            sim_time: 0.0,
            trace: None,
        }
    }
}

/// Why a case did not run to its end.
pub(super) enum Failure {
    /// Nothing of the test could run, with the kind to report: a file did not compile
    /// (`SYNTAX`), the test subroutine is missing (`SETUP`), a bug (`INTERNAL`).
    Broken(&'static str, String),
    /// The setup (a loaded program, the test file's top level) raised an error.
    Setup(RuntimeError),
    /// The test subroutine raised an error.
    Test(RuntimeError),
}

/// The outcome of a case, with the kind and message to report.
pub(super) fn judge(interp: &Interpreter, case: &Case, ran: Result<(), Failure>) -> (Outcome, String, String) {
    let render = |error: &RuntimeError| interp.render_error(error, false).trim_end().to_string();
    match (ran, &case.expect) {
        (Err(Failure::Broken(kind, text)), _) => (Outcome::Error, kind.to_string(), text.trim_end().to_string()),
        (Err(Failure::Setup(error)), _) => {
            (Outcome::Error, error.kind.code().to_string(), format!("the file's top level failed:\n{}", render(&error)))
        }
        (Ok(()), None) => (Outcome::Pass, String::new(), String::new()),
        (Ok(()), Some((kind, text))) => {
            let what = if text.is_empty() { String::new() } else { format!(" containing '{text}'") };
            (
                Outcome::Fail,
                "EXPECT".to_string(),
                format!("expected an uncaught {kind} error{what}, but the test passed"),
            )
        }
        (Err(Failure::Test(error)), Some((kind, text))) => {
            if error.kind == *kind && error.message.contains(text.as_str()) {
                (Outcome::Pass, String::new(), String::new())
            } else {
                let what = if text.is_empty() { String::new() } else { format!(" containing '{text}'") };
                (
                    Outcome::Fail,
                    "EXPECT".to_string(),
                    format!("expected an uncaught {kind} error{what}, but the test ended with:\n{}", render(&error)),
                )
            }
        }
        (Err(Failure::Test(error)), None) => {
            let outcome = if error.kind == ErrorKind::Assert { Outcome::Fail } else { Outcome::Error };
            (outcome, error.kind.code().to_string(), render(&error))
        }
    }
}

/// Runs the cases on `jobs` threads; prints each result in the cases' order as soon as it
/// and all before it are done, with a progress line on a terminal.
pub(super) fn run_all(cases: &[Case], jobs: usize, trace_dir: Option<&Path>, interrupt: &StopFlag) -> Vec<CaseResult> {
    let slots: Mutex<Vec<Option<CaseResult>>> = Mutex::new(vec![None; cases.len()]);
    let ready = Condvar::new();
    let next = AtomicUsize::new(0);
    let progress = std::io::stderr().is_terminal();
    let done = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let index = next.fetch_add(1, Ordering::SeqCst);
                    let Some(case) = cases.get(index) else { break };
                    let result = if interrupt.is_set() {
                        CaseResult::error(
                            "INTERRUPT",
                            "not run: aml test was interrupted (Ctrl-C)".into(),
                            Duration::ZERO,
                        )
                    } else {
                        run_case(case, trace_dir, interrupt)
                    };
                    done.fetch_add(1, Ordering::SeqCst);
                    slots.lock().unwrap_or_else(|p| p.into_inner())[index] = Some(result);
                    ready.notify_all();
                }
            });
        }
        let mut printed = 0;
        let mut file: Option<&Path> = None;
        let mut guard = slots.lock().unwrap_or_else(|p| p.into_inner());
        while printed < cases.len() {
            while let Some(result) = guard[printed].as_ref() {
                let case = &cases[printed];
                if progress {
                    eprint!("\r\x1b[K");
                }
                if file != Some(case.file.as_path()) {
                    println!("{}", case.file.display());
                    file = Some(case.file.as_path());
                }
                println!("  {:<5} {:<60} {:>7.2} s", result.outcome.label(), case.title(), result.wall.as_secs_f64());
                printed += 1;
                if printed == cases.len() {
                    break;
                }
            }
            let _ = std::io::stdout().flush();
            if printed < cases.len() {
                if progress {
                    let running: Vec<String> = (printed..cases.len().min(printed + jobs))
                        .filter(|&i| guard[i].is_none())
                        .map(|i| cases[i].title())
                        .collect();
                    eprint!(
                        "\r\x1b[K[{}/{}] {}",
                        done.load(Ordering::SeqCst),
                        cases.len(),
                        running.join(", ").chars().take(100).collect::<String>()
                    );
                    let _ = std::io::stderr().flush();
                }
                guard = ready
                    .wait_timeout(guard, Duration::from_millis(500))
                    .map(|(g, _)| g)
                    .unwrap_or_else(|p| p.into_inner().0);
            }
        }
        if progress {
            eprint!("\r\x1b[K");
        }
    });
    slots
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .into_iter()
        .map(|r| {
            r.unwrap_or_else(|| {
                CaseResult::error("INTERNAL", "internal error in aml: the test did not report".into(), Duration::ZERO)
            })
        })
        .collect()
}
