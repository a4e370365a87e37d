//! `aml replay FILE`: moving through a recorded run. Everything comes from the trace file
//! itself (the program's source is attached to it), so a trace copied to another machine
//! replays there with nothing else present.
//!
//! A *point* of the run is a statement starting: where it is (file, line, column, the
//! subroutine and call depth), when, and the joints and sensors at that time. The summary
//! says what the run was and how it ended; commands step through the points, or jump to a
//! time, a line, a monitor trip or the error. `--json` gives the same as JSON, one object
//! per answer.

use crate::host::Status;
use aml_sim::trace::{MonitorTrip, ProgramStep, TraceFile};
use serde_json::{Value, json};
use std::io::{BufRead, IsTerminal, Write};
use std::path::Path;

/// Where to start (the one-shot options of `aml replay`).
#[derive(Clone, Debug, Default)]
pub struct Jump {
    /// Simulated seconds.
    pub at: Option<f64>,
    /// A source line.
    pub line: Option<u32>,
    /// The N-th monitor trip (1-based).
    pub trip: Option<usize>,
    /// The error that ended the run.
    pub error: bool,
}

const HELP: &str = "commands:
  n, next [K]      the next statement (K statements on)
  p, prev [K]      the statement before (K back)
  t, time SECONDS  the statement running at that time
  l, line N        the next statement on line N (from the start when there is none after)
  trip [K]         the next monitor trip (or trip K)
  error            the error that ended the run
  s, show          this point again
  summary          the summary of the run
  source           the program's source, with this point's line marked
  q, quit          leave";

/// A joint's name, position and unit.
type Reading = (String, f64, String);

/// What a point shows.
struct Point<'a> {
    t_ns: u64,
    step: Option<&'a ProgramStep>,
    trip: Option<(usize, &'a MonitorTrip)>,
    error: Option<&'a str>,
}

struct Replay {
    trace: TraceFile,
    /// Indices of the statement starts in `trace.program`.
    starts: Vec<usize>,
    /// The point now: an index into `starts`.
    at: usize,
    json: bool,
}

/// Runs `aml replay`.
pub fn run(path: &Path, json: bool, jump: &Jump) -> Status {
    let trace = match TraceFile::open(path) {
        Ok(trace) => trace,
        Err(err) => {
            eprintln!("error: {err}");
            return Status::Syntax;
        }
    };
    let starts =
        trace.program.iter().enumerate().filter(|(_, s)| s.event == "statement_start").map(|(i, _)| i).collect();
    let mut replay = Replay { trace, starts, at: 0, json };
    let one_shot = jump.at.is_some() || jump.line.is_some() || jump.trip.is_some() || jump.error;
    if one_shot {
        let answer = if let Some(t) = jump.at {
            replay.command(&format!("time {t}"))
        } else if let Some(line) = jump.line {
            replay.command(&format!("line {line}"))
        } else if let Some(k) = jump.trip {
            replay.command(&format!("trip {k}"))
        } else {
            replay.command("error")
        };
        return match answer {
            Ok(text) => {
                print!("{text}");
                Status::Success
            }
            Err(message) => {
                eprintln!("error: {message}");
                Status::Runtime
            }
        };
    }
    print!("{}", replay.summary());
    let interactive = std::io::stdin().is_terminal();
    if interactive && !json {
        println!("(type help for the commands)");
    }
    let mut status = Status::Success;
    let stdin = std::io::stdin();
    let mut lines = stdin.lock().lines();
    loop {
        if interactive {
            print!("replay> ");
            let _ = std::io::stdout().flush();
        }
        let Some(Ok(line)) = lines.next() else { break };
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if matches!(line, "q" | "quit" | "exit") {
            break;
        }
        match replay.command(line) {
            Ok(text) => print!("{text}"),
            Err(message) => {
                if replay.json {
                    println!("{}", json!({ "error": message }));
                } else {
                    eprintln!("error: {message}");
                }
                if !interactive {
                    status = Status::Runtime;
                }
            }
        }
        let _ = std::io::stdout().flush();
    }
    status
}

