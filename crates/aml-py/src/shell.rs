//! `aml.Shell`: an interpreter on a simulated cell, driven from Python.
//!
//! Threads: a `Shell` is shared freely between Python threads. Work that runs AML (or the
//! simulation) takes the shell's session lock and runs with the GIL released, on a worker
//! thread of its own, while the calling thread waits, looking for Ctrl-C (Python's signal
//! handlers) and the time limit every 20 ms; so several shells in several threads run in
//! parallel, and Ctrl-C in a notebook stops the arm at its deceleration limit. Queries of
//! the world (`qposition`, `sensors`, `objects`, ...) lock only the simulation, so a Python
//! function that AML calls may use them; running AML on the same shell from inside such a
//! function is refused (`ShellBusyError`) rather than deadlocking.

use crate::convert::{frame_to_py, from_py, to_py, type_name};
use crate::errors::{Failure, aml_error, file_error, unreadable};
use crate::host_fn;
use crate::output::PyOutput;
use aml_core::diagnostics::ErrorKind;
use aml_core::eval::Lang;
use aml_core::robot::{Robot, RobotInfo, StopFlag, StopReason};
use aml_core::value::Value;
use aml_sim::session::{Role, Watchdog, panic_message};
use aml_sim::trace::TraceInfo;
use aml_sim::{Session, SimRobot};
use pyo3::PyTraverseError;
use pyo3::exceptions::{PyKeyboardInterrupt, PyTypeError, PyValueError};
use pyo3::gc::PyVisit;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{RecvTimeoutError, channel};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::ThreadId;
use std::time::Duration;

/// How often a waiting caller looks for Ctrl-C and the time limit.
const POLL: Duration = Duration::from_millis(20);

/// The worker thread's stack (the interpreter grows its own on deep recursion).
const WORKER_STACK: usize = 8 << 20;

pub(crate) fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The session and what belongs to it; `None` in the shell once it is closed.
struct State {
    session: Session,
    /// Sources run so far, for their names (`<python 3>`).
    inputs: u64,
}

/// The shells recording traces, so that the traces are finished when Python exits even if
/// a shell was never closed or collected (`aml` registers `_finish_traces` with `atexit`).
static TRACING: Mutex<Vec<(u64, SimRobot)>> = Mutex::new(Vec::new());
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// Finishes the trace of every shell still recording (called at interpreter exit).
#[pyfunction]
pub fn _finish_traces() {
    let shells = std::mem::take(&mut *lock(&TRACING));
    for (_, robot) in shells {
        let _ = aml_sim::trace::finish(&mut robot.lock());
    }
}

/// The Python functions a shell's program may call, by name; `None` once the collector has
/// cleared them.
pub(crate) type Functions = Arc<Mutex<Vec<(String, Option<Py<PyAny>>)>>>;

/// What a run on the worker thread gave: its result, or the panic's message.
type Ran<T> = Result<T, String>;

/// An AML shell on a simulated robot and workcell.
///
/// ``Shell()`` is the RS-1 in its default workcell; ``robot`` (a URDF, or its companion
/// ``.toml``) and ``world`` (a world ``.toml``) replace them; ``seed`` seeds the sensor and
/// camera noise; ``trace`` records everything from now until :meth:`close` to that MCAP
/// file; ``output`` is where ``DISPLAY`` writes (any object with ``write``; default
/// ``sys.stdout``). ``live`` (``"HOST:PORT"``, port 0 for a free one; see :attr:`live`)
/// serves the run to the Foxglove app as it happens, at real time unless ``pace`` (a rate
/// of real time) says otherwise; ``pace`` alone paces a run without a view.
/// ``trace_encoding`` is how the trace and the view encode their messages: ``"protobuf"``
/// (the default) or ``"json"``; ``tf_rate`` how often (Hz) they give the moving frames'
/// poses on ``/tf`` (default 100; 1000 for every tick; and at every event). ``lang`` is
/// the language :meth:`run` reads: ``"aml"`` (the default) or ``"al"`` (Stanford's AL, on
/// the same session); :meth:`run_file` reads ``.al`` files as AL and ``.aml`` files as AML.
#[pyclass(module = "aml", name = "Shell", frozen)]
pub struct Shell {
    id: u64,
    robot: SimRobot,
    info: RobotInfo,
    stop: StopFlag,
    state: Mutex<Option<State>>,
    closed: AtomicBool,
    /// The thread running AML for this shell now, if any (re-entry from it is refused).
    runner: Mutex<Option<ThreadId>>,
    /// The Python exception behind the last failure of a Python function AML called, by
    /// the message AML saw, to chain to the error that ends the run.
    host_failure: Arc<Mutex<Option<(String, PyErr)>>>,
    /// The Python functions given to `define`, by name. They live here rather than in the
    /// interpreter's host functions (which look them up), so that Python's garbage collector
    /// sees them (`__traverse__`) and can break a cycle through the shell (`__clear__`): a
    /// function that uses its own shell is the common case.
    functions: Functions,
    trace: Option<PathBuf>,
    /// Where the live view listens.
    live: Option<String>,
    /// The language `run` reads.
    lang: Lang,
    label: String,
}

