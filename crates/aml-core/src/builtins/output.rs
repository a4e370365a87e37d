//! Output and control: `DISPLAY`, `WRITE`, `STRING`, `ABORT`, `RAISE`, `TIME`.

use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Interpreter;
use crate::eval::exec::R;
use crate::eval::watch;
use crate::value::Value;

fn joined(args: &[Value]) -> String {
    args.iter().map(Value::display_text).collect::<Vec<_>>().join(" ")
}

pub(crate) fn display(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let mut text = joined(&args);
    watch::check()?;
    text.push('\n');
    interp.output.write(&text);
    Ok(None)
}

pub(crate) fn write(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let text = joined(&args);
    watch::check()?;
    interp.output.write(&text);
    Ok(None)
}

pub(crate) fn string(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let text = joined(&args);
    watch::check()?;
    Ok(Some(Value::str(&text)))
}

/// `RESULT(name, value)`: reports a named number, string or aggregate of them for the run's
/// row in a sweep (`aml.sweep`, `aml sweep`); a name reported again keeps its latest value.
pub(crate) fn result(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let mut args = args.into_iter();
    let (name, value) = (args.next().unwrap_or(Value::Int(0)), args.next().unwrap_or(Value::Int(0)));
    let Value::Str(name) = name else {
        return Err(RuntimeError::new(
            ErrorKind::Type,
            format!("RESULT's first argument is the result's name, a string, found {}", name.type_name()),
        )
        .into());
    };
    let name = name.trim().to_string();
    if name.is_empty() || name.len() > 64 || !name.chars().all(|c| c.is_alphanumeric() || "_-.".contains(c)) {
        return Err(RuntimeError::new(
            ErrorKind::Value,
            format!("RESULT's name '{name}' is not a column name (letters, digits, _ - ., at most 64)"),
        )
        .into());
    }
    fn reportable(value: &Value) -> bool {
        match value {
            Value::Int(_) | Value::Real(_) | Value::Str(_) => true,
            Value::Agg(agg) => agg.items().iter().all(reportable),
            _ => false,
        }
    }
    if !reportable(&value) {
        return Err(RuntimeError::new(
            ErrorKind::Type,
            format!("RESULT reports a number, a string or an aggregate of them, found {}", value.type_name()),
        )
        .into());
    }
    match interp.results.iter_mut().find(|(n, _)| *n == name) {
        Some((_, old)) => *old = value,
        None => interp.results.push((name, value)),
    }
    Ok(None)
}

pub(crate) fn abort(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let message = if args.is_empty() { "ABORT".to_string() } else { joined(&args) };
    Err(RuntimeError::new(ErrorKind::Abort, message).into())
}

pub(crate) fn raise(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let value = args.into_iter().next().unwrap_or(Value::Int(0));
    // RAISE(ERR) re-raises an error caught as <'KIND', 'message', line>.
    if let Some([Value::Str(kind), Value::Str(message), Value::Int(_)]) = value.as_agg() {
        let kind = ErrorKind::from_code(kind).filter(|k| k.is_catchable()).unwrap_or(ErrorKind::User);
        return Err(RuntimeError::new(kind, message.to_string()).into());
    }
    Err(RuntimeError::new(ErrorKind::User, value.display_text()).into())
}

pub(crate) fn time(interp: &mut Interpreter, _: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(Value::Real(interp.robot.as_ref().map_or(0.0, |r| r.time()))))
}
