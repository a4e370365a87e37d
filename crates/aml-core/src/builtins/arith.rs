//! The operators: APL-style element-wise arithmetic with broadcasting, comparison,
//! concatenation.
//!
//! `+ - * / **` work on numbers and, element by element and recursively, on aggregates; a
//! number combines with every element of an aggregate. Integers stay integers where the
//! result is exact (`/` always gives a real); overflow, division by zero and results that
//! are not finite numbers are `'ARITH'` errors rather than silent infinities.

use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Limits;
use crate::eval::watch;
use crate::syntax::ast::BinOp;
use crate::value::{Agg, AggItems, Value};
use smallvec::SmallVec;
use std::sync::Arc;

/// Applies a binary operator (any but `AND`/`OR`, which the evaluator short-circuits).
pub fn binary(op: BinOp, a: Value, b: Value, limits: &Limits) -> Result<Value, RuntimeError> {
    match op {
        BinOp::Eq => Ok(Value::bool(a.aml_eq(&b))),
        BinOp::Ne => Ok(Value::bool(!a.aml_eq(&b))),
        BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => compare(op, &a, &b),
        BinOp::Concat => concat(a, b, limits.max_agg_len),
        BinOp::And | BinOp::Or => {
            let truth = |v: &Value| v.as_f64().map(|x| x != 0.0);
            match (truth(&a), truth(&b)) {
                (Some(x), Some(y)) => Ok(Value::bool(if op == BinOp::And { x && y } else { x || y })),
                _ => Err(type_error(op, if truth(&a).is_none() { &a } else { &b })),
            }
        }
        BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div | BinOp::Pow => elementwise(op, a, b),
    }
}

/// The common cases of [`binary`] on two numbers, when they cannot fail: integer arithmetic
/// that does not overflow, real arithmetic with a finite result, comparisons. `None` means
/// "use [`binary`]", which also makes the error when there is one.
#[inline(always)]
pub(crate) fn fast_scalar(op: BinOp, a: &Value, b: &Value) -> Option<Value> {
    match (a, b) {
        (Value::Real(x), Value::Real(y)) if op.is_arithmetic() => fast_real(op, *x, *y).map(Value::Real),
        (Value::Int(x), Value::Int(y)) => fast_int(op, *x, *y),
        (Value::Real(_) | Value::Int(_), Value::Real(_) | Value::Int(_)) => {
            let (x, y) = (a.as_f64()?, b.as_f64()?);
            let real = |r: f64| r.is_finite().then_some(Value::Real(r));
            match op {
                BinOp::Add => real(x + y),
                BinOp::Sub => real(x - y),
                BinOp::Mul => real(x * y),
                BinOp::Div if y != 0.0 => real(x / y),
                // As `compare` orders them (a NaN compares equal).
                BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => {
                    let ordering = x.partial_cmp(&y).unwrap_or(std::cmp::Ordering::Equal);
                    Some(Value::bool(match op {
                        BinOp::Lt => ordering.is_lt(),
                        BinOp::Le => ordering.is_le(),
                        BinOp::Gt => ordering.is_gt(),
                        _ => ordering.is_ge(),
                    }))
                }
                _ => None,
            }
        }
        _ => None,
    }
}

/// An operator on two integers, when the result is an integer: arithmetic that does not
/// overflow, comparisons.
#[inline(always)]
pub(crate) fn fast_int(op: BinOp, x: i64, y: i64) -> Option<Value> {
    int_op(op, x, y).map(Value::Int)
}

/// `x op y` for integers as `fast_int` computes it, as the integer (a comparison's 1 or 0).
#[inline(always)]
pub(crate) fn int_op(op: BinOp, x: i64, y: i64) -> Option<i64> {
    match op {
        BinOp::Add => x.checked_add(y),
        BinOp::Sub => x.checked_sub(y),
        BinOp::Mul => x.checked_mul(y),
        BinOp::Lt => Some((x < y) as i64),
        BinOp::Le => Some((x <= y) as i64),
        BinOp::Gt => Some((x > y) as i64),
        BinOp::Ge => Some((x >= y) as i64),
        BinOp::Eq => Some((x == y) as i64),
        BinOp::Ne => Some((x != y) as i64),
        _ => None,
    }
}

