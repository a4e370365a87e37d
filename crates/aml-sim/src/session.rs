//! One host session: what every host (`aml run`, the REPL, `aml test`, `aml.Shell`) does to
//! run AML on a simulated cell, in one place so that they cannot drift apart.
//!
//! A [`Session`] is an interpreter attached to a [`SimRobot`], with the prelude loaded and
//! its output going where the host says. Through it a host starts and finishes a trace
//! (and any other observer), compiles sources (which observers are shown, and whose syntax
//! errors they are told in one wording), runs units and calls subroutines (an uncaught error
//! is rendered once and told to the observers), turns a panic into a message, and arms the
//! wall-time [`Watchdog`]. Hosts keep only what is theirs: arguments and exit codes, line
//! editing, the test matrix, Python conversion.
//!
//! The REPL's paused-program prompt runs inside the interpreter's error hook, which is handed
//! the interpreter alone; [`Host`] is the same session borrowed from its parts, so that
//! prompt does what every other host does.

use crate::observe::{HostEvent, SimObserver};
use crate::sim::SimRobot;
use crate::trace::{self, RecordError, TraceInfo, TraceSummary};
use aml_core::diagnostics::{Diagnostic, RuntimeError};
use aml_core::eval::{Interpreter, Lang, Observer, Output, ProgramEvent, Unit};
use aml_core::robot::{RobotInfo, StopFlag, StopReason};
use aml_core::value::Value;
use std::path::Path;
use std::sync::mpsc::{RecvTimeoutError, Sender};
use std::time::{Duration, Instant};

/// Why a session could not be set up.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SessionError {
    /// The embedded AML prelude did not load (a bug: it is part of the binary and tested).
    #[error("internal error in aml: the AML prelude did not load: {0}")]
    Prelude(String),
}

/// How a source is compiled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A whole program: everything in it runs.
    Program,
    /// A library: its subroutines and assignments, not its top-level calls (`aml test`'s
    /// `load:`).
    Library,
}

/// An interpreter on a simulated cell.
pub struct Session {
    interp: Interpreter,
    robot: SimRobot,
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session").field("robot", &self.robot).finish_non_exhaustive()
    }
}

impl Session {
    /// An interpreter attached to `robot`, with the prelude loaded, its output (`DISPLAY`)
    /// going to `output` and to whoever observes the simulation.
    pub fn new(robot: SimRobot, output: Box<dyn Output>) -> Result<Session, SessionError> {
        let mut interp = Interpreter::new();
        interp.attach_robot(Box::new(robot.clone()));
        interp.load_prelude().map_err(|error| SessionError::Prelude(format!("{error:?}")))?;
        interp.set_output(Box::new(ObservedOutput { inner: output, robot: robot.clone() }));
        Ok(Session { interp, robot })
    }

    /// The interpreter.
    pub fn interp(&self) -> &Interpreter {
        &self.interp
    }

    /// The interpreter, to change (define host functions, set variables, install hooks).
    pub fn interp_mut(&mut self) -> &mut Interpreter {
        &mut self.interp
    }

    /// The simulated robot.
    pub fn robot(&self) -> &SimRobot {
        &self.robot
    }

    /// The stop flag of every run of this session (Ctrl-C, the time limit).
    pub fn stop_flag(&self) -> StopFlag {
        self.interp.stop_flag()
    }

    /// The interpreter and the robot, for a host that passes the interpreter around itself
    /// (the REPL); [`Host::new`] puts them together again.
    pub fn into_parts(self) -> (Interpreter, SimRobot) {
        (self.interp, self.robot)
    }

    /// The session as a [`Host`].
    pub fn host(&mut self) -> Host<'_> {
        Host { interp: &mut self.interp, robot: &self.robot }
    }

    /// [`Host::start_trace`].
    pub fn start_trace(&mut self, path: &Path, info: &TraceInfo) -> Result<(), RecordError> {
        self.host().start_trace(path, info)
    }

    /// [`Host::finish_trace`].
    pub fn finish_trace(&mut self) -> Option<Result<TraceSummary, RecordError>> {
        self.host().finish_trace()
    }

    /// [`Host::compile`].
    pub fn compile(&mut self, name: &str, text: &str, role: Role) -> Result<Unit, Vec<Diagnostic>> {
        self.host().compile(name, text, role)
    }

    /// [`Host::compile_in`].
    pub fn compile_in(&mut self, lang: Lang, name: &str, text: &str, role: Role) -> Result<Unit, Vec<Diagnostic>> {
        self.host().compile_in(lang, name, text, role)
    }

    /// [`Host::run`].
    pub fn run(&mut self, unit: &Unit) -> Result<Option<Value>, RuntimeError> {
        self.host().run(unit)
    }

    /// [`Host::call`].
    pub fn call(&mut self, callee: &Value, args: Vec<Value>) -> Result<Option<Value>, RuntimeError> {
        self.host().call(callee, args)
    }

    /// [`Host::log_error`].
    pub fn log_error(&mut self, message: &str) {
        self.host().log_error(message);
    }
}

