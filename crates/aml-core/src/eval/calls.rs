//! Calls: of a global name, of a value (a subroutine, a builtin, a host function), with
//! their arguments evaluated left to right, a user subroutine's frame entered on the value
//! stack and left again, and the call stack recorded on an error that unwinds through.

use super::exec::{Exc, Flow, FrameInfo, R, arity_message};
use super::ir::{Expr, GlobalId};
use super::{GlobalKind, Interpreter, ProgramEventKind, UserSubr};
use crate::builtins::{self, BuiltinId};
use crate::diagnostics::{ErrorKind, Location, StackEntry};
use crate::source::{FileId, Span};
use crate::value::{HostFn, Value};
use std::sync::Arc;

/// Calls check the native stack every `STACK_CHECK_EVERY` levels of nesting; the red zone
/// must hold that many levels (with their deepest expressions) in a debug build, and each
/// extra segment is mapped lazily, so both are generous.
const STACK_CHECK_EVERY: usize = 16;
const STACK_RED_ZONE: usize = 4 * 1024 * 1024;
const STACK_SEGMENT: usize = 32 * 1024 * 1024;

impl Interpreter {
    /// `NAME(args)` or a bare `NAME` bound to a subroutine.
    pub(super) fn call_global(&mut self, id: GlobalId, args: &[Expr], span: Span) -> R<Option<Value>> {
        let global = &self.globals[id as usize];
        match (global.kind, &global.value) {
            (GlobalKind::Subr, Some(Value::Subr(subr))) => {
                let subr = subr.clone();
                self.call_user_exprs(&subr, args, span)
            }
            (GlobalKind::Builtin, Some(Value::Builtin(builtin))) => {
                let builtin = *builtin;
                self.call_builtin_exprs(builtin, args, span)
            }
            (GlobalKind::Subr, Some(Value::Host(host))) => {
                let host = host.clone();
                self.call_host_exprs(&host, args, span)
            }
            (_, Some(value)) => {
                let value = value.clone();
                self.apply(value, args, span)
            }
            (_, None) => Err(self.unknown(id, span)),
        }
    }

    /// Calls `callee` if it is a subroutine, otherwise indexes it with `args`.
    pub(super) fn apply(&mut self, callee: Value, args: &[Expr], span: Span) -> R<Option<Value>> {
        match callee {
            Value::Subr(subr) => self.call_user_exprs(&subr, args, span),
            Value::Builtin(builtin) => self.call_builtin_exprs(builtin, args, span),
            Value::Host(host) => self.call_host_exprs(&host, args, span),
            base => {
                if args.is_empty() {
                    return Err(self.fail(
                        span,
                        ErrorKind::Type,
                        format!("{} cannot be called; an index needs at least one argument", base.describe()),
                    ));
                }
                let mut current = base;
                for arg in args {
                    let index = self.eval(arg)?;
                    current =
                        builtins::aggregates::index(&current, &index).map_err(|e| e.at(self.location(arg.span)))?;
                }
                Ok(Some(current))
            }
        }
    }

    pub(super) fn call_builtin_exprs(&mut self, builtin: BuiltinId, args: &[Expr], span: Span) -> R<Option<Value>> {
        self.check_builtin(builtin, args.len(), span)?;
        let mut values = Vec::with_capacity(args.len());
        for arg in args {
            values.push(self.eval(arg)?);
        }
        self.invoke_builtin(builtin, values, span)
    }

    /// Robot calls without a robot fail before their arguments are evaluated (so a robot
    /// name like `GRIPPER` in them does not matter), and arity is checked before any
    /// argument runs.
    pub(super) fn check_builtin(&self, builtin: BuiltinId, n_args: usize, span: Span) -> R<()> {
        if builtin.needs_robot() && self.robot.is_none() {
            return Err(self.fail(
                span,
                ErrorKind::NoRobot,
                format!("{} needs a robot, and no robot is attached", builtin.name()),
            ));
        }
        let (min, max) = builtin.arity();
        if n_args < min || max.is_some_and(|max| n_args > max) {
            return Err(self.fail(span, ErrorKind::Arity, arity_message(builtin.name(), min, max, n_args)));
        }
        Ok(())
    }