/// An arithmetic operator on two reals, when the result is a finite number.
#[inline(always)]
fn fast_real(op: BinOp, x: f64, y: f64) -> Option<f64> {
    let result = match op {
        BinOp::Add => x + y,
        BinOp::Sub => x - y,
        BinOp::Mul => x * y,
        BinOp::Div if y != 0.0 => x / y,
        _ => return None,
    };
    result.is_finite().then_some(result)
}

/// Stores a number where a number is (a real over a real, an integer over an integer, is a
/// plain store).
#[inline(always)]
fn set_number(slot: &mut Value, value: Value) {
    match (&mut *slot, &value) {
        (Value::Real(r), Value::Real(v)) => *r = *v,
        (Value::Int(r), Value::Int(v)) => *r = *v,
        _ => {
            *slot = value;
            return;
        }
    }
    // A number owns nothing; forgetting it only skips an out-of-line call to drop it.
    std::mem::forget(value);
}

/// `a = a op b` for an arithmetic operator, computed in `a`'s own storage when nothing else
/// holds it (a variable's value that no other variable shares). On an error `a` is unchanged.
pub(crate) fn update(op: BinOp, a: &mut Value, b: &Value) -> Result<(), RuntimeError> {
    if let Some(value) = fast_scalar(op, a, b) {
        set_number(a, value);
        return Ok(());
    }
    if let Value::Agg(x) = a
        && x.depth() == 1
        && let Some(xs) = Arc::get_mut(x)
    {
        let items = xs.items_mut();
        match b {
            Value::Agg(y) if y.depth() == 1 && y.items().len() == items.len() => {
                let ys = y.items();
                if let Some(results) = real_vectors(op, items, ys) {
                    for (p, r) in items.iter_mut().zip(results) {
                        set_number(p, Value::Real(r));
                    }
                    return Ok(());
                }
                // Numbers that combine without an error (the usual case) are written in
                // one pass after checking them all; anything else goes the general way.
                if items.iter().zip(ys).all(|(p, q)| fast_scalar(op, p, q).is_some()) {
                    for (p, q) in items.iter_mut().zip(ys) {
                        if let Some(value) = fast_scalar(op, p, q) {
                            set_number(p, value);
                        }
                    }
                    return Ok(());
                }
                return combine_all(items, |i, p| element(op, p, &ys[i]));
            }
            s if s.is_number() => {
                if items.iter().all(|p| fast_scalar(op, p, s).is_some()) {
                    for p in items.iter_mut() {
                        if let Some(value) = fast_scalar(op, p, s) {
                            set_number(p, value);
                        }
                    }
                    return Ok(());
                }
                return combine_all(items, |_, p| element(op, p, s));
            }
            _ => {}
        }
    }
    *a = elementwise(op, a.clone(), b.clone())?;
    Ok(())
}

/// Short vectors of reals (a position, a frame's row): every element's result, when all are
/// reals and every result is finite.
#[inline]
fn real_vectors(op: BinOp, xs: &[Value], ys: &[Value]) -> Option<[f64; 8]> {
    if xs.len() > 8 {
        return None;
    }
    let mut results = [0.0; 8];
    for ((x, y), r) in xs.iter().zip(ys).zip(results.iter_mut()) {
        let (Value::Real(x), Value::Real(y)) = (x, y) else { return None };
        *r = fast_real(op, *x, *y)?;
    }
    Some(results)
}

/// One element of an element-wise operation on two numbers.
#[inline]
fn element(op: BinOp, a: &Value, b: &Value) -> Result<Value, RuntimeError> {
    match fast_scalar(op, a, b) {
        Some(value) => Ok(value),
        None => scalar(op, a, b),
    }
}

