//! Running compiled code: statements, expressions, calls, and the unwinding of errors.
//!
//! Frames live on one value stack (`Interpreter::stack`): a call pushes its arguments and
//! slots above the caller's and truncates back on return, so a call allocates nothing of its
//! own. Every loop pass, `BRANCH` and call polls the stop flag and the step budget, so any
//! program can be stopped. Calls grow the native stack on demand (stacker), so deep AML
//! recursion ends in a `'RECURSION'` error at `Limits::max_call_depth`, never an overflow.

use super::ir::{AssertCompare, Block, Expr, ExprKind, GlobalId, Place, Stmt, StmtKind};
use super::{GlobalKind, Interpreter, ProgramEvent, ProgramEventKind, Unit};
use crate::builtins;
use crate::diagnostics::{ErrorKind, Location, RuntimeError, StackEntry};
use crate::source::Span;
use crate::syntax::ast::BinOp;
use crate::value::Value;

/// What the REPL's debugger can decide when a program stops with an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resume {
    /// Run the failed statement again (with any new definitions).
    Retry,
    /// Carry on with the statement after it.
    Skip,
    /// Let the error end the program.
    Abort,
}

/// Called at the statement where an uncaught, catchable runtime error happened, with the
/// program's frames still in place: the hook may inspect and change the interpreter
/// (redefine a subroutine, move the arm) before choosing how to go on.
pub trait ErrorHook: Send {
    /// Decides how the program goes on after `error`.
    fn on_error(&mut self, interp: &mut Interpreter, error: &RuntimeError) -> Resume;
}

/// A runtime error on its way up the stack.
#[derive(Debug)]
pub(crate) struct Exc {
    pub err: RuntimeError,
    /// Where the error passed through the frame it is unwinding into (the call's site).
    pub(super) resume_loc: Option<Location>,
    /// The error hook has already seen it.
    hooked: bool,
    /// The hook chose to retry, but the subroutine where the error happened has been
    /// redefined since: the error unwinds to the first caller whose own definition is still
    /// current, and that caller's statement runs again (calling the new definition).
    retry_in_caller: bool,
}

impl Exc {
    pub fn into_error(self) -> RuntimeError {
        self.err
    }
}

impl From<RuntimeError> for Box<Exc> {
    fn from(err: RuntimeError) -> Box<Exc> {
        Box::new(Exc { err, resume_loc: None, hooked: false, retry_in_caller: false })
    }
}

pub(crate) type R<T> = Result<T, Box<Exc>>;

/// How a statement ended. A returned value waits in `Interpreter::returned`, so a `Flow`
/// (and the `R<Flow>` every statement returns) stays one register wide.
pub(crate) enum Flow {
    Next,
    Return,
    Branch(u32),
}

/// An active call, for messages and the debugger: the index of the running definition in
/// `Interpreter::defs` (a plain index, so a call costs no reference counting for it), where
/// its slots start on the value stack, and where it was called from. The calls register
/// code makes in its own loop are kept there as `vm::Ret`s and mirrored here only when
/// something else may look (`Interpreter::sync`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FrameInfo {
    pub def: u32,
    pub base: usize,
    pub call: Location,
}

impl Interpreter {
    #[cold]
    #[inline(never)]
    pub(crate) fn fail(&self, span: Span, kind: ErrorKind, message: impl Into<String>) -> Box<Exc> {
        RuntimeError::new(kind, message).at(self.location(span)).into()
    }

