//! `aml test`: AML programs as tests. Every `TEST_*` subroutine of every test file runs in a
//! fresh interpreter, robot and world, once per variant (worlds, seeds, displaced objects),
//! in parallel, reported in a stable order, with JUnit XML and the traces of failures kept.
//!
//! A test file says what its tests run on with directives, comment lines of the form
//! `--! key: value`. Those before the file's first statement apply to every test of the
//! file; those in the comment block right above a `TEST_` subroutine apply to it alone and
//! override the file's. Keys:
//!
//! - `robot: FILE`, `world: FILE` (relative to the test file; `workcell`: the built-in one),
//!   `seed: N`;
//! - `worlds: A, B, ...` and `seeds: 1, 2, 5..8`: run once per world and per seed;
//! - `jitter: OBJECT[,OBJECT...] RADIUS COUNT`: COUNT variants, each moving the named objects
//!   together by a seeded random offset of up to RADIUS inches in X and Y;
//! - `load: FILE` (file level, repeatable): load a program under test as a library (its
//!   subroutines and assignments, not its top-level calls) before the test file;
//! - `run: FILE` (file level, repeatable): run a whole program before the test file, so that
//!   its tests judge the state it leaves (an error it raises counts as the test's own);
//! - `expect: KIND [text]`: the test passes when it ends with an uncaught error of that kind
//!   (`ABORT`, `COLLISION`, ...) whose message contains the text;
//! - `timeout: SECONDS`: wall-time limit of each run (default: `--max-time`).

use crate::session::{self, Status};
use aml_core::diagnostics::{ErrorKind, RuntimeError};
use aml_core::eval::{CaptureOutput, Interpreter};
use aml_core::robot::{StopFlag, StopReason};
use aml_core::syntax::{self, ast::StmtKind};
use aml_sim::SimRobot;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// What `aml test` was asked to do.
#[derive(Clone, Debug)]
pub struct Options {
    /// Test files and directories (searched recursively for `*.aml` with `TEST_` subroutines).
    pub paths: Vec<PathBuf>,
    /// Tests run at once.
    pub jobs: usize,
    /// Where to write the JUnit XML report.
    pub junit: Option<PathBuf>,
    /// Where to keep the traces of failed tests.
    pub trace_failures: Option<PathBuf>,
    /// Only tests whose name (or variant) contains this, case-insensitively.
    pub filter: Option<String>,
    /// Only list the tests and their variants; run nothing.
    pub list: bool,
    /// Default wall-time limit of one run (s).
    pub max_time: f64,
}

/// How a test ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// It ran to its end (or ended with the error it expected).
    Pass,
    /// An assertion did not hold (or the expected error did not come).
    Fail,
    /// Anything else: a runtime error, a file that does not load, a bad directive.
    Error,
}

impl Outcome {
    fn label(self) -> &'static str {
        match self {
            Outcome::Pass => "ok",
            Outcome::Fail => "FAIL",
            Outcome::Error => "ERROR",
        }
    }
}

/// The settings a test runs with.
#[derive(Clone, Debug, Default)]
struct Settings {
    robot: Option<PathBuf>,
    world: Option<PathBuf>,
    seed: u64,
    worlds: Option<Vec<PathBuf>>,
    seeds: Option<Vec<u64>>,
    jitter: Option<Jitter>,
    expect: Option<(ErrorKind, String)>,
    timeout: Option<f64>,
}

/// How a file named by a directive is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    /// `load:` its subroutines and assignments.
    Library,
    /// `run:` the whole program.
    Program,
}

#[derive(Clone, Debug)]
struct Jitter {
    objects: Vec<String>,
    radius_in: f64,
    count: usize,
}

/// One run of one test in one variant.
#[derive(Clone, Debug)]
struct Case {
    file: PathBuf,
    test: String,
    variant: String,
    robot: Option<PathBuf>,
    world: Option<PathBuf>,
    seed: u64,
    /// The offset (in) that the jitter moves its objects by, and which objects.
    shift: Option<(Vec<String>, [f64; 2])>,
    expect: Option<(ErrorKind, String)>,
    timeout: f64,
    loads: Vec<(PathBuf, Role)>,
    /// A problem found before running (the file or a directive), reported as an error.
    problem: Option<String>,
}