/// Replaces every item by `f(index, item)`, all or none: if any fails, nothing has changed.
fn combine_all(
    items: &mut [Value],
    f: impl Fn(usize, &Value) -> Result<Value, RuntimeError>,
) -> Result<(), RuntimeError> {
    if items.len() <= 8 {
        let mut results: SmallVec<[Value; 8]> = SmallVec::new();
        for (i, item) in items.iter().enumerate() {
            results.push(f(i, item)?);
        }
        for (item, result) in items.iter_mut().zip(results) {
            *item = result;
        }
    } else {
        // A first pass finds any error; the second cannot fail, as `f` is a function of
        // the items alone.
        for (i, item) in items.iter().enumerate() {
            f(i, item)?;
        }
        for (i, item) in items.iter_mut().enumerate() {
            *item = f(i, item)?;
        }
    }
    Ok(())
}

/// Unary minus, element-wise.
pub fn negate(value: Value) -> Result<Value, RuntimeError> {
    match value {
        Value::Int(v) => v
            .checked_neg()
            .map(Value::Int)
            .ok_or_else(|| RuntimeError::new(ErrorKind::Arith, format!("integer overflow in -({v})"))),
        Value::Real(v) => Ok(Value::Real(-v)),
        Value::Agg(agg) => map_agg(agg, negate),
        other => Err(RuntimeError::new(
            ErrorKind::Type,
            format!("unary '-' needs a number or an aggregate of numbers, found {}", other.describe()),
        )),
    }
}

/// Maps `f` over an aggregate's elements, reusing its storage when nothing else holds it.
pub(crate) fn map_agg<E: From<RuntimeError>>(
    agg: Arc<Agg>,
    mut f: impl FnMut(Value) -> Result<Value, E>,
) -> Result<Value, E> {
    watch::work(agg.items().len() as u64)?;
    match Arc::try_unwrap(agg) {
        Ok(owned) => {
            let like = owned.clone_shell();
            let mut items = owned.into_items();
            for item in items.iter_mut() {
                let value = std::mem::replace(item, Value::Int(0));
                *item = f(value)?;
            }
            Ok(Value::agg_like(&like, items))
        }
        Err(shared) => {
            let mut items = AggItems::with_capacity(shared.items().len());
            for item in shared.items() {
                items.push(f(item.clone())?);
            }
            Ok(Value::agg_like(&shared, items))
        }
    }
}

/// Why an element-wise operation failed: the shapes of the two aggregates that did not
/// match (at the level where they did not), or another error.
enum Failure {
    Shape(String, String),
    Other(RuntimeError),
}

impl From<RuntimeError> for Failure {
    fn from(err: RuntimeError) -> Failure {
        Failure::Other(err)
    }
}