    /// Runs a unit's top-level statements: in a frame of their own, or in the paused frame
    /// being inspected (see `Interpreter::inspect_frame`), whose slots its names were compiled to.
    pub(super) fn run_main(&mut self, unit: &Unit) -> Result<Option<Value>, RuntimeError> {
        let saved = (self.base, self.file, self.depth);
        let end = self.stack.len();
        self.base = match unit.frame {
            Some((index, def)) => match self.frames.get(index) {
                Some(frame) if frame.def == def => frame.base,
                _ => {
                    let message = "this was compiled in a paused program's frame, which has ended; enter it again";
                    return Err(RuntimeError::new(ErrorKind::Name, message));
                }
            },
            None => end,
        };
        self.file = unit.file;
        self.steps = 0;
        self.last_value = None;
        let result = self.exec_block(&unit.main);
        self.stack.truncate(end);
        (self.base, self.file, self.depth) = saved;
        match result {
            Ok(_) => Ok(self.last_value.take()),
            Err(exc) => {
                let mut exc = *exc;
                if !exc.err.stack.is_empty()
                    && let Some(location) = exc.resume_loc.take()
                {
                    exc.err.stack.push(StackEntry { subr: "<top level>".to_string(), location });
                }
                Err(exc.err)
            }
        }
    }

    #[inline]
    pub(super) fn tick(&mut self, span: Span) -> R<()> {
        if self.stop.is_set() {
            return Err(self.stop.error().at(self.location(span)).into());
        }
        if let Some(max) = self.limits.max_steps {
            self.steps += 1;
            if self.steps > max {
                return Err(self.fail(span, ErrorKind::StepLimit, format!("the program ran more than {max} steps")));
            }
        }
        Ok(())
    }

    /// Whether a condition holds: an operator on numbers in variables and constants with an
    /// integer result (a comparison, say) is decided where they stand; anything else is
    /// evaluated and tested with `truthy`.
    #[inline]
    fn holds(&mut self, cond: &Expr) -> R<bool> {
        if let ExprKind::Binary(op, lhs, rhs) = &cond.kind
            && let (Some(a), Some(b)) = (self.peek(lhs), self.peek(rhs))
            && let Some(Value::Int(truth)) = builtins::arith::fast_scalar(*op, a, b)
        {
            return Ok(truth != 0);
        }
        let value = self.eval(cond)?;
        self.truthy(&value, cond.span)
    }

    pub(super) fn truthy(&self, value: &Value, span: Span) -> R<bool> {
        match value {
            Value::Int(v) => Ok(*v != 0),
            Value::Real(v) => Ok(*v != 0.0),
            other => Err(self.fail(
                span,
                ErrorKind::Type,
                format!("a condition must be a number, found {}", other.describe()),
            )),
        }
    }

    // ---- statements ----

    pub(crate) fn exec_block(&mut self, block: &Block) -> R<Flow> {
        let mut idx = 0;
        while let Some(stmt) = block.stmts.get(idx) {
            let flow = match self.exec(stmt) {
                Ok(flow) => flow,
                Err(exc) => match self.statement_failed(exc)? {
                    Resume::Retry => continue,
                    _ => Flow::Next,
                },
            };
            match flow {
                Flow::Next => idx += 1,
                Flow::Branch(label) => match block.labels.iter().find(|(id, _)| *id == label) {
                    Some(&(_, target)) => idx = target,
                    None => return Ok(Flow::Branch(label)),
                },
                other => return Ok(other),
            }
        }
        Ok(Flow::Next)
    }

    /// What a block does when one of its statements fails with `exc`: runs it again
    /// (`Retry`), goes on after it (`Skip`), or lets the error unwind (`Err`): as the error
    /// hook decides, if one is installed and the error is its to see; a retry whose
    /// subroutine has been redefined since unwinds to the first caller whose definition is
    /// current, which runs its statement again.
    #[cold]
    #[inline(never)]
    pub(super) fn statement_failed(&mut self, exc: Box<Exc>) -> R<Resume> {
        if exc.retry_in_caller {
            if self.running_definition_is_current() {
                return Ok(Resume::Retry);
            }
            return Err(exc);
        }
        let err = exc.err.clone();
        match self.consult_hook(exc)? {
            Resume::Retry if !self.running_definition_is_current() => {
                let mut retry = Box::<Exc>::from(err);
                retry.hooked = true;
                retry.retry_in_caller = true;
                Err(retry)
            }
            Resume::Retry => Ok(Resume::Retry),
            _ => Ok(Resume::Skip),
        }
    }

