//! Running a subroutine's register code (`lower.rs`) in its frame on the value stack.
//!
//! The frame's registers are `stack[base..base + n_regs]`: the slots the tree-walker uses,
//! then the temporaries. A call of a user subroutine pushes its arguments above them, one
//! by one as they are computed, and enters it as every call does (`Interpreter::enter`: depth, stop flag and step budget,
//! the frame's record, the call stack of an error). Errors are the tree-walker's, raised with
//! the same messages at the same spans.

use super::exec::{Exc, Flow, R};
use super::ir::ExprKind;
use super::lower::{Code, Op, Operand};
use super::{GlobalKind, Interpreter};
use crate::builtins;
use crate::diagnostics::{ErrorKind, Location};
use crate::source::Span;
use crate::syntax::ast::BinOp;
use crate::value::Value;

impl Interpreter {
    /// Runs `code` in the frame that starts at `self.base` (its slots set up).
    pub(super) fn run_code(&mut self, code: &Code) -> R<Flow> {
        let mut pc = 0;
        while let Some(op) = code.ops.get(pc) {
            let at = pc;
            pc += 1;
            match self.step(code, op, &mut pc) {
                Ok(None) => {}
                Ok(Some(flow)) => return Ok(flow),
                Err(exc) => pc = self.recover(code, at, exc)?,
            }
        }
        Ok(Flow::Next)
    }

    /// After the operation at `at` failed with `exc`: where the code goes on, as a block of
    /// the tree-walker would (`Interpreter::statement_failed`): its statement again, or the
    /// one after it, or the error unwinds. The arguments a failed call had pushed go.
    #[cold]
    #[inline(never)]
    fn recover(&mut self, code: &Code, at: usize, exc: Box<Exc>) -> R<usize> {
        // The innermost statement of a block around the operation.
        let Some(&(start, end)) = code
            .statements
            .iter()
            .filter(|(start, end)| (*start as usize..*end as usize).contains(&at))
            .min_by_key(|(start, end)| end - start)
        else {
            return Err(exc);
        };
        let resume = self.statement_failed(exc)?;
        self.stack.truncate(self.base + code.n_regs as usize);
        Ok(match resume {
            super::Resume::Retry => start as usize,
            _ => end as usize,
        })
    }

