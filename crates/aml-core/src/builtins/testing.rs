//! Assertions for tests: `ASSERT` and `ASSERT_NEAR`, raising catchable `'ASSERT'` errors
//! that say what the values were. (`ASSERT` of a comparison is compiled apart, so that it can
//! report both sides; see `eval::ir::AssertCompare`.)

use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Interpreter;
use crate::eval::exec::R;
use crate::value::Value;

/// Whether a condition holds: a non-zero number, or an aggregate whose elements all hold
/// (the result of comparing aggregates element by element).
pub(crate) fn holds(value: &Value) -> Result<bool, RuntimeError> {
    match value {
        Value::Int(v) => Ok(*v != 0),
        Value::Real(v) => Ok(*v != 0.0),
        Value::Agg(agg) => {
            for item in agg.items() {
                if !holds(item)? {
                    return Ok(false);
                }
            }
            Ok(true)
        }
        other => Err(RuntimeError::new(
            ErrorKind::Type,
            format!("ASSERT needs a number (or aggregate of numbers) as its condition, found {}", other.describe()),
        )),
    }
}

fn with_message(message: Option<&Value>, report: String) -> String {
    match message {
        Some(message) => format!("{}: {report}", message.display_text()),
        None => report,
    }
}

/// The report of a failed `ASSERT(a op b)`.
pub(crate) fn comparison_report(condition: &str, lhs: &Value, rhs: &Value, message: Option<&Value>) -> String {
    with_message(message, format!("{condition} (left {}, right {})", lhs.repr(), rhs.repr()))
}

pub(crate) fn assert(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    if holds(&args[0])? {
        return Ok(None);
    }
    let report = format!("the condition is {}", args[0].repr());
    Err(RuntimeError::new(ErrorKind::Assert, with_message(args.get(1), report)).into())
}

/// The first place where `a` and `b` are further apart than `tolerance`: a path of
/// 1-based indices and the two numbers (or a description of a shape mismatch).
enum Apart {
    Numbers(Vec<usize>, f64, Value, Value),
    Shapes(Vec<usize>, String),
}

fn apart(a: &Value, b: &Value, tolerance: f64, path: &mut Vec<usize>) -> Result<Option<Apart>, RuntimeError> {
    match (a, b) {
        (p, q) if p.is_number() && q.is_number() => {
            let (x, y) = (p.as_f64().unwrap_or(f64::NAN), q.as_f64().unwrap_or(f64::NAN));
            // NaN is near nothing; equal infinities are near.
            let near = (x - y).abs() <= tolerance || x == y;
            Ok((!near).then(|| Apart::Numbers(path.clone(), (x - y).abs(), p.clone(), q.clone())))
        }
        (Value::Agg(x), Value::Agg(y)) => {
            if x.items().len() != y.items().len() {
                let what = format!("{} elements against {}", x.items().len(), y.items().len());
                return Ok(Some(Apart::Shapes(path.clone(), what)));
            }
            crate::eval::watch::work(x.items().len() as u64)?;
            for (index, (p, q)) in x.items().iter().zip(y.items()).enumerate() {
                path.push(index + 1);
                let found = apart(p, q, tolerance, path)?;
                path.pop();
                if found.is_some() {
                    return Ok(found);
                }
            }
            Ok(None)
        }
        (Value::Agg(_), y) if y.is_number() => {
            Ok(Some(Apart::Shapes(path.clone(), "an aggregate against a number".into())))
        }
        (x, Value::Agg(_)) if x.is_number() => {
            Ok(Some(Apart::Shapes(path.clone(), "a number against an aggregate".into())))
        }
        (x, y) => Err(RuntimeError::new(
            ErrorKind::Type,
            format!(
                "ASSERT_NEAR compares numbers or aggregates of numbers, found {} and {}",
                x.describe(),
                y.describe()
            ),
        )),
    }
}

fn at(path: &[usize]) -> String {
    if path.is_empty() {
        String::new()
    } else {
        let indices: Vec<String> = path.iter().map(usize::to_string).collect();
        format!("({})", indices.join(")("))
    }
}

pub(crate) fn assert_near(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let tolerance = match args[2].as_f64() {
        Some(t) if t >= 0.0 => t,
        _ => {
            return Err(RuntimeError::new(
                ErrorKind::Value,
                format!("ASSERT_NEAR needs a tolerance of 0 or more, found {}", args[2].describe()),
            )
            .into());
        }
    };
    let report = match apart(&args[0], &args[1], tolerance, &mut Vec::new())? {
        None => return Ok(None),
        Some(Apart::Numbers(path, by, x, y)) => {
            let (a, b) = (args[0].repr(), args[1].repr());
            let by = crate::value::format_real(by);
            if path.is_empty() {
                format!("{a} and {b} differ by {by}, more than {}", args[2].repr())
            } else {
                let (x, y) = (x.repr(), y.repr());
                format!("{a} and {b} differ at {} by {by}, more than {} ({x} against {y})", at(&path), args[2].repr())
            }
        }
        Some(Apart::Shapes(path, what)) => {
            let place = if path.is_empty() { String::new() } else { format!(" at {}", at(&path)) };
            format!("{} and {} differ in shape{place}: {what}", args[0].repr(), args[1].repr())
        }
    };
    Err(RuntimeError::new(ErrorKind::Assert, with_message(args.get(3), report)).into())
}