    /// Whether the subroutine running now is still what its name is bound to (always true
    /// at top level): false once it has been redefined, e.g. by the user while it is paused.
    fn running_definition_is_current(&self) -> bool {
        let Some(frame) = self.frames.last() else { return true };
        let Some(def) = self.defs.get(frame.def as usize) else { return true };
        match self.global_index.get(def.name.as_str()).and_then(|&id| self.globals[id as usize].value.as_ref()) {
            Some(Value::Subr(current)) => current.def_id == def.def_id,
            _ => false,
        }
    }

    /// Offers an error to the error hook, if one is installed and the error would otherwise
    /// end the program. `Ok` means the hook chose to retry or skip.
    fn consult_hook(&mut self, mut exc: Box<Exc>) -> R<Resume> {
        let pausable = exc.err.kind.is_catchable() || (self.pause_on_interrupt && exc.err.kind == ErrorKind::Interrupt);
        if exc.hooked || self.try_depth > 0 || !pausable {
            return Err(exc);
        }
        let Some(mut hook) = self.error_hook.take() else {
            return Err(exc);
        };
        let resume = hook.on_error(self, &exc.err);
        // Whatever frame the hook looked at, the program goes on at its own.
        self.inspected = None;
        if self.error_hook.is_none() {
            self.error_hook = Some(hook);
        }
        match resume {
            Resume::Abort => {
                exc.hooked = true;
                Err(exc)
            }
            other => Ok(other),
        }
    }

    #[inline(always)]
    fn exec(&mut self, stmt: &Stmt) -> R<Flow> {
        if self.observer.is_none() || matches!(stmt.kind, StmtKind::Nop) {
            return self.exec_stmt(stmt);
        }
        self.observe(ProgramEventKind::StatementStart, stmt.span, None);
        let flow = self.exec_stmt(stmt);
        self.observe(ProgramEventKind::StatementEnd, stmt.span, None);
        flow
    }

    /// Tells the observer (there is one) about a statement of the running code, or a call of
    /// `subr` at `span`.
    #[cold]
    #[inline(never)]
    pub(super) fn observe(&mut self, kind: ProgramEventKind, span: Span, subr: Option<&str>) {
        let Some(mut observer) = self.observer.take() else { return };
        let running = self.frames.last().and_then(|frame| self.defs.get(frame.def as usize)).map(|s| s.name.as_str());
        let source = self.sources.get(self.file);
        let event = ProgramEvent {
            kind,
            file: source.map_or("", |s| s.name.as_str()),
            at: self.sources.line_col(self.file, span.start),
            text: self.sources.snippet(self.file, span),
            depth: self.depth,
            branch: self.branch,
            subr: subr.or(running).unwrap_or("<top level>"),
        };
        observer.program_event(&event);
        self.observer = Some(observer);
    }

