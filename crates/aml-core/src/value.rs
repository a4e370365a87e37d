//! AML values: integers, reals, strings, nestable aggregates, subroutines and monitors.
//!
//! Values are immutable and cheap to clone (aggregates and strings are reference counted);
//! "modifying" an element builds a new aggregate, reusing the old storage when nothing else
//! holds it. Aggregates know (an upper bound of) their nesting depth, which is capped at
//! [`MAX_AGG_DEPTH`] so that every recursive walk over a value stays within the stack.
//! `Arc` rather than `Rc` keeps an interpreter `Send`, so a host can run one per thread.

use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::UserSubr;
use crate::robot::{ForceValue, MonitorHandle};
use smallvec::SmallVec;
use std::fmt::{self, Write};
use std::sync::Arc;

/// The storage of an aggregate's elements: up to four (a vector, a matrix row, a frame) are
/// kept inline, so a small aggregate is a single allocation.
pub(crate) type AggItems = SmallVec<[Value; 4]>;

/// The deepest nesting of aggregates a value may have.
pub const MAX_AGG_DEPTH: u16 = 200;

/// An AML value.
#[derive(Clone, Debug)]
#[repr(u64)]
pub enum Value {
    /// A 64-bit integer.
    Int(i64),
    /// A 64-bit real.
    Real(f64),
    /// An immutable string (behind one thin pointer, so a `Value` is two words).
    Str(Arc<String>),
    /// An aggregate `<...>`.
    Agg(Arc<Agg>),
    /// A user subroutine as a value (`$NAME`).
    Subr(Arc<UserSubr>),
    /// A system subroutine as a value (`$DOT`).
    Builtin(crate::builtins::BuiltinId),
    /// A monitor made by `MONITOR`.
    Monitor(MonitorHandle),
    /// A force control made by `FORCE`, for a compliant move.
    Force(Arc<ForceValue>),
    /// A function the host defined (`Interpreter::define_host`: Python, say).
    Host(Arc<HostFn>),
    /// A plan's triangle table made by `TRIANGLE`.
    Table(Arc<crate::builtins::plan::TableValue>),
}

/// What a host function returns when it fails: an AML runtime error of `kind` (catchable by
/// `TRY` unless the kind is not).
#[derive(Clone, Debug, PartialEq)]
pub struct HostError {
    /// The error's kind (`ErrorKind::User` for a failure of the function itself).
    pub kind: crate::diagnostics::ErrorKind,
    /// What went wrong.
    pub message: String,
}

/// The body of a host function: the evaluated arguments in, a value (or none) out.
pub type HostBody = dyn Fn(Vec<Value>) -> Result<Option<Value>, HostError> + Send + Sync;

/// A function a host gave the interpreter, callable from AML like any subroutine.
#[derive(Clone)]
pub struct HostFn {
    /// Its name, upper-cased.
    pub name: Arc<str>,
    /// Fewest arguments it takes.
    pub min_args: usize,
    /// Most arguments it takes (`None`: any number).
    pub max_args: Option<usize>,
    /// What it does.
    pub body: Arc<HostBody>,
}

impl std::fmt::Debug for HostFn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "HostFn({})", self.name)
    }
}

/// The elements of an aggregate, with a bound on its nesting depth and how many values it
/// stands for.
#[derive(Clone, Debug, Default)]
pub struct Agg {
    depth: u16,
    /// Its elements and theirs, counted through shared storage: what a walk over it visits.
    size: u64,
    items: AggItems,
}

/// How many values items stand for: each of them, and what each aggregate among them stands
/// for (saturating; `depth` 1 means no aggregate is among them).
fn size_of(items: &[Value], depth: u16) -> u64 {
    let len = items.len() as u64;
    if depth <= 1 {
        return len;
    }
    items.iter().fold(len, |total, item| match item {
        Value::Agg(agg) => total.saturating_add(agg.size),
        _ => total,
    })
}

/// What one element stands for: itself, and what it stands for when it is an aggregate.
pub(crate) fn weight(value: &Value) -> u64 {
    match value {
        Value::Agg(agg) => agg.size.saturating_add(1),
        _ => 1,
    }
}

impl Agg {
    /// The elements.
    pub fn items(&self) -> &[Value] {
        &self.items
    }

    /// An upper bound of the nesting depth (1 for a flat aggregate).
    pub fn depth(&self) -> u16 {
        self.depth
    }

