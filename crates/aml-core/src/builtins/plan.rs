//! The task level in AML (textbook sections 10.3-10.6): `PLAN`, `TRIANGLE`, `KERNEL` and
//! `PLANEX`, over `aml-plan`.
//!
//! A task is given as PDDL text (a domain string and a problem string) or in the textbook's
//! own form: a domain as an aggregate of operators `<name, <params>, <precondition>,
//! <delete>, <add>>`, a problem as `<state, goal>`, each an aggregate of facts. A fact is
//! `'ON(C,A)'`, `'HANDEMPTY'`, or `<'ON', 'C', 'A'>`. A PDDL domain may take a problem in the
//! textbook's form when it has no types. Names are case-insensitive; plans and facts come
//! back in upper case, a step as `<'UNSTACK', 'C', 'A'>` and a fact as `<'ON', 'C', 'A'>`.
//!
//! A search is named by a string: `'ASTAR LMCUT'` (the default: optimal plans), `'ASTAR
//! HMAX'`, `'UCS'`, `'BFS'`, `'GBFS HFF'` (fast, not optimal), `'GBFS HADD'`, `'GPS'`
//! (means-ends analysis). Ctrl-C and the run's time limit stop a search like any statement.

use super::arg_type_error;
use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Interpreter;
use crate::eval::exec::R;
use crate::eval::watch;
use crate::value::Value;
use aml_plan::gps::{GpsLimits, means_ends};
use aml_plan::strips::{self, Fact, Operator};
use aml_plan::task::fact_key;
use aml_plan::{Domain, Heuristic, Notation, Outcome, Problem, Search, SearchLimits, Task, TriangleTable};
use std::collections::HashMap;
use std::fmt;
use std::sync::Arc;
use std::time::Duration;

/// The most states a search from AML keeps (about 100 bytes each).
const MAX_STATES: usize = 2_000_000;

/// The most actions `PLANEX` runs unless told otherwise.
const MAX_ACTIONS: i64 = 100;

/// The most times `PLANEX` replans in one call.
const MAX_REPLANS: usize = 10;

/// How a plan is searched for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Method {
    /// The search; `None` is means-ends analysis.
    search: Option<Search>,
    heuristic: Heuristic,
    /// Wall time (s).
    time_limit: Option<f64>,
}

impl Default for Method {
    fn default() -> Method {
        Method { search: Some(Search::Astar), heuristic: Heuristic::LmCut, time_limit: None }
    }
}

/// A task: its domain and problem, grounded.
#[derive(Clone, Debug)]
struct Planning {
    domain: Domain,
    problem: Problem,
    task: Task,
}

/// A triangle table value: the table of a plan, and the task and search it came from (for
/// replanning).
#[derive(Clone, Debug)]
pub struct TableValue {
    planning: Planning,
    table: TriangleTable,
    method: Method,
}

impl PartialEq for TableValue {
    fn eq(&self, other: &TableValue) -> bool {
        self.table == other.table && self.planning.task == other.planning.task
    }
}

impl TableValue {
    /// `a triangle table of 6 steps`.
    pub fn describe(&self) -> String {
        let n = self.table.len();
        format!("<triangle table of {n} step{}>", if n == 1 { "" } else { "s" })
    }

    /// The table as the textbook's Fig. 10.14 draws it, one line per row.
    pub fn text(&self) -> String {
        self.table.display_in(&self.planning.task, Notation::Textbook).to_string()
    }
}

fn value_error(message: String) -> Box<crate::eval::exec::Exc> {
    RuntimeError::new(ErrorKind::Value, message).into()
}

fn plan_error(message: String) -> Box<crate::eval::exec::Exc> {
    RuntimeError::new(ErrorKind::Plan, message).into()
}