    pub(super) fn exec_stmt(&mut self, stmt: &Stmt) -> R<Flow> {
        match &stmt.kind {
            StmtKind::Expr(expr) => {
                self.eval_opt(expr)?;
            }
            StmtKind::TopExpr(expr) => {
                self.last_value = self.eval_opt(expr)?;
            }
            StmtKind::Assign(place, expr) => {
                let value = self.eval(expr)?;
                self.store(*place, value, stmt.span)?;
            }
            StmtKind::Update { place, op, lhs, rhs, span } => {
                let file = self.file;
                let fail = |e: RuntimeError| -> Box<Exc> { e.at(Location { file, span: *span }).into() };
                if let ExprKind::Const(b) = &rhs.kind {
                    // A constant right side: one look at the variable.
                    if let Some(target) = self.variable_mut(*place) {
                        return builtins::arith::update(*op, target, b).map(|()| Flow::Next).map_err(fail);
                    }
                } else if self.variable_mut(*place).is_some() {
                    let b = self.eval(rhs)?;
                    if let Some(target) = self.variable_mut(*place) {
                        return builtins::arith::update(*op, target, &b).map(|()| Flow::Next).map_err(fail);
                    }
                }
                let value = self.eval_binary(*op, lhs, rhs, *span)?;
                self.store(*place, value, stmt.span)?;
            }
            StmtKind::AssignIndex { place, indices, value } => {
                let value = self.eval(value)?;
                let mut index_values = Vec::with_capacity(indices.len());
                for index in indices {
                    index_values.push(self.eval(index)?);
                }
                let location = self.location(stmt.span);
                let limit = self.limits.max_agg_len as u64;
                let target = self.place_mut(*place, stmt.span)?;
                // What the target stands for can grow by at most what the new value does.
                let grown = match target {
                    Value::Agg(agg) => agg.size().saturating_add(crate::value::weight(&value)),
                    _ => 0,
                };
                if grown > limit {
                    return Err(RuntimeError::new(ErrorKind::Value, size_message(limit)).at(location).into());
                }
                builtins::aggregates::assign_in(target, &index_values, value).map_err(|e| e.at(location))?;
            }
            StmtKind::InitNew(place, expr) => {
                let value = self.eval(expr)?;
                self.store(*place, value, stmt.span)?;
            }
            StmtKind::InitStatic(place, expr) => {
                if !self.place_is_set(*place) {
                    let value = self.eval(expr)?;
                    self.store(*place, value, stmt.span)?;
                }
            }
            StmtKind::If { cond, then_branch, else_branch } => {
                if self.holds(cond)? {
                    return self.exec(then_branch);
                } else if let Some(else_branch) = else_branch {
                    return self.exec(else_branch);
                }
            }
            StmtKind::While { cond, body } => loop {
                self.tick(stmt.span)?;
                if !self.holds(cond)? {
                    break;
                }
                match self.exec(body)? {
                    Flow::Next => {}
                    other => return Ok(other),
                }
            },
            StmtKind::Repeat { body, cond } => loop {
                self.tick(stmt.span)?;
                match self.exec_block(body)? {
                    Flow::Next => {}
                    other => return Ok(other),
                }
                if self.holds(cond)? {
                    break;
                }
            },
            StmtKind::Block(block) => return self.exec_block(block),
            StmtKind::For { var, first, last, step, body } => {
                return self.exec_for(*var, first, last, step.as_ref(), body, stmt.span);
            }
            StmtKind::Return(value) => {
                self.returned = match value {
                    Some(expr) => Some(self.eval(expr)?),
                    None => None,
                };
                return Ok(Flow::Return);
            }
            StmtKind::Branch(label) => {
                self.tick(stmt.span)?;
                return Ok(Flow::Branch(*label));
            }
            StmtKind::Try { body, var, handler } => {
                self.try_depth += 1;
                let result = self.exec_block(body);
                self.try_depth -= 1;
                return match result {
                    Err(exc) if exc.err.kind.is_catchable() => {
                        let value = self.error_value(&exc.err);
                        if let Some(var) = var {
                            self.store(*var, value, stmt.span)?;
                        }
                        self.exec_block(handler)
                    }
                    other => other,
                };
            }
            StmtKind::Cobegin { branches, slots } => return self.exec_cobegin(branches, *slots, stmt.span),
            StmtKind::Nop => {}
        }
        Ok(Flow::Next)
    }

    /// `<'KIND', 'message', line>` for `CATCH(ERR)`.
    fn error_value(&self, err: &RuntimeError) -> Value {
        let line = err.location.map_or(0, |loc| self.sources.line_col(loc.file, loc.span.start).line);
        Value::agg(vec![Value::str(err.kind.code()), Value::str(&err.message), Value::Int(line as i64)])
            .unwrap_or_else(|_| Value::empty_agg())
    }