impl Case {
    fn title(&self) -> String {
        if self.variant.is_empty() { self.test.clone() } else { format!("{} [{}]", self.test, self.variant) }
    }

    /// The name of its trace file: the file's stem, the test, the variant.
    fn trace_name(&self) -> String {
        let stem = self.file.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        let raw = if self.variant.is_empty() {
            format!("{stem}-{}", self.test)
        } else {
            format!("{stem}-{}-{}", self.test, self.variant)
        };
        let clean: String = raw
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' { c } else { '_' })
            .collect();
        format!("{clean}.mcap")
    }
}

/// How a case ended.
#[derive(Clone, Debug)]
struct CaseResult {
    outcome: Outcome,
    /// The error as rendered (with the source line and caret), or why the case failed.
    message: String,
    /// The kind of the error, for the JUnit report.
    kind: String,
    /// What the program displayed.
    output: String,
    wall: Duration,
    /// Simulated seconds the case ran.
    sim_time: f64,
    /// The trace kept of a failure.
    trace: Option<PathBuf>,
}

fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let mut seeds = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        if let Some((low, high)) = part.split_once("..") {
            let (low, high): (u64, u64) = (
                low.trim().parse().map_err(|_| format!("'{part}' is not a range of seeds like 1..5"))?,
                high.trim().parse().map_err(|_| format!("'{part}' is not a range of seeds like 1..5"))?,
            );
            if high < low || high - low > 10_000 {
                return Err(format!("'{part}' is not a range of at most 10000 seeds"));
            }
            seeds.extend(low..=high);
        } else {
            seeds.push(part.parse().map_err(|_| format!("'{part}' is not a seed (a whole number of 0 or more)"))?);
        }
    }
    if seeds.is_empty() {
        return Err("seeds: needs at least one seed".to_string());
    }
    Ok(seeds)
}

fn resolve(dir: &Path, text: &str) -> PathBuf {
    if text == "workcell" { PathBuf::from("workcell") } else { dir.join(text) }
}

/// Applies one directive to `settings` (or records a `load`).
fn apply(
    settings: &mut Settings,
    loads: Option<&mut Vec<(PathBuf, Role)>>,
    dir: &Path,
    key: &str,
    value: &str,
) -> Result<(), String> {
    match key {
        "robot" => settings.robot = Some(dir.join(value)),
        "world" => settings.world = Some(resolve(dir, value)),
        "seed" => {
            settings.seed = value.parse().map_err(|_| format!("seed: '{value}' is not a whole number of 0 or more"))?
        }
        "worlds" => {
            let worlds: Vec<PathBuf> =
                value.split(',').map(str::trim).filter(|w| !w.is_empty()).map(|w| resolve(dir, w)).collect();
            if worlds.is_empty() {
                return Err("worlds: needs at least one world file".to_string());
            }
            settings.worlds = Some(worlds);
        }
        "seeds" => settings.seeds = Some(parse_seeds(value)?),
        "jitter" => {
            let usage =
                || format!("jitter: '{value}' is not OBJECT[,OBJECT...] RADIUS_IN COUNT (like 'bolt,feeder 0.5 5')");
            let parts: Vec<&str> = value.split_whitespace().collect();
            let [objects, radius, count] = parts[..] else { return Err(usage()) };
            let radius_in: f64 = radius.parse().map_err(|_| usage())?;
            let count: usize = count.parse().map_err(|_| usage())?;
            if !(radius_in.is_finite() && radius_in >= 0.0) || count == 0 || count > 10_000 {
                return Err(usage());
            }
            let objects = objects.split(',').filter(|o| !o.is_empty()).map(str::to_string).collect();
            settings.jitter = Some(Jitter { objects, radius_in, count });
        }
        "expect" => {
            let (kind, text) = value.split_once(char::is_whitespace).unwrap_or((value, ""));
            let kind = ErrorKind::from_code(kind)
                .ok_or_else(|| format!("expect: '{kind}' is not an error kind (ABORT, COLLISION, LIMIT, ...)"))?;
            settings.expect = Some((kind, text.trim().to_string()));
        }
        "timeout" => {
            let seconds: f64 = value.parse().map_err(|_| format!("timeout: '{value}' is not a number of seconds"))?;
            if !(seconds.is_finite() && seconds > 0.0) {
                return Err(format!("timeout: '{value}' is not a number of seconds above 0"));
            }
            settings.timeout = Some(seconds);
        }
        "load" | "run" => match loads {
            Some(loads) => loads.push((dir.join(value), if key == "load" { Role::Library } else { Role::Program })),
            None => return Err(format!("{key}: belongs in the file's header, not above one test")),
        },
        other => {
            return Err(format!(
                "unknown directive '{other}' (robot, world, seed, worlds, seeds, jitter, load, run, expect, timeout)"
            ));
        }
    }
    Ok(())
}

