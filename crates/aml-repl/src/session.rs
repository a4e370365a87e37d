//! `aml run` and `aml check`: reading the files, wiring the interpreter to standard output,
//! Ctrl-C and the wall-time limit, and reporting errors on standard error.

use aml_core::diagnostics::{Diagnostic, ErrorKind, RuntimeError};
use aml_core::eval::{Interpreter, Output};
use aml_core::robot::{RobotInfo, StopFlag, StopReason};
use aml_sim::SimRobot;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How a command ended, as an exit status.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// 0: the program ran to its end, or the check found nothing.
    Success,
    /// 1: the program called `ABORT`.
    Aborted,
    /// 2: a syntax error (or the file could not be read).
    Syntax,
    /// 3: an uncaught runtime error (or check findings).
    Runtime,
    /// 4: the wall-time limit passed.
    TimeLimit,
    /// 130: interrupted by Ctrl-C.
    Interrupted,
    /// 101: a bug in aml (a panic), reported and the trace finished.
    Internal,
}

impl Status {
    /// The process exit code.
    pub fn code(self) -> u8 {
        match self {
            Status::Success => 0,
            Status::Aborted => 1,
            Status::Syntax => 2,
            Status::Runtime => 3,
            Status::TimeLimit => 4,
            Status::Interrupted => 130,
            Status::Internal => 101,
        }
    }

    /// The status for an error that ended a program.
    pub fn of_error(error: &RuntimeError) -> Status {
        match error.kind {
            ErrorKind::Abort => Status::Aborted,
            ErrorKind::Timeout => Status::TimeLimit,
            ErrorKind::Interrupt => Status::Interrupted,
            _ => Status::Runtime,
        }
    }
}

/// `DISPLAY` output to standard output. Write errors (a closed pipe) are ignored so that the
/// program still runs to its end and reports its status.
pub struct StdoutOutput;

impl Output for StdoutOutput {
    fn write(&mut self, text: &str) {
        let mut stdout = std::io::stdout().lock();
        let _ = stdout.write_all(text.as_bytes());
        if text.ends_with('\n') {
            let _ = stdout.flush();
        }
    }
}

/// Whether to colour messages on standard error.
pub fn stderr_color() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}

/// Prints diagnostics to standard error.
pub fn report(interp: &Interpreter, diagnostics: &[Diagnostic]) {
    let color = stderr_color();
    let mut stderr = std::io::stderr().lock();
    for diagnostic in diagnostics {
        let _ = write!(stderr, "{}", interp.render(diagnostic, color));
    }
}

/// Prints a runtime error to standard error.
pub fn report_error(interp: &Interpreter, error: &RuntimeError) {
    let _ = write!(std::io::stderr().lock(), "{}", interp.render_error(error, stderr_color()));
}

static STOP_HANDLER: std::sync::OnceLock<StopFlag> = std::sync::OnceLock::new();
static STOP_REQUESTED: AtomicBool = AtomicBool::new(false);

/// Routes Ctrl-C to `stop`. A second Ctrl-C while the first is still pending ends the
/// process at once, for a program stuck where it does not poll the flag.
pub fn install_interrupt(stop: &StopFlag) {
    if STOP_HANDLER.set(stop.clone()).is_err() {
        return;
    }
    let _ = ctrlc::set_handler(|| {
        if STOP_REQUESTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        if let Some(flag) = STOP_HANDLER.get() {
            flag.request(StopReason::Interrupt);
        }
    });
}

/// Marks the pending Ctrl-C as handled (the REPL calls this after each statement).
pub fn interrupt_handled() {
    STOP_REQUESTED.store(false, Ordering::SeqCst);
}

/// The names of the robot a program is written for: the file given, or the embedded RS-1.
pub fn robot_info(robot: Option<&Path>) -> Result<RobotInfo, Status> {
    aml_sim::cell::robot_model(robot).map(|m| m.info()).map_err(|err| {
        eprintln!("error: {err}");
        Status::Syntax
    })
}

/// Where a run happens: the robot and world files (the embedded RS-1 and workcell when
/// not given) and the noise seed.
#[derive(Clone, Debug, Default)]
pub struct Cell {
    /// A URDF, or a companion `.toml` naming one.
    pub robot: Option<PathBuf>,
    /// A world file.
    pub world: Option<PathBuf>,
    /// The sensor-noise seed.
    pub seed: u64,
}

/// Builds the simulated cell, or reports why it cannot be built (exit status 2).
pub fn simulator(cell: &Cell) -> Result<SimRobot, Status> {
    let built = aml_sim::cell::robot_model(cell.robot.as_deref()).and_then(|model| {
        let world = aml_sim::cell::world(cell.world.as_deref())?;
        aml_sim::cell::simulate(&model, &world, cell.seed)
    });
    built.map_err(|err| {
        eprintln!("error: {err}");
        Status::Syntax
    })
}

/// An interpreter on the simulated cell, with the prelude loaded and output to stdout.
pub fn interpreter(cell: &Cell) -> Result<(Interpreter, SimRobot), Status> {
    let robot = simulator(cell)?;
    let mut interp = Interpreter::new();
    interp.attach_robot(Box::new(robot.clone()));
    load_prelude(&mut interp);
    interp.set_output(Box::new(StdoutOutput));
    Ok((interp, robot))
}

/// Loads the AML prelude. It is part of the binary and tested, so a failure is a bug; it is
/// reported rather than ignored.
pub fn load_prelude(interp: &mut Interpreter) {
    if let Err(error) = interp.load_prelude() {
        eprintln!("error: the AML prelude did not load: {error:?}");
    }
}