/// A fact from `'ON(C,A)'`, `'HANDEMPTY'` or `<'ON', 'C', 'A'>`.
fn fact_of(value: &Value, name: &str) -> Result<Fact, RuntimeError> {
    let bad = || {
        RuntimeError::new(
            ErrorKind::Type,
            format!("{name}: a fact is 'ON(C,A)', 'HANDEMPTY' or <'ON', 'C', 'A'>, found {}", value.describe()),
        )
    };
    match value {
        Value::Str(text) => {
            let text = text.trim();
            let (predicate, args) = match text.split_once('(') {
                None => (text, Vec::new()),
                Some((head, rest)) => {
                    let inner = rest.strip_suffix(')').ok_or_else(bad)?;
                    let args: Vec<String> = inner.split(',').map(|a| a.trim().to_string()).collect();
                    if args.iter().any(String::is_empty) {
                        return Err(bad());
                    }
                    (head.trim(), args)
                }
            };
            Ok(Fact { predicate: predicate.to_string(), args })
        }
        Value::Agg(_) => {
            let items = value.as_agg().unwrap_or_default();
            let words: Option<Vec<String>> =
                items.iter().map(|v| if let Value::Str(s) = v { Some(s.to_string()) } else { None }).collect();
            match words {
                Some(words) if !words.is_empty() => Ok(Fact { predicate: words[0].clone(), args: words[1..].to_vec() }),
                _ => Err(bad()),
            }
        }
        _ => Err(bad()),
    }
}

/// Facts from an aggregate of them.
fn facts_of(value: &Value, name: &str, what: &str) -> Result<Vec<Fact>, RuntimeError> {
    let Some(items) = value.as_agg() else {
        return Err(RuntimeError::new(
            ErrorKind::Type,
            format!("{name}: the {what} is an aggregate of facts, found {}", value.describe()),
        ));
    };
    watch::work(items.len() as u64)?;
    items.iter().map(|f| fact_of(f, name)).collect()
}

/// Operators from `<<name, <params>, <pre>, <del>, <add>>, ...>`.
fn operators_of(value: &Value, name: &str) -> Result<Vec<Operator>, RuntimeError> {
    let items = value.as_agg().unwrap_or_default();
    items
        .iter()
        .enumerate()
        .map(|(i, op)| {
            let bad = || {
                RuntimeError::new(
                    ErrorKind::Type,
                    format!(
                        "{name}: operator {} must be <name, <parameters>, <precondition>, <delete>, <add>>, found {}",
                        i + 1,
                        op.describe()
                    ),
                )
            };
            let Some([Value::Str(op_name), params, pre, del, add]) = op.as_agg() else { return Err(bad()) };
            let parameters = params
                .as_agg()
                .ok_or_else(bad)?
                .iter()
                .map(|p| if let Value::Str(s) = p { Ok(s.to_string()) } else { Err(bad()) })
                .collect::<Result<Vec<_>, _>>()?;
            let list = |v: &Value, what: &str| facts_of(v, name, &format!("{} list of {op_name}", what));
            Ok(Operator {
                name: op_name.to_string(),
                parameters,
                precondition: list(pre, "precondition")?,
                delete: list(del, "delete")?,
                add: list(add, "add")?,
            })
        })
        .collect()
}

