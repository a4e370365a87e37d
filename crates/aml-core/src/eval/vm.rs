//! Running a subroutine's register code (`lower.rs`) in its frame on the value stack.
//!
//! The frame's registers are `stack[base..base + n_regs]`: the slots the tree-walker uses,
//! each `FOR` loop's state, then the temporaries. A call of a user subroutine pushes its
//! arguments above them, one by one as they are computed, and enters it with the checks
//! every call makes (`Interpreter::enter`: arity, depth, stop flag and step budget, the
//! frame's record); a callee with register code runs in the same loop, anything else
//! through `enter` or as a value. Errors are the tree-walker's, raised with the same
//! messages at the same spans, with the same call stacks.

use super::exec::{Exc, Flow, FrameInfo, R};
use super::ir::Place;
use super::ir::{ExprKind, GlobalId};
use super::lower::{CallCache, Code, LOOP_REGISTERS, Op, Operand};
use super::{GlobalKind, Interpreter, UserSubr};
use crate::builtins;
use crate::builtins::arith::int_op;
use crate::diagnostics::{ErrorKind, Location};
use crate::source::FileId;
use crate::source::Span;
use crate::syntax::ast::BinOp;
use crate::value::Value;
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

/// The global a call operation calls and its span (the operation before `pc`).
fn call_site(code: &Code, pc: usize) -> (GlobalId, Span) {
    match pc.checked_sub(1).and_then(|at| code.ops.get(at)) {
        Some(
            Op::Call { id, span, .. }
            | Op::CallBinary { id, span, .. }
            | Op::CallRI { id, span, .. }
            | Op::CallCheck { id, span, .. },
        ) => (*id, *span),
        _ => (0, Span::default()),
    }
}

impl Ret {
    /// The definition called.
    pub(crate) fn def(&self) -> u32 {
        self.def
    }
}

/// `Ret::dst` of a call whose value is dropped.
const NO_DST: u32 = u32::MAX;

/// A call register code made in its own loop (`Interpreter::rets`): the callee, and where
/// its caller goes on (its definition, next operation, frame base, and the register for
/// the value). Four words, pushed and popped in the loop; the call's `FrameInfo` is made
/// from it only when something else may look at the frames (`sync_frames`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ret {
    def: u32,
    caller: u32,
    pc: u32,
    caller_base: u32,
    dst: u32,
}

