//! Registers: a frame's values on the value stack, read and written where they stand, and
//! the operands of an operation.

use crate::builtins;
use crate::builtins::arith::int_op;
use crate::diagnostics::ErrorKind;
use crate::eval::Interpreter;
use crate::eval::exec::{Exc, R};
use crate::eval::lower::{Code, Operand};
use crate::source::Span;
use crate::syntax::ast::BinOp;
use crate::value::Value;

impl Interpreter {
    /// Pushes `Value::Int(z)` at the top (over a number left there, or onto the end).
    #[inline(always)]
    pub(super) fn push_int(&mut self, z: i64) {
        let at = self.top;
        self.top += 1;
        match self.stack.get_mut(at) {
            Some(register) => match register {
                Some(Value::Int(x)) => *x = z,
                register => *register = Some(Value::Int(z)),
            },
            None => self.stack.push(Some(Value::Int(z))),
        }
    }

    /// Pushes a value at the top (as `push_int`).
    #[inline(always)]
    pub(super) fn put(&mut self, value: Option<Value>) {
        let at = self.top;
        self.top += 1;
        match self.stack.get_mut(at) {
            Some(register) => *register = value,
            None => self.stack.push(value),
        }
    }

    /// `set(register, Value::Int(z))`, in place over an integer (no call to drop it).
    #[inline(always)]
    pub(super) fn set_int(&mut self, register: u32, z: i64) {
        match &mut self.stack[self.base + register as usize] {
            Some(Value::Int(x)) => *x = z,
            register => *register = Some(Value::Int(z)),
        }
    }

    #[inline(always)]
    pub(super) fn set(&mut self, register: u32, value: Value) {
        self.stack[self.base + register as usize] = Some(value);
    }

    /// An operand's value: a local's copied, a temporary's taken.
    #[inline(always)]
    pub(super) fn operand(&mut self, code: &Code, operand: Operand) -> R<Value> {
        match operand {
            Operand::Local(slot, span) => match &self.stack[self.base + slot as usize] {
                Some(value) => Ok(value.clone()),
                None => Err(self.unset(slot, span)),
            },
            Operand::Temp(register) => match self.stack[self.base + register as usize].take() {
                Some(value) => Ok(value),
                None => Err(self.fail(Span::default(), ErrorKind::Value, "internal error: a temporary read twice")),
            },
            Operand::Const(index) => Ok(code.consts[index as usize].clone()),
            Operand::Int(x) => Ok(Value::Int(x)),
        }
    }

    /// An operand's value if it is an integer.
    #[inline(always)]
    pub(super) fn int_of(&self, operand: Operand) -> Option<i64> {
        match operand {
            Operand::Local(slot, _) | Operand::Temp(slot) => match self.stack.get(self.base + slot as usize) {
                Some(Some(Value::Int(x))) => Some(*x),
                _ => None,
            },
            Operand::Int(x) => Some(x),
            Operand::Const(_) => None,
        }
    }

    /// Both operands' values, when they are integers.
    #[inline(always)]
    pub(super) fn int_pair(&self, a: Operand, b: Operand) -> Option<(i64, i64)> {
        Some((self.int_of(a)?, self.int_of(b)?))
    }

    /// `f` of both operands' values where they stand (an integer constant made on the
    /// spot), if they have values.
    #[inline(always)]
    pub(super) fn with_pair<T>(
        &self,
        code: &Code,
        a: Operand,
        b: Operand,
        f: impl FnOnce(&Value, &Value) -> Option<T>,
    ) -> Option<T> {
        let (int_a, int_b);
        let x = match a {
            Operand::Int(x) => {
                int_a = Value::Int(x);
                &int_a
            }
            _ => self.peek_operand(code, a)?,
        };
        let y = match b {
            Operand::Int(y) => {
                int_b = Value::Int(y);
                &int_b
            }
            _ => self.peek_operand(code, b)?,
        };
        f(x, y)
    }

    /// A register's or a non-integer constant's value where it stands, if it has one.
    #[inline(always)]
    pub(super) fn peek_operand<'a>(&'a self, code: &'a Code, operand: Operand) -> Option<&'a Value> {
        match operand {
            Operand::Local(slot, _) | Operand::Temp(slot) => self.stack[self.base + slot as usize].as_ref(),
            Operand::Const(index) => Some(&code.consts[index as usize]),
            Operand::Int(_) => None,
        }
    }

    /// `a op b` as `eval_binary` computes it: numbers where they stand, else in general.
    #[inline(always)]
    pub(super) fn binary(&mut self, code: &Code, op: BinOp, a: Operand, b: Operand, span: Span) -> R<Value> {
        // Integers first (a loop's counter, a recursion's argument); their temporaries need
        // no clearing.
        if let Some((x, y)) = self.int_pair(a, b)
            && let Some(z) = int_op(op, x, y)
        {
            return Ok(Value::Int(z));
        }
        if let Some(value) = self.with_pair(code, a, b, |x, y| builtins::arith::fast_scalar(op, x, y)) {
            if let Operand::Temp(register) = a {
                self.stack[self.base + register as usize] = None;
            }
            if let Operand::Temp(register) = b {
                self.stack[self.base + register as usize] = None;
            }
            return Ok(value);
        }
        let x = self.operand(code, a)?;
        let y = self.operand(code, b)?;
        builtins::arith::binary(op, x, y, &self.limits).map_err(|e| e.at(self.location(span)).into())
    }

    #[cold]
    #[inline(never)]
    pub(super) fn unset(&self, slot: u32, span: Span) -> Box<Exc> {
        self.fail(span, ErrorKind::Name, format!("{} has no value yet", self.slot_name(slot)))
    }
}