/// A session borrowed from its parts: an interpreter and the robot it is attached to.
pub struct Host<'a> {
    interp: &'a mut Interpreter,
    robot: &'a SimRobot,
}

impl<'a> Host<'a> {
    /// The session of `interp`, which [`Session::new`] attached to `robot`.
    pub fn new(interp: &'a mut Interpreter, robot: &'a SimRobot) -> Host<'a> {
        Host { interp, robot }
    }

    /// Starts recording the run to a trace at `path` (finishing any trace being recorded).
    /// `info.sources` are attached at the start; compiling them later attaches nothing more.
    pub fn start_trace(&mut self, path: &Path, info: &TraceInfo) -> Result<(), RecordError> {
        trace::start(&mut self.robot.lock(), path, info)?;
        self.program_events_to_observers();
        Ok(())
    }

    /// Finishes the trace being recorded, if any (what ended the run was logged where it
    /// happened: [`Host::run`], [`Host::compile`], [`Host::guarded`], [`Host::log_error`]).
    pub fn finish_trace(&mut self) -> Option<Result<TraceSummary, RecordError>> {
        self.unobserve(trace::finish)
    }

    /// Takes an observer off the simulation with `take`; when nobody watches any more,
    /// statements cost the interpreter one branch again.
    fn unobserve<T>(&mut self, take: impl FnOnce(&mut crate::sim::Sim) -> T) -> T {
        let mut sim = self.robot.lock();
        let taken = take(&mut sim);
        let observed = sim.is_observed();
        drop(sim);
        if !observed {
            self.interp.set_observer(None);
        }
        taken
    }

    /// Starts a live view of the run on `address` (`HOST:PORT`; port 0: a free one) in
    /// messages of `format`, replacing one running; where it listens.
    pub fn start_live(
        &mut self,
        address: &str,
        format: trace::Format,
    ) -> Result<std::net::SocketAddr, trace::live::LiveError> {
        let bound = trace::live::start(&mut self.robot.lock(), address, format)?;
        self.program_events_to_observers();
        Ok(bound)
    }

    /// Stops the live view, if one runs; how many events it dropped.
    pub fn stop_live(&mut self) -> Option<u64> {
        self.unobserve(trace::live::stop)
    }

    /// Runs simulated time at `pace` (`None`: as fast as it goes).
    pub fn set_pace(&mut self, pace: Option<crate::pace::Pace>) {
        let mut sim = self.robot.lock();
        sim.remove_observer::<crate::pace::Pacer>();
        if let Some(pace) = pace {
            let dt_s = sim.options().physics.dt_s;
            sim.add_observer(Box::new(crate::pace::Pacer::new(pace, dt_s)));
        }
    }

    /// Adds another observer of the simulation (a live view, a test's recorder), which is
    /// also told the program's statements, output and errors.
    pub fn observe(&mut self, observer: Box<dyn SimObserver>) {
        self.robot.lock().add_observer(observer);
        self.program_events_to_observers();
    }

    fn program_events_to_observers(&mut self) {
        self.interp.set_observer(Some(Box::new(ProgramEvents(self.robot.clone()))));
    }

    /// Compiles `text` as the source `name`. Observers are shown the source; a source that
    /// does not compile is told them as an error, and its diagnostics returned.
    pub fn compile(&mut self, name: &str, text: &str, role: Role) -> Result<Unit, Vec<Diagnostic>> {
        self.compile_in(Lang::Aml, name, text, role)
    }

    /// [`Host::compile`] of a source in either language (AL is checked and lowered onto
    /// the same compiled form; the trace records its text as written).
    pub fn compile_in(&mut self, lang: Lang, name: &str, text: &str, role: Role) -> Result<Unit, Vec<Diagnostic>> {
        {
            let mut sim = self.robot.lock();
            if sim.is_observed() {
                sim.host_event(HostEvent::Source { name, text });
            }
        }
        let compiled = self.interp.compile_in(lang, name, text, role == Role::Library);
        compiled.inspect_err(|diagnostics| {
            let mut sim = self.robot.lock();
            if sim.is_observed() {
                let rendered: String = diagnostics.iter().map(|d| self.interp.render(d, false)).collect();
                let message = format!("syntax errors in {name}: nothing of it ran\n{}", rendered.trim_end());
                sim.host_event(HostEvent::Error(&message));
            }
        })
    }

    /// Runs a compiled unit; an uncaught error is told to the observers and returned.
    pub fn run(&mut self, unit: &Unit) -> Result<Option<Value>, RuntimeError> {
        let result = self.interp.run(unit);
        self.uncaught(result)
    }

    /// Calls a subroutine (or a builtin, or a host function); an uncaught error is told to
    /// the observers and returned.
    pub fn call(&mut self, callee: &Value, args: Vec<Value>) -> Result<Option<Value>, RuntimeError> {
        let result = self.interp.call(callee, args);
        self.uncaught(result)
    }

    fn uncaught<T>(&mut self, result: Result<T, RuntimeError>) -> Result<T, RuntimeError> {
        if let Err(error) = &result {
            let mut sim = self.robot.lock();
            if sim.is_observed() {
                let rendered = self.interp.render_error(error, false);
                sim.host_event(HostEvent::Uncaught { rendered: &rendered, error, sources: self.interp.sources() });
            }
        }
        result
    }

    /// Tells the observers of an error the host found itself (a test's verdict).
    pub fn log_error(&mut self, message: &str) {
        let mut sim = self.robot.lock();
        if sim.is_observed() {
            sim.host_event(HostEvent::Error(message));
        }
    }

    /// Runs `job`; a panic in it (a bug) becomes its message, which the observers are told.
    pub fn guarded<T>(&mut self, job: impl FnOnce(&mut Host<'_>) -> T) -> Result<T, String> {
        let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(self)));
        ran.map_err(|panic| {
            let message = format!("internal error in aml (a bug; please report it): {}", panic_message(&*panic));
            self.log_error(&message);
            message
        })
    }

    /// The interpreter.
    pub fn interp(&mut self) -> &mut Interpreter {
        self.interp
    }

    /// The simulated robot.
    pub fn robot(&self) -> &SimRobot {
        self.robot
    }
}

