//! `aml plan DOMAIN PROBLEM`: a STRIPS plan for a PDDL task (aml-plan), printed in the IPC
//! plan format: one `(action arg ...)` per line, lower case, then `; cost = N`, and with
//! `--triangle` the plan's triangle table as comment lines. The search's
//! figures go to standard error. Exit 0 with a plan, 1 when the search proved there is none,
//! 2 for a file that cannot be read or bad PDDL, 4 when the time limit passed (or the state
//! limit was reached, or means-ends analysis, `--search gps`, gave up).

use crate::host::Status;
use aml_plan::{Domain, Heuristic, Outcome, Problem, Search, SearchLimits, Task};
use aml_sim::files::{FileKind, read_text};
use std::path::Path;
use std::time::Duration;

/// What `aml plan` was asked.
pub struct Request<'a> {
    pub domain: &'a Path,
    pub problem: &'a Path,
    pub search: &'a str,
    pub heuristic: Option<&'a str>,
    pub time_limit: Option<f64>,
    pub triangle: bool,
}

fn read(path: &Path) -> Result<String, Status> {
    read_text(path, FileKind::Text).map_err(|reason| {
        eprintln!("error: cannot read {}: {reason}", path.display());
        Status::Syntax
    })
}

pub fn run(request: &Request<'_>) -> Status {
    // Means-ends analysis is not a state-space search; it takes no heuristic.
    let gps = request.search == "gps";
    if gps && request.heuristic.is_some() {
        eprintln!("error: --search gps (means-ends analysis) takes no --heuristic");
        return Status::Syntax;
    }
    let Some(search) = Search::named(if gps { "bfs" } else { request.search }) else {
        eprintln!("error: --search is bfs, ucs, astar, gbfs or gps, not '{}'", request.search);
        return Status::Syntax;
    };
    let default = match search {
        Search::Bfs | Search::Ucs => "blind",
        Search::Astar => "lmcut",
        Search::Gbfs => "hff",
    };
    let Some(heuristic) = Heuristic::named(request.heuristic.unwrap_or(default)) else {
        eprintln!(
            "error: --heuristic is blind, hmax, lmcut, hadd or hff, not '{}'",
            request.heuristic.unwrap_or_default()
        );
        return Status::Syntax;
    };
    if let Some(t) = request.time_limit
        && !(t.is_finite() && t > 0.0)
    {
        eprintln!("error: --time-limit must be a number of seconds above 0, found {t}");
        return Status::Syntax;
    }
    let (domain_text, problem_text) = match (read(request.domain), read(request.problem)) {
        (Ok(d), Ok(p)) => (d, p),
        (Err(status), _) | (_, Err(status)) => return status,
    };
    let domain = match Domain::parse(&domain_text) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {}: {e}", request.domain.display());
            return Status::Syntax;
        }
    };
    let problem = match Problem::parse(&problem_text, &domain) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {}: {e}", request.problem.display());
            return Status::Syntax;
        }
    };
    let task = match Task::ground(&domain, &problem) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return Status::TimeLimit;
        }
    };
    if search == Search::Astar && !heuristic.admissible() {
        eprintln!("warning: {} is not admissible: A*'s plan may not be optimal", request.heuristic.unwrap_or(default));
    }
    let limits = SearchLimits { time: request.time_limit.map(Duration::from_secs_f64), ..SearchLimits::default() };
    let (outcome, stats) = if gps {
        let start = std::time::Instant::now();
        let outcome = aml_plan::gps::means_ends(&task, &aml_plan::gps::GpsLimits::default());
        (outcome, aml_plan::Stats { seconds: start.elapsed().as_secs_f64(), ..aml_plan::Stats::default() })
    } else {
        aml_plan::search(&task, search, heuristic, &limits)
    };
    let figures = format!(
        "; {} facts, {} actions; expanded {}, generated {}, states {}, {:.3} s",
        task.facts.len(),
        task.actions.len(),
        stats.expanded,
        stats.generated,
        stats.states,
        stats.seconds
    );
    match outcome {
        Outcome::Plan(plan) => {
            let mut out = String::new();
            for &a in &plan.actions {
                out.push_str(&format!("({})\n", task.actions[a].name));
            }
            out.push_str(&format!("; cost = {} (unit cost)\n", plan.cost));
            if request.triangle {
                // As comments, so the output is still a plan file.
                out.push_str(
                    ";\n; triangle table (rows: what each step and the goal need, by the step that supplied it)\n",
                );
                let table = aml_plan::TriangleTable::new(&task, &plan.actions);
                for line in table.display(&task).to_string().lines() {
                    out.push_str(&format!("; {line}\n"));
                }
            }
            print!("{out}");
            eprintln!("{figures}");
            Status::Success
        }
        Outcome::Unsolvable => {
            eprintln!("no plan: every reachable state was searched\n{figures}");
            Status::Aborted
        }
        Outcome::OutOfTime => {
            eprintln!("no plan within the time limit\n{figures}");
            Status::TimeLimit
        }
        Outcome::GaveUp => {
            eprintln!("means-ends analysis found no plan (it is incomplete: that proves nothing)\n{figures}");
            Status::TimeLimit
        }
        Outcome::OutOfMemory => {
            eprintln!("no plan within the state limit ({} states)\n{figures}", limits.max_states);
            Status::TimeLimit
        }
        Outcome::Stopped => {
            // `aml plan` gives the search no stop hook; Ctrl-C ends the process.
            eprintln!("the search was stopped\n{figures}");
            Status::TimeLimit
        }
    }
}