/// A robot or world file as a host names it: `FileNotFoundError` when it does not exist,
/// `SetupError` when it cannot be used.
fn load<T>(
    py: Python<'_>,
    path: Option<&Path>,
    what: &str,
    load: impl FnOnce(Option<&Path>) -> Result<T, aml_sim::cell::CellError>,
) -> PyResult<T> {
    if let Some(path) = path
        && let Err(err) = std::fs::metadata(path)
    {
        return Err(file_error(path, &err, what));
    }
    load(path).map_err(|e| aml_error(py, "SetupError", e.to_string()))
}

impl Shell {
    /// The simulated robot, while the shell is open.
    pub(crate) fn sim_robot(&self, py: Python<'_>) -> PyResult<&SimRobot> {
        self.check_open(py)?;
        Ok(&self.robot)
    }

    /// An arm's number (1, 2, ...) as its index, or a ``ValueError``.
    fn arm_index(&self, arm: i64) -> PyResult<usize> {
        let arms = self.info.arms.len();
        match usize::try_from(arm) {
            Ok(n) if (1..=arms).contains(&n) => Ok(n - 1),
            _ => Err(PyValueError::new_err(format!(
                "arm {arm}: the robot has {}",
                if arms == 1 { "one arm, arm 1".to_string() } else { format!("arms 1 to {arms}") }
            ))),
        }
    }

    fn check_open(&self, py: Python<'_>) -> PyResult<()> {
        if self.closed.load(Ordering::SeqCst) {
            return Err(aml_error(py, "ShellClosedError", "the shell is closed"));
        }
        Ok(())
    }

    /// Refuses AML from inside a Python function this shell's program is calling (it would
    /// wait for itself).
    fn check_not_reentrant(&self, py: Python<'_>) -> PyResult<()> {
        if *lock(&self.runner) == Some(std::thread::current().id()) {
            return Err(aml_error(
                py,
                "ShellBusyError",
                "this shell is running a program that called this Python function; a function AML calls cannot run AML on the same shell (use another Shell, or return a value)",
            ));
        }
        Ok(())
    }

    /// Runs `job` on the session with the GIL released, without a worker thread (for
    /// quick work: definitions, variables, reset).
    fn with_session<T: Send>(
        &self,
        py: Python<'_>,
        job: impl FnOnce(&mut State, &SimRobot) -> T + Send,
    ) -> PyResult<T> {
        self.check_open(py)?;
        self.check_not_reentrant(py)?;
        let done = py.detach(|| {
            let mut guard = lock(&self.state);
            guard.as_mut().map(|state| job(state, &self.robot))
        });
        done.ok_or_else(|| aml_error(py, "ShellClosedError", "the shell is closed"))
    }