fn elementwise(op: BinOp, a: Value, b: Value) -> Result<Value, RuntimeError> {
    if a.is_number() && b.is_number() {
        return scalar(op, &a, &b);
    }
    // Flat aggregates of numbers (vectors, the common case) take a direct loop, computing
    // into an operand's own storage when nothing else holds it (a temporary): that is
    // unobservable, since no variable can see a value only this operation holds.
    let (a, b) = match (a, b) {
        (Value::Agg(mut x), Value::Agg(mut y))
            if x.depth() == 1 && y.depth() == 1 && x.items().len() == y.items().len() =>
        {
            watch::work(x.items().len() as u64)?;
            if let Some(xs) = Arc::get_mut(&mut x) {
                for (p, q) in xs.items_mut().iter_mut().zip(y.items()) {
                    *p = element(op, p, q)?;
                }
                return Ok(Value::Agg(x));
            }
            if let Some(ys) = Arc::get_mut(&mut y) {
                for (q, p) in ys.items_mut().iter_mut().zip(x.items()) {
                    *q = element(op, p, q)?;
                }
                return Ok(Value::Agg(y));
            }
            let mut items = AggItems::with_capacity(x.items().len());
            for (p, q) in x.items().iter().zip(y.items()) {
                items.push(element(op, p, q)?);
            }
            return Ok(Value::agg_like(&x, items));
        }
        (Value::Agg(mut x), s) if x.depth() == 1 && s.is_number() => {
            watch::work(x.items().len() as u64)?;
            if let Some(xs) = Arc::get_mut(&mut x) {
                for p in xs.items_mut().iter_mut() {
                    *p = element(op, p, &s)?;
                }
                return Ok(Value::Agg(x));
            }
            let mut items = AggItems::with_capacity(x.items().len());
            for p in x.items() {
                items.push(element(op, p, &s)?);
            }
            return Ok(Value::agg_like(&x, items));
        }
        (s, Value::Agg(mut y)) if y.depth() == 1 && s.is_number() => {
            watch::work(y.items().len() as u64)?;
            if let Some(ys) = Arc::get_mut(&mut y) {
                for q in ys.items_mut().iter_mut() {
                    *q = element(op, &s, q)?;
                }
                return Ok(Value::Agg(y));
            }
            let mut items = AggItems::with_capacity(y.items().len());
            for q in y.items() {
                items.push(element(op, &s, q)?);
            }
            return Ok(Value::agg_like(&y, items));
        }
        other => other,
    };
    match elementwise_rec(op, a, b) {
        Ok(value) => Ok(value),
        Err(Failure::Shape(shape_a, shape_b)) => Err(RuntimeError::new(
            ErrorKind::Shape,
            format!("'{}' needs aggregates of the same shape, found {} and {}", op.as_str(), shape_a, shape_b),
        )),
        Err(Failure::Other(err)) => Err(err),
    }
}

fn elementwise_rec(op: BinOp, a: Value, b: Value) -> Result<Value, Failure> {
    match (a, b) {
        (a @ (Value::Int(_) | Value::Real(_)), b @ (Value::Int(_) | Value::Real(_))) => Ok(scalar(op, &a, &b)?),
        (Value::Agg(x), Value::Agg(y)) => {
            if x.items().len() != y.items().len() {
                return Err(Failure::Shape(Value::Agg(x).shape(), Value::Agg(y).shape()));
            }
            watch::work(x.items().len() as u64)?;
            let like = if x.depth() >= y.depth() { x.clone_shell() } else { y.clone_shell() };
            let mut items = AggItems::with_capacity(x.items().len());
            let ys: AggItems = match Arc::try_unwrap(y) {
                Ok(owned) => owned.into_items(),
                Err(shared) => shared.items().iter().cloned().collect(),
            };
            match Arc::try_unwrap(x) {
                Ok(owned) => {
                    for (xi, yi) in owned.into_items().into_iter().zip(ys) {
                        items.push(elementwise_rec(op, xi, yi)?);
                    }
                }
                Err(shared) => {
                    for (xi, yi) in shared.items().iter().zip(ys) {
                        items.push(elementwise_rec(op, xi.clone(), yi)?);
                    }
                }
            }
            Ok(Value::agg_like(&like, items))
        }
        (Value::Agg(x), b) if b.is_number() => map_agg(x, |xi| elementwise_rec(op, xi, b.clone())),
        (a, Value::Agg(y)) if a.is_number() => map_agg(y, |yi| elementwise_rec(op, a.clone(), yi)),
        (a, b) => {
            let bad = if a.is_number() || matches!(a, Value::Agg(_)) { b } else { a };
            Err(Failure::Other(type_error(op, &bad)))
        }
    }
}

fn type_error(op: BinOp, bad: &Value) -> RuntimeError {
    RuntimeError::new(
        ErrorKind::Type,
        format!("'{}' needs numbers or aggregates of numbers, found {}", op.as_str(), bad.describe()),
    )
}

fn arith_error(message: String) -> RuntimeError {
    RuntimeError::new(ErrorKind::Arith, message)
}

