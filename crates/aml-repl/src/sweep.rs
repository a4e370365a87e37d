//! `aml sweep`: a program over worlds, seeds and jitter offsets, each run on a fresh cell by
//! the engine `aml.sweep` uses (`aml_sim::sweep`), on a pool of threads, the rows written as
//! CSV or JSON and their success rates printed. The Ray backend, `--plot` and Parquet output
//! are Python's (`python3 -m aml sweep`, the same engine), which this hands the sweep to.

use crate::host::{self, Cell, Status};
use aml_core::robot::StopFlag;
use aml_core::value::Value;
use aml_sim::sweep::{RunRow, RunSpec, Shift};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// What `aml sweep` was asked to do: the program over worlds, seeds and jitter offsets, each
/// run on a fresh cell, in parallel: a row per run (outcome, error, times, what it reported
/// with RESULT) and the success rates, by world and by jitter distance. A failing run is a
/// row, not a failure of the sweep (exit 0; 130 on Ctrl-C, with the rows done).
#[derive(clap::Args, Clone, Debug)]
pub struct Options {
    /// The program's file(s), run in order in one session.
    #[arg(required = true, num_args = 1..)]
    pub files: Vec<PathBuf>,
    /// World files, comma-separated or repeated (`workcell`: the built-in one; default: --world).
    #[arg(long, value_name = "FILE,...", value_delimiter = ',')]
    pub worlds: Vec<PathBuf>,
    /// Seeds: `1..1000`, `1,2,5..8` (default: --seed).
    #[arg(long, value_name = "SEEDS")]
    pub seeds: Option<String>,
    /// Move the objects (`feeder` or `feeder,bolt`) by COUNT offsets drawn uniformly over the
    /// disc of AMOUNT inches, the same for every world and seed.
    #[arg(long, num_args = 3, value_names = ["OBJ[,OBJ]", "AMOUNT", "COUNT"])]
    pub jitter: Option<Vec<String>>,
    /// serial, process (a local pool, the default) or ray (through the Python package).
    #[arg(long, default_value = "process")]
    pub backend: String,
    /// The Ray cluster to use (`ray.init(address)`).
    #[arg(long, value_name = "ADDR")]
    pub address: Option<String>,
    /// Runs at once (default: one per core).
    #[arg(short = 'j', long, value_name = "N")]
    pub workers: Option<usize>,
    /// Write the rows to FILE: .csv, .json, or .parquet (through the Python package).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Draw the success rate against the jitter distance to a PNG (through the Python package).
    #[arg(long, value_name = "PNG")]
    pub plot: Option<PathBuf>,
    /// Keep the MCAP trace of every run that did not end ok in DIR.
    #[arg(long, value_name = "DIR")]
    pub trace_failures: Option<PathBuf>,
    /// Each run's wall-time limit (s).
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    /// A column worked out after each run: NAME=AML expression (repeat for more).
    #[arg(long = "metric", value_name = "NAME=EXPR")]
    pub metrics: Vec<String>,
}

/// The checked `--jitter` (objects, amount, count) and `--metric`s (name, expression).
struct Parsed {
    jitter: Option<(String, f64, usize)>,
    metrics: Vec<(String, String)>,
}

/// One run: its spec and the row's first columns.
struct Run {
    index: usize,
    spec: RunSpec,
    world: String,
    seed: u64,
    jitter: Option<usize>,
    offset: [f64; 2],
}