    /// How many values it stands for: its elements, and those of the aggregates among them,
    /// counted as often as they appear (`S = <S, S>` doubles it though it shares storage).
    /// A walk over the aggregate (an element-wise operation, `DISPLAY`) visits that many.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// An empty aggregate with the same depth bound, to pair with new items of the same shape.
    pub(crate) fn clone_shell(&self) -> Agg {
        Agg { depth: self.depth, size: 0, items: AggItems::new() }
    }

    /// The elements, by value.
    pub(crate) fn into_items(self) -> AggItems {
        self.items
    }

    /// The elements, mutably, for element assignment (the caller keeps `depth` an upper bound).
    pub(crate) fn items_mut(&mut self) -> &mut [Value] {
        &mut self.items
    }

    /// Raises the depth bound after an element was replaced by something deeper.
    pub(crate) fn raise_depth(&mut self, depth: u16) {
        self.depth = self.depth.max(depth);
    }

    /// Replaces the element at `pos` (in range), keeping the count of what it stands for.
    pub(crate) fn set_item(&mut self, pos: usize, value: Value) {
        let before = weight(&self.items[pos]);
        self.items[pos] = value;
        self.reweigh(pos, before);
    }

    /// Counts the element at `pos` again after it changed in place (it stood for `before`).
    pub(crate) fn reweigh(&mut self, pos: usize, before: u64) {
        self.size = self.size.saturating_sub(before).saturating_add(weight(&self.items[pos]));
    }

    /// The element at `pos`, mutably, for a change the caller then tells [`Agg::reweigh`].
    pub(crate) fn item_mut(&mut self, pos: usize) -> &mut Value {
        &mut self.items[pos]
    }
}

/// The nesting depth bound of a value (0 for anything but an aggregate).
pub(crate) fn depth_of(value: &Value) -> u16 {
    match value {
        Value::Agg(agg) => agg.depth,
        _ => 0,
    }
}

impl Value {
    /// The empty aggregate `<>`.
    pub fn empty_agg() -> Value {
        Value::Agg(Arc::new(Agg { depth: 1, size: 0, items: AggItems::new() }))
    }

    /// An aggregate of `items`, or a `VALUE` error when it would nest too deeply.
    pub fn agg(items: Vec<Value>) -> Result<Value, RuntimeError> {
        let depth = items.iter().map(depth_of).max().unwrap_or(0) + 1;
        if depth > MAX_AGG_DEPTH {
            return Err(RuntimeError::new(
                ErrorKind::Value,
                format!("aggregates may nest at most {MAX_AGG_DEPTH} levels deep"),
            ));
        }
        let size = size_of(&items, depth);
        Ok(Value::Agg(Arc::new(Agg { depth, size, items: AggItems::from_vec(items) })))
    }

    /// An aggregate of numbers (always within the depth limit).
    pub fn reals(items: impl IntoIterator<Item = f64>) -> Value {
        let items: AggItems = items.into_iter().map(Value::Real).collect();
        Value::Agg(Arc::new(Agg { depth: 1, size: items.len() as u64, items }))
    }

    /// An aggregate of items whose nesting the caller knows (`depth`, counting this level).
    pub(crate) fn agg_of_depth(depth: u16, items: impl IntoIterator<Item = Value>) -> Value {
        let items: AggItems = items.into_iter().collect();
        Value::Agg(Arc::new(Agg { depth, size: size_of(&items, depth), items }))
    }

    /// An aggregate with the same depth bound as `like`, for element-wise results that keep
    /// the shape of their operand.
    pub(crate) fn agg_like(like: &Agg, items: impl Into<AggItems>) -> Value {
        let items: AggItems = items.into();
        Value::Agg(Arc::new(Agg { depth: like.depth, size: size_of(&items, like.depth), items }))
    }

    /// A string value.
    pub fn str(text: &str) -> Value {
        Value::Str(Arc::new(text.to_string()))
    }

    /// `1` or `0`.
    pub fn bool(flag: bool) -> Value {
        Value::Int(flag as i64)
    }