    fn exec_for(
        &mut self,
        var: Place,
        first: &Expr,
        last: &Expr,
        step: Option<&Expr>,
        body: &Stmt,
        span: Span,
    ) -> R<Flow> {
        let first_value = self.eval(first)?;
        let last_value = self.eval(last)?;
        let step_value = match step {
            Some(expr) => self.eval(expr)?,
            None => Value::Int(1),
        };
        for (value, expr) in [(&first_value, first), (&last_value, last), (&step_value, step.unwrap_or(first))] {
            if !value.is_number() {
                return Err(self.fail(
                    expr.span,
                    ErrorKind::Type,
                    format!("FOR needs numbers, found {}", value.describe()),
                ));
            }
        }
        if step_value.as_f64() == Some(0.0) {
            return Err(self.fail(span, ErrorKind::Value, "the step of a FOR loop cannot be 0"));
        }
        if let (Value::Int(first), Value::Int(last), Value::Int(step)) = (&first_value, &last_value, &step_value) {
            let (mut current, last, step) = (*first, *last, *step);
            while (step > 0 && current <= last) || (step < 0 && current >= last) {
                self.tick(span)?;
                self.store(var, Value::Int(current), span)?;
                match self.exec(body)? {
                    Flow::Next => {}
                    other => return Ok(other),
                }
                match current.checked_add(step) {
                    Some(next) => current = next,
                    None => break,
                }
            }
        } else {
            let first = first_value.as_f64().unwrap_or(0.0);
            let last = last_value.as_f64().unwrap_or(0.0);
            let step = step_value.as_f64().unwrap_or(1.0);
            let mut count: u64 = 0;
            loop {
                // Computed from the start each pass, so rounding does not accumulate.
                let current = first + count as f64 * step;
                if (step > 0.0 && current > last) || (step < 0.0 && current < last) {
                    break;
                }
                self.tick(span)?;
                self.store(var, Value::Real(current), span)?;
                match self.exec(body)? {
                    Flow::Next => {}
                    other => return Ok(other),
                }
                count += 1;
            }
        }
        Ok(Flow::Next)
    }

    // ---- places ----

    fn global_name(&self, id: GlobalId) -> &str {
        &self.globals[id as usize].name
    }

    pub(super) fn store(&mut self, place: Place, value: Value, span: Span) -> R<()> {
        match place {
            Place::Local(slot) => self.stack[self.base + slot as usize] = Some(value),
            Place::Static(id) => self.statics[id as usize] = Some(value),
            Place::Global { id, create } => {
                let global = &mut self.globals[id as usize];
                match global.kind {
                    GlobalKind::Variable if create || global.value.is_some() => global.value = Some(value),
                    GlobalKind::Variable => {
                        let name = global.name.clone();
                        return Err(self.fail(
                            span,
                            ErrorKind::Name,
                            format!(
                                "{name} is not a parameter or declaration of this subroutine, and not a global; \
                                 declare it with '{name}: NEW ...;'"
                            ),
                        ));
                    }
                    GlobalKind::Constant => {
                        let message = format!("cannot assign to {}: it is a constant", global.name);
                        return Err(self.fail(span, ErrorKind::Name, message));
                    }
                    GlobalKind::Subr | GlobalKind::Builtin => {
                        let message = format!("cannot assign to {}: it is a subroutine", global.name);
                        return Err(self.fail(span, ErrorKind::Name, message));
                    }
                }
            }
        }
        Ok(())
    }

    /// The value of a variable that has one (what `Update` works on in place).
    #[inline(always)]
    fn variable_mut(&mut self, place: Place) -> Option<&mut Value> {
        match place {
            Place::Local(slot) => self.stack[self.base + slot as usize].as_mut(),
            Place::Static(id) => self.statics[id as usize].as_mut(),
            Place::Global { id, .. } => {
                let global = &mut self.globals[id as usize];
                if global.kind == GlobalKind::Variable { global.value.as_mut() } else { None }
            }
        }
    }