/// `aml sweep`.
pub fn run(options: &Options, cell: &Cell) -> Status {
    let python_only = options.backend == "ray"
        || options.plot.is_some()
        || options.out.as_ref().is_some_and(|p| p.extension().is_some_and(|e| e == "parquet"));
    let parsed = match check(options) {
        Ok(parsed) => parsed,
        Err(message) => {
            eprintln!("error: {message}");
            return Status::Syntax;
        }
    };
    if python_only {
        return in_python(options, &parsed, cell);
    }
    let runs = match runs(options, &parsed, cell) {
        Ok(runs) => runs,
        Err(message) => {
            eprintln!("error: {message}");
            return Status::Syntax;
        }
    };
    let workers = options.workers.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let workers = if options.backend == "serial" { 1 } else { workers };
    let interrupt = StopFlag::default();
    host::install_interrupt(&interrupt);
    let rows = run_all(&runs, workers, &interrupt);
    let done: Vec<(&Run, &RunRow)> =
        runs.iter().zip(&rows).filter_map(|(run, row)| Some((run, row.as_ref()?))).collect();
    if let Some(out) = &options.out
        && let Err(e) = write_rows(out, &done)
    {
        eprintln!("error: cannot write {}: {e}", out.display());
        return Status::Runtime;
    }
    print!("{}", summary(&done, parsed.jitter.as_ref().map(|j| j.1)));
    if done.len() < runs.len() {
        println!("interrupted: {} of {} runs done", done.len(), runs.len());
        return Status::Interrupted;
    }
    Status::Success
}