    /// The number as a real, if it is a number.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(value) => Some(*value as f64),
            Value::Real(value) => Some(*value),
            _ => None,
        }
    }

    /// The elements, if it is an aggregate.
    pub fn as_agg(&self) -> Option<&[Value]> {
        match self {
            Value::Agg(agg) => Some(&agg.items),
            _ => None,
        }
    }

    /// True for integers and reals.
    pub fn is_number(&self) -> bool {
        matches!(self, Value::Int(_) | Value::Real(_))
    }

    /// The kind of value in words, for error messages: "an integer", "an aggregate".
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Int(_) => "an integer",
            Value::Real(_) => "a real",
            Value::Str(_) => "a string",
            Value::Agg(_) => "an aggregate",
            Value::Subr(_) | Value::Builtin(_) | Value::Host(_) => "a subroutine",
            Value::Monitor(_) => "a monitor",
            Value::Force(_) => "a force control",
            Value::Table(_) => "a triangle table",
        }
    }

    /// The type name and, for short values, the value itself: "a string 'ABC'".
    pub fn describe(&self) -> String {
        // Only the start is shown, so only the start is written (the value may stand for
        // millions of elements).
        let mut shown = String::new();
        self.write_repr(&mut shown, 64);
        if shown.chars().count() <= 40 {
            format!("{} {}", self.type_name(), shown)
        } else {
            let cut: String = shown.chars().take(37).collect();
            format!("{} {}...", self.type_name(), cut)
        }
    }

    /// The shape: `<3>` for three elements, `<2, 3>` for two rows of three, `scalar` for a
    /// number or string. Ragged aggregates show the outer length and `?`.
    pub fn shape(&self) -> String {
        let mut dims = Vec::new();
        let mut current = self;
        while let Value::Agg(agg) = current {
            dims.push(agg.items.len().to_string());
            let Some(first) = agg.items.first() else {
                break;
            };
            let first_len = first.as_agg().map(|items| items.len());
            if agg.items.iter().any(|item| item.as_agg().map(|items| items.len()) != first_len) {
                if first_len.is_some() {
                    dims.push("?".to_string());
                }
                break;
            }
            current = first;
        }
        if dims.is_empty() { "scalar".to_string() } else { format!("<{}>", dims.join(", ")) }
    }

    /// Structural equality as AML's `=` sees it: numbers compare by value whatever their
    /// type, aggregates element by element, subroutines and monitors by identity.
    pub fn aml_eq(&self, other: &Value) -> bool {
        match (self, other) {
            (Value::Int(a), Value::Int(b)) => a == b,
            (a, b) if a.is_number() && b.is_number() => a.as_f64() == b.as_f64(),
            (Value::Str(a), Value::Str(b)) => a == b,
            // The same storage is equal (AML has no NaN), however much it stands for; a walk
            // that a stop cuts short answers no, and the stop acts at the next statement.
            (Value::Agg(a), Value::Agg(b)) => {
                Arc::ptr_eq(a, b)
                    || (a.items.len() == b.items.len()
                        && crate::eval::watch::work(a.items.len() as u64).is_ok()
                        && a.items.iter().zip(b.items.iter()).all(|(x, y)| x.aml_eq(y)))
            }
            (Value::Subr(a), Value::Subr(b)) => Arc::ptr_eq(a, b),
            (Value::Builtin(a), Value::Builtin(b)) => a == b,
            (Value::Host(a), Value::Host(b)) => Arc::ptr_eq(&a.body, &b.body),
            (Value::Monitor(a), Value::Monitor(b)) => a.same(b),
            (Value::Force(a), Value::Force(b)) => a == b,
            (Value::Table(a), Value::Table(b)) => Arc::ptr_eq(a, b) || a == b,
            _ => false,
        }
    }

    /// The value as AML would write it: strings quoted, aggregates in `<...>`.
    pub fn repr(&self) -> String {
        let mut out = String::new();
        self.write_repr(&mut out, usize::MAX);
        out
    }

    /// The value as `DISPLAY` prints it: like [`Value::repr`], but a top-level string is
    /// printed as its text.
    pub fn display_text(&self) -> String {
        match self {
            Value::Str(text) => text.to_string(),
            Value::Table(table) => table.text(),
            other => other.repr(),
        }
    }

    /// Writes the value as [`Value::repr`] does, stopping once `out` holds more than `cap`
    /// bytes.
    fn write_repr(&self, out: &mut String, cap: usize) {
        if out.len() > cap {
            return;
        }
        match self {
            Value::Int(value) => {
                let _ = write!(out, "{value}");
            }
            Value::Real(value) => out.push_str(&format_real(*value)),
            Value::Str(text) => {
                out.push('\'');
                out.push_str(&text.replace('\'', "''"));
                out.push('\'');
            }
            Value::Agg(agg) => {
                // A stop (Ctrl-C, the time limit) cuts a long text short; whoever asked for
                // it reports the stop.
                if crate::eval::watch::work(agg.items.len() as u64).is_err() {
                    out.push_str("<...>");
                    return;
                }
                out.push('<');
                for (idx, item) in agg.items.iter().enumerate() {
                    if idx > 0 {
                        out.push_str(", ");
                    }
                    item.write_repr(out, cap);
                    if out.len() > cap {
                        return;
                    }
                }
                out.push('>');
            }
            Value::Subr(subr) => {
                out.push('$');
                out.push_str(&subr.name);
            }
            Value::Builtin(id) => {
                out.push('$');
                out.push_str(id.name());
            }
            Value::Host(host) => {
                out.push('$');
                out.push_str(&host.name);
            }
            Value::Monitor(monitor) => out.push_str(&monitor.describe()),
            Value::Force(force) => out.push_str(&force.describe()),
            Value::Table(table) => out.push_str(&table.describe()),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.repr())
    }
}