    /// Runs `job` (AML, or the simulation) on a worker thread with the GIL released; the
    /// caller waits, turning Ctrl-C into an interrupt of the program (then raised here as
    /// `KeyboardInterrupt`) and stopping it after `timeout` seconds of wall time.
    fn run_job<T: Send>(
        &self,
        py: Python<'_>,
        timeout: Option<f64>,
        job: impl FnOnce(&mut State, &SimRobot) -> T + Send,
    ) -> PyResult<T> {
        self.check_open(py)?;
        self.check_not_reentrant(py)?;
        let limit = match timeout {
            None => None,
            Some(seconds) if seconds.is_finite() && seconds >= 0.0 => Some(Duration::from_secs_f64(seconds)),
            Some(seconds) => {
                return Err(PyValueError::new_err(format!(
                    "timeout must be a number of seconds >= 0, found {seconds}"
                )));
            }
        };
        let stop = self.stop.clone();
        let outcome: Option<(Ran<T>, Option<PyErr>)> = py.detach(|| {
            let mut guard = lock(&self.state);
            let state = guard.as_mut()?;
            stop.clear();
            let _watchdog = Watchdog::start(stop.clone(), limit, None);
            let robot = &self.robot;
            let runner = &self.runner;
            Some(std::thread::scope(|scope| {
                let (done_tx, done_rx) = channel::<()>();
                let worker = std::thread::Builder::new().name("aml".to_string()).stack_size(WORKER_STACK).spawn_scoped(
                    scope,
                    move || {
                        *lock(runner) = Some(std::thread::current().id());
                        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(state, robot)));
                        *lock(runner) = None;
                        let _ = done_tx.send(());
                        result.map_err(|panic| panic_message(&*panic))
                    },
                );
                let worker = match worker {
                    Ok(worker) => worker,
                    Err(err) => return (Err(format!("cannot start a thread to run on: {err}")), None),
                };
                let mut interrupt = None;
                loop {
                    match done_rx.recv_timeout(POLL) {
                        Ok(()) | Err(RecvTimeoutError::Disconnected) => break,
                        Err(RecvTimeoutError::Timeout) => {}
                    }
                    if interrupt.is_none()
                        && let Err(err) = Python::attach(|py| py.check_signals())
                    {
                        stop.request(StopReason::Interrupt);
                        interrupt = Some(err);
                    }
                }
                let result = worker.join().unwrap_or_else(|_| Err("a panic".to_string()));
                (result, interrupt)
            }))
        });
        let Some((result, interrupt)) = outcome else {
            return Err(aml_error(py, "ShellClosedError", "the shell is closed"));
        };
        if let Some(interrupt) = interrupt {
            return Err(interrupt);
        }
        result.map_err(|what| {
            aml_error(py, "AmlError", format!("internal error in aml (a bug; please report it): {what}"))
        })
    }

    /// Compiles and runs `source` as `name`, returning the last statement's value.
    fn execute(
        &self,
        py: Python<'_>,
        lang: Lang,
        name: Option<String>,
        source: String,
        timeout: Option<f64>,
    ) -> PyResult<Option<Value>> {
        *lock(&self.host_failure) = None;
        let result = self.run_job(py, timeout, move |state, _| {
            state.inputs += 1;
            let name = name.unwrap_or_else(|| format!("<python {}>", state.inputs));
            let session = &mut state.session;
            let unit = session
                .compile_in(lang, &name, &source, Role::Program)
                .map_err(|diagnostics| Failure::syntax(session.interp(), &diagnostics))?;
            session.run(&unit).map_err(|error| Failure::runtime(session.interp(), &error))
        })?;
        result.map_err(|failure| self.raise(py, failure))
    }

    /// The exception for a failure; a Python function's own exception becomes its cause.
    fn raise(&self, py: Python<'_>, failure: Failure) -> PyErr {
        let cause = lock(&self.host_failure).take();
        if failure.kind() == Some(ErrorKind::Interrupt)
            && let Some((_, original)) = &cause
            && original.is_instance_of::<PyKeyboardInterrupt>(py)
        {
            return original.clone_ref(py);
        }
        let message = failure.message().to_string();
        let error = failure.into_py_err(py);
        if let Some((said, original)) = cause
            && message.contains(&said)
        {
            error.set_cause(py, Some(original));
        }
        error
    }
}