fn read_source(path: &Path) -> Result<String, Status> {
    std::fs::read_to_string(path).map_err(|err| {
        eprintln!("error: cannot read {}: {err}", path.display());
        Status::Syntax
    })
}

/// `aml run FILE...`: the files run in order in one session; the first that fails ends
/// the run with its status. Every file is read and compiled before anything runs, so a
/// syntax error in the last file moves no joint.
pub fn run_files(paths: &[PathBuf], max_time: Option<f64>, trace: Option<&Path>, cell: &Cell) -> Status {
    let Ok(texts) = paths.iter().map(|p| read_source(p)).collect::<Result<Vec<_>, _>>() else {
        return Status::Syntax;
    };
    if let Some(seconds) = max_time
        && !(seconds.is_finite() && seconds >= 0.0)
    {
        eprintln!("error: --max-time needs a number of seconds of 0 or more, found {seconds}");
        return Status::Syntax;
    }
    let (mut interp, robot) = match interpreter(cell) {
        Ok(pair) => pair,
        Err(status) => return status,
    };
    if let Some(trace) = trace {
        let sources = paths.iter().map(|p| p.display().to_string()).zip(texts.iter().cloned()).collect();
        if let Err(status) = start_trace(&mut interp, &robot, trace, sources) {
            return status;
        }
    }
    let mut units = Vec::with_capacity(paths.len());
    let mut syntax_errors = false;
    for (path, text) in paths.iter().zip(&texts) {
        match interp.compile(&path.display().to_string(), text) {
            Ok(unit) => units.push(unit),
            Err(errors) => {
                report(&interp, &errors);
                syntax_errors = true;
            }
        }
    }
    if syntax_errors {
        return finish_trace(&robot, Some("syntax errors: nothing ran"), Status::Syntax);
    }
    let stop = interp.stop_flag();
    install_interrupt(&stop);
    if let Some(seconds) = max_time {
        let timer_flag = stop.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(seconds));
            timer_flag.request(StopReason::Timeout);
        });
    }
    // A panic (a bug) inside the run is reported and still leaves a finished trace.
    let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        for unit in &units {
            let result = interp.run(unit);
            let _ = std::io::stdout().flush();
            if let Err(error) = result {
                report_error(&interp, &error);
                return Err((interp.render_error(&error, false), Status::of_error(&error)));
            }
        }
        Ok(())
    }));
    match ran {
        Ok(Ok(())) => finish_trace(&robot, None, Status::Success),
        Ok(Err((message, status))) => finish_trace(&robot, Some(&message), status),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".to_string());
            eprintln!("error: internal error in aml (a bug; please report it): {what}");
            finish_trace(&robot, Some(&format!("internal error in aml: {what}")), Status::Internal)
        }
    }
}

/// Starts recording the run to `path`: program events and output go to the trace too.
pub fn start_trace(
    interp: &mut Interpreter,
    robot: &SimRobot,
    path: &Path,
    sources: Vec<(String, String)>,
) -> Result<(), Status> {
    let info = aml_sim::trace::TraceInfo {
        sources,
        command_line: std::env::args().collect::<Vec<_>>().join(" "),
        aml_version: env!("CARGO_PKG_VERSION").to_string(),
    };
    aml_sim::trace::record(interp, robot, path, &info, StdoutOutput).map_err(|err| {
        eprintln!("error: {err}");
        Status::Syntax
    })
}

/// Finishes the trace being recorded, if any, with `error` logged as the run's end; a
/// trace that could not be written is reported (and makes a successful run fail with 3).
pub fn finish_trace(robot: &SimRobot, error: Option<&str>, status: Status) -> Status {
    let mut sim = robot.lock();
    if let (Some(message), Some(recorder)) = (error, sim.recorder()) {
        recorder.error(message);
    }
    match sim.finish_trace() {
        Some(Err(err)) => {
            eprintln!("error: {err}");
            if status == Status::Success { Status::Runtime } else { status }
        }
        _ => status,
    }
}

/// `aml check FILE...`: each file is checked knowing what the earlier ones define.
pub fn check_files(paths: &[PathBuf], robot: Option<&Path>) -> Status {
    let Ok(texts) = paths.iter().map(|p| read_source(p)).collect::<Result<Vec<_>, _>>() else {
        return Status::Syntax;
    };
    let Ok(info) = robot_info(robot) else {
        return Status::Syntax;
    };
    let mut interp = Interpreter::new();
    interp.bind_robot_names(&info);
    load_prelude(&mut interp);
    let mut status = Status::Success;
    for (path, text) in paths.iter().zip(&texts) {
        let name = path.display().to_string();
        match interp.compile(&name, text) {
            Err(errors) => {
                report(&interp, &errors);
                status = Status::Syntax;
            }
            Ok(unit) if unit.findings.is_empty() => {
                println!("{name}: ok");
                let _ = std::io::stdout().flush();
            }
            Ok(unit) => {
                report(&interp, &unit.findings);
                let n = unit.findings.len();
                eprintln!("{name}: {n} problem{}", if n == 1 { "" } else { "s" });
                if status == Status::Success {
                    status = Status::Runtime;
                }
            }
        }
    }
    status
}

/// A number for people: at most `decimals` decimals, no trailing zeros, no `-0`; `NaN` and
/// infinities as Rust writes them.
pub fn rounded(value: f64, decimals: usize) -> String {
    if !value.is_finite() {
        return value.to_string();
    }
    let text = format!("{value:.decimals$}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" { "0".to_string() } else { text.to_string() }
}
