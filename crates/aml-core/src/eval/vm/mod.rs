//! Running a subroutine's register code (`lower.rs`) in its frame on the value stack.
//!
//! The frame's registers are `stack[base..base + n_regs]`: the slots the tree-walker uses,
//! each `FOR` loop's state, then the temporaries. A call of a user subroutine pushes its
//! arguments at the top, one by one as they are computed, and enters it with the checks
//! every call makes (`Interpreter::enter`: arity, depth, stop flag and step budget); a
//! callee with register code runs in the same loop, anything else through `enter` or as a
//! value. What a call needs to know to go on is four words kept by the loop (`Ret`,
//! `frames.rs`), and what its call site found its global bound to is kept in the operation
//! for as long as the bindings stay (`lower::CallCache`). While the loop runs, the stack's
//! length may be past its top (`Interpreter::top`): numbers a frame left, written over by
//! the next call; before anything else may look at the stack or the frames (an operation
//! run out of line by `step.rs`, a call made by `enter`, an error), the stack is cut to the
//! top and the loop's frames are made into `Interpreter::frames`. Errors are the
//! tree-walker's, raised with the same messages at the same spans, with the same call
//! stacks.

mod frames;
mod registers;
mod step;

pub(crate) use frames::Ret;

use super::exec::{Exc, Flow, R};
use super::ir::{GlobalId, Place};
use super::lower::{CallSite, Code, Op, Operand};
use super::{GlobalKind, Interpreter, UserSubr};
use crate::builtins::arith::int_op;
use crate::diagnostics::ErrorKind;
use crate::source::{FileId, Span};
use crate::syntax::ast::BinOp;
use crate::value::Value;
use frames::call_site;
use std::sync::Arc;

/// A snapshot of `Interpreter::defs`, which the loop borrows code from.
type Defs = Arc<Vec<Arc<UserSubr>>>;

/// Definition `def`: from the snapshot, or the loop's first subroutine before there is one
/// (it is the only one running then).
#[inline(always)]
fn subr_of<'a>(defs: Option<&'a Vec<Arc<UserSubr>>>, entry: &'a UserSubr, def: u32) -> &'a UserSubr {
    match defs {
        Some(defs) => &defs[def as usize],
        None => entry,
    }
}

/// The code of definition `def`, whose file the running frame's becomes.
#[inline(always)]
fn code_of<'a>(defs: &'a Option<Defs>, entry: &'a UserSubr, def: u32, file: &mut FileId) -> &'a Code {
    let subr = subr_of(defs.as_deref(), entry, def);
    *file = subr.file;
    &subr.code
}

/// What an operation leaves the loop to do.
enum Next<'a> {
    /// Make this call, its arguments on the stack.
    Call(&'a CallSite),
    /// The frame returns this value.
    Return(Option<Value>),
    /// Run the next operation.
    Go,
    /// Go on at this operation.
    Jump(usize),
    /// The frame's code is over (`Control::Leave`).
    Leave(Flow),
    Fail(Box<Exc>),
}

/// What an operation run by `step` tells the loop.
pub(super) enum Control {
    Next,
    /// Go on at this operation of the frame's code.
    Jump(usize),
    /// The frame's code is over: a `RETURN` (its value in `Interpreter::returned`), or a
    /// `BRANCH` out of it.
    Leave(Flow),
}
impl Interpreter {
    /// Runs `entry`'s register code in the frame that starts at `self.base` (its slots set
    /// up). A call of a user subroutine from it runs in the same loop: its `Ret` (above the
    /// length `rets` had when the loop began) keeps where the caller goes on, and the code
    /// is borrowed from a snapshot of the definitions (they are only ever added to), so
    /// register code calling register code grows no native stack and counts no
    /// references. The definition running now is `Interpreter::running` (the loop's
    /// caller's, when it is register code too, is back when the loop ends).
    pub(super) fn run_code(&mut self, entry: &UserSubr) -> R<Flow> {
        let outer = self.running;
        self.running = entry.def_id;
        let ran = self.run_loop(entry);
        self.running = outer;
        ran
    }

