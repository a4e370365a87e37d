//! One run of a sweep: a program on a fresh cell (a world, a seed, objects moved by a jitter
//! offset), its outcome judged and what it reported collected as a row. `aml.sweep` (Python,
//! every backend) and `aml test`'s jitter share it, so a run gives the same row wherever it
//! runs: it depends only on its [`RunSpec`] (the wall time aside).

use crate::Session;
use crate::session::{Role, Watchdog};
use crate::world::World;
use aml_core::diagnostics::{ErrorKind, RuntimeError};
use aml_core::eval::DiscardOutput;
use aml_core::robot::StopFlag;
use aml_core::value::Value;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Named objects of a world moved in the plane, by inches.
#[derive(Clone, Debug, PartialEq)]
pub struct Shift {
    /// The objects (by name, any case).
    pub objects: Vec<String>,
    /// How far, in x and y (in).
    pub offset_in: [f64; 2],
}

/// What one run is.
#[derive(Clone, Debug, Default)]
pub struct RunSpec {
    /// The sources, as (name, text), run in order in one session (libraries, then the program).
    pub sources: Vec<(String, String)>,
    /// The robot description (default: the built-in RS-1).
    pub robot: Option<PathBuf>,
    /// The world file (default: the built-in workcell).
    pub world: Option<PathBuf>,
    /// The sensor-noise seed.
    pub seed: u64,
    /// Objects moved before the run.
    pub shift: Option<Shift>,
    /// The run's wall-time limit (s).
    pub timeout_s: Option<f64>,
    /// Columns worked out after the run: (name, AML expression), in the run's session.
    pub metrics: Vec<(String, String)>,
    /// Where to keep the run's trace if it does not end `ok` (it is recorded, and deleted
    /// when the run succeeds).
    pub trace_failure: Option<PathBuf>,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunOutcome {
    /// The program ran to its end.
    Ok,
    /// It called `ABORT`.
    Abort,
    /// A runtime error, a syntax error, or a cell that could not be built.
    Error,
    /// The wall-time limit passed (or the sweep was interrupted).
    Timeout,
}

impl RunOutcome {
    /// Its name in a row: `ok`, `abort`, `error`, `timeout`.
    pub fn name(self) -> &'static str {
        match self {
            RunOutcome::Ok => "ok",
            RunOutcome::Abort => "abort",
            RunOutcome::Error => "error",
            RunOutcome::Timeout => "timeout",
        }
    }
}

/// A run's row.
#[derive(Clone, Debug)]
pub struct RunRow {
    /// How it ended.
    pub outcome: RunOutcome,
    /// The error's kind (`COLLISION`, `SYNTAX`, `SETUP`, ...), unless it ended `ok`.
    pub kind: Option<String>,
    /// What went wrong, with where (`file:line:column`).
    pub message: Option<String>,
    /// Simulated seconds it ran.
    pub sim_time_s: f64,
    /// Wall seconds it took, building the cell included.
    pub wall_s: f64,
    /// What the program reported with `RESULT`, then the metrics, by name.
    pub results: Vec<(String, Value)>,
    /// The trace kept of a failure.
    pub trace: Option<PathBuf>,
}