    pub(super) fn invoke_builtin(&mut self, builtin: BuiltinId, args: Vec<Value>, span: Span) -> R<Option<Value>> {
        let location = self.location(span);
        self.call_span = span;
        let result = (builtin.function())(self, args).map_err(|mut exc| {
            exc.err.location.get_or_insert(location);
            exc
        })?;
        if let Some(Value::Agg(agg)) = &result
            && agg.size() > self.limits.max_agg_len as u64
        {
            return Err(self.too_large(span));
        }
        Ok(result)
    }

    pub(super) fn call_host_exprs(&mut self, host: &HostFn, args: &[Expr], span: Span) -> R<Option<Value>> {
        let mut values = Vec::with_capacity(args.len());
        for arg in args {
            values.push(self.eval(arg)?);
        }
        self.invoke_host(host, values, span)
    }

    /// Calls a host function: arity first, then the function; its failure (or a panic in
    /// it) is a runtime error at the call.
    pub(super) fn invoke_host(&mut self, host: &HostFn, args: Vec<Value>, span: Span) -> R<Option<Value>> {
        if args.len() < host.min_args || host.max_args.is_some_and(|max| args.len() > max) {
            return Err(self.fail(
                span,
                ErrorKind::Arity,
                arity_message(&host.name, host.min_args, host.max_args, args.len()),
            ));
        }
        self.tick(span)?;
        let body = host.body.clone();
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| body(args))) {
            Ok(Ok(value)) => Ok(value),
            Ok(Err(error)) => Err(self.fail(span, error.kind, error.message)),
            Err(_) => Err(self.fail(span, ErrorKind::User, format!("{} failed inside the host (a panic)", host.name))),
        }
    }

    pub(super) fn call_user_exprs(&mut self, subr: &Arc<UserSubr>, args: &[Expr], span: Span) -> R<Option<Value>> {
        self.check_arity(subr, args.len(), span)?;
        let base = self.stack.len();
        for arg in args {
            match self.eval(arg) {
                Ok(value) => self.stack.push(Some(value)),
                Err(exc) => {
                    self.stack.truncate(base);
                    return Err(exc);
                }
            }
        }
        self.enter(subr, base, args.len(), span)
    }

    /// Calls any subroutine value with evaluated arguments (for `APPLY`, `EACH` and hosts).
    pub(crate) fn call_value(&mut self, callee: &Value, args: Vec<Value>, span: Span) -> R<Option<Value>> {
        match callee {
            Value::Subr(subr) => {
                self.check_arity(subr, args.len(), span)?;
                let base = self.stack.len();
                let n_args = args.len();
                self.stack.extend(args.into_iter().map(Some));
                self.enter(subr, base, n_args, span)
            }
            Value::Builtin(builtin) => {
                self.check_builtin(*builtin, args.len(), span)?;
                self.invoke_builtin(*builtin, args, span)
            }
            Value::Host(host) => self.invoke_host(host, args, span),
            other => {
                Err(self.fail(span, ErrorKind::Type, format!("expected a subroutine, found {}", other.describe())))
            }
        }
    }

    /// A user subroutine's arity against `n_args` arguments: the `'ARITY'` error at `span`.
    #[inline]
    pub(super) fn check_arity(&self, subr: &UserSubr, n_args: usize, span: Span) -> R<()> {
        if n_args < subr.n_required || n_args > subr.params.len() {
            let message = arity_message(&subr.name, subr.n_required, Some(subr.params.len()), n_args);
            return Err(self.fail(span, ErrorKind::Arity, message));
        }
        Ok(())
    }

    /// Runs a subroutine whose first `n_args` arguments are on the stack from `base`.
    pub(super) fn enter(&mut self, subr: &Arc<UserSubr>, base: usize, n_args: usize, span: Span) -> R<Option<Value>> {
        if self.depth >= self.limits.max_call_depth {
            self.stack.truncate(base);
            let message = format!("more than {} nested calls (in {})", self.limits.max_call_depth, subr.name);
            return Err(self.fail(span, ErrorKind::Recursion, message));
        }
        if let Err(exc) = self.tick(span) {
            self.stack.truncate(base);
            return Err(exc);
        }
        if self.observer.is_some() {
            self.observe(ProgramEventKind::Call, span, Some(&subr.name));
        }
        let caller = (self.base, self.file);
        self.base = base;
        self.file = subr.file;
        self.depth += 1;
        let call = Location { file: caller.1, span };
        self.frames.push(FrameInfo { def: subr.def_id, base, call });
        // Counted apart from `depth`: the calls register code makes in its own loop take no
        // native stack, so every so many of these nested calls is not every so many levels.
        self.nested_enters += 1;
        let result = if self.nested_enters.is_multiple_of(STACK_CHECK_EVERY) {
            stacker::maybe_grow(STACK_RED_ZONE, STACK_SEGMENT, || self.run_body(subr, n_args))
        } else {
            self.run_body(subr, n_args)
        };
        self.nested_enters -= 1;
        self.frames.pop();
        self.depth -= 1;
        self.stack.truncate(base);
        (self.base, self.file) = caller;
        if self.observer.is_some() {
            self.observe(ProgramEventKind::Return, span, Some(&subr.name));
        }
        match result {
            Ok(Flow::Return) => Ok(self.returned.take()),
            Ok(_) => Ok(None),
            Err(exc) => Err(self.unwound(exc, subr, caller.1, span)),
        }
    }

    /// An error leaving `subr`, called at `span` in `file`: the frame's entry on its call
    /// stack, and the call's site for the caller's.
    #[cold]
    #[inline(never)]
    pub(super) fn unwound(&self, mut exc: Box<Exc>, subr: &UserSubr, file: FileId, span: Span) -> Box<Exc> {
        let location =
            exc.resume_loc.take().or(exc.err.location).unwrap_or(Location { file: subr.file, span: subr.span });
        exc.err.stack.push(StackEntry { subr: subr.name.clone(), location });
        exc.resume_loc = Some(Location { file, span });
        exc
    }

    pub(super) fn run_body(&mut self, subr: &UserSubr, n_args: usize) -> R<Flow> {
        // Every slot exists before any default runs, so a default that names a parameter
        // without a value yet is a 'NAME' error, not a read past the frame.
        let register_code = self.register_code && self.observer.is_none();
        let n_regs = if register_code { subr.code.n_regs as usize } else { subr.n_slots };
        // Pushed rather than `resize`d: this is on every call, and `resize` cost a call of
        // `fib` 36 instructions.
        let end = self.base + n_regs;
        self.stack.extend((self.stack.len()..end).map(|_| None));
        if n_args < subr.params.len() {
            self.defaults(subr, n_args)?;
        }
        if register_code { self.run_code(subr) } else { self.exec_block(&subr.body) }
    }

    /// The values of the parameters after the first `n_args`, from their defaults.
    #[inline(never)]
    pub(super) fn defaults(&mut self, subr: &UserSubr, n_args: usize) -> R<()> {
        for (idx, default) in subr.defaults.iter().enumerate().skip(n_args) {
            let value = match default {
                Some(expr) => self.eval(expr)?,
                None => {
                    return Err(self.fail(
                        subr.span,
                        ErrorKind::Arity,
                        format!("{} is missing an argument", subr.name),
                    ));
                }
            };
            self.stack[self.base + idx] = Some(value);
        }
        Ok(())
    }
}