/// The task of a domain and a problem argument, grounded.
fn planning_of(domain_value: &Value, problem: &Value, name: &str) -> Result<Planning, RuntimeError> {
    let domain = match domain_value {
        Value::Str(text) => Domain::parse(text)
            .map_err(|e| RuntimeError::new(ErrorKind::Value, format!("{name}: the domain's PDDL, {e}")))?,
        Value::Agg(_) => strips::domain(&operators_of(domain_value, name)?)
            .map_err(|e| RuntimeError::new(ErrorKind::Value, format!("{name}: {e}")))?,
        other => return Err(arg_type_error(name, 1, "PDDL text or an aggregate of operators", other)),
    };
    let problem = match problem {
        Value::Str(_) if !matches!(domain_value, Value::Str(_)) => {
            return Err(arg_type_error(name, 2, "<state, goal> (a PDDL problem needs a PDDL domain)", problem));
        }
        Value::Str(text) => Problem::parse(text, &domain)
            .map_err(|e| RuntimeError::new(ErrorKind::Value, format!("{name}: the problem's PDDL, {e}")))?,
        Value::Agg(_) => {
            let Some([state, goal]) = problem.as_agg() else {
                return Err(arg_type_error(name, 2, "PDDL text or <state, goal>", problem));
            };
            let state = facts_of(state, name, "state")?;
            let goal = facts_of(goal, name, "goal")?;
            strips::problem(&domain, &state, &goal)
                .map_err(|e| RuntimeError::new(ErrorKind::Value, format!("{name}: {e}")))?
        }
        other => return Err(arg_type_error(name, 2, "PDDL text or <state, goal>", other)),
    };
    let task =
        Task::ground(&domain, &problem).map_err(|e| RuntimeError::new(ErrorKind::Value, format!("{name}: {e}")))?;
    Ok(Planning { domain, problem, task })
}

/// The search a string names, and an optional time limit.
fn method_of(search: Option<&Value>, time: Option<&Value>, name: &str) -> Result<Method, RuntimeError> {
    let mut method = Method::default();
    if let Some(value) = search {
        let Value::Str(text) = value else {
            return Err(arg_type_error(name, 3, "a search such as 'ASTAR LMCUT'", value));
        };
        let lower = text.to_ascii_lowercase();
        let words: Vec<&str> = lower.split_whitespace().collect();
        let bad = || {
            RuntimeError::new(
                ErrorKind::Value,
                format!(
                    "{name}: unknown search '{text}' (searches: BFS, UCS, ASTAR, GBFS, GPS; heuristics: HMAX, LMCUT, HADD, HFF, BLIND)"
                ),
            )
        };
        match words.as_slice() {
            ["gps"] => method.search = None,
            [search, rest @ ..] if rest.len() <= 1 => {
                method.search = Some(Search::named(search).ok_or_else(bad)?);
                method.heuristic = match rest.first() {
                    Some(h) => Heuristic::named(h).ok_or_else(bad)?,
                    None if *search == "gbfs" => Heuristic::HFf,
                    None if *search == "astar" => Heuristic::LmCut,
                    None => Heuristic::Blind,
                };
            }
            _ => return Err(bad()),
        }
    }
    if let Some(value) = time {
        match value.as_f64() {
            Some(t) if t > 0.0 && t.is_finite() => method.time_limit = Some(t),
            _ => return Err(arg_type_error(name, 4, "a time limit in seconds (a positive number)", value)),
        }
    }
    Ok(method)
}

fn stopped() -> bool {
    watch::check().is_err()
}

/// A plan for the task, or the error that says why there is none.
fn search_plan(planning: &Planning, method: &Method, name: &str) -> Result<Vec<usize>, RuntimeError> {
    let task = &planning.task;
    let limits = SearchLimits {
        time: method.time_limit.map(Duration::from_secs_f64),
        max_states: MAX_STATES,
        stop: Some(stopped),
    };
    let outcome = match method.search {
        Some(search) => aml_plan::search(task, search, method.heuristic, &limits).0,
        None => means_ends(task, &GpsLimits::default()),
    };
    match outcome {
        Outcome::Plan(plan) => Ok(plan.actions),
        Outcome::Unsolvable => Err(RuntimeError::new(
            ErrorKind::Plan,
            format!("{name}: no plan reaches the goal (every state reachable from the start was searched)"),
        )),
        Outcome::OutOfTime => Err(RuntimeError::new(
            ErrorKind::Plan,
            format!("{name}: no plan within the time limit of {} s", method.time_limit.unwrap_or_default()),
        )),
        Outcome::OutOfMemory => Err(RuntimeError::new(
            ErrorKind::Plan,
            format!("{name}: no plan within {MAX_STATES} states (try 'GBFS HFF')"),
        )),
        Outcome::GaveUp => Err(RuntimeError::new(
            ErrorKind::Plan,
            format!("{name}: means-ends analysis found no plan (it is incomplete: that proves nothing)"),
        )),
        Outcome::Stopped => {
            Err(watch::check().err().unwrap_or_else(|| RuntimeError::new(ErrorKind::Interrupt, "stopped")))
        }
    }
}