/// The `n`th jitter offset for `key` (in): a deterministic draw, uniform over the disc of
/// `radius_in`, so every run and every machine tries the same worlds.
pub fn jitter_offset(key: &str, n: usize, radius_in: f64) -> [f64; 2] {
    // SplitMix64 over a hash of the key and the variant number.
    let mut state =
        key.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
    state ^= (n as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    let mut next = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let (r, angle) = (radius_in * next().sqrt(), std::f64::consts::TAU * next());
    [r * angle.cos(), r * angle.sin()]
}

/// Moves the shift's objects in `world`; an object it does not have is an error.
pub fn shift_world(world: &mut World, shift: &Shift) -> Result<(), String> {
    let [dx, dy] = shift.offset_in;
    for name in &shift.objects {
        let object = world
            .objects
            .iter_mut()
            .find(|o| o.name.eq_ignore_ascii_case(name))
            .ok_or_else(|| format!("jitter: the world {} has no object '{name}'", world.name))?;
        object.world_pose.translation.vector.x += dx * crate::description::M_PER_IN;
        object.world_pose.translation.vector.y += dy * crate::description::M_PER_IN;
    }
    Ok(())
}

/// The cell of a run: its robot, its world (moved by the shift), its seed.
pub fn cell(
    robot: Option<&Path>,
    world: Option<&Path>,
    seed: u64,
    shift: Option<&Shift>,
) -> Result<crate::SimRobot, String> {
    let model = crate::cell::robot_model(robot).map_err(|e| e.to_string())?;
    let mut world = crate::cell::world(world).map_err(|e| e.to_string())?;
    if let Some(shift) = shift {
        shift_world(&mut world, shift)?;
    }
    crate::cell::simulate(&model, &world, seed).map_err(|e| e.to_string())
}

/// How a run failed before its program could end by itself.
enum Failure {
    Setup(String),
    Syntax(String),
    Runtime(RuntimeError, String),
}

/// Runs `spec` in a fresh session; `interrupt` (Ctrl-C of the sweep) stops it like its
/// time limit. Never panics: a bug in aml is a row of kind `INTERNAL`.
pub fn run(spec: &RunSpec, interrupt: Option<&StopFlag>) -> RunRow {
    let started = Instant::now();
    let row = |outcome, kind: Option<&str>, message: Option<String>, sim_time_s, results, trace| RunRow {
        outcome,
        kind: kind.map(str::to_string),
        message,
        sim_time_s,
        wall_s: started.elapsed().as_secs_f64(),
        results,
        trace,
    };
    let robot = match cell(spec.robot.as_deref(), spec.world.as_deref(), spec.seed, spec.shift.as_ref()) {
        Ok(robot) => robot,
        Err(message) => return row(RunOutcome::Error, Some("SETUP"), Some(message), 0.0, Vec::new(), None),
    };
    let mut session = match Session::new(robot.clone(), Box::new(DiscardOutput)) {
        Ok(session) => session,
        Err(e) => return row(RunOutcome::Error, Some("INTERNAL"), Some(e.to_string()), 0.0, Vec::new(), None),
    };
    if let Some(path) = &spec.trace_failure {
        let info = crate::trace::TraceInfo::new(spec.sources.clone(), "aml sweep".to_string());
        if let Err(e) = session.start_trace(path, &info) {
            return row(RunOutcome::Error, Some("SETUP"), Some(e.to_string()), 0.0, Vec::new(), None);
        }
    }
    let watchdog =
        Watchdog::start(session.stop_flag(), spec.timeout_s.map(Duration::from_secs_f64), interrupt.cloned());
    let ran = session.host().guarded(|host| -> Result<(), Failure> {
        let mut units = Vec::new();
        for (name, text) in &spec.sources {
            let unit = host.compile(name, text, Role::Program).map_err(|diagnostics| {
                Failure::Syntax(diagnostics.iter().map(|d| host.interp().render(d, false)).collect())
            })?;
            units.push(unit);
        }
        for unit in &units {
            host.run(unit).map_err(|e| {
                let at = where_of(host.interp(), &e);
                Failure::Runtime(e, at)
            })?;
        }
        Ok(())
    });
    let ran = ran.unwrap_or_else(|message| Err(Failure::Setup(message)));
    let (outcome, kind, message) = match ran {
        Ok(()) => (RunOutcome::Ok, None, None),
        Err(Failure::Setup(message)) => (RunOutcome::Error, Some("INTERNAL".to_string()), Some(message)),
        Err(Failure::Syntax(message)) => (RunOutcome::Error, Some("SYNTAX".to_string()), Some(message)),
        Err(Failure::Runtime(error, at)) => {
            let outcome = match error.kind {
                ErrorKind::Abort => RunOutcome::Abort,
                ErrorKind::Timeout | ErrorKind::Interrupt => RunOutcome::Timeout,
                _ => RunOutcome::Error,
            };
            (outcome, Some(error.kind.code().to_string()), Some(format!("{}{at}", error.message)))
        }
    };
    drop(watchdog);
    let mut results = session.interp().results().to_vec();
    // The metrics, in the state the run left (a stopped run's stop is cleared first), under
    // a time limit of their own (the run's), so that a metric that never ends ends the row.
    if !spec.metrics.is_empty() {
        session.stop_flag().clear();
        let _metrics_watchdog =
            Watchdog::start(session.stop_flag(), spec.timeout_s.map(Duration::from_secs_f64), interrupt.cloned());
        for (name, expression) in &spec.metrics {
            let value = session
                .compile(&format!("metric {name}"), &format!("{expression};"), Role::Program)
                .ok()
                .and_then(|unit| session.run(&unit).ok().flatten());
            results.push((name.clone(), value.unwrap_or_else(|| Value::str(""))));
        }
    }
    let sim_time_s = robot.lock().time();
    let mut trace = None;
    if let Some(path) = &spec.trace_failure {
        let finished = session.finish_trace();
        if outcome == RunOutcome::Ok {
            let _ = std::fs::remove_file(path);
        } else if let Some(Ok(_)) = finished {
            trace = Some(path.clone());
        }
    }
    row(outcome, kind.as_deref(), message, sim_time_s, results, trace)
}

/// ` at file:line:column` of a runtime error, when it has a place.
fn where_of(interp: &aml_core::eval::Interpreter, error: &RuntimeError) -> String {
    error.location.as_ref().map_or(String::new(), |location| {
        let sources = interp.sources();
        let at = sources.line_col(location.file, location.span.start);
        format!(" at {}:{}:{}", sources.name(location.file), at.line, at.column)
    })
}

#[cfg(test)]
mod tests {
    use super::{RunOutcome, RunSpec, Shift, jitter_offset, run};

    fn spec(program: &str) -> RunSpec {
        RunSpec { sources: vec![("p.aml".to_string(), program.to_string())], ..RunSpec::default() }
    }

    #[test]
    fn offsets_are_inside_the_disc_and_the_same_every_time() {
        for n in 0..200 {
            let [x, y] = jitter_offset("feeder", n, 0.3);
            assert!(x.hypot(y) <= 0.3);
            assert_eq!(jitter_offset("feeder", n, 0.3), [x, y]);
        }
        assert_ne!(jitter_offset("feeder", 1, 0.3), jitter_offset("feeder", 2, 0.3));
    }

    #[test]
    fn outcomes_kinds_and_results() {
        let ok = run(&spec("MOVE(JZ, 18); RESULT('z', QPOSITION(JZ));"), None);
        assert_eq!((ok.outcome, ok.kind.as_deref()), (RunOutcome::Ok, None));
        assert!(ok.sim_time_s > 0.1);
        assert_eq!(ok.results.len(), 1);
        let aborted = run(&spec("RESULT('a', 1);\nABORT('no');"), None);
        assert_eq!((aborted.outcome, aborted.kind.as_deref()), (RunOutcome::Abort, Some("ABORT")));
        assert_eq!(aborted.results.len(), 1, "what was reported before the abort is kept");
        let failed = run(&spec("X = 1;\nY = X + 'a';"), None);
        assert_eq!((failed.outcome, failed.kind.as_deref()), (RunOutcome::Error, Some("TYPE")));
        assert!(failed.message.as_deref().is_some_and(|m| m.ends_with(" at p.aml:2:5")), "{:?}", failed.message);
        let syntax = run(&spec("X = ;"), None);
        assert_eq!((syntax.outcome, syntax.kind.as_deref()), (RunOutcome::Error, Some("SYNTAX")));
        let slow = RunSpec { timeout_s: Some(0.2), ..spec("WHILE 1 DO X = 1;") };
        assert_eq!(run(&slow, None).outcome, RunOutcome::Timeout);
        let shifted =
            RunSpec { shift: Some(Shift { objects: vec!["nothing".into()], offset_in: [0.1, 0.0] }), ..spec("") };
        let setup = run(&shifted, None);
        assert_eq!((setup.outcome, setup.kind.as_deref()), (RunOutcome::Error, Some("SETUP")));
        let measured = RunSpec { metrics: vec![("t".into(), "TIME()".into())], ..spec("DELAY(0.5);") };
        let row = run(&measured, None);
        assert_eq!(row.results.len(), 1);
        assert!(matches!(row.results[0].1, aml_core::value::Value::Real(t) if (t - 0.5).abs() < 1e-9));
        // A metric that never ends is stopped by the time limit; its cell is empty.
        let endless = RunSpec {
            timeout_s: Some(0.3),
            metrics: vec![("f".into(), "F()".into())],
            ..spec("F: SUBR; WHILE 1 DO X = 1; END;")
        };
        let row = run(&endless, None);
        assert_eq!(row.outcome, RunOutcome::Ok);
        assert!(matches!(&row.results[0].1, aml_core::value::Value::Str(s) if s.is_empty()));
    }
}