fn check(options: &Options) -> Result<Parsed, String> {
    if !["serial", "process", "ray"].contains(&options.backend.as_str()) {
        return Err(format!("--backend is serial, process or ray, found '{}'", options.backend));
    }
    if options.workers == Some(0) {
        return Err("--workers is 1 or more".to_string());
    }
    if let Some(t) = options.timeout
        && !(t.is_finite() && t > 0.0)
    {
        return Err(format!("--timeout is a number of seconds above 0, found {t}"));
    }
    let jitter = match options.jitter.as_deref() {
        None => None,
        Some([objects, amount, count]) => {
            let amount =
                amount.parse::<f64>().map_err(|_| format!("--jitter: '{amount}' is not a distance in inches"))?;
            let count = count.parse::<usize>().map_err(|_| format!("--jitter: '{count}' is not a count of offsets"))?;
            Some((objects.clone(), amount, count))
        }
        Some(_) => return Err("--jitter takes OBJ[,OBJ] AMOUNT COUNT".to_string()),
    };
    if let Some((objects, amount, count)) = &jitter {
        if objects.split(',').any(|o| o.trim().is_empty()) {
            return Err(format!("--jitter names objects, OBJ[,OBJ], found '{objects}'"));
        }
        if !(amount.is_finite() && *amount >= 0.0) || *count == 0 {
            return Err(format!(
                "--jitter takes a distance of 0 in or more and a count of 1 or more, found {amount} {count}"
            ));
        }
    }
    if let Some(out) = &options.out
        && !out.extension().is_some_and(|e| e == "csv" || e == "json" || e == "parquet")
    {
        return Err(format!("--out is a .csv, .json or .parquet file, found {}", out.display()));
    }
    let metrics = options
        .metrics
        .iter()
        .map(|m| match m.split_once('=') {
            Some((name, expression)) if !name.trim().is_empty() && !expression.trim().is_empty() => {
                Ok((name.trim().to_string(), expression.trim().to_string()))
            }
            _ => Err(format!("--metric is NAME=AML expression, like bolt_z=LOCATE('bolt')(1)(3); found '{m}'")),
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Parsed { jitter, metrics })
}

/// Every run, in the order of the rows: worlds, then seeds, then jitter offsets (as
/// `aml.sweep` orders and draws them).
fn runs(options: &Options, parsed: &Parsed, cell: &Cell) -> Result<Vec<Run>, String> {
    let mut sources = Vec::new();
    for path in &options.files {
        let text = aml_sim::files::read_text(path, aml_sim::files::FileKind::Text)
            .map_err(|e| format!("cannot read the program {}: {e}", path.display()))?;
        sources.push((path.display().to_string(), text));
    }
    let worlds: Vec<Option<PathBuf>> = if options.worlds.is_empty() {
        vec![cell.world.clone()]
    } else {
        options.worlds.iter().map(|w| (w != Path::new("workcell")).then(|| w.clone())).collect()
    };
    let seeds = match &options.seeds {
        Some(text) => crate::testing::parse_seeds(text)?,
        None => vec![cell.seed],
    };
    let offsets: Vec<(Option<usize>, [f64; 2])> = match &parsed.jitter {
        None => vec![(None, [0.0, 0.0])],
        Some((objects, amount, count)) => {
            let key = objects.split(',').map(|o| o.trim().to_lowercase()).collect::<Vec<_>>().join(",");
            (0..*count).map(|n| (Some(n + 1), aml_sim::sweep::jitter_offset(&key, n, *amount))).collect()
        }
    };
    let objects: Vec<String> =
        parsed.jitter.as_ref().map(|(o, ..)| o.split(',').map(|s| s.trim().to_string()).collect()).unwrap_or_default();
    let mut runs = Vec::new();
    for world in &worlds {
        for &seed in &seeds {
            for &(jitter, offset) in &offsets {
                let index = runs.len();
                runs.push(Run {
                    index,
                    spec: RunSpec {
                        sources: sources.clone(),
                        robot: cell.robot.clone(),
                        world: world.clone(),
                        seed,
                        shift: jitter.map(|_| Shift { objects: objects.clone(), offset_in: offset }),
                        timeout_s: options.timeout,
                        metrics: parsed.metrics.clone(),
                        trace_failure: options.trace_failures.as_ref().map(|d| d.join(format!("run-{index:05}.mcap"))),
                    },
                    world: world.as_ref().map_or("workcell".to_string(), |w| w.display().to_string()),
                    seed,
                    jitter,
                    offset,
                });
            }
        }
    }
    if let Some(dir) = &options.trace_failures {
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot make {}: {e}", dir.display()))?;
    }
    Ok(runs)
}

/// The runs on `workers` threads; a run left out by Ctrl-C (or stopped by it) has no row.
fn run_all(runs: &[Run], workers: usize, interrupt: &StopFlag) -> Vec<Option<RunRow>> {
    let rows: Mutex<Vec<Option<RunRow>>> = Mutex::new((0..runs.len()).map(|_| None).collect());
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let started = Instant::now();
    let terminal = std::io::stderr().is_terminal();
    std::thread::scope(|scope| {
        for _ in 0..workers.min(runs.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let index = next.fetch_add(1, Ordering::SeqCst);
                    let Some(run) = runs.get(index) else { break };
                    if interrupt.is_set() {
                        break;
                    }
                    let row = aml_sim::sweep::run(&run.spec, Some(interrupt));
                    if interrupt.is_set() {
                        break;
                    }
                    rows.lock().unwrap_or_else(|p| p.into_inner())[index] = Some(row);
                    let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                    if terminal {
                        progress(n, runs.len(), started);
                    }
                }
            });
        }
    });
    if terminal {
        eprintln!();
    }
    rows.into_inner().unwrap_or_else(|p| p.into_inner())
}

/// The progress line: runs done, the rate, the time left.
fn progress(done: usize, total: usize, started: Instant) {
    let rate = done as f64 / started.elapsed().as_secs_f64().max(1e-9);
    let left = (total - done) as f64 / rate;
    let filled = 30 * done / total.max(1);
    eprint!(
        "\r[{}{}] {done}/{total} runs, {rate:.1}/s, {left:.0} s left ",
        "#".repeat(filled),
        ".".repeat(30 - filled)
    );
}

/// The columns of the rows: the fixed ones, then what the runs reported, first seen first.
const COLUMNS: [&str; 12] =
    ["run", "world", "seed", "jitter", "dx", "dy", "outcome", "kind", "message", "sim_time", "wall_time", "trace"];

fn reported(rows: &[(&Run, &RunRow)]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for (_, row) in rows {
        for (name, _) in &row.results {
            if !names.contains(name) {
                names.push(name.clone());
            }
        }
    }
    names
}

