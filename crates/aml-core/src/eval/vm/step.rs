//! The operations the loop does not run in line (`Interpreter::step`), and a `FOR` loop's
//! passes.

use super::Control;
use crate::builtins;
use crate::diagnostics::{ErrorKind, Location};
use crate::eval::exec::{Exc, Flow, R};
use crate::eval::ir::{ExprKind, Place};
use crate::eval::lower::{Code, LOOP_REGISTERS, Op};
use crate::eval::{GlobalKind, Interpreter};
use crate::source::Span;
use crate::value::Value;

impl Interpreter {
    /// Runs one operation the loop does not run itself (out of line, so the loop's own
    /// operations keep their values in registers).
    #[inline(never)]
    pub(super) fn step(&mut self, code: &Code, op: &Op) -> R<Control> {
        match op {
            Op::Binary { op, dst, a, b, span } => {
                let value = self.binary(code, *op, *a, *b, *span)?;
                self.set(*dst, value);
            }
            Op::Load { dst, src } => {
                let value = self.operand(code, *src)?;
                self.set(*dst, value);
            }
            Op::Eval { dst, expr } => {
                let value = self.eval(&code.exprs[*expr as usize])?;
                self.set(*dst, value);
            }
            Op::EvalStmt { expr } => {
                self.eval_opt(&code.exprs[*expr as usize])?;
            }
            Op::Exec { stmt, chain } => match self.exec_stmt(&code.stmts[*stmt as usize])? {
                Flow::Next => {}
                Flow::Return => return Ok(Control::Leave(Flow::Return)),
                Flow::Branch(label) => {
                    let target = code.chains[*chain as usize]
                        .iter()
                        .find_map(|&block| code.labels[block as usize].iter().find(|(l, _)| *l == label));
                    match target {
                        Some(&(_, target)) => return Ok(Control::Jump(target as usize)),
                        None => return Ok(Control::Leave(Flow::Branch(label))),
                    }
                }
            },
            Op::Store { place, src, span } => {
                let value = self.operand(code, *src)?;
                match place {
                    Place::Local(slot) => self.set(*slot, value),
                    _ => self.store(*place, value, *span)?,
                }
            }
            Op::CallCheck { id, n_args, call, dst, skip, span } => {
                let global = &self.globals[*id as usize];
                if let (GlobalKind::Subr, Some(Value::Subr(subr))) = (global.kind, &global.value) {
                    self.check_arity(subr, *n_args as usize, *span)?;
                    return Ok(Control::Next);
                }
                // Anything but a user subroutine: the call as the tree-walker makes it.
                let ExprKind::CallGlobal(_, args) = &code.exprs[*call as usize].kind else { return Ok(Control::Next) };
                let result = self.call_global(*id, args, *span)?;
                if let Some(dst) = dst {
                    let value = result.ok_or_else(|| self.no_value(*id, *span))?;
                    self.set(*dst, value);
                }
                return Ok(Control::Jump(*skip as usize));
            }
            Op::UpdateLocal { slot, op, rhs, span, stmt } => {
                if self.stack[self.base + *slot as usize].is_some() {
                    let b = self.operand(code, *rhs)?;
                    let file = self.file;
                    if let Some(target) = self.stack[self.base + *slot as usize].as_mut() {
                        builtins::arith::update(*op, target, &b)
                            .map_err(|e| Box::<Exc>::from(e.at(Location { file, span: *span })))?;
                    }
                } else {
                    // No value yet: the general path, and its error.
                    self.exec_stmt(&code.stmts[*stmt as usize])?;
                }
            }
            Op::UpdateCheck { slot, stmt, skip } => {
                if self.stack[self.base + *slot as usize].is_none() {
                    self.exec_stmt(&code.stmts[*stmt as usize])?;
                    return Ok(Control::Jump(*skip as usize));
                }
            }
            Op::Push(operand) => {
                let value = self.operand(code, *operand)?;
                self.stack.push(Some(value));
            }
            Op::PushBinary { op, a, b, span } => {
                let value = self.binary(code, *op, *a, *b, *span)?;
                self.stack.push(Some(value));
            }
            Op::Jump(target) => return Ok(Control::Jump(*target as usize)),
            Op::JumpIfCompare { op, a, b, when, target, span, .. } => {
                // (Integers were tried by the loop.) Other numbers where they stand.
                let truth = self.with_pair(code, *a, *b, |x, y| match builtins::arith::fast_scalar(*op, x, y) {
                    Some(Value::Int(truth)) => Some(truth != 0),
                    _ => None,
                });
                let truth = match truth {
                    Some(truth) => truth,
                    None => {
                        let value = self.binary(code, *op, *a, *b, *span)?;
                        self.truthy(&value, *span)?
                    }
                };
                if truth == *when {
                    return Ok(Control::Jump(*target as usize));
                }
            }
            Op::ForPrep { first, last, step, spans, var, state, exit, span } => {
                let values = [
                    self.operand(code, *first)?,
                    self.operand(code, *last)?,
                    match step {
                        Some(step) => self.operand(code, *step)?,
                        None => Value::Int(1),
                    },
                ];
                for (value, at) in values.iter().zip(spans) {
                    if !value.is_number() {
                        let message = format!("FOR needs numbers, found {}", value.describe());
                        return Err(self.fail(*at, ErrorKind::Type, message));
                    }
                }
                if values[2].as_f64() == Some(0.0) {
                    return Err(self.fail(*span, ErrorKind::Value, "the step of a FOR loop cannot be 0"));
                }
                let [first, last, step] = match values {
                    ints @ [Value::Int(_), Value::Int(_), Value::Int(_)] => ints,
                    reals => reals.map(|value| Value::Real(value.as_f64().unwrap_or(0.0))),
                };
                // A real loop's first value as every later one, computed from the count (so
                // a first of -0.0 is 0.0 there too, as the tree-walker has it).
                let current = match (&first, &step) {
                    (Value::Real(first), Value::Real(step)) => Value::Real(first + 0.0 * step),
                    _ => first.clone(),
                };
                for (at, value) in [first, last, step, Value::Int(0)].into_iter().enumerate() {
                    self.set(*state + at as u32, value);
                }
                if !self.pass(*state, current, *var, *span)? {
                    return Ok(Control::Jump(*exit as usize));
                }
            }
            Op::ForNext { var, state, body, span } => {
                if let Some(current) = self.next_pass(*state)
                    && self.pass(*state, current, *var, *span)?
                {
                    return Ok(Control::Jump(*body as usize));
                }
            }
            Op::JumpIf { cond, when, target, span } => {
                let value = self.operand(code, *cond)?;
                if self.truthy(&value, *span)? == *when {
                    return Ok(Control::Jump(*target as usize));
                }
            }
            Op::Tick(span) => self.tick(*span)?,
            Op::BranchOut { label, span } => {
                self.tick(*span)?;
                return Ok(Control::Leave(Flow::Branch(*label)));
            }
            Op::Call(_)
            | Op::CallBinary { .. }
            | Op::Return(_)
            | Op::ReturnBinary { .. }
            | Op::JumpCompareRI { .. }
            | Op::JumpCompareRR { .. }
            | Op::ReturnIfRI { .. }
            | Op::CallRI { .. }
            | Op::ReturnR { .. }
            | Op::ReturnRR { .. }
            | Op::ReturnRI { .. }
            | Op::BinaryRI { .. }
            | Op::UpdateLocalRR { .. }
            | Op::UpdateLocalRI { .. } => {
                unreachable!("run by the loop")
            }
        }
        Ok(Control::Next)
    }

