//! What the `aml` command's subcommands share: exit statuses, standard output as the
//! program's output, errors on standard error, Ctrl-C, and the cell a program runs on (as an
//! [`aml_sim::Session`], which does the rest of what every host does).

use aml_core::diagnostics::{Diagnostic, ErrorKind, RuntimeError};
use aml_core::eval::{Interpreter, Output};
use aml_core::robot::{RobotInfo, StopFlag, StopReason};
use aml_sim::pace::Pace;
use aml_sim::session::Host;
use aml_sim::trace::{Format, TraceInfo};
use aml_sim::{Session, SimRobot};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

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
    /// 130: interrupted by Ctrl-C (143 by SIGTERM, 129 by SIGHUP).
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
            Status::Interrupted => interrupted_code(),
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
/// The signal that told the process to end (SIGTERM, SIGHUP), once one has: its exit status
/// is 128 plus its number, as a shell reports a process killed by it.
static TERMINATED_BY: AtomicI32 = AtomicI32::new(0);

/// Routes Ctrl-C (SIGINT) to `stop`, and SIGTERM and SIGHUP (what CI systems, `timeout` and
/// a closed terminal send first) too: the program stops as for Ctrl-C, its trace is
/// finished, and the process exits with 143 or 129. A second signal while the first is
/// still pending ends the process at once, for a program stuck where it does not poll.
pub fn install_interrupt(stop: &StopFlag) {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    if STOP_HANDLER.set(stop.clone()).is_err() {
        return;
    }
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else { return };
    let _ = std::thread::Builder::new().name("aml-signals".to_string()).spawn(move || {
        for signal in signals.forever() {
            let reason = if signal == SIGINT {
                StopReason::Interrupt
            } else {
                TERMINATED_BY.store(signal, Ordering::SeqCst);
                StopReason::Terminate
            };
            if STOP_REQUESTED.swap(true, Ordering::SeqCst) {
                std::process::exit(128 + signal);
            }
            if let Some(flag) = STOP_HANDLER.get() {
                flag.request(reason);
            }
        }
    });
}

/// The exit status of a run stopped like an interrupt: 130 for Ctrl-C, 128 plus the signal's
/// number for one that told the process to end.
fn interrupted_code() -> u8 {
    match TERMINATED_BY.load(Ordering::SeqCst) {
        0 => 130,
        signal => (128 + signal).clamp(0, 255) as u8,
    }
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

/// How a run is watched as it goes: a live view (its address) and the pace of simulated
/// time (`Some(None)`: as fast as it goes; `None`: the command's default).
#[derive(Clone, Debug, Default)]
pub struct View {
    /// Serve a live view on this `HOST:PORT`.
    pub live: Option<String>,
    /// The pace asked for.
    pub pace: Option<Option<Pace>>,
}

impl View {
    /// Starts the live view and sets the pace on `host`; with a live view and no pace asked
    /// for, `live_pace` (the REPL's real time, `aml run`'s as fast as it goes). A live view
    /// that cannot listen is reported (exit status 2).
    pub fn apply(&self, host: &mut Host<'_>, live_pace: Option<Pace>) -> Result<(), Status> {
        if let Some(address) = &self.live {
            start_live(host, address)?;
        }
        let pace = self.pace.unwrap_or(if self.live.is_some() { live_pace } else { None });
        host.set_pace(pace);
        Ok(())
    }
}

/// How this process's traces and live views write their messages (`--trace-encoding`,
/// `--tf-rate`).
static TRACE_FORMAT: std::sync::OnceLock<Format> = std::sync::OnceLock::new();

/// Sets how this process's traces and live views write their messages (once, at the start).
pub fn set_trace_format(format: Format) {
    let _ = TRACE_FORMAT.set(format);
}

fn trace_format() -> Format {
    TRACE_FORMAT.get().copied().unwrap_or_default()
}

/// Starts a live view on `address`, telling the user where (on standard error).
pub fn start_live(host: &mut Host<'_>, address: &str) -> Result<(), Status> {
    match host.start_live(address, trace_format()) {
        Ok(bound) => {
            eprintln!("live view on ws://{bound} (in Foxglove: Open connection, Foxglove WebSocket)");
            Ok(())
        }
        Err(err) => {
            eprintln!("error: {err}");
            Err(Status::Syntax)
        }
    }
}

/// Stops the live view, if one runs, saying what it dropped.
pub fn stop_live(host: &mut Host<'_>) -> bool {
    match host.stop_live() {
        Some(dropped) => {
            if dropped > 0 {
                eprintln!("live view: {dropped} batches of messages dropped (the view could not keep up)");
            }
            true
        }
        None => false,
    }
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

/// A session on the simulated cell, its output to standard output.
pub fn session(cell: &Cell) -> Result<Session, Status> {
    let robot = simulator(cell)?;
    Session::new(robot, Box::new(StdoutOutput)).map_err(|err| {
        eprintln!("error: {err}");
        Status::Internal
    })
}

/// What a trace of this process records besides the run: the sources known at the start and
/// the command line; and how it writes its messages.
pub fn trace_info(sources: Vec<(String, String)>) -> TraceInfo {
    let mut info = TraceInfo::new(sources, std::env::args().collect::<Vec<_>>().join(" "));
    info.format = trace_format();
    info
}

/// Reads a source file, or reports why it cannot be read (exit status 2).
pub fn read_source(path: &Path) -> Result<String, Status> {
    aml_sim::files::read_text(path, aml_sim::files::FileKind::Text).map_err(|err| {
        eprintln!("error: cannot read {}: {err}", path.display());
        Status::Syntax
    })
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