/// A reported value as a CSV cell (an aggregate as its AML text).
fn cell_text(value: &Value) -> String {
    match value {
        Value::Str(s) => s.to_string(),
        other => other.to_string(),
    }
}

fn write_rows(path: &Path, rows: &[(&Run, &RunRow)]) -> std::io::Result<()> {
    let names = reported(rows);
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    let json = path.extension().is_some_and(|e| e == "json");
    if json {
        let list: Vec<serde_json::Value> = rows
            .iter()
            .map(|(run, row)| {
                let mut object = serde_json::Map::new();
                for (key, value) in fixed(run, row) {
                    object.insert(key.to_string(), value);
                }
                for (name, value) in &row.results {
                    object.insert(name.clone(), to_json(value));
                }
                serde_json::Value::Object(object)
            })
            .collect();
        serde_json::to_writer_pretty(&mut out, &list)?;
        writeln!(out)?;
        return out.flush();
    }
    let header: Vec<String> = COLUMNS.iter().map(|c| c.to_string()).chain(names.iter().cloned()).collect();
    writeln!(out, "{}", header.iter().map(|c| csv_field(c)).collect::<Vec<_>>().join(","))?;
    for (run, row) in rows {
        let mut fields: Vec<String> = fixed(run, row)
            .into_iter()
            .map(|(_, v)| match v {
                serde_json::Value::Null => String::new(),
                serde_json::Value::String(s) => csv_field(&s),
                other => other.to_string(),
            })
            .collect();
        for name in &names {
            let value = row.results.iter().find(|(n, _)| n == name).map(|(_, v)| cell_text(v)).unwrap_or_default();
            fields.push(csv_field(&value));
        }
        writeln!(out, "{}", fields.join(","))?;
    }
    out.flush()
}

/// The fixed columns of a row, as JSON values (`run` is the run's place among all runs).
fn fixed(run: &Run, row: &RunRow) -> Vec<(&'static str, serde_json::Value)> {
    use serde_json::json;
    vec![
        ("run", json!(run.index)),
        ("world", json!(run.world)),
        ("seed", json!(run.seed)),
        ("jitter", json!(run.jitter)),
        ("dx", json!(run.offset[0])),
        ("dy", json!(run.offset[1])),
        ("outcome", json!(row.outcome.name())),
        ("kind", json!(row.kind)),
        ("message", json!(row.message)),
        ("sim_time", json!(row.sim_time_s)),
        ("wall_time", json!(row.wall_s)),
        ("trace", json!(row.trace.as_ref().map(|p| p.display().to_string()))),
    ]
}

fn to_json(value: &Value) -> serde_json::Value {
    match value {
        Value::Int(i) => serde_json::json!(i),
        Value::Real(r) => serde_json::json!(r),
        Value::Str(s) => serde_json::json!(s.as_str()),
        Value::Agg(agg) => serde_json::Value::Array(agg.items().iter().map(to_json).collect()),
        other => serde_json::json!(other.to_string()),
    }
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) { format!("\"{}\"", text.replace('"', "\"\"")) } else { text.to_string() }
}