/// `on c a` as `<'ON', 'C', 'A'>`.
fn name_value(name: &str) -> Value {
    Value::agg(name.split(' ').map(|w| Value::str(&w.to_ascii_uppercase())).collect())
        .unwrap_or_else(|_| Value::empty_agg())
}

/// `on c a` as `ON(C,A)`.
fn name_text(name: &str) -> String {
    Notation::Textbook.write(name)
}

fn plan_value(task: &Task, plan: &[usize]) -> Value {
    Value::agg(plan.iter().map(|&a| name_value(&task.actions[a].name)).collect()).unwrap_or_else(|_| Value::empty_agg())
}

/// Plans for a task given as AML values (the host API behind `PLAN`, for Python too):
/// `search` and `time_limit` as `PLAN`'s third and fourth arguments.
pub fn plan(
    domain: &Value,
    problem: &Value,
    search: Option<&Value>,
    time_limit: Option<&Value>,
) -> Result<Value, RuntimeError> {
    let method = method_of(search, time_limit, "PLAN")?;
    let planning = planning_of(domain, problem, "PLAN")?;
    let actions = search_plan(&planning, &method, "PLAN")?;
    Ok(plan_value(&planning.task, &actions))
}

/// `PLAN(domain, problem [, search [, time_limit]])`.
pub(crate) fn plan_builtin(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(plan(&args[0], &args[1], args.get(2), args.get(3))?))
}

/// The actions of a plan value, checked to apply in turn and reach the goal.
fn plan_of(planning: &Planning, value: &Value, name: &str) -> Result<Vec<usize>, RuntimeError> {
    let task = &planning.task;
    let Some(steps) = value.as_agg() else {
        return Err(arg_type_error(name, 3, "a plan (an aggregate of steps)", value));
    };
    let by_name: HashMap<&str, usize> = task.actions.iter().enumerate().map(|(i, a)| (a.name.as_str(), i)).collect();
    let mut state = task.initial_state();
    let mut actions = Vec::with_capacity(steps.len());
    for (i, step) in steps.iter().enumerate() {
        let fact = fact_of(step, name)?;
        let key = fact_key(&fact.predicate, &fact.args).to_ascii_lowercase();
        let text = name_text(&key);
        let Some(&a) = by_name.get(key.as_str()) else {
            return Err(RuntimeError::new(
                ErrorKind::Value,
                format!("{name}: step {}, {text}, is no action of the task", i + 1),
            ));
        };
        if !task.applicable(&state, a) {
            return Err(RuntimeError::new(
                ErrorKind::Value,
                format!("{name}: step {}, {text}, does not apply after the steps before it", i + 1),
            ));
        }
        state = task.apply(&state, a);
        actions.push(a);
    }
    if !task.is_goal(&state) {
        return Err(RuntimeError::new(ErrorKind::Value, format!("{name}: the plan does not reach the goal")));
    }
    Ok(actions)
}

/// `TRIANGLE(domain, problem [, plan [, search]])`.
pub(crate) fn triangle(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let planning = planning_of(&args[0], &args[1], "TRIANGLE")?;
    let method = method_of(args.get(3), None, "TRIANGLE")?;
    let actions = match args.get(2) {
        Some(plan) => plan_of(&planning, plan, "TRIANGLE")?,
        None => search_plan(&planning, &method, "TRIANGLE")?,
    };
    let table = TriangleTable::new(&planning.task, &actions);
    Ok(Some(Value::Table(Arc::new(TableValue { planning, table, method }))))
}

