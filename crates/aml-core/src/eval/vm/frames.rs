//! The frames register code enters in its own loop: where each caller goes on (`Ret`), how
//! a frame is left, and how the loop's own records are made into `Interpreter::frames`
//! (and the stack cut to its top) before anything else looks, and how an error unwinds
//! through them.

use super::subr_of;
use crate::diagnostics::Location;
use crate::eval::exec::{Exc, FrameInfo, R};
use crate::eval::ir::GlobalId;
use crate::eval::lower::{Code, NO_DST, Op};
use crate::eval::{Interpreter, UserSubr};
use crate::source::Span;
use crate::value::Value;
use std::sync::Arc;

/// The global a call operation calls and its span (the operation before `pc`).
pub(super) fn call_site(code: &Code, pc: usize) -> (GlobalId, Span) {
    match pc.checked_sub(1).and_then(|at| code.ops.get(at)) {
        Some(Op::Call(site) | Op::CallBinary { site, .. } | Op::CallRI { site, .. }) => (site.id, site.span),
        Some(Op::CallCheck { id, span, .. }) => (*id, *span),
        _ => (0, Span::default()),
    }
}

/// A call register code made in its own loop (`Interpreter::rets`): the callee, and where
/// its caller goes on (its definition, next operation, frame base, and the register for
/// the value): five numbers, pushed and popped in the loop; the call's `FrameInfo` is made
/// from it only when something else may look at the frames (`sync`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ret {
    pub(super) def: u32,
    pub(super) caller: u32,
    pub(super) pc: u32,
    pub(super) caller_base: u32,
    pub(super) dst: u32,
}

impl Ret {
    /// The definition called.
    pub(crate) fn def(&self) -> u32 {
        self.def
    }
}

impl Interpreter {
    /// Returns `Value::Int(z)` from the innermost frame this loop entered to its caller's
    /// register (if it needs one): the caller's definition and where it goes on.
    #[inline(always)]
    pub(super) fn return_int(&mut self, z: i64, n_locals: u32) -> (u32, usize) {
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
    pub(super) fn return_value(&mut self, value: Option<Value>, n_locals: u32) -> (u32, usize, bool) {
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
    pub(super) fn leave(&mut self, n_locals: u32) -> Ret {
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
    /// stack's length after it): the stack cut to its top, and `frames` made to hold every
    /// frame this loop (and the loops it runs in) entered. `cur` is the definition running
    /// now.
    #[inline(always)]
    pub(super) fn sync(&mut self, defs: Option<&Vec<Arc<UserSubr>>>, entry: &UserSubr, cur: u32) {
        self.stack.truncate(self.top);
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

    /// After an error in `cur`'s code (at operation `at`, or in no statement of it): where
    /// the code goes on, as the tree-walker's blocks and calls would decide: at a statement
    /// of this frame or of a caller in this loop (each frame it leaves on the error's call
    /// stack), or nowhere, the error leaving the loop.
    #[cold]
    #[inline(never)]
    pub(super) fn unwind(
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
    pub(super) fn recover(&mut self, code: &Code, at: usize, exc: Box<Exc>) -> R<usize> {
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
            crate::eval::Resume::Retry => start as usize,
            _ => end as usize,
        })
    }

    /// Drops the values of a frame's variables and loops' state (the `n_locals` registers
    /// from `from`) that are not numbers. Numbers, and its temporaries (each taken by its
    /// one reader, or a number), stay past the top to be written over, or cut off when the
    /// stack is next synced: leaving a frame of numbers costs a look at each variable.
    #[inline(always)]
    pub(super) fn drop_registers(&mut self, from: usize, n_locals: u32) {
        let number = |register: &Option<Value>| matches!(register, None | Some(Value::Int(_) | Value::Real(_)));
        match (n_locals, self.stack.get_mut(from)) {
            (0, _) | (_, None) => {}
            // One variable (a subroutine of one argument): looked at without a loop.
            (1, Some(register)) => {
                if !number(register) {
                    *register = None;
                }
            }
            _ => {
                let end = (from + n_locals as usize).min(self.stack.len());
                for register in &mut self.stack[from..end] {
                    if !number(register) {
                        *register = None;
                    }
                }
            }
        }
    }
}
