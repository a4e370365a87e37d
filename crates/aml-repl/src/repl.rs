//! `aml` with no arguments: the REPL. Statements run as soon as they are complete, values of
//! expressions are shown, the arm moves as each `MOVE` runs.
//!
//! On a terminal, lines are edited with rustyline (history kept between sessions in
//! `~/.aml_history`, or `$AML_HISTORY`; Up/Down, Ctrl-R; Tab completes builtins, keywords,
//! subroutines, variables, joint and sensor names and `:` commands), input that is not yet a
//! whole statement (an open `SUBR ... END;`, an unclosed aggregate or string) asks for a
//! continuation line, and a program that stops with a runtime error or Ctrl-C *pauses* with
//! its state kept: the user can inspect it, redefine subroutines, move the arm, then
//! `:retry`, `:skip` or `:abort`. Piped input (`aml < script.aml`) runs with no prompt noise
//! and no pausing: an error is reported and the next statement runs, and the exit status is
//! that of the last statement that failed.

mod help;
mod input;
mod jog;
mod teach;

use crate::host::{self, Status};
use aml_core::diagnostics::{ErrorKind, Location, RuntimeError};
use aml_core::eval::{ErrorHook, Interpreter, Lang, Resume};
use aml_sim::SimRobot;
use aml_sim::files::FileKind;
use aml_sim::session::{Host, Role};
use help::{help, sensors_help};
use input::{Input, Read, terminal_input};
use std::io::{IsTerminal, Read as _, Write};
use std::path::Path;
use std::sync::{Arc, Mutex};

/// The `:` commands, for `:help` and completion.
const COMMANDS: [(&str, &str); 26] = [
    (":help", ":help [NAME]  the commands, or what a builtin or subroutine takes and does"),
    (":load", ":load FILE  define and run a file (AL when it ends .al)"),
    (":lang", ":lang [aml | al]  the language entries are read in (AL's statements, on the same session), or show it"),
    (":where", ":where  joint positions and the tool frame"),
    (":sensors", ":sensors  every sensor's reading"),
    (":objects", ":objects  the world's objects and where they are"),
    (":vars", ":vars  variables and their values (paused: the chosen frame's)"),
    (":subrs", ":subrs  the subroutines defined"),
    (":reset", ":reset  the robot and the world back to the start (variables stay)"),
    (
        ":trace",
        ":trace FILE | :trace off  start or stop recording the session to a trace (--force: over a file that is not one)",
    ),
    (
        ":live",
        ":live [HOST:PORT] | :live off  serve the session live to the Foxglove app (default 127.0.0.1:8765), or stop",
    ),
    (":pace", ":pace R | :pace max  run simulated time at R times real time (1: real time), or as fast as it goes"),
    (":jog", ":jog  move a joint or the tool with keys, a step at a time (a teach pendant; Esc leaves)"),
    (
        ":teach",
        ":teach NAME [joints | arm2]  store the tool frame (or the joint positions, or arm 2's tool frame) as the variable NAME",
    ),
    (":points", ":points  the points taught"),
    (":save", ":save FILE  write the points taught as AML, for aml run FILE PROGRAM (--force: over another file)"),
    (":retry", ":retry  (paused) run the statement that failed again, with any new definitions"),
    (":skip", ":skip  (paused) carry on after the statement that failed"),
    (":abort", ":abort  (paused) end the paused program"),
    (":stack", ":stack  (paused) the calls of the paused program, with their lines"),
    (":up", ":up  (paused) choose the caller's frame: what expressions and :vars see"),
    (":down", ":down  (paused) choose the frame it called"),
    (":frame", ":frame N  (paused) choose frame N of :stack"),
    (":quit", ":quit  leave (also Ctrl-D)"),
    (":exit", ":exit  leave"),
    (":q", ":q  leave"),
];

/// The REPL's state shared by the main loop and the paused-program prompt.
struct Shell {
    input: Input,
    robot: SimRobot,
    n_entry: usize,
    status: Status,
    quit: bool,
    /// Where the paused program stopped, while one is.
    paused_at: Option<Location>,
    /// The points taught (`:teach`).
    points: teach::Points,
    /// Whether the user chose a pace (`--pace`, `:pace`); if not, a live view runs at real
    /// time.
    pace_chosen: bool,
}