    /// Runs one operation; `Some(flow)` when the code is over.
    #[inline(always)]
    fn step(&mut self, code: &Code, op: &Op, pc: &mut usize) -> R<Option<Flow>> {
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
                Flow::Return => return Ok(Some(Flow::Return)),
                Flow::Branch(label) => {
                    let target = code.chains[*chain as usize]
                        .iter()
                        .find_map(|&block| code.labels[block as usize].iter().find(|(l, _)| *l == label));
                    match target {
                        Some(&(_, target)) => *pc = target as usize,
                        None => return Ok(Some(Flow::Branch(label))),
                    }
                }
            },
            Op::Store { place, src, span } => {
                let value = self.operand(code, *src)?;
                match place {
                    super::ir::Place::Local(slot) => self.set(*slot, value),
                    _ => self.store(*place, value, *span)?,
                }
            }
            Op::CallCheck { id, n_args, call, dst, skip, span } => {
                let global = &self.globals[*id as usize];
                if let (GlobalKind::Subr, Some(Value::Subr(subr))) = (global.kind, &global.value) {
                    self.check_arity(subr, *n_args as usize, *span)?;
                    return Ok(None);
                }
                // Anything but a user subroutine: the call as the tree-walker makes it.
                let ExprKind::CallGlobal(_, args) = &code.exprs[*call as usize].kind else { return Ok(None) };
                let result = self.call_global(*id, args, *span)?;
                if let Some(dst) = dst {
                    let value = result.ok_or_else(|| self.no_value(*id, *span))?;
                    self.set(*dst, value);
                }
                *pc = *skip as usize;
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
            Op::Push(operand) => {
                let value = self.operand(code, *operand)?;
                self.stack.push(Some(value));
            }
            Op::PushBinary { op, a, b, span } => {
                let value = self.binary(code, *op, *a, *b, *span)?;
                self.stack.push(Some(value));
            }
            Op::Call { id, n_args, dst, span } => {
                // The arguments are pushed (an error before the call leaves them to the
                // frame's end, which truncates the stack to its base).
                let n_args = *n_args as usize;
                let base = self.stack.len() - n_args;
                let global = &self.globals[*id as usize];
                let result = match (global.kind, &global.value) {
                    (GlobalKind::Subr, Some(Value::Subr(subr))) => {
                        let subr = subr.clone();
                        // Checked again: the callee may have been redefined with another
                        // arity since the call was compiled without a `CallCheck`.
                        match self.check_arity(&subr, n_args, *span) {
                            Ok(()) => self.enter(&subr, base, n_args, *span),
                            Err(exc) => {
                                self.stack.truncate(base);
                                Err(exc)
                            }
                        }
                    }
                    // Rebound while its arguments ran: called as a value.
                    (_, Some(callee)) => {
                        let callee = callee.clone();
                        let args = self.stack.drain(base..).flatten().collect();
                        self.call_value(&callee, args, *span)
                    }
                    (_, None) => {
                        self.stack.truncate(base);
                        Err(self.unknown(*id, *span))
                    }
                }?;
                if let Some(dst) = dst {
                    let value = result.ok_or_else(|| self.no_value(*id, *span))?;
                    self.set(*dst, value);
                }
            }
            Op::Jump(target) => *pc = *target as usize,
            Op::JumpIfCompare { op, a, b, when, target, span } => {
                let truth = match (self.peek_operand(code, *a), self.peek_operand(code, *b)) {
                    (Some(Value::Int(x)), Some(Value::Int(y))) => match builtins::arith::fast_int(*op, *x, *y) {
                        Some(Value::Int(truth)) => Some(truth != 0),
                        _ => None,
                    },
                    (Some(x), Some(y)) => match builtins::arith::fast_scalar(*op, x, y) {
                        Some(Value::Int(truth)) => Some(truth != 0),
                        _ => None,
                    },
                    _ => None,
                };
                let truth = match truth {
                    Some(truth) => truth,
                    None => {
                        let value = self.binary(code, *op, *a, *b, *span)?;
                        self.truthy(&value, *span)?
                    }
                };
                if truth == *when {
                    *pc = *target as usize;
                }
            }
            Op::JumpIf { cond, when, target, span } => {
                let value = self.operand(code, *cond)?;
                if self.truthy(&value, *span)? == *when {
                    *pc = *target as usize;
                }
            }
            Op::Tick(span) => self.tick(*span)?,
            Op::BranchOut { label, span } => {
                self.tick(*span)?;
                return Ok(Some(Flow::Branch(*label)));
            }
            Op::ReturnBinary { op, a, b, span } => {
                self.returned = Some(self.binary(code, *op, *a, *b, *span)?);
                return Ok(Some(Flow::Return));
            }
            Op::Return(value) => {
                self.returned = match value {
                    Some(value) => Some(self.operand(code, *value)?),
                    None => None,
                };
                return Ok(Some(Flow::Return));
            }
        }
        Ok(None)
    }

    #[inline(always)]
    fn set(&mut self, register: u32, value: Value) {
        self.stack[self.base + register as usize] = Some(value);
    }

    /// An operand's value: a local's copied, a temporary's taken.
    #[inline(always)]
    fn operand(&mut self, code: &Code, operand: Operand) -> R<Value> {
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
        }
    }

    /// An operand's value where it stands, if it has one.
    #[inline(always)]
    fn peek_operand<'a>(&'a self, code: &'a Code, operand: Operand) -> Option<&'a Value> {
        match operand {
            Operand::Local(slot, _) | Operand::Temp(slot) => self.stack[self.base + slot as usize].as_ref(),
            Operand::Const(index) => Some(&code.consts[index as usize]),
        }
    }

    /// `a op b` as `eval_binary` computes it: numbers where they stand, else in general.
    #[inline(always)]
    fn binary(&mut self, code: &Code, op: BinOp, a: Operand, b: Operand, span: Span) -> R<Value> {
        // Integers first (a loop's counter, a recursion's argument); their temporaries need
        // no clearing.
        if let (Some(Value::Int(x)), Some(Value::Int(y))) = (self.peek_operand(code, a), self.peek_operand(code, b))
            && let Some(value) = builtins::arith::fast_int(op, *x, *y)
        {
            return Ok(value);
        }
        if let (Some(x), Some(y)) = (self.peek_operand(code, a), self.peek_operand(code, b))
            && let Some(value) = builtins::arith::fast_scalar(op, x, y)
        {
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
    fn unset(&self, slot: u32, span: Span) -> Box<Exc> {
        self.fail(span, ErrorKind::Name, format!("{} has no value yet", self.slot_name(slot)))
    }
}