    fn place_is_set(&self, place: Place) -> bool {
        match place {
            Place::Local(slot) => self.stack[self.base + slot as usize].is_some(),
            Place::Static(id) => self.statics[id as usize].is_some(),
            Place::Global { id, .. } => self.globals[id as usize].value.is_some(),
        }
    }

    fn place_mut(&mut self, place: Place, span: Span) -> R<&mut Value> {
        let location = self.location(span);
        let unset = |name: &str| -> Box<Exc> {
            RuntimeError::new(ErrorKind::Name, format!("{name} has no value yet")).at(location).into()
        };
        match place {
            Place::Local(slot) => {
                let name = self.slot_name(slot);
                self.stack[self.base + slot as usize].as_mut().ok_or_else(|| unset(&name))
            }
            Place::Static(id) => {
                let name = format!("static #{id}");
                self.statics[id as usize].as_mut().ok_or_else(|| unset(&name))
            }
            Place::Global { id, .. } => {
                let global = &mut self.globals[id as usize];
                match global.kind {
                    GlobalKind::Variable => {
                        let name = global.name.clone();
                        global.value.as_mut().ok_or_else(|| unset(&name))
                    }
                    _ => {
                        let message = format!("cannot assign to an element of {}: it is not a variable", global.name);
                        Err(RuntimeError::new(ErrorKind::Name, message).at(location).into())
                    }
                }
            }
        }
    }

    /// The `'VALUE'` error at `span` for an aggregate that stands for more values than
    /// [`crate::eval::Limits::max_agg_len`] (see [`crate::value::Agg::size`]).
    #[cold]
    #[inline(never)]
    pub(crate) fn too_large(&self, span: Span) -> Box<Exc> {
        self.fail(span, ErrorKind::Value, size_message(self.limits.max_agg_len as u64))
    }

    pub(super) fn slot_name(&self, slot: u32) -> String {
        // The frame whose slots are in use: the innermost (a call register code made in
        // its own loop, not yet in `frames`, or the last there), or the one a paused
        // program's prompt runs in.
        let unmirrored = self.rets.get(self.mirrored..).and_then(<[_]>::last).map(|ret| ret.def());
        unmirrored
            .or_else(|| self.frames.iter().rev().find(|frame| frame.base == self.base).map(|frame| frame.def))
            .and_then(|def| self.defs.get(def as usize))
            .and_then(|subr| subr.slot_names.get(slot as usize).cloned())
            .unwrap_or_else(|| format!("local #{slot}"))
    }

    // ---- expressions ----

    /// Evaluates an expression that must have a value.
    pub(crate) fn eval(&mut self, expr: &Expr) -> R<Value> {
        match &expr.kind {
            ExprKind::Const(value) => Ok(value.clone()),
            ExprKind::Local(slot) => match &self.stack[self.base + *slot as usize] {
                Some(value) => Ok(value.clone()),
                None => {
                    Err(self.fail(expr.span, ErrorKind::Name, format!("{} has no value yet", self.slot_name(*slot))))
                }
            },
            ExprKind::Binary(op, lhs, rhs) => self.eval_binary(*op, lhs, rhs, expr.span),
            ExprKind::CallGlobal(id, args) => {
                let result = self.call_global(*id, args, expr.span)?;
                result.ok_or_else(|| self.no_value(*id, expr.span))
            }
            _ => self.eval_other(expr),
        }
    }

    #[inline]
    fn eval_binary(&mut self, op: BinOp, lhs: &Expr, rhs: &Expr, span: Span) -> R<Value> {
        // Numbers in variables and constants are combined where they stand, without a copy;
        // anything else is evaluated and combined in general.
        if let (Some(a), Some(b)) = (self.peek(lhs), self.peek(rhs))
            && let Some(value) = builtins::arith::fast_scalar(op, a, b)
        {
            return Ok(value);
        }
        let a = self.eval(lhs)?;
        let b = self.eval(rhs)?;
        if let Some(value) = builtins::arith::fast_scalar(op, &a, &b) {
            return Ok(value);
        }
        builtins::arith::binary(op, a, b, &self.limits).map_err(|e| e.at(self.location(span)).into())
    }