type SharedShell = Arc<Mutex<Shell>>;

/// The language entries are read in (`--lang`, `:lang`): 0 AML, 1 AL. One REPL runs in a
/// process; the line editor's validator reads it too.
static LANG: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

fn lang() -> Lang {
    if LANG.load(std::sync::atomic::Ordering::Relaxed) == 1 { Lang::Al } else { Lang::Aml }
}

fn set_lang(lang: Lang) {
    LANG.store(u8::from(lang == Lang::Al), std::sync::atomic::Ordering::Relaxed);
}

fn lock(shell: &SharedShell) -> std::sync::MutexGuard<'_, Shell> {
    shell.lock().unwrap_or_else(|p| p.into_inner())
}

/// Runs the REPL until end of input or `:quit`.
pub fn run(cell: &host::Cell, view: &host::View, language: Lang) -> Status {
    set_lang(language);
    let (mut interp, robot) = match host::session(cell) {
        Ok(session) => session.into_parts(),
        Err(status) => return status,
    };
    if let Err(status) = view.apply(&mut Host::new(&mut interp, &robot), aml_sim::pace::Pace::new(1.0)) {
        return status;
    }
    let input = if std::io::stdin().is_terminal() {
        match terminal_input() {
            Ok(input) => input,
            Err(message) => {
                eprintln!("error: cannot use the terminal: {message}");
                return Status::Runtime;
            }
        }
    } else {
        Input::piped()
    };
    let interactive = input.interactive();
    let stop = interp.stop_flag();
    host::install_interrupt(&stop);
    let shell = Arc::new(Mutex::new(Shell {
        input,
        robot,
        n_entry: 0,
        status: Status::Success,
        quit: false,
        paused_at: None,
        points: teach::Points::default(),
        pace_chosen: view.pace.is_some(),
    }));
    if interactive {
        println!(
            "aml {}: AML on a simulated {}. :help for the commands, Ctrl-D to leave.",
            env!("CARGO_PKG_VERSION"),
            lock(&shell).robot.lock().info().name
        );
        interp.set_error_hook(Some(Box::new(Pause { shell: shell.clone() })));
        interp.set_pause_on_interrupt(true);
    }
    loop {
        let names = completion_names(&interp);
        let read = lock(&shell).input.read(if lang() == Lang::Al { "al> " } else { "aml> " }, &names);
        match read {
            Read::Eof => break,
            Read::Refused(why) => {
                eprintln!("error: {why}");
                lock(&shell).status = Status::Syntax;
                break;
            }
            Read::Interrupted => continue,
            Read::Entry(entry) => {
                if entry.trim().is_empty() {
                    continue;
                }
                if let Some(command) = entry.trim().strip_prefix(':') {
                    run_command(&shell, &mut interp, command, false);
                } else {
                    run_entry(&shell, &mut interp, &entry);
                }
            }
        }
        let shell = lock(&shell);
        if shell.quit
            || (!interactive && matches!(shell.status, Status::Aborted | Status::Interrupted | Status::TimeLimit))
        {
            break;
        }
    }
    let _ = std::io::stdout().flush();
    let shell = lock(&shell);
    if let Some(Err(err)) = Host::new(&mut interp, &shell.robot).finish_trace() {
        eprintln!("error: {err}");
    }
    host::stop_live(&mut Host::new(&mut interp, &shell.robot));
    if interactive { Status::Success } else { shell.status }
}

/// Everything Tab can complete: bound names (builtins, constants, joint and sensor names,
/// subroutines, variables) and keywords.
fn completion_names(interp: &Interpreter) -> Vec<String> {
    let mut names = interp.bound_names();
    names.extend(aml_core::lexer::Keyword::ALL.iter().map(|k| k.as_str().to_string()));
    names
}