fn table_arg<'a>(value: &'a Value, name: &str) -> Result<&'a Arc<TableValue>, RuntimeError> {
    match value {
        Value::Table(t) => Ok(t),
        other => Err(arg_type_error(name, 1, "a triangle table (from TRIANGLE)", other)),
    }
}

fn facts_value(task: &Task, facts: &[usize]) -> Value {
    Value::agg(facts.iter().map(|&f| name_value(&task.facts[f])).collect()).unwrap_or_else(|_| Value::empty_agg())
}

/// `KERNEL(table, i)`: kernel i's facts (i = n+1: the goal's).
pub(crate) fn kernel(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let table = table_arg(&args[0], "KERNEL")?;
    let n = table.table.len() as i64;
    let i = match &args[1] {
        Value::Int(i) if (1..=n + 1).contains(i) => *i as usize,
        other => return Err(arg_type_error("KERNEL", 2, &format!("a kernel number from 1 to {}", n + 1), other).into()),
    };
    Ok(Some(facts_value(&table.planning.task, &table.table.kernel(i))))
}

/// `TABLEPLAN(table)`: the table's plan.
pub(crate) fn table_plan(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let table = table_arg(&args[0], "TABLEPLAN")?;
    Ok(Some(plan_value(&table.planning.task, &table.table.actions)))
}

/// The state a sensing subroutine returned, as the task's bits and as facts.
fn sensed(planning: &Planning, value: &Value) -> Result<(Box<[u64]>, Problem), RuntimeError> {
    let facts = facts_of(value, "PLANEX", "sensed state")?;
    let problem = strips::from_state(&planning.domain, &planning.problem, &facts)
        .map_err(|e| RuntimeError::new(ErrorKind::Value, format!("PLANEX: {e}")))?;
    let index: HashMap<&str, usize> = planning.task.facts.iter().enumerate().map(|(i, f)| (f.as_str(), i)).collect();
    // A fact the task never has (none of its actions needs or makes it) is in no kernel.
    let state = planning
        .task
        .state_of(problem.init.iter().filter_map(|a| index.get(fact_key(&a.predicate, &a.args).as_str()).copied()));
    Ok((state, problem))
}

fn state_text(problem: &Problem) -> String {
    let mut facts: Vec<String> = problem.init.iter().map(|a| strips::fact_text(&a.predicate, &a.args)).collect();
    facts.sort();
    facts.join(" ")
}