    /// The value of a constant or a variable that has one, by reference (nothing runs).
    #[inline]
    fn peek<'a>(&'a self, expr: &'a Expr) -> Option<&'a Value> {
        match &expr.kind {
            ExprKind::Const(value) => Some(value),
            ExprKind::Local(slot) => self.stack[self.base + *slot as usize].as_ref(),
            ExprKind::Global(id) => {
                let global = &self.globals[*id as usize];
                match global.kind {
                    GlobalKind::Variable | GlobalKind::Constant => global.value.as_ref(),
                    _ => None,
                }
            }
            _ => None,
        }
    }

    /// The less frequent expression kinds, kept out of [`Interpreter::eval`] so that its
    /// stack frame stays small on the hot path of every call and loop.
    #[inline(never)]
    fn eval_other(&mut self, expr: &Expr) -> R<Value> {
        match &expr.kind {
            ExprKind::Static(id) => match &self.statics[*id as usize] {
                Some(value) => Ok(value.clone()),
                None => {
                    Err(self.fail(expr.span, ErrorKind::Name, "a STATIC variable was read before its declaration ran"))
                }
            },
            ExprKind::Global(id) => {
                let global = &self.globals[*id as usize];
                match (global.kind, &global.value) {
                    (GlobalKind::Variable | GlobalKind::Constant, Some(value)) => Ok(value.clone()),
                    (GlobalKind::Subr | GlobalKind::Builtin, _) => {
                        let result = self.call_global(*id, &[], expr.span)?;
                        result.ok_or_else(|| self.no_value(*id, expr.span))
                    }
                    _ => Err(self.unknown(*id, expr.span)),
                }
            }
            ExprKind::Quote(id) => {
                let global = &self.globals[*id as usize];
                match (global.kind, &global.value) {
                    (GlobalKind::Subr | GlobalKind::Builtin, Some(value)) => Ok(value.clone()),
                    (_, Some(value)) => Err(self.fail(
                        expr.span,
                        ErrorKind::Type,
                        format!("${} quotes a subroutine, but {} is {}", global.name, global.name, value.describe()),
                    )),
                    (_, None) => Err(self.unknown(*id, expr.span)),
                }
            }
            ExprKind::Agg(items) => {
                let mut values = Vec::with_capacity(items.len());
                for item in items {
                    values.push(self.eval(item)?);
                }
                let value = Value::agg(values).map_err(|e| e.at(self.location(expr.span)))?;
                if let Value::Agg(agg) = &value
                    && agg.size() > self.limits.max_agg_len as u64
                {
                    return Err(self.too_large(expr.span));
                }
                Ok(value)
            }
            ExprKind::Neg(operand) => {
                let value = self.eval(operand)?;
                builtins::arith::negate(value).map_err(|e| e.at(self.location(expr.span)).into())
            }
            ExprKind::Not(operand) => {
                let value = self.eval(operand)?;
                Ok(Value::bool(!self.truthy(&value, operand.span)?))
            }
            ExprKind::And(lhs, rhs) => {
                let a = self.eval(lhs)?;
                if !self.truthy(&a, lhs.span)? {
                    return Ok(Value::Int(0));
                }
                let b = self.eval(rhs)?;
                Ok(Value::bool(self.truthy(&b, rhs.span)?))
            }
            ExprKind::Or(lhs, rhs) => {
                let a = self.eval(lhs)?;
                if self.truthy(&a, lhs.span)? {
                    return Ok(Value::Int(1));
                }
                let b = self.eval(rhs)?;
                Ok(Value::bool(self.truthy(&b, rhs.span)?))
            }
            ExprKind::If(cond, then_value, else_value) => {
                let c = self.eval(cond)?;
                if self.truthy(&c, cond.span)? { self.eval(then_value) } else { self.eval(else_value) }
            }
            ExprKind::CallValue(callee, args) => {
                let callee_value = self.eval(callee)?;
                let name = callee_value.repr();
                let result = self.apply(callee_value, args, expr.span)?;
                result.ok_or_else(|| self.fail(expr.span, ErrorKind::NoValue, format!("{name} returned no value")))
            }
            ExprKind::AssertCompare(assert) => {
                self.assert_compare(assert, expr.span)?;
                Err(self.fail(expr.span, ErrorKind::NoValue, "ASSERT returns no value, but a value is needed here"))
            }
            ExprKind::Const(_) | ExprKind::Local(_) | ExprKind::Binary(..) | ExprKind::CallGlobal(..) => {
                self.eval(expr)
            }
        }
    }