/// A `--! key: value` line.
fn directive(line: &str) -> Option<(String, String)> {
    let rest = line.trim_start().strip_prefix("--!")?;
    let (key, value) = rest.split_once(':')?;
    Some((key.trim().to_ascii_lowercase(), value.trim().to_string()))
}

/// The cases of one test file.
fn cases_of(file: &Path, defaults: &Settings, max_time: f64) -> Vec<Case> {
    let problem_case = |problem: String| Case {
        file: file.to_path_buf(),
        test: "(file)".to_string(),
        variant: String::new(),
        robot: None,
        world: None,
        seed: 0,
        shift: None,
        expect: None,
        timeout: max_time,
        loads: Vec::new(),
        problem: Some(problem),
    };
    let text = match std::fs::read_to_string(file) {
        Ok(text) => text,
        Err(err) => return vec![problem_case(format!("cannot read {}: {err}", file.display()))],
    };
    let dir = file.parent().unwrap_or(Path::new("."));
    let parsed = syntax::parse(&text);
    let lines: Vec<&str> = text.lines().collect();
    let line_of = |offset: u32| text[..(offset as usize).min(text.len())].matches('\n').count();
    let first_code = parsed.program.stmts.first().map_or(lines.len(), |s| line_of(s.span.start));
    let mut file_settings = defaults.clone();
    let mut loads = Vec::new();
    for (number, line) in lines.iter().enumerate().take(first_code) {
        if let Some((key, value)) = directive(line)
            && let Err(problem) = apply(&mut file_settings, Some(&mut loads), dir, &key, &value)
        {
            return vec![problem_case(format!("{}:{}: {problem}", file.display(), number + 1))];
        }
    }
    // Directive lines that belong to the file's head or to a test; any other is a mistake
    // (a directive above a helper, or cut off from its test by a blank line).
    let mut placed: std::collections::BTreeSet<usize> = (0..first_code).collect();
    let mut cases = Vec::new();
    for stmt in &parsed.program.stmts {
        let StmtKind::Subr { name, .. } = &stmt.kind else { continue };
        if !name.name.starts_with("TEST_") {
            continue;
        }
        let mut settings = file_settings.clone();
        let subr_line = line_of(stmt.span.start);
        let mut block = Vec::new();
        for number in (0..subr_line).rev() {
            let line = lines[number].trim_start();
            if !line.starts_with("--") || number < first_code {
                break;
            }
            block.push(number);
        }
        placed.extend(&block);
        let mut problem = None;
        for &number in block.iter().rev() {
            if let Some((key, value)) = directive(lines[number])
                && let Err(p) = apply(&mut settings, None, dir, &key, &value)
            {
                problem = Some(format!("{}:{}: {p}", file.display(), number + 1));
            }
        }
        let worlds: Vec<Option<PathBuf>> = match &settings.worlds {
            Some(worlds) => worlds.iter().cloned().map(Some).collect(),
            None => vec![settings.world.clone()],
        };
        let seeds: Vec<u64> = settings.seeds.clone().unwrap_or_else(|| vec![settings.seed]);
        let shifts: Vec<Option<(Vec<String>, [f64; 2])>> = match &settings.jitter {
            None => vec![None],
            Some(jitter) => (0..jitter.count)
                .map(|n| Some((jitter.objects.clone(), shift(&name.name, n, jitter.radius_in))))
                .collect(),
        };
        for world in &worlds {
            for &seed in &seeds {
                for (n, shift) in shifts.iter().enumerate() {
                    let mut variant = Vec::new();
                    if settings.worlds.is_some() {
                        let shown = world.as_ref().map_or("workcell".to_string(), |w| {
                            w.file_name().map_or(w.display().to_string(), |f| f.to_string_lossy().to_string())
                        });
                        variant.push(format!("world={shown}"));
                    }
                    if settings.seeds.is_some() {
                        variant.push(format!("seed={seed}"));
                    }
                    if let Some((_, [dx, dy])) = shift {
                        variant.push(format!("jitter {}: {dx:+.3}, {dy:+.3}", n + 1));
                    }
                    cases.push(Case {
                        file: file.to_path_buf(),
                        test: name.name.clone(),
                        variant: variant.join(" "),
                        robot: settings.robot.clone(),
                        world: world.clone(),
                        seed,
                        shift: shift.clone(),
                        expect: settings.expect.clone(),
                        timeout: settings.timeout.unwrap_or(max_time),
                        loads: loads.clone(),
                        problem: problem.clone(),
                    });
                }
            }
        }
    }
    if cases.is_empty() {
        return vec![problem_case(format!("{} has no TEST_ subroutines", file.display()))];
    }
    if let Some(stray) = (0..lines.len()).find(|n| !placed.contains(n) && directive(lines[*n]).is_some()) {
        return vec![problem_case(format!(
            "{}:{}: a directive belongs in the file's head or in the comment block right above a TEST_ subroutine",
            file.display(),
            stray + 1
        ))];
    }
    cases
}