#[pymethods]
impl Shell {
    #[new]
    // `tf_rate`'s default is `Format::DEFAULT_TF_RATE_HZ`, written out so that the signature
    // Python sees shows it.
    #[pyo3(signature = (
        robot = None, world = None, seed = 0, trace = None, output = None, live = None, pace = None,
        trace_encoding = "protobuf", tf_rate = 100.0, lang = "aml"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: Option<PathBuf>,
        world: Option<PathBuf>,
        seed: u64,
        trace: Option<PathBuf>,
        output: Option<Py<PyAny>>,
        live: Option<String>,
        pace: Option<f64>,
        trace_encoding: &str,
        tf_rate: f64,
        lang: &str,
    ) -> PyResult<Shell> {
        let lang =
            Lang::parse(lang).ok_or_else(|| PyValueError::new_err(format!("lang is 'aml' or 'al', found '{lang}'")))?;
        let encoding = aml_sim::trace::Encoding::from_name(trace_encoding).ok_or_else(|| {
            PyValueError::new_err(format!("trace_encoding is 'protobuf' or 'json', found '{trace_encoding}'"))
        })?;
        let format = aml_sim::trace::Format { encoding, ..Default::default() }
            .with_tf_rate(tf_rate)
            .map_err(|e| PyValueError::new_err(format!("tf_rate: {e}")))?;
        let pace = match pace {
            None => None,
            Some(rate) => Some(aml_sim::pace::Pace::new(rate).ok_or_else(|| {
                PyValueError::new_err(format!("pace is a rate of real time above 0 and up to 1e6, found {rate}"))
            })?),
        };
        if let Some(target) = &output
            && !target.bind(py).hasattr("write")?
        {
            return Err(PyTypeError::new_err(format!(
                "output must have a write(str) method (a file, io.StringIO), found a {}",
                type_name(target.bind(py))
            )));
        }
        if trace.is_some() || live.is_some() {
            // The schemas' descriptors built while the robot and world are read.
            aml_sim::trace::prepare(encoding);
        }
        let model = load(py, robot.as_deref(), "the robot description", aml_sim::cell::robot_model)?;
        let world_model = load(py, world.as_deref(), "the world", aml_sim::cell::world)?;
        let sim = py
            .detach(|| aml_sim::cell::simulate(&model, &world_model, seed))
            .map_err(|e| aml_error(py, "SetupError", e.to_string()))?;
        let label = format!("{} in {}", model.name, world_model.name);
        let mut session = Session::new(sim.clone(), Box::new(PyOutput { target: output }))
            .map_err(|e| aml_error(py, "AmlError", e.to_string()))?;
        let id = NEXT_ID.fetch_add(1, Ordering::SeqCst);
        if let Some(path) = &trace {
            let argv: Vec<String> = py
                .import("sys")
                .and_then(|sys| sys.getattr("argv"))
                .and_then(|argv| argv.extract())
                .unwrap_or_default();
            let mut info = TraceInfo::new(Vec::new(), format!("python {}", argv.join(" ")));
            info.format = format;
            session
                .start_trace(path, &info)
                .map_err(|e| aml_error(py, "SetupError", format!("cannot record the trace: {e}")))?;
            lock(&TRACING).push((id, sim.clone()));
        }
        let live = match &live {
            Some(address) => {
                let bound = py
                    .detach(|| session.host().start_live(address, format))
                    .map_err(|e| aml_error(py, "SetupError", e.to_string()))?;
                // With a view, real time unless a pace is given.
                session.host().set_pace(pace.or(aml_sim::pace::Pace::new(1.0)));
                Some(bound.to_string())
            }
            None => {
                session.host().set_pace(pace);
                None
            }
        };
        let info = sim.info().clone();
        Ok(Shell {
            id,
            stop: session.stop_flag(),
            robot: sim,
            info,
            state: Mutex::new(Some(State { session, inputs: 0 })),
            closed: AtomicBool::new(false),
            runner: Mutex::new(None),
            host_failure: Arc::new(Mutex::new(None)),
            functions: Arc::new(Mutex::new(Vec::new())),
            trace,
            live,
            lang,
            label,
        })
    }

    /// Runs AML statements (AL's, for a shell made with ``lang="al"``; a program, or a few
    /// lines). Their output goes to the shell's
    /// output; an uncaught error raises ``AmlRuntimeError`` (or ``ProtectiveStop``,
    /// ``LimitError``) and a program that does not parse raises ``AmlSyntaxError`` before
    /// anything runs. ``name`` names the source in messages and traces; ``timeout`` stops it
    /// after that many seconds of wall time (kind ``'TIMEOUT'``). Ctrl-C stops it and raises
    /// ``KeyboardInterrupt``.
    #[pyo3(signature = (source, *, name = None, timeout = None))]
    fn run(&self, py: Python<'_>, source: String, name: Option<String>, timeout: Option<f64>) -> PyResult<()> {
        self.execute(py, self.lang, name, source, timeout).map(|_| ())
    }

    /// Runs an AML file, like ``aml run FILE`` (an ``.al`` file as AL, an ``.aml`` file as
    /// AML, any other in the shell's language).
    #[pyo3(signature = (path, *, timeout = None))]
    fn run_file(&self, py: Python<'_>, path: PathBuf, timeout: Option<f64>) -> PyResult<()> {
        self.check_open(py)?;
        let text =
            aml_sim::files::read_text(&path, aml_sim::files::FileKind::Text).map_err(
                |reason| match std::fs::metadata(&path) {
                    Err(e) => file_error(&path, &e, "the program"),
                    Ok(_) => unreadable(&path, &reason, "the program"),
                },
            )?;
        let lang = match path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()) {
            Some(e) if e == "al" => Lang::Al,
            Some(e) if e == "aml" => Lang::Aml,
            _ => self.lang,
        };
        self.execute(py, lang, Some(path.display().to_string()), text, timeout).map(|_| ())
    }

    /// The value of an AML expression: ``int``, ``float``, ``str``, nested ``tuple`` for an
    /// aggregate (``aml.Frame.from_value`` makes a frame of one), ``aml.AmlObject`` for a
    /// subroutine or monitor, ``None`` for a call that returns nothing.
    #[pyo3(signature = (expr, *, timeout = None))]
    fn eval(&self, py: Python<'_>, expr: String, timeout: Option<f64>) -> PyResult<Option<Py<PyAny>>> {
        let mut source = expr.trim_end().to_string();
        if !source.ends_with(';') {
            // On a line of its own after a trailing comment.
            source.push_str(if source.contains("--") { "\n;" } else { ";" });
        }
        let value = self.execute(py, Lang::Aml, Some("<eval>".to_string()), source, timeout)?;
        value.map(|v| to_py(py, &v)).transpose()
    }

    /// Calls an AML subroutine (by name, or an ``AmlObject``) with Python arguments.
    #[pyo3(signature = (subr, *args, timeout = None))]
    fn call(
        &self,
        py: Python<'_>,
        subr: &Bound<'_, PyAny>,
        args: &Bound<'_, PyTuple>,
        timeout: Option<f64>,
    ) -> PyResult<Option<Py<PyAny>>> {
        let callee = match subr.extract::<String>() {
            Ok(name) => {
                let (subr, other) = self.with_session(py, |state, _| {
                    (state.session.interp().subroutine(&name), state.session.interp().global(&name))
                })?;
                match (subr, other) {
                    (Some(subr), _) => subr,
                    (None, Some(other)) => {
                        return Err(PyTypeError::new_err(format!(
                            "{} is {}, not a subroutine",
                            name.to_uppercase(),
                            other.describe()
                        )));
                    }
                    (None, None) => {
                        return Err(PyValueError::new_err(format!("there is no subroutine {}", name.to_uppercase())));
                    }
                }
            }
            Err(_) => match from_py(subr) {
                Ok(value @ (Value::Subr(_) | Value::Builtin(_) | Value::Host(_))) => value,
                _ => {
                    return Err(PyTypeError::new_err(format!(
                        "call() needs a subroutine's name or an AmlObject, found a {}",
                        type_name(subr)
                    )));
                }
            },
        };
        let mut values = Vec::with_capacity(args.len());
        for (index, arg) in args.iter().enumerate() {
            values.push(from_py(&arg).map_err(|what| PyTypeError::new_err(format!("argument {}: {what}", index + 1)))?);
        }
        *lock(&self.host_failure) = None;
        let result = self.run_job(py, timeout, move |state, _| {
            let session = &mut state.session;
            session.call(&callee, values).map_err(|error| Failure::runtime(session.interp(), &error))
        })?;
        let value = result.map_err(|failure| self.raise(py, failure))?;
        value.map(|v| to_py(py, &v)).transpose()
    }

    /// Makes a Python function callable from AML as ``name``: its arguments arrive as Python
    /// values (see ``eval``), its result goes back as an AML value (``None``: no value). An
    /// exception it raises becomes an AML runtime error of kind ``'USER'``, which ``TRY``
    /// catches (uncaught, it is the ``__cause__`` of the ``AmlRuntimeError``); a result AML
    /// cannot hold is an error of kind ``'TYPE'``. It replaces a subroutine or variable of
    /// that name; system subroutines and constants cannot be replaced.
    fn define(&self, py: Python<'_>, name: String, function: Bound<'_, PyAny>) -> PyResult<()> {
        if !function.is_callable() {
            return Err(PyTypeError::new_err(format!("define() needs a callable, found a {}", type_name(&function))));
        }
        let upper = name.to_ascii_uppercase();
        let (min, max) = host_fn::arity(py, &function, &upper)?;
        let index = {
            let mut functions = lock(&self.functions);
            let index = functions.iter().position(|(name, _)| *name == upper).unwrap_or(functions.len());
            if index == functions.len() {
                functions.push((upper.clone(), None));
            }
            functions[index].1 = Some(function.unbind());
            index
        };
        let body = host_fn::calling(self.functions.clone(), index, self.host_failure.clone(), upper.clone());
        let defined =
            self.with_session(py, move |state, _| state.session.interp_mut().define_host(&upper, min, max, body))?;
        defined.map_err(|e| PyValueError::new_err(e.message))
    }

    /// The value of an AML global variable or constant (``KeyError`` if it has none).
    fn __getitem__(&self, py: Python<'_>, name: String) -> PyResult<Py<PyAny>> {
        let value = self.with_session(py, |state, _| state.session.interp().global(&name))?;
        match value {
            Some(value) => to_py(py, &value),
            None => Err(pyo3::exceptions::PyKeyError::new_err(name.to_uppercase())),
        }
    }

    /// Sets an AML global variable (``shell["FEEDER"] = frame``).
    fn __setitem__(&self, py: Python<'_>, name: String, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let value = from_py(value).map_err(PyTypeError::new_err)?;
        let set = self.with_session(py, |state, _| state.session.interp_mut().set_global(&name, value))?;
        set.map_err(|e| PyValueError::new_err(e.message))
    }

    /// The joint positions, in AML's joint order and units (in, deg): ``QPOSITION()``.
    fn qposition<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        self.check_open(py)?;
        let positions = py.detach(|| self.robot.lock().positions().to_vec());
        PyTuple::new(py, positions)
    }

    /// The joint names, in AML's order.
    #[getter]
    pub(crate) fn joint_names(&self) -> Vec<String> {
        self.info.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// The sensor names, in the robot's order.
    #[getter]
    fn sensor_names(&self) -> Vec<String> {
        self.info.sensors.iter().map(|s| s.name.clone()).collect()
    }

    /// Every sensor's latest reading, by name (ozf for forces, in for the LED beam).
    fn sensors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.check_open(py)?;
        let readings = py.detach(|| self.robot.lock().readings().to_vec());
        let dict = PyDict::new(py);
        for (sensor, reading) in self.info.sensors.iter().zip(readings) {
            dict.set_item(&sensor.name, reading)?;
        }
        Ok(dict)
    }

    /// The tool frame of arm ``arm`` (``QFRAME(arm)``; arm 1 by default) as an ``aml.Frame``.
    #[pyo3(signature = (arm = 1))]
    fn frame(&self, py: Python<'_>, arm: i64) -> PyResult<Py<PyAny>> {
        self.check_open(py)?;
        let arm = self.arm_index(arm)?;
        let frame = py.detach(|| self.robot.tool_frame(arm));
        frame_to_py(py, &frame)
    }

    /// How many arms the robot has (2 for ``robots/dual``).
    #[getter]
    fn arms(&self) -> usize {
        self.info.arms.len()
    }

    /// The arm (1, 2, ...) whose hand holds ``held``, or ``None``.
    #[getter]
    fn held_by(&self, py: Python<'_>) -> PyResult<Option<usize>> {
        self.check_open(py)?;
        Ok(py.detach(|| self.robot.lock().holding_arm().map(|arm| arm + 1)))
    }

    /// What each hand holds, arm 1's first: an object's name or ``None`` for each arm.
    #[getter]
    fn hands(&self, py: Python<'_>) -> PyResult<Vec<Option<String>>> {
        self.check_open(py)?;
        let arms = self.info.arms.len();
        Ok(py.detach(|| {
            let sim = self.robot.lock();
            (0..arms).map(|arm| sim.held_by(arm).map(str::to_string)).collect()
        }))
    }

    /// Stores where the robot is now as the AML variable ``name`` (upper-cased) and returns
    /// it, as ``:teach`` does at the REPL: the tool frame as an ``aml.Frame``, or with
    /// ``joints=True`` the joint positions. ``ValueError`` for a name that cannot be a
    /// variable (not a name, a word of the language, a system subroutine, a robot's name).
    #[pyo3(signature = (name, *, joints = false, arm = 1))]
    fn teach(&self, py: Python<'_>, name: String, joints: bool, arm: i64) -> PyResult<Py<PyAny>> {
        self.check_open(py)?;
        let name = aml_sim::teach::point_name(&name).map_err(PyValueError::new_err)?;
        let arm = self.arm_index(arm)?;
        let pose = py.detach(|| aml_sim::teach::Pose::of(&self.robot.lock(), joints, arm));
        let value = pose.value();
        let set = self.with_session(py, |state, _| state.session.interp_mut().set_global(&name, value))?;
        set.map_err(|e| PyValueError::new_err(format!("cannot teach {name}: {}", e.message)))?;
        match pose {
            aml_sim::teach::Pose::Tool(frame) => frame_to_py(py, &frame),
            aml_sim::teach::Pose::Joints(positions) => Ok(PyTuple::new(py, positions)?.into_any().unbind()),
        }
    }

    /// One jog step, as ``:jog`` makes at the REPL: ``target`` is a joint's name (``'JX'``), or
    /// ``'X'``, ``'Y'``, ``'Z'`` (the tool along the world's axis, ``step`` inches) or ``'RX'``,
    /// ``'RY'``, ``'RZ'`` (about it through the tool's point, degrees), with the arm's number
    /// for another arm's tool (``'X2'``, ``'RZ2'``); ``speed`` is the speed fraction for this
    /// step (the shell's own is kept). A step the robot cannot make raises as ``run`` does.
    #[pyo3(signature = (target, step = 1.0, *, speed = 0.5))]
    fn jog(&self, py: Python<'_>, target: String, step: f64, speed: f64) -> PyResult<()> {
        self.check_open(py)?;
        let names = self.joint_names();
        let arms = self.info.arms.len();
        let jog = aml_sim::teach::JogTarget::parse(&target, &names, arms).ok_or_else(|| {
            let tools = if arms == 1 { String::new() } else { format!(", or those with an arm's number 2 to {arms}") };
            PyValueError::new_err(format!(
                "{target} is neither a joint ({}) nor X, Y, Z, RX, RY or RZ{tools}",
                names.join(", ")
            ))
        })?;
        if !step.is_finite() {
            return Err(PyValueError::new_err(format!("a jog step must be a finite number, not {step}")));
        }
        if !(speed > 0.0 && speed <= 1.0) {
            return Err(PyValueError::new_err(format!("a jog speed is a fraction in (0, 1], not {speed}")));
        }
        let was = self.execute(py, Lang::Aml, Some("<jog>".to_string()), "SPEED();".to_string(), None)?;
        let moved = self.execute(
            py,
            Lang::Aml,
            Some("<jog>".to_string()),
            aml_sim::teach::jog_statement(&jog, step, speed),
            None,
        );
        if let Some(was) = was {
            self.execute(py, Lang::Aml, Some("<jog>".to_string()), format!("SPEED({});", was.repr()), None)?;
        }
        moved.map(|_| ())
    }

    /// Every object's true pose in the workcell (inches), by name.
    fn objects<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.check_open(py)?;
        let poses = py.detach(|| self.robot.lock().object_poses());
        let dict = PyDict::new(py);
        for (name, pose) in poses {
            dict.set_item(name, frame_to_py(py, &aml_sim::kinematics::frame_of_pose(&pose))?)?;
        }
        Ok(dict)
    }

    /// The object a hand holds (of two, arm 1's), or ``None``; ``held_by`` says whose, ``hands``
    /// what each holds.
    #[getter]
    fn held(&self, py: Python<'_>) -> PyResult<Option<String>> {
        self.check_open(py)?;
        Ok(py.detach(|| self.robot.lock().held_object().map(str::to_string)))
    }

    /// Simulated seconds since the start (or the last ``reset``).
    #[getter]
    fn time(&self, py: Python<'_>) -> PyResult<f64> {
        self.check_open(py)?;
        Ok(py.detach(|| self.robot.lock().time()))
    }

    /// The trace file being recorded, or ``None``.
    #[getter]
    fn trace(&self) -> Option<String> {
        self.trace.as_ref().map(|p| p.display().to_string())
    }

    /// Where the live view listens (``HOST:PORT``; the port chosen when 0 was asked for), or
    /// None.
    #[getter]
    fn live(&self) -> Option<String> {
        self.live.clone()
    }

    /// Whether the shell is closed.
    #[getter]
    fn closed(&self) -> bool {
        self.closed.load(Ordering::SeqCst)
    }

    /// Lets ``seconds`` of simulated time pass with the arm still (objects keep moving).
    fn step(&self, py: Python<'_>, seconds: f64) -> PyResult<()> {
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(PyValueError::new_err(format!("step() needs a number of seconds >= 0, found {seconds}")));
        }
        let stop = self.stop.clone();
        let result = self.run_job(py, None, move |state, robot| {
            let mut handle = robot.clone();
            handle
                .delay(seconds, &stop)
                .map_err(|fault| Failure::runtime(state.session.interp(), &fault.into_runtime_error(&stop)))
        })?;
        result.map_err(|failure| self.raise(py, failure))
    }

    /// Puts the robot and every object back where they started, time back to 0; the
    /// program's variables and subroutines stay (the REPL's ``:reset``).
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        let reset = self.with_session(py, |_, robot| robot.lock().reset().map_err(|e| e.to_string()))?;
        reset.map_err(|e| aml_error(py, "SetupError", format!("cannot reset: {e}")))
    }

    /// Finishes the trace (if any) and releases the interpreter; later calls raise
    /// ``ShellClosedError``. Closing twice is harmless.
    fn close(&self, py: Python<'_>) -> PyResult<()> {
        self.check_not_reentrant(py)?;
        let Some(mut state) = py.detach(|| lock(&self.state).take()) else {
            return Ok(());
        };
        self.closed.store(true, Ordering::SeqCst);
        lock(&TRACING).retain(|(id, _)| *id != self.id);
        py.detach(|| state.session.host().stop_live());
        let finished = py.detach(|| state.session.finish_trace());
        match finished {
            Some(Err(err)) => Err(aml_error(py, "AmlError", format!("the trace could not be finished: {err}"))),
            _ => Ok(()),
        }
    }

    fn __traverse__(&self, visit: PyVisit<'_>) -> Result<(), PyTraverseError> {
        // Never wait here: a run may hold the list for a moment (then this pass skips it).
        if let Ok(functions) = self.functions.try_lock() {
            for (_, function) in functions.iter() {
                visit.call(function)?;
            }
        }
        Ok(())
    }

    fn __clear__(&self) {
        if let Ok(mut functions) = self.functions.try_lock() {
            for (_, function) in functions.iter_mut() {
                *function = None;
            }
        }
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    fn __exit__(
        &self,
        py: Python<'_>,
        exc_type: &Bound<'_, PyAny>,
        exc: &Bound<'_, PyAny>,
        tb: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let _ = (exc_type, exc, tb);
        self.close(py)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let state = if self.closed.load(Ordering::SeqCst) {
            "closed".to_string()
        } else {
            format!("t = {:.3} s", py.detach(|| self.robot.lock().time()))
        };
        format!("<aml.Shell {}, {state}>", self.label)
    }
}

impl Drop for Shell {
    fn drop(&mut self) {
        lock(&TRACING).retain(|(id, _)| *id != self.id);
    }
}