    /// Evaluates an expression statement, where a call may return nothing.
    pub(super) fn eval_opt(&mut self, expr: &Expr) -> R<Option<Value>> {
        match &expr.kind {
            ExprKind::Global(id) => {
                let global = &self.globals[*id as usize];
                match global.kind {
                    GlobalKind::Subr | GlobalKind::Builtin => self.call_global(*id, &[], expr.span),
                    _ => self.eval(expr).map(Some),
                }
            }
            ExprKind::CallGlobal(id, args) => self.call_global(*id, args, expr.span),
            ExprKind::CallValue(callee, args) => {
                let callee_value = self.eval(callee)?;
                self.apply(callee_value, args, expr.span)
            }
            ExprKind::AssertCompare(assert) => self.assert_compare(assert, expr.span).map(|()| None),
            _ => self.eval(expr).map(Some),
        }
    }

    /// `ASSERT(a op b [, message])`: a failure reports both sides' values.
    fn assert_compare(&mut self, assert: &AssertCompare, span: Span) -> R<()> {
        let lhs = self.eval(&assert.lhs)?;
        let rhs = self.eval(&assert.rhs)?;
        let holds = builtins::arith::binary(assert.op, lhs.clone(), rhs.clone(), &self.limits)
            .map_err(|e| e.at(self.location(assert.condition)))?;
        if builtins::testing::holds(&holds).map_err(|e| e.at(self.location(assert.condition)))? {
            return Ok(());
        }
        let message = match &assert.message {
            Some(message) => Some(self.eval(message)?),
            None => None,
        };
        let condition = self.sources.snippet(self.file, assert.condition).to_string();
        let report = builtins::testing::comparison_report(&condition, &lhs, &rhs, message.as_ref());
        Err(self.fail(span, ErrorKind::Assert, report))
    }

    pub(super) fn unknown(&self, id: GlobalId, span: Span) -> Box<Exc> {
        let name = self.global_name(id);
        self.fail(span, ErrorKind::Name, format!("unknown name {name}: it has not been assigned or defined"))
    }

    pub(super) fn no_value(&self, id: GlobalId, span: Span) -> Box<Exc> {
        let name = self.global_name(id);
        self.fail(span, ErrorKind::NoValue, format!("{name} returned no value, but a value is needed here"))
    }
}

pub(crate) fn arity_message(name: &str, min: usize, max: Option<usize>, found: usize) -> String {
    let expected = match max {
        Some(max) if max == min => format!("{min} argument{}", if min == 1 { "" } else { "s" }),
        Some(max) => format!("{min} to {max} arguments"),
        None => format!("at least {min} argument{}", if min == 1 { "" } else { "s" }),
    };
    format!("{name} takes {expected}, found {found}")
}

/// Why an aggregate is refused for what it stands for.
pub(crate) fn size_message(limit: u64) -> String {
    format!(
        "the aggregate would stand for more than {limit} values (its elements and theirs, an aggregate it holds counted each time it appears)"
    )
}