/// Compiles and runs one entry, showing its value (on a terminal) or its error.
fn run_entry(shell: &SharedShell, interp: &mut Interpreter, entry: &str) {
    let (name, source, interactive, robot) = {
        let mut shell = lock(shell);
        shell.n_entry += 1;
        let interactive = shell.input.interactive();
        let (name, source) = if interactive {
            (format!("<repl {}>", shell.n_entry), entry.to_string())
        } else {
            // Piped input is one stream: pad the entry so its line numbers are the stream's.
            let start = shell.input.line_no().saturating_sub(entry.lines().count());
            ("<stdin>".to_string(), "\n".repeat(start) + entry)
        };
        (name, source, interactive, shell.robot.clone())
    };
    let mut host = Host::new(interp, &robot);
    match host.compile_in(lang(), &name, &source, Role::Program) {
        Err(errors) => {
            host::report(host.interp(), &errors);
            lock(shell).status = Status::Syntax;
        }
        Ok(unit) => {
            host.interp().stop_flag().clear();
            host::interrupt_handled();
            match host.run(&unit) {
                Ok(Some(value)) if interactive => println!("{}", value.repr()),
                Ok(_) => {}
                Err(error) => {
                    host::report_error(host.interp(), &error);
                    lock(shell).status = Status::of_error(&error);
                }
            }
            host.interp().stop_flag().clear();
            host::interrupt_handled();
        }
    }
    let _ = std::io::stdout().flush();
}

/// Whether `path` holds something a trace must not overwrite unasked: a file that is not
/// empty and does not start as an MCAP file does (an earlier trace may be replaced).
fn holds_something_else(path: &Path) -> bool {
    const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
    let Ok(meta) = std::fs::metadata(path) else { return false };
    if meta.is_file() && meta.len() == 0 {
        return false;
    }
    let mut start = [0u8; 8];
    let read = std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut start));
    !(meta.is_file() && read.is_ok() && start == MCAP_MAGIC)
}

/// Where a paused program's frame is, as `file:line`.
fn frame_place(interp: &Interpreter, location: Option<Location>) -> String {
    location.map_or("?".to_string(), |l| {
        let lc = interp.sources().line_col(l.file, l.span.start);
        format!("{}:{}", interp.sources().name(l.file), lc.line)
    })
}

/// `:stack`: the paused program's frames, innermost first, the chosen one marked.
fn show_stack(shell: &SharedShell, interp: &Interpreter) {
    let at = lock(shell).paused_at;
    let chosen = interp.inspected_frame();
    for (n, frame) in interp.paused_frames(at).iter().enumerate() {
        let mark = if n == chosen { ">" } else { " " };
        println!("{mark} {n}  {} at {}", frame.subr, frame_place(interp, frame.location));
    }
}

/// The frame just chosen, and its line.
fn show_frame(shell: &SharedShell, interp: &Interpreter, n: usize) {
    let at = lock(shell).paused_at;
    let frames = interp.paused_frames(at);
    let Some(frame) = frames.get(n) else { return };
    let place = frame_place(interp, frame.location);
    println!("> {n}  {} at {place}", frame.subr);
    if let Some(l) = frame.location {
        let text = interp.sources().snippet(l.file, l.span);
        let first = text.lines().next().unwrap_or("").trim();
        if !first.is_empty() {
            println!("    {}", first.chars().take(100).collect::<String>());
        }
    }
}

/// What a command decided for a paused program.
enum Decision {
    Stay,
    Resume(Resume),
}

