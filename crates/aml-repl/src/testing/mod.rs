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

mod directives;
mod discover;
mod junit;
mod pool;

use crate::host::{Cell, Status};
use aml_core::robot::StopFlag;
pub(crate) use directives::parse_seeds;
use directives::{Case, Settings, cases_of};
use discover::discover;
use junit::junit;
use pool::{CaseResult, run_all};
use std::path::{Path, PathBuf};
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

/// `aml test`.
pub fn run(options: &Options, cell: &Cell) -> Status {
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
    crate::host::install_interrupt(&interrupt);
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

fn indent(text: &str, by: &str) -> String {
    text.lines().map(|l| format!("{by}{l}\n")).collect()
}