    /// The loop of `run_code` (apart, so that the definition running is restored on every
    /// way out of it).
    #[inline(never)]
    fn run_loop(&mut self, entry: &UserSubr) -> R<Flow> {
        let floor = self.rets.len();
        self.top = self.stack.len();
        // Taken at the first call (a body that calls nothing counts no reference).
        let mut defs: Option<Defs> = None;
        let mut code: &Code = &entry.code;
        let mut pc = 0;
        'run: loop {
            let exc: Box<Exc> = 'fail: {
                // What the operation leaves to the loop: a call to make, or the frame's
                // value to return (at the end of the code, none). A specialised form whose
                // operands do not suit it goes round again as its general one.
                let next = 'next: {
                    let Some(mut op) = code.ops.get(pc) else { break 'next Next::Leave(Flow::Next) };
                    pc += 1;
                    'op: loop {
                        break 'op match op {
                            Op::JumpCompareRI { register, arc, target, general } => {
                                if let Some(Some(Value::Int(x))) = self.stack.get(self.base + *register as usize) {
                                    if arc.holds(*x) {
                                        pc = *target as usize;
                                    }
                                    continue 'run;
                                }
                                op = general;
                                continue 'op;
                            }
                            Op::ReturnIfRI { register, arc, target, value, general } => {
                                if let Some(Some(Value::Int(x))) = self.stack.get(self.base + *register as usize) {
                                    if arc.holds(*x) {
                                        pc = *target as usize;
                                    } else if let Some(Some(Value::Int(z))) =
                                        self.stack.get(self.base + *value as usize)
                                    {
                                        let z = *z;
                                        if self.rets.len() <= floor {
                                            return Ok(self.return_from_loop(z));
                                        }
                                        (self.running, pc) = self.return_int(z, code.n_locals);
                                        code = code_of(&defs, entry, self.running, &mut self.file);
                                    }
                                    continue 'run;
                                }
                                op = general;
                                continue 'op;
                            }
                            Op::JumpCompareRR { a, b, orders, target, general } => {
                                if let (Some(Some(Value::Int(x))), Some(Some(Value::Int(y)))) =
                                    (self.stack.get(self.base + *a as usize), self.stack.get(self.base + *b as usize))
                                {
                                    if orders & (1 << (x.cmp(y) as i8 + 1)) != 0 {
                                        pc = *target as usize;
                                    }
                                    continue 'run;
                                }
                                op = general;
                                continue 'op;
                            }
                            Op::CallRI { site, op: arith, register, imm, general } => {
                                if let Some(Some(Value::Int(x))) = self.stack.get(self.base + *register as usize)
                                    && let Some(z) = arith.apply(*x, *imm)
                                {
                                    self.push_int(z);
                                    Next::Call(site)
                                } else {
                                    op = general;
                                    continue 'op;
                                }
                            }
                            // An integer returned where it stands: to a caller in this loop
                            // straight to its register, no value made and moved on the way;
                            // from the loop's first frame, as its value.
                            Op::ReturnR { register, general } => {
                                if let Some(Some(Value::Int(z))) = self.stack.get(self.base + *register as usize) {
                                    let z = *z;
                                    if self.rets.len() <= floor {
                                        return Ok(self.return_from_loop(z));
                                    }
                                    (self.running, pc) = self.return_int(z, code.n_locals);
                                    code = code_of(&defs, entry, self.running, &mut self.file);
                                    continue 'run;
                                }
                                op = general;
                                continue 'op;
                            }
                            Op::ReturnRI { op: arith, register, imm, general } => {
                                if let Some(Some(Value::Int(x))) = self.stack.get(self.base + *register as usize)
                                    && let Some(z) = arith.apply(*x, *imm)
                                {
                                    if self.rets.len() <= floor {
                                        return Ok(self.return_from_loop(z));
                                    }
                                    (self.running, pc) = self.return_int(z, code.n_locals);
                                    code = code_of(&defs, entry, self.running, &mut self.file);
                                    continue 'run;
                                }
                                op = general;
                                continue 'op;
                            }
                            Op::ReturnRR { op: arith, a, b, general } => {
                                if let (Some(Some(Value::Int(x))), Some(Some(Value::Int(y)))) =
                                    (self.stack.get(self.base + *a as usize), self.stack.get(self.base + *b as usize))
                                    && let Some(z) = arith.apply(*x, *y)
                                {
                                    if self.rets.len() <= floor {
                                        return Ok(self.return_from_loop(z));
                                    }
                                    (self.running, pc) = self.return_int(z, code.n_locals);
                                    code = code_of(&defs, entry, self.running, &mut self.file);
                                    continue 'run;
                                }
                                op = general;
                                continue 'op;
                            }
                            Op::BinaryRI { op: arith, dst, register, imm, general } => {
                                if let Some(Some(Value::Int(x))) = self.stack.get(self.base + *register as usize)
                                    && let Some(z) = arith.apply(*x, *imm)
                                {
                                    self.set_int(*dst, z);
                                    continue 'run;
                                }
                                op = general;
                                continue 'op;
                            }
                            // A loop's `S = S + X` and `I = I + 1` on integers, in the variable.
                            Op::UpdateLocalRR { slot, op: arith, rhs, general } => {
                                if let Some(&Some(Value::Int(y))) = self.stack.get(self.base + *rhs as usize)
                                    && let Some(Some(Value::Int(x))) = self.stack.get_mut(self.base + *slot as usize)
                                    && let Some(z) = arith.apply(*x, y)
                                {
                                    *x = z;
                                    continue 'run;
                                }
                                op = general;
                                continue 'op;
                            }
                            Op::UpdateLocalRI { slot, op: arith, imm, general } => {
                                if let Some(Some(Value::Int(x))) = self.stack.get_mut(self.base + *slot as usize)
                                    && let Some(z) = arith.apply(*x, *imm)
                                {
                                    *x = z;
                                    continue 'run;
                                }
                                op = general;
                                continue 'op;
                            }
                            Op::Call(site) => Next::Call(site),
                            Op::CallBinary { site, op, a, b, arg_span } => {
                                if let Some((x, y)) = self.int_pair(*a, *b)
                                    && let Some(z) = int_op(*op, x, y)
                                {
                                    self.push_int(z);
                                } else if let Err(exc) = self.push_binary(code, *op, *a, *b, *arg_span) {
                                    break 'fail exc;
                                }
                                Next::Call(site)
                            }
                            Op::ReturnBinary { op, a, b, span } => {
                                if let Some((x, y)) = self.int_pair(*a, *b)
                                    && let Some(z) = int_op(*op, x, y)
                                {
                                    if self.rets.len() > floor {
                                        (self.running, pc) = self.return_int(z, code.n_locals);
                                        code = code_of(&defs, entry, self.running, &mut self.file);
                                        continue 'run;
                                    }
                                    Next::Return(Some(Value::Int(z)))
                                } else {
                                    match self.binary(code, *op, *a, *b, *span) {
                                        Ok(value) => Next::Return(Some(value)),
                                        Err(exc) => break 'fail exc,
                                    }
                                }
                            }
                            Op::Return(value) => match value {
                                Some(value) => {
                                    if self.rets.len() > floor
                                        && let Some(z) = self.int_of(*value)
                                    {
                                        (self.running, pc) = self.return_int(z, code.n_locals);
                                        code = code_of(&defs, entry, self.running, &mut self.file);
                                        continue 'run;
                                    }
                                    match self.operand(code, *value) {
                                        Ok(value) => Next::Return(Some(value)),
                                        Err(exc) => break 'fail exc,
                                    }
                                }
                                None => Next::Return(None),
                            },
                            // Integers where they stand: no value made and moved to compare them,
                            // or to push their sum.
                            Op::JumpIfCompare { op: bin, a, b, when, orders, target, .. }
                                if let Some((x, y)) = self.int_pair(*a, *b) =>
                            {
                                let jump = if *orders != 0 {
                                    orders & (1 << (x.cmp(&y) as i8 + 1)) != 0
                                } else {
                                    match int_op(*bin, x, y) {
                                        Some(truth) => (truth != 0) == *when,
                                        None => {
                                            self.sync(defs.as_deref(), entry, self.running);
                                            break 'op self.general(code, op);
                                        }
                                    }
                                };
                                if jump {
                                    pc = *target as usize;
                                }
                                continue 'run;
                            }
                            Op::PushBinary { op, a, b, .. }
                                if let Some((x, y)) = self.int_pair(*a, *b)
                                    && let Some(z) = int_op(*op, x, y) =>
                            {
                                self.push_int(z);
                                continue 'run;
                            }
                            Op::Binary { op, dst, a, b, .. }
                                if let Some((x, y)) = self.int_pair(*a, *b)
                                    && let Some(z) = int_op(*op, x, y) =>
                            {
                                self.set_int(*dst, z);
                                continue 'run;
                            }
                            // A loop's `I = I + 1`, `S = S + X` on integers, in place.
                            Op::UpdateLocal { slot, op, rhs, .. }
                                if let Some(Some(Value::Int(x))) = self.stack.get(self.base + *slot as usize)
                                    && let Some(y) = self.int_of(*rhs)
                                    && let Some(z) = int_op(*op, *x, y) =>
                            {
                                self.set_int(*slot, z);
                                continue 'run;
                            }
                            Op::UpdateCheck { slot, .. }
                                if matches!(self.stack.get(self.base + *slot as usize), Some(Some(_))) =>
                            {
                                continue 'run;
                            }
                            // The next pass of a `FOR` over integers into a local.
                            Op::ForNext { var: Place::Local(slot), state, body, span }
                                if let Some((current, last, step)) = self.int_loop(*state) =>
                            {
                                match current.checked_add(step) {
                                    Some(next) if (step > 0 && next <= last) || (step < 0 && next >= last) => {
                                        if let Err(exc) = self.tick(*span) {
                                            break 'fail exc;
                                        }
                                        self.set_int(*state, next);
                                        self.set_int(*slot, next);
                                        pc = *body as usize;
                                    }
                                    _ => {}
                                }
                                continue 'run;
                            }
                            Op::Tick(span) => match self.tick(*span) {
                                Ok(()) => continue 'run,
                                Err(exc) => break 'fail exc,
                            },
                            Op::Jump(target) => {
                                pc = *target as usize;
                                continue 'run;
                            }
                            // Every other operation, and the ones above whose operands do not
                            // suit them, out of line. (Each named, so the dispatch's table
                            // covers every operation and needs no range check.)
                            Op::Load { .. }
                            | Op::Eval { .. }
                            | Op::EvalStmt { .. }
                            | Op::Exec { .. }
                            | Op::Store { .. }
                            | Op::CallCheck { .. }
                            | Op::UpdateLocal { .. }
                            | Op::UpdateCheck { .. }
                            | Op::Push(_)
                            | Op::PushBinary { .. }
                            | Op::JumpIfCompare { .. }
                            | Op::ForPrep { .. }
                            | Op::ForNext { .. }
                            | Op::JumpIf { .. }
                            | Op::BranchOut { .. }
                            | Op::Binary { .. } => {
                                self.sync(defs.as_deref(), entry, self.running);
                                self.general(code, op)
                            }
                        };
                    }
                };
                let site = match next {
                    Next::Call(site) => site,
                    Next::Go => continue 'run,
                    Next::Jump(target) => {
                        pc = target;
                        continue 'run;
                    }
                    Next::Fail(exc) => break 'fail exc,
                    Next::Leave(flow) if self.rets.len() == floor => return Ok(flow),
                    Next::Return(value) if self.rets.len() == floor => {
                        self.returned = value;
                        return Ok(Flow::Return);
                    }
                    // The frame returns to its caller in this loop.
                    left @ (Next::Leave(_) | Next::Return(_)) => {
                        let value = match left {
                            Next::Return(value) => value,
                            Next::Leave(Flow::Return) => self.returned.take(),
                            _ => None,
                        };
                        let missing;
                        (self.running, pc, missing) = self.return_value(value, code.n_locals);
                        code = code_of(&defs, entry, self.running, &mut self.file);
                        if missing {
                            let (id, span) = call_site(code, pc);
                            break 'fail self.no_value(id, span);
                        }
                        continue 'run;
                    }
                };
                let (n_args, span, dst) = (site.n_args as usize, site.span, site.dst);
                let base = self.top - n_args;
                let cached = match &defs {
                    Some(snapshot) => site.cache.get(self.generation).and_then(|def| snapshot.get(def as usize)),
                    None => None,
                };
                let callee: &UserSubr = match cached {
                    Some(callee) => callee,
                    None => {
                        let global = &self.globals[site.id as usize];
                        let (GlobalKind::Subr, Some(Value::Subr(subr)), true) =
                            (global.kind, &global.value, self.register_code && self.observer.is_none())
                        else {
                            self.sync(defs.as_deref(), entry, self.running);
                            let called = self.call_other(site.id, base, n_args, site.dst(), span);
                            self.top = self.stack.len();
                            match called {
                                Ok(()) => continue 'run,
                                Err(exc) => break 'fail exc,
                            }
                        };
                        // Checked again: the callee may have been redefined with another
                        // arity since the call was compiled without a `CallCheck`.
                        if let Err(exc) = self.check_arity(subr, n_args, span) {
                            self.stack.truncate(base);
                            self.top = base;
                            break 'fail exc;
                        }
                        let def = subr.def_id;
                        site.cache.set(self.generation, def);
                        if defs.as_ref().is_none_or(|snapshot| def as usize >= snapshot.len()) {
                            // The first call, or a callee defined since the snapshot was taken.
                            defs = Some(self.defs.clone());
                        }
                        subr_of(defs.as_deref(), entry, def)
                    }
                };
                let def = callee.def_id;
                if let Err(exc) = self.may_enter(callee, span) {
                    self.stack.truncate(base);
                    self.top = base;
                    break 'fail exc;
                }
                self.rets.push(Ret { def, caller: self.running, pc: pc as u32, caller_base: self.base as u32, dst });
                self.base = base;
                self.file = callee.file;
                self.depth += 1;
                // The registers past the top may hold numbers a frame left there (the
                // callee's temporaries are written before they are read).
                let end = base + callee.code.n_regs as usize;
                while self.stack.len() < end {
                    self.stack.push(None);
                }
                self.top = end;
                self.running = def;
                pc = 0;
                code = &callee.code;
                // The callee's slots past its arguments and its loops' state start unset (its
                // parameters come first: past the arguments, they take their defaults).
                let n_locals = callee.code.n_locals as usize;
                if n_args < n_locals {
                    for register in &mut self.stack[base + n_args..base + n_locals] {
                        *register = None;
                    }
                    if n_args < callee.params.len()
                        && let Err(exc) = {
                            self.sync(defs.as_deref(), entry, self.running);
                            let set = self.defaults(callee, n_args);
                            self.top = self.stack.len();
                            set
                        }
                    {
                        // In no statement of the callee.
                        (self.running, pc) = self.unwind(defs.as_deref(), entry, self.running, None, exc, floor)?;
                        self.top = self.stack.len();
                        code = code_of(&defs, entry, self.running, &mut self.file);
                    }
                }
                continue 'run;
            };
            // `exc` happened at the operation before `pc` in the running code.
            (self.running, pc) = self.unwind(defs.as_deref(), entry, self.running, Some(pc - 1), exc, floor)?;
            self.top = self.stack.len();
            code = code_of(&defs, entry, self.running, &mut self.file);
        }
    }

    /// An operation the loop does not run in line (`step`), as what the loop does next.
    #[inline(always)]
    fn general(&mut self, code: &Code, op: &Op) -> Next<'static> {
        let done = self.step(code, op);
        self.top = self.stack.len();
        match done {
            Ok(Control::Next) => Next::Go,
            Ok(Control::Jump(target)) => Next::Jump(target),
            Ok(Control::Leave(flow)) => Next::Leave(flow),
            Err(exc) => Next::Fail(exc),
        }
    }

    /// The loop's first frame returns the integer `z` (its caller, outside the loop, takes
    /// it from `Interpreter::returned`).
    #[inline(always)]
    fn return_from_loop(&mut self, z: i64) -> Flow {
        self.returned = Some(Value::Int(z));
        Flow::Return
    }

    /// Pushes `a op b` onto the stack, in general (out of line, so that the loop's push of
    /// an integer writes it straight to the stack).
    #[inline(never)]
    fn push_binary(&mut self, code: &Code, op: BinOp, a: Operand, b: Operand, span: Span) -> R<()> {
        let value = self.binary(code, op, a, b, span)?;
        self.put(Some(value));
        Ok(())
    }

    /// Whether a call may enter a subroutine, as `Interpreter::enter` checks: the depth,
    /// the stop flag and the step budget.
    #[inline(always)]
    fn may_enter(&mut self, subr: &UserSubr, span: Span) -> R<()> {
        if self.depth >= self.limits.max_call_depth {
            let message = format!("more than {} nested calls (in {})", self.limits.max_call_depth, subr.name);
            return Err(self.fail(span, ErrorKind::Recursion, message));
        }
        self.tick(span)
    }

    /// A call from register code of anything but a user subroutine it can run in its own
    /// loop (a redefinition's value, a subroutine while an observer watches), its arguments
    /// on the stack from `base`.
    #[inline(never)]
    fn call_other(&mut self, id: GlobalId, base: usize, n_args: usize, dst: Option<u32>, span: Span) -> R<()> {
        let global = &self.globals[id as usize];
        let result = match (global.kind, &global.value) {
            (GlobalKind::Subr, Some(Value::Subr(subr))) => {
                let subr = subr.clone();
                match self.check_arity(&subr, n_args, span) {
                    Ok(()) => self.enter(&subr, base, n_args, span),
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
                self.call_value(&callee, args, span)
            }
            (_, None) => {
                self.stack.truncate(base);
                Err(self.unknown(id, span))
            }
        }?;
        if let Some(dst) = dst {
            let value = result.ok_or_else(|| self.no_value(id, span))?;
            self.set(dst, value);
        }
        Ok(())
    }
}
