//! Aggregates: indexing and element assignment, and the system subroutines over aggregates
//! (`SIZE`, `IOTA`, `SUM`, `PROD`, `MIN`, `MAX`, `REVERSE`, `CONCAT`, `EACH`, `APPLY`).

use super::arith;
use super::{arg_type_error, one_arg as first, two_args};
use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Interpreter;
use crate::eval::exec::R;
use crate::syntax::ast::BinOp;
use crate::value::{MAX_AGG_DEPTH, Value, depth_of};
use std::sync::Arc;

/// The 0-based position of a 1-based AML index into something of `len` elements.
fn position(index: &Value, len: usize) -> Result<usize, RuntimeError> {
    let number = match index {
        Value::Int(v) => *v,
        Value::Real(v) if v.fract() == 0.0 && v.abs() < 9.0e15 => *v as i64,
        Value::Real(v) => {
            return Err(RuntimeError::new(ErrorKind::Type, format!("an index must be a whole number, found {v}")));
        }
        other => {
            return Err(RuntimeError::new(
                ErrorKind::Type,
                format!("an index must be an integer, found {}", other.describe()),
            ));
        }
    };
    if number >= 1 && (number as u64) <= len as u64 {
        Ok(number as usize - 1)
    } else if len == 0 {
        Err(RuntimeError::new(ErrorKind::Index, format!("index {number} into an empty aggregate")))
    } else {
        Err(RuntimeError::new(ErrorKind::Index, format!("index {number} is outside 1 to {len}")))
    }
}

/// `base(index)`: an element, or for an aggregate index the elements it selects.
pub(crate) fn index(base: &Value, index: &Value) -> Result<Value, RuntimeError> {
    match (base, index) {
        (Value::Agg(agg), Value::Agg(selection)) => {
            let mut items = Vec::with_capacity(selection.items().len());
            for idx in selection.items() {
                items.push(agg.items()[position(idx, agg.items().len())?].clone());
            }
            Ok(Value::agg_like(agg, items))
        }
        (Value::Agg(agg), idx) => Ok(agg.items()[position(idx, agg.items().len())?].clone()),
        (Value::Str(text), Value::Agg(selection)) => {
            let chars: Vec<char> = text.chars().collect();
            let mut out = String::new();
            for idx in selection.items() {
                out.push(chars[position(idx, chars.len())?]);
            }
            Ok(Value::Str(out.into()))
        }
        (Value::Str(text), idx) => {
            let len = text.chars().count();
            let pos = position(idx, len)?;
            Ok(Value::Str(text.chars().nth(pos).map(String::from).unwrap_or_default().into()))
        }
        (other, _) => Err(RuntimeError::new(ErrorKind::Type, format!("cannot index {}", other.describe()))),
    }
}

fn depth_error() -> RuntimeError {
    RuntimeError::new(ErrorKind::Value, format!("aggregates may nest at most {MAX_AGG_DEPTH} levels deep"))
}

/// `target(i)(j)... = new`, changing `target` in place (its storage is copied first if
/// another value shares it, so no other variable sees the change).
pub(crate) fn assign_in(target: &mut Value, indices: &[Value], new: Value) -> Result<(), RuntimeError> {
    let Some((first, rest)) = indices.split_first() else {
        *target = new;
        return Ok(());
    };
    match target {
        Value::Agg(arc) => {
            let len = arc.items().len();
            if let Value::Agg(selection) = first {
                if !rest.is_empty() {
                    return Err(RuntimeError::new(
                        ErrorKind::Type,
                        "an aggregate index must be the last index of an assignment",
                    ));
                }
                let positions: Vec<usize> =
                    selection.items().iter().map(|idx| position(idx, len)).collect::<Result<_, _>>()?;
                let values: Vec<Value> = match &new {
                    Value::Agg(items) if items.items().len() == positions.len() => items.items().to_vec(),
                    Value::Agg(items) => {
                        return Err(RuntimeError::new(
                            ErrorKind::Shape,
                            format!(
                                "{} positions are selected but {} values are given",
                                positions.len(),
                                items.items().len()
                            ),
                        ));
                    }
                    scalar => vec![scalar.clone(); positions.len()],
                };
                let depth = values.iter().map(depth_of).max().unwrap_or(0) + 1;
                if depth > MAX_AGG_DEPTH {
                    return Err(depth_error());
                }
                let agg = Arc::make_mut(arc);
                for (pos, value) in positions.into_iter().zip(values) {
                    agg.set_item(pos, value);
                }
                agg.raise_depth(depth);
                return Ok(());
            }
            let pos = position(first, len)?;
            let agg = Arc::make_mut(arc);
            if rest.is_empty() {
                let depth = depth_of(&new) + 1;
                if depth > MAX_AGG_DEPTH {
                    return Err(depth_error());
                }
                agg.set_item(pos, new);
                agg.raise_depth(depth);
            } else {
                let before = crate::value::weight(&agg.items()[pos]);
                let assigned = assign_in(agg.item_mut(pos), rest, new);
                agg.reweigh(pos, before);
                assigned?;
                let depth = depth_of(&agg.items()[pos]) + 1;
                if depth > MAX_AGG_DEPTH {
                    return Err(depth_error());
                }
                agg.raise_depth(depth);
            }
            Ok(())
        }
        Value::Str(_) => Err(RuntimeError::new(
            ErrorKind::Type,
            "a string cannot be changed character by character; build a new one with |",
        )),
        other => {
            Err(RuntimeError::new(ErrorKind::Type, format!("cannot assign to an element of {}", other.describe())))
        }
    }
}

