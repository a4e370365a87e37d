//! `aml run` and `aml check`: the files read, compiled and run (or checked) in order in one
//! session, and the outcome as an exit status.

use crate::host::{self, Cell, Status, View};
use aml_core::eval::Lang;
use aml_sim::session::{self, Role, Watchdog};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// `aml run FILE...`: the files run in order in one session; the first that fails ends
/// the run with its status. Every file is read and compiled before anything runs, so a
/// syntax error in the last file moves no joint.
pub fn run_files(
    paths: &[PathBuf],
    lang: Option<Lang>,
    max_time: Option<f64>,
    trace: Option<&Path>,
    cell: &Cell,
    view: &View,
) -> Status {
    let Ok(texts) = paths.iter().map(|p| host::read_source(p)).collect::<Result<Vec<_>, _>>() else {
        return Status::Syntax;
    };
    if let Some(seconds) = max_time
        && !(seconds.is_finite() && seconds >= 0.0)
    {
        eprintln!("error: --max-time needs a number of seconds of 0 or more, found {seconds}");
        return Status::Syntax;
    }
    let mut session = match host::session(cell) {
        Ok(session) => session,
        Err(status) => return status,
    };
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    if let Some(trace) = trace {
        let sources = names.iter().cloned().zip(texts.iter().cloned()).collect();
        if let Err(err) = session.start_trace(trace, &host::trace_info(sources)) {
            eprintln!("error: {err}");
            return Status::Syntax;
        }
    }
    if let Err(status) = view.apply(&mut session.host(), None) {
        return finish(&mut session, status);
    }
    let mut units = Vec::with_capacity(paths.len());
    let mut syntax_errors = false;
    for ((name, text), path) in names.iter().zip(&texts).zip(paths) {
        match session.compile_in(lang.unwrap_or_else(|| Lang::of_path(path)), name, text, Role::Program) {
            Ok(unit) => units.push(unit),
            Err(errors) => {
                host::report(session.interp(), &errors);
                syntax_errors = true;
            }
        }
    }
    if syntax_errors {
        return finish(&mut session, Status::Syntax);
    }
    let stop = session.stop_flag();
    host::install_interrupt(&stop);
    let _watchdog = Watchdog::start(stop, max_time.map(Duration::from_secs_f64), None);
    let ran = session.host().guarded(|host| {
        for unit in &units {
            let result = host.run(unit);
            let _ = std::io::stdout().flush();
            if let Err(error) = result {
                crate::host::report_error(host.interp(), &error);
                return Status::of_error(&error);
            }
        }
        Status::Success
    });
    let status = ran.unwrap_or_else(|message| {
        eprintln!("error: {message}");
        Status::Internal
    });
    finish(&mut session, status)
}

/// Finishes the trace being recorded, if any; a trace that could not be written is reported
/// (and makes a successful run fail with 3).
fn finish(session: &mut aml_sim::Session, status: Status) -> Status {
    host::stop_live(&mut session.host());
    match session.finish_trace() {
        Some(Err(err)) => {
            eprintln!("error: {err}");
            if status == Status::Success { Status::Runtime } else { status }
        }
        _ => status,
    }
}

/// `aml check FILE...`: each file is checked knowing what the earlier ones define (AL files
/// by their extension, or all of them with `--lang al`).
pub fn check_files(paths: &[PathBuf], lang: Option<Lang>, robot: Option<&Path>) -> Status {
    let Ok(texts) = paths.iter().map(|p| host::read_source(p)).collect::<Result<Vec<_>, _>>() else {
        return Status::Syntax;
    };
    let Ok(info) = host::robot_info(robot) else {
        return Status::Syntax;
    };
    let mut interp = match session::checker(&info) {
        Ok(interp) => interp,
        Err(err) => {
            eprintln!("error: {err}");
            return Status::Internal;
        }
    };
    let mut status = Status::Success;
    for (path, text) in paths.iter().zip(&texts) {
        let name = path.display().to_string();
        match interp.compile_in(lang.unwrap_or_else(|| Lang::of_path(path)), &name, text, false) {
            Err(errors) => {
                host::report(&interp, &errors);
                status = Status::Syntax;
            }
            Ok(unit) if unit.findings.is_empty() => {
                println!("{name}: ok");
                let _ = std::io::stdout().flush();
            }
            Ok(unit) => {
                host::report(&interp, &unit.findings);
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