    /// A `FOR` loop's pass with the variable at `current`, if it has one to make (as
    /// `Interpreter::exec_for` decides): its tick, the variable stored, its value kept in
    /// the loop's state (registers from `state`: current or first, last, step, count).
    pub(super) fn pass(&mut self, state: u32, current: Value, var: Place, span: Span) -> R<bool> {
        let register = |at: u32| self.stack.get(self.base + (state + at) as usize).and_then(Option::as_ref);
        let more = match (&current, register(1), register(2)) {
            (Value::Int(current), Some(Value::Int(last)), Some(Value::Int(step))) => {
                (*step > 0 && current <= last) || (*step < 0 && current >= last)
            }
            (Value::Real(current), Some(Value::Real(last)), Some(Value::Real(step))) => {
                (*step > 0.0 && current <= last) || (*step < 0.0 && current >= last)
            }
            _ => false,
        };
        if !more {
            return Ok(false);
        }
        self.tick(span)?;
        if let Value::Int(_) = current {
            self.set(state, current.clone());
        }
        match var {
            Place::Local(slot) => self.set(slot, current),
            place => self.store(place, current, span)?,
        }
        Ok(true)
    }

    /// A `FOR` loop's state when it goes over integers: the current value, the last, the
    /// step.
    #[inline(always)]
    pub(super) fn int_loop(&self, state: u32) -> Option<(i64, i64, i64)> {
        let at = self.base + state as usize;
        match self.stack.get(at..at + 3)? {
            [Some(Value::Int(current)), Some(Value::Int(last)), Some(Value::Int(step))] => {
                Some((*current, *last, *step))
            }
            _ => None,
        }
    }

    /// The next value of a `FOR` loop's variable: an integer stepped (none past the
    /// largest), or a real computed from the start for the next count, so that rounding does
    /// not accumulate.
    pub(super) fn next_pass(&mut self, state: u32) -> Option<Value> {
        let at = self.base + state as usize;
        match self.stack.get(at..at + LOOP_REGISTERS as usize)? {
            [Some(Value::Int(current)), _, Some(Value::Int(step)), _] => current.checked_add(*step).map(Value::Int),
            [Some(Value::Real(first)), _, Some(Value::Real(step)), Some(Value::Int(count))] => {
                let (first, step, count) = (*first, *step, *count + 1);
                self.set(state + 3, Value::Int(count));
                Some(Value::Real(first + count as f64 * step))
            }
            _ => None,
        }
    }
}