/// `PLANEX(table, $SENSE [, bindings [, max_actions]])`: PLANEX's execution monitor.
pub(crate) fn planex(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let span = interp.call_span;
    let mut table: TableValue = (**table_arg(&args[0], "PLANEX")?).clone();
    let sense = args[1].clone();
    if !matches!(sense, Value::Subr(_) | Value::Builtin(_) | Value::Host(_)) {
        return Err(arg_type_error("PLANEX", 2, "a sensing subroutine ($NAME)", &sense).into());
    }
    let mut bindings: HashMap<String, Value> = HashMap::new();
    if let Some(given) = args.get(2) {
        let bad = || arg_type_error("PLANEX", 3, "bindings <<'OPERATOR', $SUBR>, ...>", given);
        for pair in given.as_agg().ok_or_else(bad)? {
            match pair.as_agg() {
                Some([Value::Str(op), subr @ (Value::Subr(_) | Value::Builtin(_) | Value::Host(_))]) => {
                    bindings.insert(op.to_ascii_lowercase(), subr.clone());
                }
                _ => return Err(bad().into()),
            }
        }
    }
    let max_actions = match args.get(3) {
        None => MAX_ACTIONS,
        Some(Value::Int(n)) if *n >= 0 => *n,
        Some(other) => return Err(arg_type_error("PLANEX", 4, "a number of actions (0 or more)", other).into()),
    };
    // Each operator's subroutine, looked up now, so that a missing one fails before the arm
    // moves.
    let subroutine_of = |interp: &Interpreter, bindings: &HashMap<String, Value>, op: &str| -> R<Value> {
        let subr = op.replace('-', "_").to_ascii_uppercase();
        bindings.get(op).cloned().or_else(|| interp.program_subroutine(&subr)).ok_or_else(|| {
            value_error(format!(
                "PLANEX: no subroutine for operator {} (define SUBR {subr} or bind one)",
                op.to_ascii_uppercase()
            ))
        })
    };
    let check = |interp: &Interpreter, table: &TableValue| -> R<()> {
        for &a in &table.table.actions {
            let op = table.planning.task.actions[a].name.split(' ').next().unwrap_or_default();
            subroutine_of(interp, &bindings, op)?;
        }
        Ok(())
    };
    check(interp, &table)?;
    let mut done: Vec<Value> = Vec::new();
    // The last step run, for saying what the monitor decided.
    let mut last: Option<usize> = None;
    let mut replans = 0;
    loop {
        let state_value = interp
            .call_value(&sense, Vec::new(), span)?
            .ok_or_else(|| RuntimeError::new(ErrorKind::NoValue, "PLANEX: the sensing subroutine returned no state"))?;
        let (state, problem) = sensed(&table.planning, &state_value)?;
        let n = table.table.len();
        let task = &table.planning.task;
        match table.table.highest_kernel(&state) {
            Some(k) if k == n + 1 => {
                let count = done.len();
                interp.output.write(&format!(
                    "PLANEX: the goal holds (kernel {k}) after {count} action{}\n",
                    if count == 1 { "" } else { "s" }
                ));
                return Ok(Some(Value::agg(done)?));
            }
            Some(k) => {
                if done.len() as i64 >= max_actions {
                    return Err(plan_error(format!("PLANEX: the goal does not hold after {max_actions} actions")));
                }
                let step = &task.actions[table.table.actions[k - 1]].name;
                let text = name_text(step);
                let line = match last {
                    Some(l) if k <= l => format!("kernel {k} holds, not kernel {}: step {k}, {text}, again", l + 1),
                    Some(l) if k > l + 1 => {
                        format!("kernel {k} holds: steps {} to {} are not needed; step {k}, {text}", l + 1, k - 1)
                    }
                    None if k > 1 => format!("kernel {k} holds: steps 1 to {} are not needed; step {k}, {text}", k - 1),
                    _ => format!("kernel {k} holds: step {k}, {text}"),
                };
                interp.output.write(&format!("PLANEX: {line}\n"));
                let mut words = step.split(' ');
                let op = words.next().unwrap_or_default();
                let subr = subroutine_of(interp, &bindings, op)?;
                let call_args: Vec<Value> = words.map(|w| Value::str(&w.to_ascii_uppercase())).collect();
                done.push(name_value(step));
                interp.call_value(&subr, call_args, span)?;
                last = Some(k);
            }
            None => {
                replans += 1;
                if replans > MAX_REPLANS {
                    return Err(plan_error(format!("PLANEX: no kernel holds after {MAX_REPLANS} replans")));
                }
                interp.output.write(&format!("PLANEX: no kernel holds in {}: replanning\n", state_text(&problem)));
                let task = Task::ground(&table.planning.domain, &problem)
                    .map_err(|e| RuntimeError::new(ErrorKind::Value, format!("PLANEX: {e}")))?;
                let planning = Planning { domain: table.planning.domain.clone(), problem, task };
                let actions = search_plan(&planning, &table.method, "PLANEX")?;
                let plan_text: Vec<String> =
                    actions.iter().map(|&a| name_text(&planning.task.actions[a].name)).collect();
                interp.output.write(&format!("PLANEX: new plan: {}\n", plan_text.join(" ")));
                let new_table = TriangleTable::new(&planning.task, &actions);
                table = TableValue { planning, table: new_table, method: table.method };
                check(interp, &table)?;
                last = None;
            }
        }
    }
}

impl fmt::Display for TableValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text())
    }
}