/// The success rates, as `aml.sweep`'s summary prints them.
fn summary(rows: &[(&Run, &RunRow)], amount: Option<f64>) -> String {
    let ok = |row: &RunRow| row.outcome == aml_sim::sweep::RunOutcome::Ok;
    let total = rows.len();
    let good = rows.iter().filter(|(_, r)| ok(r)).count();
    let rate = if total > 0 { 100.0 * good as f64 / total as f64 } else { 0.0 };
    let others: Vec<String> = ["abort", "error", "timeout"]
        .iter()
        .filter_map(|name| {
            let n = rows.iter().filter(|(_, r)| r.outcome.name() == *name).count();
            (n > 0).then(|| format!("{n} {name}"))
        })
        .collect();
    let others = if others.is_empty() { String::new() } else { format!("; {}", others.join(", ")) };
    let mut text = format!("{good} of {total} runs ok ({rate:.1} %){others}\n");
    let mut worlds: Vec<(&str, usize, usize)> = Vec::new();
    for (run, row) in rows {
        match worlds.iter_mut().find(|(w, ..)| *w == run.world) {
            Some((_, g, n)) => {
                *g += usize::from(ok(row));
                *n += 1;
            }
            None => worlds.push((&run.world, usize::from(ok(row)), 1)),
        }
    }
    if worlds.len() > 1 {
        text.push_str("by world:\n");
        for (world, g, n) in &worlds {
            text.push_str(&format!("  {world:<32} {g:>6} / {n:<6} {:5.1} %\n", 100.0 * *g as f64 / *n as f64));
        }
    }
    if let Some(top) = amount.filter(|a| *a > 0.0) {
        const BINS: usize = 6;
        let mut counts = [[0usize; 2]; BINS];
        for (run, row) in rows {
            let at = ((run.offset[0].hypot(run.offset[1]) / top * BINS as f64) as usize).min(BINS - 1);
            counts[at][0] += usize::from(ok(row));
            counts[at][1] += 1;
        }
        text.push_str("by jitter distance (in):\n");
        for (i, [g, n]) in counts.iter().enumerate() {
            let (lo, hi) = (top * i as f64 / BINS as f64, top * (i + 1) as f64 / BINS as f64);
            let share = if *n > 0 { format!("{:5.1} %", 100.0 * *g as f64 / *n as f64) } else { "    -".to_string() };
            text.push_str(&format!("  {lo:6.3} - {hi:6.3}  {g:>6} / {n:<6} {share}\n"));
        }
    }
    text
}

/// Hands the sweep to `python3 -m aml sweep` (`AML_PYTHON` names another interpreter), which
/// has the Ray backend, the plot and Parquet, over the same engine.
fn in_python(options: &Options, parsed: &Parsed, cell: &Cell) -> Status {
    let python = std::env::var("AML_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let mut command = std::process::Command::new(&python);
    command.args(["-m", "aml", "sweep"]).args(&options.files);
    let mut flag = |name: &str, value: Option<String>| {
        if let Some(value) = value {
            command.arg(name).arg(value);
        }
    };
    flag("--robot", cell.robot.as_ref().map(|p| p.display().to_string()));
    for world in &options.worlds {
        flag("--world", Some(world.display().to_string()));
    }
    if options.worlds.is_empty() {
        flag("--world", cell.world.as_ref().map(|p| p.display().to_string()));
    }
    flag("--seeds", Some(options.seeds.clone().unwrap_or_else(|| cell.seed.to_string())));
    flag("--backend", Some(options.backend.clone()));
    flag("--address", options.address.clone());
    flag("--workers", options.workers.map(|w| w.to_string()));
    flag("--out", options.out.as_ref().map(|p| p.display().to_string()));
    flag("--plot", options.plot.as_ref().map(|p| p.display().to_string()));
    flag("--trace-failures", options.trace_failures.as_ref().map(|p| p.display().to_string()));
    flag("--timeout", options.timeout.map(|t| t.to_string()));
    for (name, expression) in &parsed.metrics {
        command.arg("--metric").arg(format!("{name}={expression}"));
    }
    if let Some((objects, amount, count)) = &parsed.jitter {
        command.arg("--jitter").arg(objects).arg(amount.to_string()).arg(count.to_string());
    }
    match command.status() {
        Ok(status) => match status.code() {
            Some(0) => Status::Success,
            Some(130) => Status::Interrupted,
            Some(2) => Status::Syntax,
            _ => Status::Runtime,
        },
        Err(e) => {
            eprintln!(
                "error: the Ray backend, --plot and .parquet run through the aml Python package, and {python} could \
                 not be started ({e}); install the package (pip install the wheel; ray, matplotlib or pyarrow as \
                 needed) or name its Python with AML_PYTHON"
            );
            Status::Syntax
        }
    }
}