impl Replay {
    fn command(&mut self, line: &str) -> Result<String, String> {
        let mut words = line.split_whitespace();
        let verb = words.next().unwrap_or("");
        let arg = words.next();
        let count = |arg: Option<&str>| -> Result<usize, String> {
            arg.map_or(Ok(1), |a| a.parse::<usize>().map_err(|_| format!("'{a}' is not a count")))
        };
        match verb {
            "n" | "next" => {
                let k = count(arg)?;
                if self.starts.is_empty() {
                    return Err("the trace has no statements".to_string());
                }
                self.at = (self.at + k).min(self.starts.len() - 1);
                Ok(self.show_statement())
            }
            "p" | "prev" => {
                let k = count(arg)?;
                self.at = self.at.saturating_sub(k);
                Ok(self.show_statement())
            }
            "t" | "time" => {
                let seconds: f64 = arg
                    .and_then(|a| a.trim_end_matches('s').parse().ok())
                    .filter(|s: &f64| s.is_finite() && *s >= 0.0)
                    .ok_or_else(|| "time takes a number of seconds, like: time 2.5".to_string())?;
                let t_ns = (seconds * 1e9).round() as u64;
                if t_ns > self.trace.end_ns {
                    return Err(format!("the run ends at {:.3} s", self.trace.end_ns as f64 * 1e-9));
                }
                self.at = self.statement_at(t_ns);
                Ok(self.render(&Point { t_ns, step: self.step(), trip: None, error: None }))
            }
            "l" | "line" => {
                let line: u32 = arg
                    .and_then(|a| a.parse().ok())
                    .ok_or_else(|| "line takes a line number, like: line 42".to_string())?;
                let on_line = |i: &usize| self.trace.program[self.starts[*i]].line == line;
                let found =
                    (self.at + 1..self.starts.len()).find(on_line).or_else(|| (0..self.starts.len()).find(on_line));
                match found {
                    Some(i) => {
                        self.at = i;
                        Ok(self.show_statement())
                    }
                    None => Err(format!("no statement on line {line} ran")),
                }
            }
            "trip" => {
                if self.trace.trips.is_empty() {
                    return Err("no monitor tripped in this run".to_string());
                }
                let index = match arg {
                    Some(a) => {
                        let k: usize = a.parse().map_err(|_| format!("'{a}' is not a trip number"))?;
                        if k == 0 || k > self.trace.trips.len() {
                            return Err(format!("the run has trips 1 to {}", self.trace.trips.len()));
                        }
                        k - 1
                    }
                    None => {
                        let now = self.step().map_or(0, |s| s.t_ns);
                        let next = self.trace.trips.iter().position(|t| t.t_ns > now);
                        next.ok_or_else(|| "no monitor trips after this point".to_string())?
                    }
                };
                let trip = &self.trace.trips[index];
                self.at = self.statement_at(trip.t_ns);
                Ok(self.render(&Point {
                    t_ns: trip.t_ns,
                    step: self.step(),
                    trip: Some((index + 1, trip)),
                    error: None,
                }))
            }
            "error" => {
                let Some(line) = self.trace.log.iter().rev().find(|l| l.level >= 4) else {
                    return Err("the run ended without an error".to_string());
                };
                let t_ns = line.t_ns;
                // The statement the error came from: the last one that started.
                self.at = self.starts.len().saturating_sub(1);
                let message = line.message.clone();
                let text = self.render(&Point { t_ns, step: self.step(), trip: None, error: Some(&message) });
                Ok(text)
            }
            "s" | "show" => Ok(self.show_statement()),
            "summary" => Ok(self.summary()),
            "source" => Ok(self.source()),
            "h" | "help" | "?" => Ok(format!("{HELP}\n")),
            other => Err(format!("unknown command '{other}' (type help for the commands)")),
        }
    }

    fn step(&self) -> Option<&ProgramStep> {
        self.starts.get(self.at).map(|&i| &self.trace.program[i])
    }

    /// The last statement that started at or before `t_ns` (the first if none did).
    fn statement_at(&self, t_ns: u64) -> usize {
        let after = self.starts.partition_point(|&i| self.trace.program[i].t_ns <= t_ns);
        after.saturating_sub(1)
    }

    fn show_statement(&self) -> String {
        let t_ns = self.step().map_or(0, |s| s.t_ns);
        self.render(&Point { t_ns, step: self.step(), trip: None, error: None })
    }

    /// Joint positions and sensor readings at `t_ns`, by name.
    fn state_at(&self, t_ns: u64) -> (Vec<Reading>, Vec<(String, f64)>) {
        let joints = TraceFile::sample_at(&self.trace.joints, t_ns, |j| j.t_ns)
            .map(|i| &self.trace.joints[i])
            .map(|sample| {
                self.trace
                    .joint_names
                    .iter()
                    .zip(&sample.position)
                    .zip(self.trace.joint_units.iter().chain(std::iter::repeat(&String::new())))
                    .map(|((n, v), u)| (n.clone(), *v, u.clone()))
                    .collect()
            })
            .unwrap_or_default();
        let sensors = TraceFile::sample_at(&self.trace.sensors, t_ns, |s| s.t_ns)
            .map(|i| &self.trace.sensors[i])
            .map(|sample| self.trace.sensor_names.iter().cloned().zip(sample.values.iter().copied()).collect())
            .unwrap_or_default();
        (joints, sensors)
    }