/// Runs a `:` command (without its colon).
fn run_command(shell: &SharedShell, interp: &mut Interpreter, command: &str, paused: bool) -> Decision {
    let mut words = command.split_whitespace();
    let verb = words.next().unwrap_or("").to_ascii_lowercase();
    let rest: Vec<&str> = words.collect();
    // Everything after the command's name, for a file name that may hold spaces.
    let argument = command.trim().split_once(char::is_whitespace).map(|(_, a)| a.trim()).filter(|a| !a.is_empty());
    let robot = lock(shell).robot.clone();
    match verb.as_str() {
        "help" | "h" | "?" => {
            let name = rest.first().copied();
            println!("{}", help(interp, name));
            if name.is_some_and(|n| matches!(n.to_ascii_uppercase().as_str(), "SENSOR" | "MONITOR")) {
                println!("{}", sensors_help(&robot));
            }
        }
        "lang" => match rest.first().map(|l| Lang::parse(l)) {
            None => println!("{}", lang().name()),
            Some(Some(chosen)) if rest.len() == 1 => {
                set_lang(chosen);
                println!("entries are {} now", if chosen == Lang::Al { "AL" } else { "AML" });
            }
            Some(_) => eprintln!("error: :lang takes aml or al"),
        },
        "load" => match argument {
            None => eprintln!("error: :load takes a file name"),
            Some(path) => load(shell, interp, path),
        },
        "where" => println!("{}", where_text(&robot)),
        "sensors" => {
            let sim = robot.lock();
            let text: Vec<String> = sim
                .info()
                .sensors
                .iter()
                .zip(sim.readings())
                .map(|(s, v)| format!("  {:8} {}", s.name, short(*v)))
                .collect();
            println!("{}", text.join("\n"));
        }
        "objects" => {
            let sim = robot.lock();
            for (name, pose) in sim.object_poses() {
                let t = pose.translation.vector / aml_sim::description::M_PER_IN;
                let (roll, pitch, yaw) = pose.rotation.euler_angles();
                let fixed = sim.world().object(&name).is_some_and(|o| o.fixed);
                // The physics keeps poses in single precision: 0.0001 in and 0.01 deg are
                // what it can tell. The angles in EULERROT's order, as world files give
                // them: <rx, ry, rz> for Rz * Ry * Rx.
                println!(
                    "  {name:10} at <{}, {}, {}> in, turned <{}, {}, {}> deg{}",
                    host::rounded(t.x, 4),
                    host::rounded(t.y, 4),
                    host::rounded(t.z, 4),
                    host::rounded(roll.to_degrees(), 2),
                    host::rounded(pitch.to_degrees(), 2),
                    host::rounded(yaw.to_degrees(), 2),
                    if fixed { " (fixed)" } else { "" }
                );
            }
            let arms = sim.model().arms.len();
            for arm in 0..arms {
                if let Some(held) = sim.held_by(arm) {
                    let hand = if arms == 1 { String::new() } else { format!(" of arm {}", arm + 1) };
                    println!("  the hand{hand} holds {held}");
                }
            }
        }
        "stack" | "up" | "down" | "frame" if !paused => eprintln!("error: no program is paused"),
        "stack" => show_stack(shell, interp),
        "up" | "down" | "frame" => {
            let chosen = interp.inspected_frame();
            let frame = match (verb.as_str(), rest.first().map(|n| n.parse::<usize>())) {
                ("up", _) => Some(chosen + 1),
                ("down", _) => chosen.checked_sub(1),
                (_, Some(Ok(n))) => Some(n),
                _ => {
                    eprintln!("error: :frame takes a frame's number from :stack");
                    return Decision::Stay;
                }
            };
            match frame {
                Some(n) if interp.inspect_frame(Some(n)) => show_frame(shell, interp, n),
                _ if verb == "up" => eprintln!("error: already at the top level"),
                _ if verb == "down" => eprintln!("error: already at the frame that stopped"),
                _ => eprintln!("error: there is no frame {} (:stack lists them)", rest.first().unwrap_or(&"")),
            }
        }
        "vars" if paused && interp.inspected_frame() + 1 < interp.paused_frames(None).len() => {
            let frames = interp.paused_frames(None);
            let chosen = interp.inspected_frame();
            let frame = &frames[chosen];
            println!("  in {} (frame {chosen}):", frame.subr);
            for (name, value) in &frame.variables {
                println!("  {name} = {}", value.as_ref().map_or("(not set yet)".to_string(), |v| v.repr()));
            }
        }
        "vars" => {
            let vars = interp.variables();
            if vars.is_empty() {
                println!("  no variables");
            }
            for (name, value) in vars {
                println!("  {name} = {}", value.repr());
            }
        }
        "subrs" => {
            for subr in interp.subroutines() {
                let file = interp.sources().name(subr.file).to_string();
                println!("  {}({})  from {file}", subr.name, subr.params.join(", "));
            }
        }
        "reset" => {
            if paused {
                eprintln!("error: :abort the paused program before :reset");
            } else {
                match robot.lock().reset() {
                    Ok(()) => println!("the robot and the world are back at the start (time 0)"),
                    Err(err) => eprintln!("error: cannot reset: {err}"),
                }
            }
        }
        "live" => match argument {
            Some("off") => {
                let mut host = Host::new(interp, &robot);
                if !host::stop_live(&mut host) {
                    eprintln!("error: no live view is running");
                } else if !lock(shell).pace_chosen {
                    host.set_pace(None);
                }
            }
            address => {
                let address = address.unwrap_or(aml_sim::trace::live::DEFAULT_ADDRESS);
                let mut host = Host::new(interp, &robot);
                if host::start_live(&mut host, address).is_err() {
                    lock(shell).status = Status::Runtime;
                } else if !lock(shell).pace_chosen {
                    host.set_pace(aml_sim::pace::Pace::new(1.0));
                    println!("simulated time at real time while the view runs (:pace max for full speed)");
                }
            }
        },
        "pace" => match argument.map(aml_sim::pace::Pace::parse) {
            None => eprintln!("error: :pace takes a rate of real time (1 is real time) or max"),
            Some(Err(message)) => eprintln!("error: {message}"),
            Some(Ok(pace)) => {
                Host::new(interp, &robot).set_pace(pace);
                lock(shell).pace_chosen = true;
                match pace {
                    Some(pace) => println!("simulated time at {} times real time", pace.rate()),
                    None => println!("simulated time as fast as it goes"),
                }
            }
        },
        "trace" => match argument {
            None => eprintln!("error: :trace takes a file name, or off"),
            Some("off") => match Host::new(interp, &robot).finish_trace() {
                Some(result) => match result {
                    Ok(summary) => println!(
                        "wrote {} ({} messages, {} ticks)",
                        summary.path.display(),
                        summary.messages,
                        summary.ticks
                    ),
                    Err(err) => eprintln!("error: {err}"),
                },
                None => eprintln!("error: no trace is being recorded"),
            },
            Some(path) => {
                let (force, path) = match path.strip_prefix("--force") {
                    Some(rest) if rest.starts_with(char::is_whitespace) => (true, rest.trim()),
                    _ => (false, path),
                };
                if !force && holds_something_else(Path::new(path)) {
                    eprintln!("error: {path} exists and is not an aml trace; :trace --force {path} overwrites it");
                    lock(shell).status = Status::Runtime;
                } else {
                    match Host::new(interp, &robot).start_trace(Path::new(path), &host::trace_info(Vec::new())) {
                        Ok(()) => println!("recording to {path} (:trace off to finish it)"),
                        Err(err) => eprintln!("error: {err}"),
                    }
                }
            }
        },
        "teach" => {
            let taught = lock(shell).points.teach(interp, &robot, &rest);
            match taught {
                Ok(shown) => println!("{shown}"),
                Err(message) => {
                    eprintln!("error: {message}");
                    lock(shell).status = Status::Runtime;
                }
            }
        }
        "points" => println!("{}", lock(shell).points.list()),
        "jog" => {
            if let Err(message) = jog::jog(shell, interp) {
                eprintln!("error: {message}");
                lock(shell).status = Status::Runtime;
            }
        }
        "save" => {
            let (force, path) =
                match argument.map(|a| a.strip_prefix("--force").map_or((false, a), |r| (true, r.trim()))) {
                    Some((force, path)) if !path.is_empty() => (force, path),
                    _ => {
                        eprintln!("error: :save takes a file name");
                        lock(shell).status = Status::Runtime;
                        return Decision::Stay;
                    }
                };
            let saved = lock(shell).points.save(Path::new(path), &robot, force);
            match saved {
                Ok(message) => println!("{message}"),
                Err(message) => {
                    eprintln!("error: {message}");
                    lock(shell).status = Status::Runtime;
                }
            }
        }
        "retry" | "skip" | "abort" if !paused => eprintln!("error: no program is paused"),
        "retry" => return Decision::Resume(Resume::Retry),
        "skip" => return Decision::Resume(Resume::Skip),
        "abort" => return Decision::Resume(Resume::Abort),
        "quit" | "exit" | "q" => {
            lock(shell).quit = true;
            if paused {
                return Decision::Resume(Resume::Abort);
            }
        }
        "" => {}
        other => eprintln!("error: unknown command :{other} (:help lists them)"),
    }
    Decision::Stay
}