fn finite(value: f64, what: impl FnOnce() -> String) -> Result<Value, RuntimeError> {
    if value.is_finite() {
        Ok(Value::Real(value))
    } else {
        Err(arith_error(format!("{} is not a finite number", what())))
    }
}

/// An operator on two numbers.
pub(crate) fn scalar(op: BinOp, a: &Value, b: &Value) -> Result<Value, RuntimeError> {
    let describe = || format!("{} {} {}", a.repr(), op.as_str(), b.repr());
    if let (Value::Int(x), Value::Int(y)) = (a, b) {
        let (x, y) = (*x, *y);
        let result = match op {
            BinOp::Add => x.checked_add(y),
            BinOp::Sub => x.checked_sub(y),
            BinOp::Mul => x.checked_mul(y),
            BinOp::Div => {
                if y == 0 {
                    return Err(arith_error(format!("division by zero in {}", describe())));
                }
                return Ok(Value::Real(x as f64 / y as f64));
            }
            BinOp::Pow => {
                if y < 0 {
                    if x == 0 {
                        return Err(arith_error(format!("division by zero in {}", describe())));
                    }
                    return finite((x as f64).powf(y as f64), describe);
                }
                u32::try_from(y).ok().and_then(|e| x.checked_pow(e)).or(match x {
                    0 | 1 => Some(x),
                    -1 => Some(if y % 2 == 0 { 1 } else { -1 }),
                    _ => None,
                })
            }
            _ => None,
        };
        return result.map(Value::Int).ok_or_else(|| arith_error(format!("integer overflow in {}", describe())));
    }
    let (Some(x), Some(y)) = (a.as_f64(), b.as_f64()) else {
        return Err(type_error(op, if a.is_number() { b } else { a }));
    };
    let result = match op {
        BinOp::Add => x + y,
        BinOp::Sub => x - y,
        BinOp::Mul => x * y,
        BinOp::Div => {
            if y == 0.0 {
                return Err(arith_error(format!("division by zero in {}", describe())));
            }
            x / y
        }
        BinOp::Pow => x.powf(y),
        _ => return Err(type_error(op, a)),
    };
    finite(result, describe)
}

fn compare(op: BinOp, a: &Value, b: &Value) -> Result<Value, RuntimeError> {
    let ordering = match (a, b) {
        (Value::Int(x), Value::Int(y)) => x.cmp(y),
        (Value::Str(x), Value::Str(y)) => x.cmp(y),
        (x, y) if x.is_number() && y.is_number() => {
            let (x, y) = (x.as_f64().unwrap_or(0.0), y.as_f64().unwrap_or(0.0));
            x.partial_cmp(&y).unwrap_or(std::cmp::Ordering::Equal)
        }
        _ => {
            return Err(RuntimeError::new(
                ErrorKind::Type,
                format!(
                    "{} compares two numbers or two strings, found {} and {}",
                    op.as_str(),
                    a.describe(),
                    b.describe()
                ),
            ));
        }
    };
    use std::cmp::Ordering::*;
    let result = match op {
        BinOp::Lt => ordering == Less,
        BinOp::Le => ordering != Greater,
        BinOp::Gt => ordering == Greater,
        _ => ordering != Less,
    };
    Ok(Value::bool(result))
}