/// What an operation leaves the loop to do.
enum Next<'a> {
    /// Call global `id` with the `n_args` arguments on the stack, its value to `dst`.
    Call(GlobalId, u32, Option<u32>, Span, &'a CallCache),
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
    /// up). A call of a user subroutine from it runs in the same loop: its frame's record
    /// (`FrameInfo`, above the length `frames` had when the loop began) keeps where the
    /// caller goes on, and the code is borrowed from a snapshot of the definitions (they
    /// are only ever added to), so register code calling register code grows no native
    /// stack and counts no references.
    pub(super) fn run_code(&mut self, entry: &UserSubr) -> R<Flow> {
        let floor = self.rets.len();
        self.top = self.stack.len();
        // Taken at the first call (a body that calls nothing counts no reference).
        let mut defs: Option<Defs> = None;
        let mut cur = entry.def_id;
        let mut code: &Code = &entry.code;
        let mut pc = 0;
        'run: loop {
            let exc: Box<Exc> = 'fail: {
                let Some(mut op) = code.ops.get(pc) else {
                    // The end of the code.
                    if self.rets.len() == floor {
                        return Ok(Flow::Next);
                    }
                    let missing;
                    (cur, pc, missing) = self.return_value(None, code.n_locals);
                    code = code_of(&defs, entry, cur, &mut self.file);
                    if missing {
                        let (id, span) = call_site(code, pc);
                        break 'fail self.no_value(id, span);
                    }
                    continue 'run;
                };
                pc += 1;
                // What the operation leaves to the loop: a call to make, or the frame's
                // value to return. A specialised form whose operands do not suit it goes
                // round again as its general one.
                let next = 'op: loop {
                    break 'op match op {
                        Op::JumpCompareRI { register, imm, orders, target, general } => {
                            if let Some(Some(Value::Int(x))) = self.stack.get(self.base + *register as usize) {
                                if orders & (1 << (x.cmp(imm) as i8 + 1)) != 0 {
                                    pc = *target as usize;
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
                        Op::CallRI { id, n_args, dst, span, cache, op: arith, register, imm, general } => {
                            if let Some(Some(Value::Int(x))) = self.stack.get(self.base + *register as usize)
                                && let Some(z) = arith.apply(*x, *imm)
                            {
                                self.push_int(z);
                                Next::Call(*id, *n_args, *dst, *span, cache)
                            } else {
                                op = general;
                                continue 'op;
                            }
                        }
                        // An integer returned to a caller in this loop: straight to its
                        // register, no value made and moved on the way.
                        Op::ReturnR { register, general } => {
                            if self.rets.len() > floor
                                && let Some(Some(Value::Int(z))) = self.stack.get(self.base + *register as usize)
                            {
                                (cur, pc) = self.return_int(*z, code.n_locals);
                                code = code_of(&defs, entry, cur, &mut self.file);
                                continue 'run;
                            }
                            op = general;
                            continue 'op;
                        }
                        Op::ReturnRR { op: arith, a, b, general } => {
                            if self.rets.len() > floor
                                && let (Some(Some(Value::Int(x))), Some(Some(Value::Int(y)))) =
                                    (self.stack.get(self.base + *a as usize), self.stack.get(self.base + *b as usize))
                                && let Some(z) = arith.apply(*x, *y)
                            {
                                (cur, pc) = self.return_int(z, code.n_locals);
                                code = code_of(&defs, entry, cur, &mut self.file);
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
                        Op::Call { id, n_args, dst, span, cache } => Next::Call(*id, *n_args, *dst, *span, cache),
                        Op::CallBinary { id, n_args, dst, span, cache, op, a, b, arg_span } => {
                            if let Some((x, y)) = self.int_pair(*a, *b)
                                && let Some(z) = int_op(*op, x, y)
                            {
                                self.push_int(z);
                            } else if let Err(exc) = self.push_binary(code, *op, *a, *b, *arg_span) {
                                break 'fail exc;
                            }
                            Next::Call(*id, *n_args, *dst, *span, cache)
                        }
                        Op::ReturnBinary { op, a, b, span } => {
                            if let Some((x, y)) = self.int_pair(*a, *b)
                                && let Some(z) = int_op(*op, x, y)
                            {
                                if self.rets.len() > floor {
                                    (cur, pc) = self.return_int(z, code.n_locals);
                                    code = code_of(&defs, entry, cur, &mut self.file);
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
                                    (cur, pc) = self.return_int(z, code.n_locals);
                                    code = code_of(&defs, entry, cur, &mut self.file);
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
                                        self.sync(defs.as_deref(), entry, cur);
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
                        _ => {
                            self.sync(defs.as_deref(), entry, cur);
                            self.general(code, op)
                        }
                    };
                };
                let (id, n_args, dst, span, cache) = match next {
                    Next::Call(id, n_args, dst, span, cache) => (id, n_args, dst, span, cache),
                    Next::Go => continue 'run,
                    Next::Jump(target) => {
                        pc = target;
                        continue 'run;
                    }
                    Next::Fail(exc) => break 'fail exc,
                    Next::Leave(flow) => {
                        if self.rets.len() == floor {
                            return Ok(flow);
                        }
                        let value = match flow {
                            Flow::Return => self.returned.take(),
                            _ => None,
                        };
                        let missing;
                        (cur, pc, missing) = self.return_value(value, code.n_locals);
                        code = code_of(&defs, entry, cur, &mut self.file);
                        if missing {
                            let (id, span) = call_site(code, pc);
                            break 'fail self.no_value(id, span);
                        }
                        continue 'run;
                    }
                    Next::Return(value) => {
                        // The frame returns `value`.
                        if self.rets.len() == floor {
                            self.returned = value;
                            return Ok(Flow::Return);
                        }
                        let missing;
                        (cur, pc, missing) = self.return_value(value, code.n_locals);
                        code = code_of(&defs, entry, cur, &mut self.file);
                        if missing {
                            let (id, span) = call_site(code, pc);
                            break 'fail self.no_value(id, span);
                        }
                        continue 'run;
                    }
                };
                let n_args = n_args as usize;
                let base = self.top - n_args;
                let cached = match &defs {
                    Some(snapshot) => cache.get(self.generation).filter(|&def| (def as usize) < snapshot.len()),
                    None => None,
                };
                let def = match cached {
                    Some(def) => def,
                    None => {
                        let global = &self.globals[id as usize];
                        let (GlobalKind::Subr, Some(Value::Subr(subr)), true) =
                            (global.kind, &global.value, self.register_code && self.observer.is_none())
                        else {
                            self.sync(defs.as_deref(), entry, cur);
                            let called = self.call_other(id, base, n_args, dst, span);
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
                        cache.set(self.generation, def);
                        if defs.as_ref().is_none_or(|snapshot| def as usize >= snapshot.len()) {
                            // The first call, or a callee defined since the snapshot was taken.
                            defs = Some(self.defs.clone());
                        }
                        def
                    }
                };
                let callee = subr_of(defs.as_deref(), entry, def);
                if let Err(exc) = self.may_enter(callee, span) {
                    self.stack.truncate(base);
                    self.top = base;
                    break 'fail exc;
                }
                let dst = dst.unwrap_or(NO_DST);
                self.rets.push(Ret { def, caller: cur, pc: pc as u32, caller_base: self.base as u32, dst });
                self.base = base;
                self.file = callee.file;
                self.depth += 1;
                // The registers past the top may hold numbers a frame left there: the
                // callee's slots after its arguments and its loops' state start unset (its
                // temporaries are written before they are read).
                let end = base + callee.code.n_regs as usize;
                while self.stack.len() < end {
                    self.stack.push(None);
                }
                let locals = base + callee.code.n_locals as usize;
                if base + n_args < locals
                    && let Some(unset) = self.stack.get_mut(base + n_args..locals)
                {
                    for register in unset {
                        *register = None;
                    }
                }
                self.top = end;
                cur = def;
                pc = 0;
                code = &callee.code;
                if n_args < callee.params.len()
                    && let Err(exc) = {
                        self.sync(defs.as_deref(), entry, cur);
                        let set = self.defaults(callee, n_args);
                        self.top = self.stack.len();
                        set
                    }
                {
                    // In no statement of the callee.
                    (cur, pc) = self.unwind(defs.as_deref(), entry, cur, None, exc, floor)?;
                    self.top = self.stack.len();
                    code = code_of(&defs, entry, cur, &mut self.file);
                }
                continue 'run;
            };
            // `exc` happened at the operation before `pc` in `cur`'s code.
            (cur, pc) = self.unwind(defs.as_deref(), entry, cur, Some(pc - 1), exc, floor)?;
            self.top = self.stack.len();
            code = code_of(&defs, entry, cur, &mut self.file);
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

    /// Returns `Value::Int(z)` from the innermost frame this loop entered to its caller's
    /// register (if it needs one): the caller's definition and where it goes on.
    #[inline(always)]
    fn return_int(&mut self, z: i64, n_locals: u32) -> (u32, usize) {
        let ret = self.leave(n_locals);
        if ret.dst != NO_DST {
            match &mut self.stack[ret.caller_base as usize + ret.dst as usize] {
                Some(Value::Int(x)) => *x = z,
                register => *register = Some(Value::Int(z)),
            }
        }
        (ret.caller, ret.pc as usize)
    }

    /// Returns `value` (as `return_int`); true when the caller needs a value and there is
    /// none (its error, raised at the call once the frame is left).
    #[inline(always)]
    fn return_value(&mut self, value: Option<Value>, n_locals: u32) -> (u32, usize, bool) {
        let ret = self.leave(n_locals);
        let mut missing = false;
        if ret.dst != NO_DST {
            match value {
                Some(value) => self.stack[ret.caller_base as usize + ret.dst as usize] = Some(value),
                None => missing = true,
            }
        }
        (ret.caller, ret.pc as usize, missing)
    }

    /// Leaves the innermost frame this loop entered: its registers dropped, the caller's
    /// base back (its file is the caller's code's, set with it).
    #[inline(always)]
    fn leave(&mut self, n_locals: u32) -> Ret {
        let ret = self.rets.pop().expect("a frame entered by register code");
        if self.rets.len() < self.mirrored {
            self.frames.pop();
            self.mirrored = self.rets.len();
        }
        self.depth -= 1;
        self.drop_registers(self.base, n_locals);
        self.top = self.base;
        self.base = ret.caller_base as usize;
        ret
    }

    /// Before anything but the loop may look at the frames or the stack (an operation run
    /// out of line, a call made by `enter`, a default, an error; `top` is taken from the
    /// stack's length after it): the stack cut to its top, the frames mirrored.
    #[inline(always)]
    fn sync(&mut self, defs: Option<&Vec<Arc<UserSubr>>>, entry: &UserSubr, cur: u32) {
        self.stack.truncate(self.top);
        self.sync_frames(defs, entry, cur);
    }

    /// Makes `frames` hold every frame this loop (and the loops it runs in) entered. `cur`
    /// is the definition running now.
    #[inline(always)]
    fn sync_frames(&mut self, defs: Option<&Vec<Arc<UserSubr>>>, entry: &UserSubr, cur: u32) {
        if self.mirrored < self.rets.len() {
            self.mirror_frames(defs, entry, cur);
        }
    }

    #[cold]
    #[inline(never)]
    fn mirror_frames(&mut self, defs: Option<&Vec<Arc<UserSubr>>>, entry: &UserSubr, cur: u32) {
        for at in self.mirrored..self.rets.len() {
            let ret = self.rets[at];
            debug_assert!(at + 1 < self.rets.len() || ret.def == cur, "the innermost frame runs {cur}");
            let base = self.rets.get(at + 1).map_or(self.base, |next| next.caller_base as usize);
            let caller = subr_of(defs, entry, ret.caller);
            let (_, span) = call_site(&caller.code, ret.pc as usize);
            self.frames.push(FrameInfo { def: ret.def, base, call: Location { file: caller.file, span } });
        }
        self.mirrored = self.rets.len();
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

    /// After an error in `cur`'s code (at operation `at`, or in no statement of it): where
    /// the code goes on, as the tree-walker's blocks and calls would decide: at a statement
    /// of this frame or of a caller in this loop (each frame it leaves on the error's call
    /// stack), or nowhere, the error leaving the loop.
    #[cold]
    #[inline(never)]
    fn unwind(
        &mut self,
        defs: Option<&Vec<Arc<UserSubr>>>,
        entry: &UserSubr,
        mut cur: u32,
        mut at: Option<usize>,
        mut exc: Box<Exc>,
        floor: usize,
    ) -> R<(u32, usize)> {
        self.sync(defs, entry, cur);
        loop {
            let subr = subr_of(defs, entry, cur);
            if let Some(at) = at {
                match self.recover(&subr.code, at, exc) {
                    Ok(pc) => return Ok((cur, pc)),
                    Err(e) => exc = e,
                }
            }
            if self.rets.len() == floor {
                return Err(exc);
            }
            let ret = self.leave(subr.code.n_locals);
            self.stack.truncate(self.top);
            let caller = subr_of(defs, entry, ret.caller);
            let (_, span) = call_site(&caller.code, ret.pc as usize);
            self.file = caller.file;
            exc = self.unwound(exc, subr, caller.file, span);
            cur = ret.caller;
            at = Some(ret.pc as usize - 1);
        }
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

    /// Runs one operation the loop does not run itself (out of line, so the loop's own
    /// operations keep their values in registers).
    #[inline(never)]
    fn step(&mut self, code: &Code, op: &Op) -> R<Control> {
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
                    super::ir::Place::Local(slot) => self.set(*slot, value),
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
            Op::Call { .. }
            | Op::CallBinary { .. }
            | Op::Return(_)
            | Op::ReturnBinary { .. }
            | Op::JumpCompareRI { .. }
            | Op::JumpCompareRR { .. }
            | Op::CallRI { .. }
            | Op::ReturnR { .. }
            | Op::ReturnRR { .. }
            | Op::BinaryRI { .. } => {
                unreachable!("run by the loop")
            }
        }
        Ok(Control::Next)
    }

    /// A `FOR` loop's pass with the variable at `current`, if it has one to make (as
    /// `Interpreter::exec_for` decides): its tick, the variable stored, its value kept in
    /// the loop's state (registers from `state`: current or first, last, step, count).
    fn pass(&mut self, state: u32, current: Value, var: Place, span: Span) -> R<bool> {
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
    fn int_loop(&self, state: u32) -> Option<(i64, i64, i64)> {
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
    fn next_pass(&mut self, state: u32) -> Option<Value> {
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

    /// Drops the values of a frame's variables and loops' state (the `n_locals` registers
    /// from `from`) that are not numbers. Numbers, and its temporaries (each taken by its
    /// one reader, or a number), stay past the top to be written over, or cut off when the
    /// stack is next synced: leaving a frame of numbers costs a look at each variable.
    #[inline(always)]
    fn drop_registers(&mut self, from: usize, n_locals: u32) {
        let end = (from + n_locals as usize).min(self.top);
        if let Some(registers) = self.stack.get_mut(from..end) {
            for register in registers {
                if !matches!(register, None | Some(Value::Int(_) | Value::Real(_))) {
                    *register = None;
                }
            }
        }
    }

    /// Pushes `Value::Int(z)` at the top (over a number left there, or onto the end).
    #[inline(always)]
    fn push_int(&mut self, z: i64) {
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
    fn put(&mut self, value: Option<Value>) {
        let at = self.top;
        self.top += 1;
        match self.stack.get_mut(at) {
            Some(register) => *register = value,
            None => self.stack.push(value),
        }
    }

    /// `set(register, Value::Int(z))`, in place over an integer (no call to drop it).
    #[inline(always)]
    fn set_int(&mut self, register: u32, z: i64) {
        match &mut self.stack[self.base + register as usize] {
            Some(Value::Int(x)) => *x = z,
            register => *register = Some(Value::Int(z)),
        }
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
            Operand::Int(x) => Ok(Value::Int(x)),
        }
    }

    /// An operand's value if it is an integer.
    #[inline(always)]
    fn int_of(&self, operand: Operand) -> Option<i64> {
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
    fn int_pair(&self, a: Operand, b: Operand) -> Option<(i64, i64)> {
        Some((self.int_of(a)?, self.int_of(b)?))
    }

    /// `f` of both operands' values where they stand (an integer constant made on the
    /// spot), if they have values.
    #[inline(always)]
    fn with_pair<T>(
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
    fn peek_operand<'a>(&'a self, code: &'a Code, operand: Operand) -> Option<&'a Value> {
        match operand {
            Operand::Local(slot, _) | Operand::Temp(slot) => self.stack[self.base + slot as usize].as_ref(),
            Operand::Const(index) => Some(&code.consts[index as usize]),
            Operand::Int(_) => None,
        }
    }

    /// `a op b` as `eval_binary` computes it: numbers where they stand, else in general.
    #[inline(always)]
    fn binary(&mut self, code: &Code, op: BinOp, a: Operand, b: Operand, span: Span) -> R<Value> {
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
    fn unset(&self, slot: u32, span: Span) -> Box<Exc> {
        self.fail(span, ErrorKind::Name, format!("{} has no value yet", self.slot_name(slot)))
    }
}