    fn render(&self, point: &Point<'_>) -> String {
        let (mut joints, sensors) = self.state_at(point.t_ns);
        if let Some((_, trip)) = point.trip {
            // At the trip itself: the positions the monitor recorded.
            for (joint, value) in joints.iter_mut().zip(&trip.positions) {
                joint.1 = *value;
            }
        }
        if self.json {
            let statement = point.step.map(|s| {
                json!({ "file": s.file, "line": s.line, "column": s.column, "text": s.text,
                        "depth": s.depth, "subr": s.subr, "branch": s.branch, "time_s": s.t_ns as f64 * 1e-9 })
            });
            let mut value = json!({
                "time_s": point.t_ns as f64 * 1e-9,
                "statement": statement,
                "index": self.at + 1,
                "statements": self.starts.len(),
                "joints": joints.iter().map(|(n, v, _)| (n.clone(), json!(v))).collect::<serde_json::Map<String, Value>>(),
                "sensors": sensors.iter().map(|(n, v)| (n.clone(), json!(v))).collect::<serde_json::Map<String, Value>>(),
            });
            if let Some((number, trip)) = point.trip {
                value["trip"] = json!({ "number": number, "move": trip.number, "monitor": trip.monitor,
                    "sensor": trip.sensor, "value": trip.value, "test": trip.test, "low": trip.low, "high": trip.high });
            }
            if let Some(error) = point.error {
                value["error"] = json!(error);
                // The error in its parts, when the trace has them (an uncaught runtime error).
                if let Some(e) = self.trace.program.iter().rev().find(|s| s.event == "error") {
                    value["error_detail"] = json!({
                        "kind": e.kind, "message": e.message, "file": e.file, "line": e.line, "column": e.column,
                        "subr": e.subr,
                        "stack": e.stack.iter().map(|f| json!({
                            "subr": f.subr, "file": f.file, "line": f.line, "column": f.column,
                        })).collect::<Vec<_>>(),
                    });
                }
            }
            return format!("{value}\n");
        }
        let mut out = String::new();
        if let Some((number, trip)) = point.trip {
            out.push_str(&format!(
                "monitor trip {number} of {}: {} read {} ({} {} to {}), monitor {} of move {}\n",
                self.trace.trips.len(),
                trip.sensor,
                short(trip.value),
                trip.test,
                short(trip.low),
                short(trip.high),
                trip.monitor,
                trip.number
            ));
        }
        if let Some(error) = point.error {
            out.push_str(&format!("the run ended with an error:\n{}\n", indent(error.trim_end())));
        }
        match point.step {
            Some(step) => out.push_str(&format!(
                "t = {:.3} s  statement {} of {}  {}:{}:{}  depth {} in {}{}\n  {}\n",
                point.t_ns as f64 * 1e-9,
                self.at + 1,
                self.starts.len(),
                step.file,
                step.line,
                step.column,
                step.depth,
                step.subr,
                if step.branch > 0 { format!(", branch {}", step.branch) } else { String::new() },
                first_line(&step.text)
            )),
            None => out.push_str(&format!("t = {:.3} s  (no statement)\n", point.t_ns as f64 * 1e-9)),
        }
        let joint_text: Vec<String> = joints.iter().map(|(n, v, u)| format!("{n} {} {u}", short(*v))).collect();
        out.push_str(&format!("  joints   {}\n", joint_text.join(", ")));
        for (row, chunk) in sensors.chunks(7).enumerate() {
            let text: Vec<String> = chunk.iter().map(|(n, v)| format!("{n} {}", short(*v))).collect();
            out.push_str(&format!("  {}{}\n", if row == 0 { "sensors  " } else { "         " }, text.join(", ")));
        }
        out
    }

