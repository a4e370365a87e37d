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
