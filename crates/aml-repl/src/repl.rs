//! `aml` with no arguments: read statements, run each as soon as it is complete, show the
//! value of expressions.
//!
//! Input that is not yet a whole statement (an open `SUBR ... END;`, an unclosed aggregate
//! or string) waits for more lines. On a terminal a prompt is shown; piped input
//! (`echo 'DISPLAY(1+2);' | aml`) runs with no prompt noise. Line editing, history and the
//! `:` commands come with the REPL issue; this loop is the part they build on.

use crate::session::{self, Status};
use aml_core::syntax;
use std::io::{BufRead, IsTerminal, Write};

/// Runs the loop until end of input. The status is that of the last statement that failed
/// when input is piped (so scripts can tell), and success on a terminal.
pub fn run(cell: &session::Cell) -> Status {
    let interactive = std::io::stdin().is_terminal();
    let (mut interp, _robot) = match session::interpreter(cell) {
        Ok(pair) => pair,
        Err(status) => return status,
    };
    let stop = interp.stop_flag();
    session::install_interrupt(&stop);
    let mut pending = String::new();
    let mut status = Status::Success;
    let mut n_entry = 0;
    let mut line_no = 0;
    let stdin = std::io::stdin();
    let mut lines = stdin.lock().lines();
    loop {
        if interactive {
            print!("{}", if pending.is_empty() { "aml> " } else { "...> " });
            let _ = std::io::stdout().flush();
        }
        let Some(Ok(line)) = lines.next() else { break };
        pending.push_str(&line);
        pending.push('\n');
        if syntax::parse(&pending).is_incomplete() {
            continue;
        }
        n_entry += 1;
        let entry = std::mem::take(&mut pending);
        let n_lines = entry.matches('\n').count();
        // Piped input is one stream: pad each entry so its line numbers are the stream's.
        let (name, source) = if interactive {
            (format!("<repl {n_entry}>"), entry)
        } else {
            ("<stdin>".to_string(), "\n".repeat(line_no) + &entry)
        };
        line_no += n_lines;
        match interp.compile(&name, &source) {
            Err(errors) => {
                session::report(&interp, &errors);
                status = Status::Syntax;
            }
            Ok(unit) => {
                stop.clear();
                session::interrupt_handled();
                match interp.run(&unit) {
                    Ok(Some(value)) if interactive => println!("{}", value.repr()),
                    Ok(_) => {}
                    Err(error) => {
                        session::report_error(&interp, &error);
                        status = Status::of_error(&error);
                        if !interactive && matches!(status, Status::Aborted | Status::Interrupted | Status::TimeLimit) {
                            return status;
                        }
                    }
                }
            }
        }
    }
    if !pending.trim().is_empty() {
        // The input ended inside a statement: report what is missing.
        if let Err(errors) = interp.compile("<stdin>", &pending) {
            session::report(&interp, &errors);
        }
        status = Status::Syntax;
    }
    let _ = std::io::stdout().flush();
    if interactive { Status::Success } else { status }
}