    fn summary(&self) -> String {
        let t = &self.trace;
        let meta = |key: &str| t.metadata.get(key).cloned().unwrap_or_default();
        let moves = t.motions.iter().filter(|m| m.event == "start").count();
        let refused = t.motions.iter().filter(|m| m.event == "refused").count();
        let errors: Vec<&str> = t.log.iter().filter(|l| l.level >= 4).map(|l| l.message.as_str()).collect();
        let last = self.starts.last().map(|&i| &t.program[i]);
        let (final_joints, _) = self.state_at(t.end_ns);
        if self.json {
            let value = json!({
                "program": meta("sources").lines().collect::<Vec<_>>(),
                "robot": meta("robot"),
                "world": meta("world"),
                "seed": meta("seed"),
                "aml_version": meta("aml_version"),
                "duration_s": t.end_ns as f64 * 1e-9,
                "ticks": t.joints.len().saturating_sub(1),
                "statements": self.starts.len(),
                "moves": moves,
                "refused_moves": refused,
                "monitor_trips": t.trips.iter().map(|trip| json!({
                    "time_s": trip.t_ns as f64 * 1e-9, "sensor": trip.sensor, "value": trip.value, "move": trip.number,
                })).collect::<Vec<_>>(),
                "errors": errors,
                "cut_short": t.cut_short,
                "ended_at": last.map(|s| json!({ "file": s.file, "line": s.line, "column": s.column, "text": s.text })),
                "final_joints": final_joints.iter().map(|(n, v, _)| (n.clone(), json!(v))).collect::<serde_json::Map<String, Value>>(),
            });
            return format!("{value}\n");
        }
        let mut out = format!(
            "trace of {} on {} in {} (seed {}, aml {})\n",
            self.program_name(),
            meta("robot"),
            meta("world"),
            meta("seed"),
            meta("aml_version")
        );
        out.push_str(&format!(
            "  {:.3} s of simulated time, {}, {}, {}{}\n",
            t.end_ns as f64 * 1e-9,
            counted(t.joints.len().saturating_sub(1), "tick"),
            counted(self.starts.len(), "statement"),
            counted(moves, "move"),
            if refused > 0 { format!(" ({refused} refused)") } else { String::new() }
        ));
        if t.trips.is_empty() {
            out.push_str("  no monitor tripped\n");
        }
        for (i, trip) in t.trips.iter().enumerate() {
            out.push_str(&format!(
                "  trip {}: {} read {} at {:.3} s (move {})\n",
                i + 1,
                trip.sensor,
                short(trip.value),
                trip.t_ns as f64 * 1e-9,
                trip.number
            ));
        }
        for error in &errors {
            out.push_str(&format!("  error:\n{}\n", indent(error.trim_end())));
        }
        if let Some(step) = last {
            out.push_str(&format!(
                "  ended at {}:{}:{}  {}\n",
                step.file,
                step.line,
                step.column,
                first_line(&step.text)
            ));
        }
        let joint_text: Vec<String> = final_joints.iter().map(|(n, v, u)| format!("{n} {} {u}", short(*v))).collect();
        out.push_str(&format!("  final joints {}\n", joint_text.join(", ")));
        if let Some(reason) = &t.cut_short {
            out.push_str(&format!("  CUT SHORT: {reason}\n"));
        }
        out
    }

    /// What ran: the files named at the start (`aml run`, `aml test`), else the sources a
    /// session met as it went (the REPL's entries, Python's runs), else "a session".
    fn program_name(&self) -> String {
        let files = self.trace.metadata.get("sources").map(String::as_str).unwrap_or("");
        if !files.trim().is_empty() {
            return files.lines().collect::<Vec<_>>().join(", ");
        }
        let met: Vec<String> = self.trace.sources().into_iter().map(|(name, _)| name).collect();
        match met.len() {
            0 => "a session".to_string(),
            1..=3 => format!("a session of {}", met.join(", ")),
            n => format!("a session of {}, ... ({n} sources)", met[..3].join(", ")),
        }
    }

    fn source(&self) -> String {
        let Some(step) = self.step() else { return "no statement here\n".to_string() };
        let sources = self.trace.sources();
        let Some((_, text)) = sources.iter().find(|(name, _)| *name == step.file) else {
            return format!("{} is not attached to the trace (the prelude, or a REPL entry)\n", step.file);
        };
        let line = step.line as usize;
        let mut out = String::new();
        for (i, content) in text.lines().enumerate().skip(line.saturating_sub(4)).take(7) {
            let marker = if i + 1 == line { ">" } else { " " };
            out.push_str(&format!("{marker}{:5} | {content}\n", i + 1));
        }
        out
    }
}

/// A number as replay shows it: at most 6 decimals, no trailing zeros.
fn short(value: f64) -> String {
    crate::host::rounded(value, 6)
}

/// `n` things, in the singular for one: `1 move`, `2 moves`.
fn counted(n: usize, thing: &str) -> String {
    if n == 1 { format!("1 {thing}") } else { format!("{n} {thing}s") }
}

fn first_line(text: &str) -> &str {
    text.lines().next().unwrap_or("")
}

fn indent(text: &str) -> String {
    text.lines().map(|l| format!("    {l}")).collect::<Vec<_>>().join("\n")
}

/// `aml replay --live FILE`: the trace served to the Foxglove app with its playback controls
/// (paused at the start) until Ctrl-C, which ends it with status 0.
pub fn serve(path: &Path, address: &str) -> Status {
    let stop = aml_core::robot::StopFlag::default();
    crate::host::install_interrupt(&stop);
    let ready = |bound: std::net::SocketAddr| {
        eprintln!(
            "serving {} live on ws://{bound} (in Foxglove: Open connection, Foxglove WebSocket; Ctrl-C to stop)",
            path.display()
        );
    };
    match aml_sim::trace::live::replay(path, address, ready, || stop.is_set()) {
        Ok(()) => Status::Success,
        Err(err) => {
            eprintln!("error: {err}");
            Status::Syntax
        }
    }
}