fn load(shell: &SharedShell, interp: &mut Interpreter, path: &str) {
    let text = match aml_sim::files::read_text(Path::new(path), FileKind::Text) {
        Ok(text) => text,
        Err(err) => {
            eprintln!("error: cannot read {path}: {err}");
            return;
        }
    };
    let robot = lock(shell).robot.clone();
    let mut host = Host::new(interp, &robot);
    match host.compile_in(Lang::of_path(Path::new(path)), path, &text, Role::Program) {
        Err(errors) => host::report(host.interp(), &errors),
        Ok(unit) => {
            host.interp().stop_flag().clear();
            host::interrupt_handled();
            if let Err(error) = host.run(&unit) {
                host::report_error(host.interp(), &error);
            }
            host.interp().stop_flag().clear();
        }
    }
}

fn where_text(robot: &SimRobot) -> String {
    let sim = robot.lock();
    let joints: Vec<String> = sim
        .info()
        .joints
        .iter()
        .zip(sim.positions())
        .map(|(j, v)| format!("{} {} {}", j.name, short(*v), j.kind.unit()))
        .collect();
    let arms = sim.model().arms.len();
    let tools: Vec<String> = (0..arms)
        .map(|arm| {
            let p = sim.tool_frame(arm).position;
            let which = if arms == 1 { String::new() } else { format!(" {}", arm + 1) };
            format!("tool{which} at <{}, {}, {}> in", short(p.x), short(p.y), short(p.z))
        })
        .collect();
    format!("  joints  {}\n  {}, time {} s", joints.join(", "), tools.join(", "), short(sim.time()))
}