pub(crate) fn size(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    match first(args) {
        Value::Agg(agg) => Ok(Some(Value::Int(agg.items().len() as i64))),
        Value::Str(text) => Ok(Some(Value::Int(text.chars().count() as i64))),
        other => Err(arg_type_error("SIZE", 1, "an aggregate or a string", &other).into()),
    }
}

/// A whole number argument, accepting reals with no fractional part.
pub(crate) fn whole_number(name: &str, n: usize, value: &Value) -> Result<i64, RuntimeError> {
    match value {
        Value::Int(v) => Ok(*v),
        Value::Real(v) if v.fract() == 0.0 && v.abs() < 9.0e15 => Ok(*v as i64),
        other => Err(arg_type_error(name, n, "a whole number", other)),
    }
}

pub(crate) fn iota(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let n = whole_number("IOTA", 1, &first(args))?;
    if n < 0 {
        return Err(RuntimeError::new(ErrorKind::Value, format!("IOTA needs a count of 0 or more, found {n}")).into());
    }
    if n as u64 > interp.limits.max_agg_len as u64 {
        let message = format!("IOTA({n}) would exceed the aggregate size limit of {}", interp.limits.max_agg_len);
        return Err(RuntimeError::new(ErrorKind::Value, message).into());
    }
    Ok(Some(Value::agg((1..=n).map(Value::Int).collect())?))
}

fn fold(interp: &Interpreter, name: &str, op: BinOp, start: Value, arg: Value) -> R<Option<Value>> {
    match arg {
        Value::Agg(agg) => {
            crate::eval::watch::work(agg.items().len() as u64)?;
            let mut acc = start;
            for item in agg.items() {
                acc = arith::binary(op, acc, item.clone(), &interp.limits)?;
            }
            Ok(Some(acc))
        }
        number if number.is_number() => Ok(Some(number)),
        other => Err(arg_type_error(name, 1, "an aggregate of numbers", &other).into()),
    }
}

pub(crate) fn sum(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    fold(interp, "SUM", BinOp::Add, Value::Int(0), first(args))
}

pub(crate) fn prod(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    fold(interp, "PROD", BinOp::Mul, Value::Int(1), first(args))
}

fn extremum(name: &str, args: Vec<Value>, want: BinOp) -> R<Option<Value>> {
    let candidates: Vec<Value> = match args.as_slice() {
        [Value::Agg(agg)] => agg.items().to_vec(),
        _ => args,
    };
    let mut best: Option<Value> = None;
    for candidate in candidates {
        if !(candidate.is_number() || matches!(candidate, Value::Str(_))) {
            return Err(RuntimeError::new(
                ErrorKind::Type,
                format!("{name} compares numbers or strings, found {}", candidate.describe()),
            )
            .into());
        }
        best = match best {
            None => Some(candidate),
            Some(current) => {
                let better = arith::binary(want, candidate.clone(), current.clone(), &Default::default())?;
                if matches!(better, Value::Int(1)) { Some(candidate) } else { Some(current) }
            }
        };
    }
    match best {
        Some(value) => Ok(Some(value)),
        None => Err(RuntimeError::new(ErrorKind::Value, format!("{name} of an empty aggregate")).into()),
    }
}

pub(crate) fn min(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    extremum("MIN", args, BinOp::Lt)
}

pub(crate) fn max(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    extremum("MAX", args, BinOp::Gt)
}

pub(crate) fn reverse(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    match first(args) {
        Value::Agg(agg) => {
            let items: Vec<Value> = agg.items().iter().rev().cloned().collect();
            Ok(Some(Value::agg_like(&agg, items)))
        }
        Value::Str(text) => Ok(Some(Value::Str(text.chars().rev().collect::<String>().into()))),
        other => Err(arg_type_error("REVERSE", 1, "an aggregate or a string", &other).into()),
    }
}

pub(crate) fn concat(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let (a, b) = two_args(args);
    Ok(Some(arith::concat(a, b, interp.limits.max_agg_len)?))
}

fn callable(name: &str, value: &Value) -> Result<(), RuntimeError> {
    match value {
        Value::Subr(_) | Value::Builtin(_) | Value::Host(_) => Ok(()),
        other => Err(arg_type_error(name, 1, "a subroutine (write $NAME)", other)),
    }
}

pub(crate) fn each(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let (function, items) = two_args(args);
    callable("EACH", &function)?;
    let elements: Vec<Value> = match &items {
        Value::Agg(agg) => agg.items().to_vec(),
        Value::Str(text) => text.chars().map(|c| Value::Str(String::from(c).into())).collect(),
        other => return Err(arg_type_error("EACH", 2, "an aggregate or a string", other).into()),
    };
    let span = interp.call_span;
    let mut results = Vec::with_capacity(elements.len());
    for (idx, element) in elements.into_iter().enumerate() {
        match interp.call_value(&function, vec![element], span)? {
            Some(value) => results.push(value),
            None => {
                let message = format!("{} returned no value for element {}", function.repr(), idx + 1);
                return Err(RuntimeError::new(ErrorKind::NoValue, message).into());
            }
        }
    }
    Ok(Some(Value::agg(results)?))
}

pub(crate) fn apply(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let (function, call_args) = two_args(args);
    callable("APPLY", &function)?;
    let call_args = match call_args {
        Value::Agg(agg) => agg.items().to_vec(),
        other => {
            return Err(arg_type_error("APPLY", 2, "an aggregate of arguments", &other).into());
        }
    };
    let span = interp.call_span;
    interp.call_value(&function, call_args, span)
}
