//! Numeric functions: `ABS SQRT SIN COS TAN ASIN ACOS ATAN2 FLOOR ROUND MOD`, all
//! element-wise over aggregates. Angles are in degrees, and the sine and cosine of whole
//! multiples of 30 and 90 degrees are exact (`COS(90)` is 0, not 6E-17), so frames built
//! from right angles come out clean.

use super::arith::map_agg;
use super::{one_arg as first, two_args as two};
use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Interpreter;
use crate::eval::exec::R;
use crate::value::Value;

/// Sine of an angle in degrees, exact at multiples of 30 degrees where the value is 0, ±½ or ±1.
pub fn sin_deg(angle: f64) -> f64 {
    let reduced = angle.rem_euclid(360.0);
    match reduced {
        0.0 | 180.0 => 0.0,
        90.0 => 1.0,
        270.0 => -1.0,
        30.0 | 150.0 => 0.5,
        210.0 | 330.0 => -0.5,
        _ => angle.to_radians().sin(),
    }
}

/// Cosine of an angle in degrees, exact where [`sin_deg`] is.
pub fn cos_deg(angle: f64) -> f64 {
    let reduced = angle.rem_euclid(360.0);
    match reduced {
        0.0 => 1.0,
        180.0 => -1.0,
        90.0 | 270.0 => 0.0,
        60.0 | 300.0 => 0.5,
        120.0 | 240.0 => -0.5,
        _ => angle.to_radians().cos(),
    }
}

fn number(name: &str, value: &Value) -> Result<f64, RuntimeError> {
    value.as_f64().ok_or_else(|| {
        RuntimeError::new(
            ErrorKind::Type,
            format!("{name} needs numbers or aggregates of numbers, found {}", value.describe()),
        )
    })
}

/// Applies `f` to a number, or to every number of a (nested) aggregate.
fn unary(value: Value, f: &dyn Fn(&Value) -> Result<Value, RuntimeError>) -> Result<Value, RuntimeError> {
    match value {
        Value::Agg(agg) => map_agg(agg, |item| unary(item, f)),
        other => f(&other),
    }
}

fn real_result(name: &str, input: &Value, result: f64) -> Result<Value, RuntimeError> {
    if result.is_finite() {
        Ok(Value::Real(result))
    } else {
        Err(RuntimeError::new(ErrorKind::Arith, format!("{name}({}) is not a finite number", input.repr())))
    }
}

pub(crate) fn abs(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(unary(first(args), &|v| match v {
        Value::Int(i) => i
            .checked_abs()
            .map(Value::Int)
            .ok_or_else(|| RuntimeError::new(ErrorKind::Arith, format!("integer overflow in ABS({i})"))),
        other => Ok(Value::Real(number("ABS", other)?.abs())),
    })?))
}

pub(crate) fn sqrt(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(unary(first(args), &|v| {
        let x = number("SQRT", v)?;
        if x < 0.0 {
            return Err(RuntimeError::new(ErrorKind::Arith, format!("SQRT of a negative number ({})", v.repr())));
        }
        Ok(Value::Real(x.sqrt()))
    })?))
}

pub(crate) fn sin(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(unary(first(args), &|v| real_result("SIN", v, sin_deg(number("SIN", v)?)))?))
}

pub(crate) fn cos(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(unary(first(args), &|v| real_result("COS", v, cos_deg(number("COS", v)?)))?))
}

pub(crate) fn tan(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(unary(first(args), &|v| {
        let angle = number("TAN", v)?;
        let reduced = angle.rem_euclid(180.0);
        let result = match reduced {
            0.0 => 0.0,
            45.0 => 1.0,
            135.0 => -1.0,
            90.0 => {
                return Err(RuntimeError::new(ErrorKind::Arith, format!("TAN({}) is infinite", v.repr())));
            }
            _ => angle.to_radians().tan(),
        };
        real_result("TAN", v, result)
    })?))
}