/// `a | b`: aggregates are joined; a non-aggregate joins as one element; two strings make a
/// longer string.
pub fn concat(a: Value, b: Value, max_len: usize) -> Result<Value, RuntimeError> {
    let too_long = |n: usize| {
        RuntimeError::new(
            ErrorKind::Value,
            format!("the result would have {n} elements, more than the limit of {max_len}"),
        )
    };
    match (a, b) {
        (Value::Str(x), Value::Str(y)) => {
            let n = x.chars().count() + y.chars().count();
            if n > max_len {
                return Err(too_long(n));
            }
            Ok(Value::Str(format!("{x}{y}").into()))
        }
        (a, b) => {
            let take = |v: Value| -> Vec<Value> {
                match v {
                    Value::Agg(agg) => match Arc::try_unwrap(agg) {
                        Ok(owned) => owned.into_items().into_vec(),
                        Err(shared) => shared.items().to_vec(),
                    },
                    other => vec![other],
                }
            };
            let len_of = |v: &Value| v.as_agg().map_or(1, |items| items.len());
            let n = len_of(&a) + len_of(&b);
            if n > max_len {
                return Err(too_long(n));
            }
            let mut items = take(a);
            items.extend(take(b));
            let joined = Value::agg(items)?;
            match &joined {
                Value::Agg(agg) if agg.size() > max_len as u64 => {
                    Err(RuntimeError::new(ErrorKind::Value, crate::eval::exec::size_message(max_len as u64)))
                }
                _ => Ok(joined),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{binary, fast_scalar, update};
    use crate::eval::Limits;
    use crate::syntax::ast::BinOp;
    use crate::value::Value;
    use proptest::prelude::*;

    const OPS: [BinOp; 11] = [
        BinOp::Add,
        BinOp::Sub,
        BinOp::Mul,
        BinOp::Div,
        BinOp::Pow,
        BinOp::Eq,
        BinOp::Ne,
        BinOp::Lt,
        BinOp::Le,
        BinOp::Gt,
        BinOp::Ge,
    ];

    fn number() -> impl Strategy<Value = Value> {
        prop_oneof![
            any::<i64>().prop_map(Value::Int),
            (-3i64..4).prop_map(Value::Int),
            any::<f64>().prop_map(Value::Real),
            prop::sample::select(vec![0.0, -0.0, 0.5, 1e308, -1e308, 1e-310, f64::NAN, f64::INFINITY])
                .prop_map(Value::Real),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Where the fast path gives a value, the general operator gives the same one (the
        /// same kind of number, the same bits).
        #[test]
        fn fast_scalar_is_binary(a in number(), b in number(), op in prop::sample::select(OPS.to_vec())) {
            if let Some(fast) = fast_scalar(op, &a, &b) {
                let general = binary(op, a.clone(), b.clone(), &Limits::default());
                let same = match (&fast, &general) {
                    (Value::Int(x), Ok(Value::Int(y))) => x == y,
                    (Value::Real(x), Ok(Value::Real(y))) => x.to_bits() == y.to_bits(),
                    _ => false,
                };
                prop_assert!(same, "{:?} {:?} {:?}: fast {:?}, general {:?}", a, op, b, fast, general);
            }
        }

        /// `update` leaves what `binary` gives, or on an error the value it had.
        #[test]
        fn update_is_binary(
            xs in prop::collection::vec(number(), 0..10),
            ys in prop::collection::vec(number(), 0..10),
            scalar in any::<bool>(),
            op in prop::sample::select(OPS[..5].to_vec()),
        ) {
            let a = Value::agg(xs).unwrap_or_else(|_| Value::empty_agg());
            let b = if scalar { ys.first().cloned().unwrap_or(Value::Int(1)) } else { Value::agg(ys).unwrap_or_else(|_| Value::empty_agg()) };
            // A fresh copy of `a`, held by nothing else, so that `update` works in place.
            let mut target = Value::agg(a.as_agg().unwrap_or_default().to_vec()).unwrap_or_else(|_| Value::empty_agg());
            let general = binary(op, a.clone(), b.clone(), &Limits::default());
            match (update(op, &mut target, &b), general) {
                (Ok(()), Ok(value)) => prop_assert_eq!(target.repr(), value.repr()),
                (Err(e1), Err(e2)) => {
                    prop_assert_eq!(e1.message, e2.message);
                    prop_assert_eq!(target.repr(), a.repr());
                }
                (mine, theirs) => prop_assert!(false, "update {:?} but binary {:?}", mine, theirs),
            }
        }
    }
}