pub use crate::sim::panic_message;

/// An interpreter for `aml check`: the robot's names bound, the prelude loaded, no robot.
pub fn checker(info: &RobotInfo) -> Result<Interpreter, SessionError> {
    let mut interp = Interpreter::new();
    interp.bind_robot_names(info);
    interp.load_prelude().map_err(|error| SessionError::Prelude(format!("{error:?}")))?;
    Ok(interp)
}

/// The program's statements and calls, to the simulation's observers.
struct ProgramEvents(SimRobot);

impl Observer for ProgramEvents {
    fn program_event(&mut self, event: &ProgramEvent<'_>) {
        self.0.lock().host_event(HostEvent::Program(event));
    }
}

/// Program output to the host's output, and to the simulation's observers.
struct ObservedOutput {
    inner: Box<dyn Output>,
    robot: SimRobot,
}

impl Output for ObservedOutput {
    fn write(&mut self, text: &str) {
        self.inner.write(text);
        let mut sim = self.robot.lock();
        if sim.is_observed() {
            sim.host_event(HostEvent::Output(text));
        }
    }
}

/// Stops a run after a wall-time limit, or when another flag (Ctrl-C for a whole test run)
/// is set; it watches until it is dropped.
#[derive(Debug)]
pub struct Watchdog {
    _done: Option<Sender<()>>,
}

/// How often a watchdog looks at its flag.
const WATCH_EVERY: Duration = Duration::from_millis(50);

impl Watchdog {
    /// Requests [`StopReason::Timeout`] on `stop` after `limit` of wall time, or
    /// [`StopReason::Interrupt`] once `interrupt` is set. With neither it does nothing.
    pub fn start(stop: StopFlag, limit: Option<Duration>, interrupt: Option<StopFlag>) -> Watchdog {
        if limit.is_none() && interrupt.is_none() {
            return Watchdog { _done: None };
        }
        let (done, watched) = std::sync::mpsc::channel::<()>();
        std::thread::spawn(move || {
            let started = Instant::now();
            loop {
                let wait = match limit {
                    Some(limit) if interrupt.is_none() => limit.saturating_sub(started.elapsed()),
                    Some(limit) => limit.saturating_sub(started.elapsed()).min(WATCH_EVERY),
                    None => WATCH_EVERY,
                };
                match watched.recv_timeout(wait) {
                    Err(RecvTimeoutError::Timeout) => {}
                    // The run ended.
                    Ok(()) | Err(RecvTimeoutError::Disconnected) => return,
                }
                if interrupt.as_ref().is_some_and(StopFlag::is_set) {
                    stop.request(StopReason::Interrupt);
                    return;
                }
                if limit.is_some_and(|limit| started.elapsed() >= limit) {
                    stop.request(StopReason::Timeout);
                    return;
                }
            }
        });
        Watchdog { _done: Some(done) }
    }
}