fn inverse_trig(name: &'static str, f: fn(f64) -> f64) -> impl Fn(&Value) -> Result<Value, RuntimeError> {
    move |v| {
        let x = number(name, v)?;
        if !(-1.0..=1.0).contains(&x) {
            return Err(RuntimeError::new(
                ErrorKind::Arith,
                format!("{name} needs a value from -1 to 1, found {}", v.repr()),
            ));
        }
        Ok(Value::Real(f(x).to_degrees()))
    }
}

pub(crate) fn asin(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(unary(first(args), &inverse_trig("ASIN", f64::asin))?))
}

pub(crate) fn acos(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(unary(first(args), &inverse_trig("ACOS", f64::acos))?))
}

fn to_int(name: &str, input: &Value, value: f64) -> Result<Value, RuntimeError> {
    if value.is_finite() && value.abs() < 9.2e18 {
        Ok(Value::Int(value as i64))
    } else {
        Err(RuntimeError::new(ErrorKind::Arith, format!("{name}({}) does not fit in an integer", input.repr())))
    }
}

pub(crate) fn floor(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(unary(first(args), &|v| match v {
        Value::Int(i) => Ok(Value::Int(*i)),
        other => to_int("FLOOR", other, number("FLOOR", other)?.floor()),
    })?))
}

pub(crate) fn round(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(unary(first(args), &|v| match v {
        Value::Int(i) => Ok(Value::Int(*i)),
        other => to_int("ROUND", other, number("ROUND", other)?.round()),
    })?))
}

/// Applies `f` element-wise to two arguments with broadcasting, as the operators do.
fn binary(
    name: &str,
    a: Value,
    b: Value,
    f: &dyn Fn(&Value, &Value) -> Result<Value, RuntimeError>,
) -> Result<Value, RuntimeError> {
    match (a, b) {
        (Value::Agg(x), Value::Agg(y)) => {
            if x.items().len() != y.items().len() {
                return Err(RuntimeError::new(
                    ErrorKind::Shape,
                    format!(
                        "{name} needs aggregates of the same shape, found {} and {}",
                        Value::Agg(x.clone()).shape(),
                        Value::Agg(y.clone()).shape()
                    ),
                ));
            }
            let mut items = Vec::with_capacity(x.items().len());
            for (xi, yi) in x.items().iter().zip(y.items()) {
                items.push(binary(name, xi.clone(), yi.clone(), f)?);
            }
            Ok(Value::agg_like(&x, items))
        }
        (Value::Agg(x), b) => map_agg(x, |xi| binary(name, xi, b.clone(), f)),
        (a, Value::Agg(y)) => map_agg(y, |yi| binary(name, a.clone(), yi, f)),
        (a, b) => f(&a, &b),
    }
}

pub(crate) fn atan2(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let (y, x) = two(args);
    Ok(Some(binary("ATAN2", y, x, &|y, x| {
        let (y, x) = (number("ATAN2", y)?, number("ATAN2", x)?);
        Ok(Value::Real(y.atan2(x).to_degrees()))
    })?))
}

pub(crate) fn modulo(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let (a, b) = two(args);
    Ok(Some(binary("MOD", a, b, &|a, b| match (a, b) {
        (Value::Int(x), Value::Int(y)) => {
            if *y == 0 {
                return Err(RuntimeError::new(ErrorKind::Arith, format!("MOD({x}, 0): division by zero")));
            }
            // The result takes the sign of the divisor, as in APL and Python.
            let r = x.wrapping_rem(*y);
            Ok(Value::Int(if r != 0 && ((r < 0) != (*y < 0)) { r + y } else { r }))
        }
        _ => {
            let (x, y) = (number("MOD", a)?, number("MOD", b)?);
            if y == 0.0 {
                return Err(RuntimeError::new(ErrorKind::Arith, format!("MOD({}, 0): division by zero", a.repr())));
            }
            let r = x % y;
            Ok(Value::Real(if r != 0.0 && ((r < 0.0) != (y < 0.0)) { r + y } else { r }))
        }
    })?))
}