/// The `n`th jitter offset of a test (in): a deterministic draw from the test's name, so
/// every run and every machine tries the same worlds.
fn shift(test: &str, n: usize, radius_in: f64) -> [f64; 2] {
    // SplitMix64 over a hash of the name and the variant number.
    let mut state =
        test.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
    state ^= (n as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    let mut next = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    // Uniform over the disc of the radius.
    let (r, angle) = (radius_in * next().sqrt(), std::f64::consts::TAU * next());
    [r * angle.cos(), r * angle.sin()]
}

/// Test files under `path`: the file itself, or every `*.aml` below a directory that
/// defines a `TEST_` subroutine (hidden directories and `target` are skipped).
fn discover(path: &Path, found: &mut Vec<PathBuf>) -> Result<(), String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if meta.is_file() {
        found.push(path.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for entry in entries {
        let name = entry.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        if entry.is_dir() {
            if !name.starts_with('.') && name != "target" {
                discover(&entry, found)?;
            }
        } else if name.ends_with(".aml")
            && let Ok(text) = std::fs::read_to_string(&entry)
            && syntax::parse(&text)
                .program
                .stmts
                .iter()
                .any(|s| matches!(&s.kind, StmtKind::Subr { name, .. } if name.name.starts_with("TEST_")))
        {
            found.push(entry);
        }
    }
    Ok(())
}

/// The cell a case runs in: its robot, its world with the jitter applied, its seed.
fn cell_of(case: &Case) -> Result<SimRobot, String> {
    let model = aml_sim::cell::robot_model(case.robot.as_deref()).map_err(|e| e.to_string())?;
    // `world: workcell` names the built-in one.
    let world_path = case.world.as_deref().filter(|p| *p != Path::new("workcell"));
    let mut world = aml_sim::cell::world(world_path).map_err(|e| e.to_string())?;
    if let Some((objects, [dx, dy])) = &case.shift {
        for name in objects {
            let object = world
                .objects
                .iter_mut()
                .find(|o| o.name.eq_ignore_ascii_case(name))
                .ok_or_else(|| format!("jitter: the world {} has no object '{name}'", world.name))?;
            object.world_pose.translation.vector.x += dx * aml_sim::description::M_PER_IN;
            object.world_pose.translation.vector.y += dy * aml_sim::description::M_PER_IN;
        }
    }
    aml_sim::cell::simulate(&model, &world, case.seed).map_err(|e| e.to_string())
}

/// Runs one case in a fresh interpreter, robot and world.
fn run_case(case: &Case, trace_dir: Option<&Path>, interrupt: &StopFlag) -> CaseResult {
    let started = Instant::now();
    let error = |message: String| CaseResult::error("SETUP", message, started.elapsed());
    if let Some(problem) = &case.problem {
        return error(problem.clone());
    }
    let robot = match cell_of(case) {
        Ok(robot) => robot,
        Err(message) => return error(message),
    };
    let mut interp = Interpreter::new();
    interp.attach_robot(Box::new(robot.clone()));
    session::load_prelude(&mut interp);
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    let mut sources = Vec::new();
    for (path, _) in &case.loads {
        match std::fs::read_to_string(path) {
            Ok(text) => sources.push((path.display().to_string(), text)),
            Err(err) => return error(format!("cannot read {}: {err}", path.display())),
        }
    }
    match std::fs::read_to_string(&case.file) {
        Ok(text) => sources.push((case.file.display().to_string(), text)),
        Err(err) => return error(format!("cannot read {}: {err}", case.file.display())),
    }
    let trace_path = trace_dir.map(|dir| dir.join(case.trace_name()));
    if let Some(path) = &trace_path {
        let info = aml_sim::trace::TraceInfo {
            sources: sources.clone(),
            command_line: std::env::args().collect::<Vec<_>>().join(" "),
            aml_version: env!("CARGO_PKG_VERSION").to_string(),
        };
        if let Err(err) = aml_sim::trace::record(&mut interp, &robot, path, &info, output.clone()) {
            return error(format!("cannot record the trace: {err}"));
        }
    }
    // The wall-time limit and Ctrl-C: a watchdog that ends when the case does (its channel
    // closes).
    let stop = interp.stop_flag();
    let (done, watchdog) = std::sync::mpsc::channel::<()>();
    let limit = Duration::from_secs_f64(case.timeout);
    let interrupt = interrupt.clone();
    std::thread::spawn(move || {
        let started = Instant::now();
        while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = watchdog.recv_timeout(Duration::from_millis(50)) {
            if interrupt.is_set() {
                stop.request(StopReason::Interrupt);
                break;
            }
            if started.elapsed() >= limit {
                stop.request(StopReason::Timeout);
                break;
            }
        }
    });
    let roles: Vec<Option<Role>> = case.loads.iter().map(|(_, role)| Some(*role)).chain([None]).collect();
    let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<(), Failure> {
        for ((name, text), role) in sources.iter().zip(&roles) {
            let unit = if *role == Some(Role::Library) {
                interp.compile_library(name, text)
            } else {
                interp.compile(name, text)
            };
            let unit = unit.map_err(|diagnostics| {
                Failure::Broken("SYNTAX", diagnostics.iter().map(|d| interp.render(d, false)).collect())
            })?;
            // A program under test failing is the test's outcome; anything else failing is
            // the test's setup going wrong.
            interp
                .run(&unit)
                .map_err(|e| if *role == Some(Role::Program) { Failure::Test(e) } else { Failure::Setup(e) })?;
        }
        let Some(test) = interp.subroutine(&case.test) else {
            return Err(Failure::Broken("SETUP", format!("{} is not a subroutine after the file ran", case.test)));
        };
        interp.call(&test, Vec::new()).map(|_| ()).map_err(Failure::Test)
    }));
    drop(done);
    let ran = ran.unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".to_string());
        Err(Failure::Broken("INTERNAL", format!("internal error in aml (a bug; please report it): {what}")))
    });
    let (outcome, kind, message) = judge(&interp, case, ran);
    let sim_time = robot.lock().time();
    let mut trace = None;
    if let Some(path) = trace_path {
        let mut sim = robot.lock();
        if outcome != Outcome::Pass
            && let Some(recorder) = sim.recorder()
        {
            recorder.error(&message);
        }
        let finished = sim.finish_trace();
        drop(sim);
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
    fn error(kind: &str, message: String, wall: Duration) -> CaseResult {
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
enum Failure {
    /// Nothing of the test could run, with the kind to report: a file did not compile
    /// (`SYNTAX`), the test subroutine is missing (`SETUP`), a bug (`INTERNAL`).
    Broken(&'static str, String),
    /// The setup (a loaded program, the test file's top level) raised an error.
    Setup(RuntimeError),
    /// The test subroutine raised an error.
    Test(RuntimeError),
}

/// The outcome of a case, with the kind and message to report.
fn judge(interp: &Interpreter, case: &Case, ran: Result<(), Failure>) -> (Outcome, String, String) {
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

fn escape_xml(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' | '\t' | '\r' => out.push(c),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// The JUnit XML report: one `testsuite` per file, one `testcase` per case.
fn junit(cases: &[Case], results: &[CaseResult], wall: Duration) -> String {
    let mut by_file: BTreeMap<&Path, Vec<usize>> = BTreeMap::new();
    for (index, case) in cases.iter().enumerate() {
        by_file.entry(case.file.as_path()).or_default().push(index);
    }
    let count =
        |indices: &[usize], outcome: Outcome| indices.iter().filter(|&&i| results[i].outcome == outcome).count();
    let all: Vec<usize> = (0..cases.len()).collect();
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        xml,
        "<testsuites name=\"aml test\" tests=\"{}\" failures=\"{}\" errors=\"{}\" time=\"{:.3}\">",
        cases.len(),
        count(&all, Outcome::Fail),
        count(&all, Outcome::Error),
        wall.as_secs_f64()
    );
    for (file, indices) in &by_file {
        let name = escape_xml(&file.display().to_string());
        let time: f64 = indices.iter().map(|&i| results[i].wall.as_secs_f64()).sum();
        let _ = writeln!(
            xml,
            "  <testsuite name=\"{name}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" time=\"{time:.3}\">",
            indices.len(),
            count(indices, Outcome::Fail),
            count(indices, Outcome::Error)
        );
        for &i in indices {
            let (case, result) = (&cases[i], &results[i]);
            let _ = write!(
                xml,
                "    <testcase classname=\"{name}\" name=\"{}\" time=\"{:.3}\"",
                escape_xml(&case.title()),
                result.wall.as_secs_f64()
            );
            if result.outcome == Outcome::Pass && result.output.is_empty() {
                xml.push_str("/>\n");
                continue;
            }
            xml.push_str(">\n");
            let headline = result.message.lines().next().unwrap_or("");
            match result.outcome {
                Outcome::Pass => {}
                Outcome::Fail | Outcome::Error => {
                    let tag = if result.outcome == Outcome::Fail { "failure" } else { "error" };
                    let _ = writeln!(
                        xml,
                        "      <{tag} type=\"{}\" message=\"{}\">{}</{tag}>",
                        escape_xml(&result.kind),
                        escape_xml(headline),
                        escape_xml(&result.message)
                    );
                }
            }
            if !result.output.is_empty() {
                let _ = writeln!(xml, "      <system-out>{}</system-out>", escape_xml(&result.output));
            }
            if let Some(trace) = &result.trace {
                let _ =
                    writeln!(xml, "      <system-err>trace: {}</system-err>", escape_xml(&trace.display().to_string()));
            }
            xml.push_str("    </testcase>\n");
        }
        xml.push_str("  </testsuite>\n");
    }
    xml.push_str("</testsuites>\n");
    xml
}

fn indent(text: &str, by: &str) -> String {
    text.lines().map(|l| format!("{by}{l}\n")).collect()
}

/// `aml test`.
pub fn run(options: &Options, cell: &session::Cell) -> Status {
    let paths = if options.paths.is_empty() {
        vec![if Path::new("tests").is_dir() { PathBuf::from("tests") } else { PathBuf::from(".") }]
    } else {
        options.paths.clone()
    };
    let mut files = Vec::new();
    for path in &paths {
        if let Err(problem) = discover(path, &mut files) {
            eprintln!("error: {problem}");
            return Status::Syntax;
        }
    }
    if !(options.max_time.is_finite() && options.max_time > 0.0) {
        eprintln!("error: --max-time needs a number of seconds above 0, found {}", options.max_time);
        return Status::Syntax;
    }
    let defaults =
        Settings { robot: cell.robot.clone(), world: cell.world.clone(), seed: cell.seed, ..Settings::default() };
    let mut cases: Vec<Case> = files.iter().flat_map(|f| cases_of(f, &defaults, options.max_time)).collect();
    if let Some(filter) = &options.filter {
        let filter = filter.to_ascii_uppercase();
        cases.retain(|c| c.problem.is_some() || c.title().to_ascii_uppercase().contains(&filter));
    }
    if cases.is_empty() {
        eprintln!(
            "error: no tests found in {}",
            paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        );
        return Status::Syntax;
    }
    if options.list {
        let mut file: Option<&Path> = None;
        for case in &cases {
            if file != Some(case.file.as_path()) {
                println!("{}", case.file.display());
                file = Some(case.file.as_path());
            }
            match &case.problem {
                Some(problem) => println!("  {}  (will be an error: {problem})", case.title()),
                None => println!("  {}", case.title()),
            }
        }
        return Status::Success;
    }
    if let Some(dir) = &options.trace_failures
        && let Err(err) = std::fs::create_dir_all(dir)
    {
        eprintln!("error: cannot make {}: {err}", dir.display());
        return Status::Syntax;
    }
    let jobs = options.jobs.clamp(1, cases.len());
    let n_files = cases.iter().map(|c| &c.file).collect::<std::collections::BTreeSet<_>>().len();
    println!(
        "aml test: {} test{} in {n_files} file{}, {jobs} at a time",
        cases.len(),
        if cases.len() == 1 { "" } else { "s" },
        if n_files == 1 { "" } else { "s" }
    );
    // Ctrl-C stops the tests running (their traces are finished) and the rest do not start;
    // a second Ctrl-C ends the process at once.
    let interrupt = StopFlag::default();
    session::install_interrupt(&interrupt);
    let started = Instant::now();
    let results = run_all(&cases, jobs, options.trace_failures.as_deref(), &interrupt);
    let wall = started.elapsed();
    summarize(&cases, &results, wall);
    if let Some(path) = &options.junit
        && let Err(err) = std::fs::write(path, junit(&cases, &results, wall))
    {
        eprintln!("error: cannot write {}: {err}", path.display());
        return Status::Runtime;
    }
    if interrupt.is_set() {
        Status::Interrupted
    } else if results.iter().all(|r| r.outcome == Outcome::Pass) {
        Status::Success
    } else {
        Status::Aborted
    }
}

/// Runs the cases on `jobs` threads; prints each result in the cases' order as soon as it
/// and all before it are done, with a progress line on a terminal.
fn run_all(cases: &[Case], jobs: usize, trace_dir: Option<&Path>, interrupt: &StopFlag) -> Vec<CaseResult> {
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

/// The failures in full, then the counts.
fn summarize(cases: &[Case], results: &[CaseResult], wall: Duration) {
    let failed: Vec<usize> = (0..cases.len()).filter(|&i| results[i].outcome != Outcome::Pass).collect();
    if !failed.is_empty() {
        println!("\nfailures and errors:");
    }
    for &i in &failed {
        let (case, result) = (&cases[i], &results[i]);
        let simulated =
            if result.sim_time > 0.0 { format!(" (simulated {:.3} s)", result.sim_time) } else { String::new() };
        println!("\n{} {} {}{simulated}", result.outcome.label(), case.file.display(), case.title());
        print!("{}", indent(&result.message, "  "));
        if !result.output.is_empty() {
            println!("  output:");
            print!("{}", indent(&result.output, "    "));
        }
        if let Some(trace) = &result.trace {
            println!("  trace: {} (aml replay {} --error)", trace.display(), trace.display());
        }
    }
    let count = |outcome: Outcome| results.iter().filter(|r| r.outcome == outcome).count();
    let (passed, fails, errors) = (count(Outcome::Pass), count(Outcome::Fail), count(Outcome::Error));
    println!(
        "\n{passed} passed, {fails} failed, {errors} error{} in {:.2} s",
        if errors == 1 { "" } else { "s" },
        wall.as_secs_f64()
    );
}