impl From<i64> for Value {
    fn from(value: i64) -> Value {
        Value::Int(value)
    }
}

impl From<f64> for Value {
    fn from(value: f64) -> Value {
        Value::Real(value)
    }
}

/// Formats a real "without needless digits": twelve significant digits at most, trailing
/// zeros removed, always with a decimal point or exponent so it reads as a real
/// (`2.0`, `0.3`, `1.5E20`). Negative zero prints as `0.0`. It never shows a digit the value
/// does not have: a number whose integer part needs more than twelve digits is written
/// positionally only when those twelve say it exactly (`100000000000000.0`), else in
/// exponent form (`1.23456789012E14`, not `123456789012000.0`).
pub fn format_real(value: f64) -> String {
    if value == 0.0 {
        return "0.0".to_string();
    }
    if !value.is_finite() {
        return if value.is_nan() {
            "NAN".to_string()
        } else if value > 0.0 {
            "INF".to_string()
        } else {
            "-INF".to_string()
        };
    }
    // Scientific form with 12 significant digits, then decide how to show it.
    let sci = format!("{value:.11e}");
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let negative = mantissa.starts_with('-');
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    let digits = digits.trim_end_matches('0');
    let digits = if digits.is_empty() { "0" } else { digits };
    let sign = if negative { "-" } else { "" };
    let point = exponent + 1; // digits before the decimal point
    let exact = || format!("{sign}{digits}e{}", exponent + 1 - digits.len() as i32).parse::<f64>() == Ok(value);
    if (-5..15).contains(&exponent) && (point <= 12 || exact()) {
        let text = if point <= 0 {
            format!("0.{}{}", "0".repeat((-point) as usize), digits)
        } else if point as usize >= digits.len() {
            format!("{}{}.0", digits, "0".repeat(point as usize - digits.len()))
        } else {
            format!("{}.{}", &digits[..point as usize], &digits[point as usize..])
        };
        format!("{sign}{text}")
    } else {
        let (first, rest) = digits.split_at(1);
        let rest = if rest.is_empty() { "0" } else { rest };
        format!("{sign}{first}.{rest}E{exponent}")
    }
}

// A value is two words (every variant holds at most one), which keeps the evaluator's
// results and frame slots small.
const _: () = assert!(std::mem::size_of::<Value>() == 16);
const _: () = assert!(std::mem::size_of::<Option<Value>>() == 16);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_print_without_needless_digits() {
        assert_eq!(format_real(2.0), "2.0");
        assert_eq!(format_real(0.1 + 0.2), "0.3");
        assert_eq!(format_real(-0.0), "0.0");
        assert_eq!(format_real(1.5e20), "1.5E20");
        assert_eq!(format_real(1.25e-7), "1.25E-7");
        assert_eq!(format_real(-35.5), "-35.5");
        assert_eq!(format_real(0.000125), "0.000125");
        assert_eq!(format_real(123456789012345.0), "1.23456789012E14");
        assert_eq!(format_real(-123456789012345.0), "-1.23456789012E14");
        assert_eq!(format_real(1e14), "100000000000000.0");
        assert_eq!(format_real(123456789012.0), "123456789012.0");
        assert_eq!(format_real(1234567890123.0), "1.23456789012E12");
    }

    #[test]
    fn shapes_name_their_dimensions() {
        let row = Value::reals([1.0, 2.0, 3.0]);
        let matrix = Value::agg(vec![row.clone(), row.clone()]).unwrap_or(Value::Int(0));
        assert_eq!(row.shape(), "<3>");
        assert_eq!(matrix.shape(), "<2, 3>");
        assert_eq!(Value::Int(1).shape(), "scalar");
    }
}
