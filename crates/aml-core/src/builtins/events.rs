//! `EVENT`, `SIGNAL` and `WAIT`: AL's events (semaphores) between the branches of a
//! `COBEGIN` (`eval/cobegin.rs`).

use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Interpreter;
use crate::eval::cobegin::{Reply, Wait};
use crate::eval::exec::R;
use crate::value::Value;
use std::sync::Arc;

/// The event an argument names.
fn event_name(interp: &Interpreter, function: &str, value: &Value, exists: bool) -> Result<Arc<str>, RuntimeError> {
    let Value::Str(name) = value else {
        return Err(super::arg_type_error(function, 1, "an event's name (a string)", value));
    };
    if exists && !interp.has_event(name) {
        return Err(RuntimeError::new(
            ErrorKind::Value,
            format!("there is no event '{name}': EVENT('{name}') makes one"),
        ));
    }
    Ok(Arc::from(name.as_str()))
}

pub(crate) fn event(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let name = event_name(interp, "EVENT", &args[0], false)?;
    interp.make_event(&name);
    Ok(None)
}

pub(crate) fn signal(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let name = event_name(interp, "SIGNAL", &args[0], true)?;
    interp.signal_event(&name);
    Ok(None)
}

pub(crate) fn wait(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let name = event_name(interp, "WAIT", &args[0], true)?;
    let timeout = match args.get(1) {
        None => None,
        Some(value) => match value.as_f64() {
            Some(seconds) if seconds.is_finite() && seconds >= 0.0 => Some(seconds),
            Some(_) => {
                return Err(RuntimeError::new(
                    ErrorKind::Value,
                    format!("WAIT's timeout must be 0 or more seconds, found {}", value.repr()),
                )
                .into());
            }
            None => return Err(super::arg_type_error("WAIT", 2, "a timeout in seconds", value).into()),
        },
    };
    if interp.link.is_some() {
        return match interp.wait_in_branch(Wait::Event { name, timeout }) {
            Some(Reply::Waited(signalled)) => Ok(Some(Value::Int(signalled as i64))),
            Some(Reply::Refused(error)) => Err(error.into()),
            Some(other) => Err(interp.branch_stopped(&other).into()),
            None => Err(RuntimeError::new(ErrorKind::Robot, "WAIT lost its COBEGIN").into()),
        };
    }
    // Outside COBEGIN nothing runs beside this program to signal the event.
    if interp.try_wait(&name) {
        return Ok(Some(Value::Int(1)));
    }
    match timeout {
        Some(seconds) => {
            let stop = interp.stop.clone();
            if let Some(robot) = interp.robot.as_deref_mut() {
                robot.delay(seconds, &stop).map_err(|fault| fault.into_runtime_error(&stop))?;
            }
            Ok(Some(Value::Int(0)))
        }
        None => Err(RuntimeError::new(
            ErrorKind::Deadlock,
            format!(
                "WAIT('{name}') outside COBEGIN, and the event has no signal: nothing else runs that could signal it"
            ),
        )
        .into()),
    }
}