/// A number as the REPL's commands show it: at most 6 decimals, no trailing zeros.
fn short(value: f64) -> String {
    host::rounded(value, 6)
}

/// The paused-program prompt: offered every uncaught error (and Ctrl-C) of a program run at
/// the REPL, with the program's frames still live.
struct Pause {
    shell: SharedShell,
}

impl ErrorHook for Pause {
    fn on_error(&mut self, interp: &mut Interpreter, error: &RuntimeError) -> Resume {
        interp.stop_flag().clear();
        host::interrupt_handled();
        host::report_error(interp, error);
        let at = error.location.map(|l| {
            let lc = interp.sources().line_col(l.file, l.span.start);
            format!("{}:{}", interp.sources().name(l.file), lc.line)
        });
        let why = if error.kind == ErrorKind::Interrupt { "interrupted" } else { "stopped" };
        println!(
            "The program {why}{} and is paused. Look around, redefine what needs it, then :retry, :skip or :abort.",
            at.map(|a| format!(" at {a}")).unwrap_or_default()
        );
        // Entries see the names of the frame that stopped.
        let frames = interp.paused_frames(error.location);
        if frames.len() > 1 {
            interp.inspect_frame(Some(0));
            println!(
                "Expressions see {}'s names; :stack shows the calls, :up and :down choose another.",
                frames[0].subr
            );
        }
        lock(&self.shell).paused_at = error.location;
        loop {
            let names = completion_names(interp);
            let prompt = if lang() == Lang::Al { "al (paused)> " } else { "aml (paused)> " };
            let read = lock(&self.shell).input.read(prompt, &names);
            match read {
                Read::Eof | Read::Refused(_) => {
                    lock(&self.shell).paused_at = None;
                    return Resume::Abort;
                }
                Read::Interrupted => continue,
                Read::Entry(entry) => {
                    if entry.trim().is_empty() {
                        continue;
                    }
                    if let Some(command) = entry.trim().strip_prefix(':') {
                        if let Decision::Resume(resume) = run_command(&self.shell, interp, command, true) {
                            interp.stop_flag().clear();
                            host::interrupt_handled();
                            lock(&self.shell).paused_at = None;
                            return resume;
                        }
                    } else {
                        run_entry(&self.shell, interp, &entry);
                    }
                }
            }
        }
    }
}
