//! The evaluator: an [`Interpreter`] holds globals, subroutines, the attached robot and the
//! sources it has loaded, and runs compiled [`Unit`]s.
//!
//! Loading a source is two steps: [`Interpreter::compile`] parses it and resolves every name
//! (reporting syntax and compile errors, all at once), then [`Interpreter::run`] binds its
//! `SUBR`s and runs its statements. [`Interpreter::check`] does the first step and the
//! static checks (unknown names, arity) without running anything.
//!
//! Subroutines are called by name through the global table at every call, so redefining one
//! (at the REPL, or by loading a file again) takes effect at its next call, also for a program
//! that is running.

mod calls;
pub(crate) mod cobegin;
mod compile;
pub(crate) mod exec;
pub(crate) mod ir;
mod lang;
mod lower;
mod vm;
pub(crate) mod watch;

pub use crate::al::Lang;
use crate::builtins::{self, BuiltinId};
use crate::diagnostics::{Diagnostic, ErrorKind, Location, RuntimeError, Severity};
use crate::robot::{Robot, StopFlag};
use crate::source::{FileId, SourceMap, Span};
use crate::syntax;
use crate::value::Value;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

pub use exec::{ErrorHook, Resume};

/// Where `DISPLAY` and `WRITE` send their text.
pub trait Output: Send {
    /// Writes text (a `DISPLAY` line includes its newline).
    fn write(&mut self, text: &str);
}

/// What a program event is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgramEventKind {
    /// A statement is about to run.
    StatementStart,
    /// A statement has finished (normally or with an error).
    StatementEnd,
    /// A user subroutine is called (after its arguments are evaluated).
    Call,
    /// A user subroutine returns (or its call ends in an error).
    Return,
}

impl ProgramEventKind {
    /// The name traces use: `statement_start`, `statement_end`, `call`, `return`.
    pub fn name(self) -> &'static str {
        match self {
            ProgramEventKind::StatementStart => "statement_start",
            ProgramEventKind::StatementEnd => "statement_end",
            ProgramEventKind::Call => "call",
            ProgramEventKind::Return => "return",
        }
    }
}

/// One step of the program as an [`Observer`] sees it.
#[derive(Clone, Copy, Debug)]
pub struct ProgramEvent<'a> {
    /// What happened.
    pub kind: ProgramEventKind,
    /// The source's display name.
    pub file: &'a str,
    /// Where: the statement, or for a call and its return the call expression.
    pub at: crate::source::LineCol,
    /// The source text of the statement or call.
    pub text: &'a str,
    /// Call depth: 0 at top level, 1 inside a subroutine called from it, ...
    pub depth: usize,
    /// The `COBEGIN` branch that ran it (1, 2, ... in program order), or 0 outside one.
    pub branch: u32,
    /// For a statement, the subroutine it is in (`<top level>` outside any); for a call
    /// and its return, the subroutine called.
    pub subr: &'a str,
}

/// Watches a program run (a trace recorder). Called at every statement and user call when
/// installed, so it must be quick; with none installed the interpreter pays one branch.
pub trait Observer: Send {
    /// One event of the program.
    fn program_event(&mut self, event: &ProgramEvent<'_>);
}

/// Output that is thrown away (the default: the core does no I/O of its own).
#[derive(Debug, Default)]
pub struct DiscardOutput;

impl Output for DiscardOutput {
    fn write(&mut self, _text: &str) {}
}

/// Output collected in memory; clones share the buffer.
#[derive(Clone, Debug, Default)]
pub struct CaptureOutput(Arc<Mutex<String>>);

impl CaptureOutput {
    /// Takes everything written so far.
    pub fn take(&self) -> String {
        std::mem::take(&mut *self.0.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

impl Output for CaptureOutput {
    fn write(&mut self, text: &str) {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).push_str(text);
    }
}

/// Bounds on a run, so that no program can exhaust the host.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Deepest nesting of subroutine calls (a `'RECURSION'` error beyond it).
    pub max_call_depth: usize,
    /// Most elements one aggregate (or characters one string) may have.
    pub max_agg_len: usize,
    /// If set, the run stops with a `'STEPS'` error after this many statements, loop passes
    /// and calls (for fuzzing and sandboxes).
    pub max_steps: Option<u64>,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits { max_call_depth: 10_000, max_agg_len: 1 << 24, max_steps: None }
    }
}

/// A user subroutine: what `SUBR` compiles to.
#[derive(Debug)]
pub struct UserSubr {
    /// Its name, upper-cased.
    pub name: String,
    /// Parameter names in order.
    pub params: Vec<String>,
    pub(crate) defaults: Vec<Option<ir::Expr>>,
    pub(crate) n_required: usize,
    pub(crate) n_slots: usize,
    /// This definition's index in the interpreter's list of definitions.
    pub(crate) def_id: u32,
    /// The name of each frame slot (parameters first), for messages and the debugger.
    pub slot_names: Vec<String>,
    /// Its `STATIC` names and their cells.
    pub(crate) static_names: Vec<(String, u32)>,
    pub(crate) body: ir::Block,
    /// The body lowered to register code (`lower.rs`), which runs it unless an observer is
    /// installed (the tree-walker runs `body` then).
    pub(crate) code: lower::Code,
    /// The source it was defined in.
    pub file: FileId,
    /// The span of its declaration.
    pub span: Span,
}

/// A frame of a paused program, as [`Interpreter::paused_frames`] lists them.
#[derive(Clone, Debug)]
pub struct PausedFrame {
    /// The subroutine running in it, or `<top level>`.
    pub subr: String,
    /// Where it is: the statement that failed, or the call of the next frame in.
    pub location: Option<Location>,
    /// Its parameters, locals and statics, in slot order (statics last), `None` while unset.
    pub variables: Vec<(String, Option<Value>)>,
}

/// What a global name is bound to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum GlobalKind {
    /// Assigned or declared by the program; `value` may still be `None`.
    Variable,
    /// Predefined (`TRUE`, a robot's joint and sensor names): cannot be assigned.
    Constant,
    /// A user `SUBR`.
    Subr,
    /// A system subroutine.
    Builtin,
}

#[derive(Debug)]
pub(crate) struct Global {
    pub name: Arc<str>,
    pub kind: GlobalKind,
    pub value: Option<Value>,
}

/// A compiled source, ready to run.
#[derive(Debug)]
pub struct Unit {
    file: FileId,
    subrs: Vec<(ir::GlobalId, Arc<UserSubr>)>,
    main: ir::Block,
    /// The paused frame it was compiled to run in (its index in `Interpreter::frames` and
    /// the definition running there), if any.
    frame: Option<(usize, u32)>,
    /// Findings of the static checks (unknown names, wrong arity). They are errors to
    /// `aml check`; a run goes ahead, since a name may be bound by the time it is reached.
    pub findings: Vec<Diagnostic>,
}

impl Unit {
    /// The source this unit came from.
    pub fn file(&self) -> FileId {
        self.file
    }
}

/// Why evaluating a source failed.
#[derive(Debug)]
pub enum EvalError {
    /// It did not parse or compile; nothing ran.
    Syntax(Vec<Diagnostic>),
    /// It ran and stopped with an error.
    Runtime(RuntimeError),
}

/// Everything about one AML session.
pub struct Interpreter {
    pub(crate) globals: Vec<Global>,
    pub(crate) global_index: HashMap<Arc<str>, ir::GlobalId>,
    /// What the AL sources compiled so far defined (their variables' types, procedures).
    al_context: crate::al::lower::Context,
    pub(crate) statics: Vec<Option<Value>>,
    /// Frame slots of all active calls.
    pub(crate) stack: Vec<Option<Value>>,
    /// Start of the running subroutine's slots in `stack`.
    pub(crate) base: usize,
    /// The source of the running code, for error locations.
    pub(crate) file: FileId,
    pub(crate) depth: usize,
    /// Calls nested on the native stack (`Interpreter::enter`), for its checks of it.
    pub(crate) nested_enters: usize,
    pub(crate) sources: SourceMap,
    pub(crate) robot: Option<Box<dyn Robot>>,
    pub(crate) output: Box<dyn Output>,
    pub(crate) stop: StopFlag,
    pub(crate) limits: Limits,
    pub(crate) steps: u64,
    /// The global `SPEED` fraction.
    pub(crate) speed: f64,
    pub(crate) last_value: Option<Value>,
    /// The value of the `RETURN` that is ending the innermost call.
    pub(crate) returned: Option<Value>,
    pub(crate) error_hook: Option<Box<dyn ErrorHook>>,
    /// How many `TRY` bodies are running (errors inside them are not offered to the hook).
    pub(crate) try_depth: usize,
    /// The active user calls, innermost last.
    pub(crate) frames: Vec<exec::FrameInfo>,
    /// The calls register code made in its own loop, innermost last (`vm.rs`); the first
    /// `mirrored` of them are in `frames` too.
    pub(crate) rets: Vec<vm::Ret>,
    pub(crate) mirrored: usize,
    /// Which bindings of the globals' names (and observer and register code switches) are
    /// in force: a number no other bindings of any interpreter have had, renewed when they
    /// change, so that a call of register code may keep what it found (its `CallCache`).
    pub(crate) generation: u64,
    /// The top of the stack while register code runs (`vm.rs`): past it the stack may
    /// hold numbers frames left, until it is next synced.
    pub(crate) top: usize,
    /// The definition the innermost register-code loop runs (here to spare its registers).
    pub(crate) running: u32,
    /// The frame (an index into `frames`) whose names source compiled now sees, at a paused
    /// program's prompt (see [`Interpreter::inspect_frame`]).
    pub(crate) inspected: Option<usize>,
    /// Every subroutine definition compiled so far, by `UserSubr::def_id`; only ever added
    /// to, and shared with the register code's loops running (`vm.rs`).
    pub(crate) defs: Arc<Vec<Arc<UserSubr>>>,
    /// The span of the system subroutine call running now (for calls it makes back).
    pub(crate) call_span: Span,
    /// What the top levels of the sources compiled so far define, so that a later source
    /// (the next file of `aml check a.aml b.aml`) is checked knowing them.
    pub(crate) surveyed: compile::Surveyed,
    /// Who watches the program run, if anyone.
    pub(crate) observer: Option<Box<dyn Observer>>,
    /// What the program reported with `RESULT`, by name, in the order first reported.
    pub(crate) results: Vec<(String, Value)>,
    /// Whether an interrupt (Ctrl-C) is offered to the error hook like a runtime error, so
    /// that the REPL can pause the program rather than end it.
    pub(crate) pause_on_interrupt: bool,
    /// Whether subroutines run their register code (the default) or always the tree-walker
    /// ([`Interpreter::set_register_code`]).
    pub(crate) register_code: bool,
    /// The events of `EVENT`, `SIGNAL` and `WAIT`: name and signals not yet taken.
    pub(crate) events: Vec<(Arc<str>, u64)>,
    /// How many arms the robot whose names are bound has (0 without one): the prelude for
    /// arm 2 ([`PRELUDE_ARM2`]) is loaded with two or more.
    arms: usize,
    /// Which branch of a `COBEGIN` this interpreter runs (1, 2, ...), or 0 outside one.
    pub(crate) branch: u32,
    /// In a branch: its end of the baton (`cobegin.rs`).
    pub(crate) link: Option<cobegin::BranchLink>,
}

/// A number for `Interpreter::generation` that no interpreter has had.
pub(crate) fn next_generation() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl std::fmt::Debug for Interpreter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Interpreter").field("globals", &self.globals.len()).finish_non_exhaustive()
    }
}

impl Default for Interpreter {
    fn default() -> Self {
        Interpreter::new()
    }
}

/// The AML prelude (`GRASP`, `RELEASE`, `MOVEF`, `APPROACH`, `DEPART`), AML source that hosts
/// load with [`Interpreter::load_prelude`].
pub const PRELUDE: &str = include_str!("../prelude.aml");

/// The prelude's commands for a second arm (`GRASP2`, `RELEASE2`, `MOVEF2`, `APPROACH2`,
/// `DEPART2`), loaded beside [`PRELUDE`] when the robot has two arms or more.
pub const PRELUDE_ARM2: &str = include_str!("../prelude_arm2.aml");

/// The predefined constants every interpreter has.
const BASE_CONSTANTS: &[(&str, i64)] = &[("TRUE", 1), ("FALSE", 0), ("OUTSIDE", 1), ("INSIDE", 2)];

impl Interpreter {
    /// An interpreter with the system subroutines and constants, and no robot.
    pub fn new() -> Interpreter {
        let mut interp = Interpreter::blank();
        for id in BuiltinId::all() {
            interp.bind(id.name(), GlobalKind::Builtin, Value::Builtin(id));
        }
        for &(name, value) in BASE_CONSTANTS {
            interp.bind(name, GlobalKind::Constant, Value::Int(value));
        }
        interp
    }

    /// An interpreter with nothing bound.
    pub(crate) fn blank() -> Interpreter {
        Interpreter {
            globals: Vec::new(),
            global_index: HashMap::new(),
            al_context: Default::default(),
            statics: Vec::new(),
            stack: Vec::new(),
            base: 0,
            file: FileId(0),
            depth: 0,
            nested_enters: 0,
            sources: SourceMap::default(),
            robot: None,
            output: Box::new(DiscardOutput),
            stop: StopFlag::default(),
            limits: Limits::default(),
            steps: 0,
            speed: 1.0,
            last_value: None,
            error_hook: None,
            try_depth: 0,
            frames: Vec::new(),
            rets: Vec::new(),
            mirrored: 0,
            top: 0,
            running: 0,
            generation: next_generation(),
            inspected: None,
            defs: Arc::default(),
            returned: None,
            call_span: Span::default(),
            surveyed: compile::Surveyed::default(),
            observer: None,
            results: Vec::new(),
            pause_on_interrupt: false,
            register_code: true,
            events: Vec::new(),
            arms: 0,
            branch: 0,
            link: None,
        }
    }

    /// What the program reported with `RESULT(name, value)`: each name's latest value, in
    /// the order the names were first reported (a sweep's columns, `aml.sweep`).
    pub fn results(&self) -> &[(String, Value)] {
        &self.results
    }

    /// Whether user subroutines run as register code (the default: `lower.rs`, `vm.rs`) or
    /// on the tree-walking evaluator, which runs them anyway while an observer is
    /// installed. The two give the same results and errors; this is for testing
    /// that (the differential property test) and for measuring one against the other.
    pub fn set_register_code(&mut self, on: bool) {
        self.register_code = on;
        self.generation = next_generation();
    }

    /// Sets the run limits.
    pub fn set_limits(&mut self, limits: Limits) {
        self.limits = limits;
    }

    /// Where `DISPLAY` and `WRITE` write.
    pub fn set_output(&mut self, output: Box<dyn Output>) {
        self.output = output;
    }

    /// Installs (or with `None` removes) the observer of program events; returns the one
    /// it replaces.
    pub fn set_observer(&mut self, observer: Option<Box<dyn Observer>>) -> Option<Box<dyn Observer>> {
        self.generation = next_generation();
        std::mem::replace(&mut self.observer, observer)
    }

    /// Defines `name` as a function of the host (Python, say), callable from AML like a
    /// subroutine with `min_args` to `max_args` arguments. A later `SUBR` of the same name
    /// replaces it, and it replaces a subroutine or variable of that name; constants and
    /// system subroutines cannot be replaced.
    pub fn define_host(
        &mut self,
        name: &str,
        min_args: usize,
        max_args: Option<usize>,
        body: Arc<crate::value::HostBody>,
    ) -> Result<(), RuntimeError> {
        let upper = name.to_ascii_uppercase();
        let valid = upper.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && upper.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && crate::lexer::Keyword::from_word(&upper).is_none();
        if !valid {
            return Err(RuntimeError::new(ErrorKind::Value, format!("'{name}' is not an AML name")));
        }
        if let Some(&id) = self.global_index.get(upper.as_str()) {
            let global = &self.globals[id as usize];
            if global.value.is_some() && matches!(global.kind, GlobalKind::Constant | GlobalKind::Builtin) {
                return Err(RuntimeError::new(
                    ErrorKind::Value,
                    format!(
                        "{upper} is a {} and cannot be redefined",
                        if global.kind == GlobalKind::Constant { "constant" } else { "system subroutine" }
                    ),
                ));
            }
        }
        if max_args.is_some_and(|max| max < min_args) {
            return Err(RuntimeError::new(
                ErrorKind::Value,
                format!("{upper}: at most {max_args:?} arguments is fewer than at least {min_args}"),
            ));
        }
        let host = crate::value::HostFn { name: upper.as_str().into(), min_args, max_args, body };
        self.bind(&upper, GlobalKind::Subr, Value::Host(Arc::new(host)));
        Ok(())
    }

    /// Whether an interrupt is offered to the error hook (so a program stopped with Ctrl-C
    /// pauses like one stopped by an error, and `Retry` runs the interrupted statement
    /// again). The hook must clear the stop flag before anything more runs.
    pub fn set_pause_on_interrupt(&mut self, pause: bool) {
        self.pause_on_interrupt = pause;
    }

    /// Installs a hook called where an uncaught runtime error happens, with the program's
    /// state still intact (the REPL uses it to let the user fix and retry).
    pub fn set_error_hook(&mut self, hook: Option<Box<dyn ErrorHook>>) {
        self.error_hook = hook;
    }

    /// The flag that stops a running program when raised from another thread.
    pub fn stop_flag(&self) -> StopFlag {
        self.stop.clone()
    }

    /// Attaches a robot and binds its joint, group and sensor names as constants
    /// (joints as their numbers, groups as aggregates of numbers, sensors as name strings).
    pub fn attach_robot(&mut self, robot: Box<dyn Robot>) {
        let info = robot.info().clone();
        self.bind_robot_names(&info);
        self.robot = Some(robot);
    }

    /// Binds a robot's joint, group and sensor names as constants without attaching it, so
    /// a program can be checked (or run up to its first robot call) against that robot.
    pub fn bind_robot_names(&mut self, info: &crate::robot::RobotInfo) {
        for (idx, joint) in info.joints.iter().enumerate() {
            self.bind(&joint.name, GlobalKind::Constant, Value::Int(idx as i64 + 1));
        }
        for (name, joints) in &info.groups {
            let numbers = joints.iter().map(|&j| Value::Int(j as i64)).collect();
            let value = Value::agg(numbers).unwrap_or_else(|_| Value::empty_agg());
            self.bind(name, GlobalKind::Constant, value);
        }
        for sensor in &info.sensors {
            self.bind(&sensor.name, GlobalKind::Constant, Value::str(&sensor.name));
        }
        self.arms = info.arms.len();
    }

    /// Defines the prelude's subroutines (see [`PRELUDE`]). It only defines subroutines, so
    /// it can be loaded with or without a robot.
    pub fn load_prelude(&mut self) -> Result<(), EvalError> {
        self.eval_source("<prelude>", PRELUDE)?;
        if self.arms >= 2 {
            self.eval_source("<prelude>", PRELUDE_ARM2)?;
        }
        Ok(())
    }

    /// The attached robot, if any.
    pub fn robot(&self) -> Option<&dyn Robot> {
        self.robot.as_deref()
    }

    /// The attached robot, mutably.
    pub fn robot_mut(&mut self) -> Option<&mut (dyn Robot + 'static)> {
        self.robot.as_deref_mut()
    }

    /// Every source loaded so far.
    pub fn sources(&self) -> &SourceMap {
        &self.sources
    }

    /// Parses and compiles `text` (shown in messages as `name`). Syntax errors and compile
    /// errors (a bad label, a misplaced `SUBR`) come back all together.
    pub fn compile(&mut self, name: &str, text: &str) -> Result<Unit, Vec<Diagnostic>> {
        self.compile_as(name, text, false)
    }

    /// Compiles `text` as a library of the program it is: its `SUBR`s and its top-level
    /// assignments and declarations, without its other top-level statements (the calls,
    /// loops and conditionals that make it a program). `aml test` loads programs under test
    /// this way, so that a test can call their subroutines one by one.
    pub fn compile_library(&mut self, name: &str, text: &str) -> Result<Unit, Vec<Diagnostic>> {
        self.compile_as(name, text, true)
    }

    /// The frames of the program running now (a paused one, when an [`ErrorHook`] is
    /// looking at it), innermost first and the top level last: the subroutine running in
    /// each, where it is, and its variables (none listed for the top level, whose variables
    /// are [`Interpreter::variables`]). `at` is where the innermost frame is (the error's
    /// location); each outer one is where it called the next.
    pub fn paused_frames(&self, at: Option<Location>) -> Vec<PausedFrame> {
        let mut frames = Vec::with_capacity(self.frames.len() + 1);
        let mut location = at;
        for frame in self.frames.iter().rev() {
            let Some(subr) = self.defs.get(frame.def as usize) else { continue };
            let mut variables: Vec<(String, Option<Value>)> = subr
                .slot_names
                .iter()
                .enumerate()
                .map(|(slot, name)| (name.clone(), self.stack.get(frame.base + slot).cloned().flatten()))
                .collect();
            for (name, cell) in &subr.static_names {
                variables.push((name.clone(), self.statics.get(*cell as usize).cloned().flatten()));
            }
            frames.push(PausedFrame { subr: subr.name.clone(), location, variables });
            location = Some(frame.call);
        }
        frames.push(PausedFrame { subr: "<top level>".to_string(), location, variables: Vec::new() });
        frames
    }

    /// Chooses the frame of the running program whose names source compiled from now on
    /// sees (numbered as [`Interpreter::paused_frames`] lists them: 0 is the innermost): its
    /// parameters and locals by name, every other name a global, as at the top level. `None`,
    /// or the top level's number, compiles at the top level again. False (and nothing
    /// changed) when there is no such frame.
    pub fn inspect_frame(&mut self, frame: Option<usize>) -> bool {
        match frame {
            None => self.inspected = None,
            Some(n) if n == self.frames.len() => self.inspected = None,
            Some(n) if n < self.frames.len() => self.inspected = Some(self.frames.len() - 1 - n),
            Some(_) => return false,
        }
        true
    }

    /// The frame [`Interpreter::inspect_frame`] chose, numbered as it numbers them (the top
    /// level's number when none is).
    pub fn inspected_frame(&self) -> usize {
        match self.inspected {
            Some(index) if index < self.frames.len() => self.frames.len() - 1 - index,
            _ => self.frames.len(),
        }
    }

    fn compile_as(&mut self, name: &str, text: &str, library: bool) -> Result<Unit, Vec<Diagnostic>> {
        let file = self.sources.add(name, text);
        let mut parsed = syntax::parse(text);
        if library {
            parsed.program.stmts = lang::library_of(std::mem::take(&mut parsed.program.stmts), false);
        }
        let errors: Vec<Diagnostic> = parsed.errors.iter().map(|e| Diagnostic::syntax(file, e)).collect();
        self.finish_compile(file, &parsed.program, errors)
    }

    fn finish_compile(
        &mut self,
        file: FileId,
        program: &syntax::ast::Program,
        mut errors: Vec<Diagnostic>,
    ) -> Result<Unit, Vec<Diagnostic>> {
        let (unit, compile_errors) = compile::compile(self, file, program, self.inspected);
        errors.extend(compile_errors);
        if errors.is_empty() {
            Ok(unit)
        } else {
            errors.sort_by_key(|d| d.location.map(|l| l.span.start));
            Err(errors)
        }
    }

    /// Every problem `aml check` reports for a source: syntax and compile errors, then
    /// unknown names and calls with the wrong number of arguments. Nothing runs.
    pub fn check(&mut self, name: &str, text: &str) -> Vec<Diagnostic> {
        match self.compile(name, text) {
            Ok(unit) => unit.findings,
            Err(errors) => errors,
        }
    }

    /// Binds the unit's subroutines, then runs its statements. The value is that of the last
    /// top-level expression statement, if it had one.
    pub fn run(&mut self, unit: &Unit) -> Result<Option<Value>, RuntimeError> {
        for (id, subr) in &unit.subrs {
            let global = &mut self.globals[*id as usize];
            global.kind = GlobalKind::Subr;
            global.value = Some(Value::Subr(subr.clone()));
        }
        self.generation = next_generation();
        let _watch = watch::Watch::new(&self.stop, self.limits.max_steps);
        self.run_main(unit)
    }

    /// Compiles and runs a source.
    pub fn eval_source(&mut self, name: &str, text: &str) -> Result<Option<Value>, EvalError> {
        let unit = self.compile(name, text).map_err(EvalError::Syntax)?;
        self.run(&unit).map_err(EvalError::Runtime)
    }

    /// The value of a global variable or constant.
    pub fn global(&self, name: &str) -> Option<Value> {
        self.named(name, false)
    }

    /// A subroutine (user, system or host) by name, as the value `$NAME` would give.
    pub fn subroutine(&self, name: &str) -> Option<Value> {
        self.named(name, true)
    }

    /// The program's own subroutine of this name: one defined by a program, not a system
    /// subroutine, nor the prelude's or the AL runtime's (`PLANEX` binds its operators to
    /// these, so the prelude's `PICKUP` is not taken for a STRIPS operator's).
    pub fn program_subroutine(&self, name: &str) -> Option<Value> {
        let value = self.named(name, true)?;
        match &value {
            Value::Subr(subr) if !matches!(self.sources.name(subr.file), "<prelude>" | "<AL runtime>") => Some(value),
            _ => None,
        }
    }

    /// The value bound to a global name, if it is a subroutine (or, with `subroutine`
    /// false, a variable or constant).
    fn named(&self, name: &str, subroutine: bool) -> Option<Value> {
        let id = *self.global_index.get(name.to_ascii_uppercase().as_str())?;
        let global = &self.globals[id as usize];
        let is_subroutine = matches!(global.kind, GlobalKind::Subr | GlobalKind::Builtin);
        if is_subroutine == subroutine { global.value.clone() } else { None }
    }

    /// Sets (or creates) a global variable, as a top-level assignment would.
    pub fn set_global(&mut self, name: &str, value: Value) -> Result<(), RuntimeError> {
        let id = self.intern(&name.to_ascii_uppercase());
        let global = &mut self.globals[id as usize];
        match global.kind {
            GlobalKind::Variable => {
                global.value = Some(value);
                Ok(())
            }
            _ => Err(RuntimeError::new(ErrorKind::Name, format!("{} is not a variable", global.name))),
        }
    }

    /// Names and values of the global variables that have values, sorted by name.
    pub fn variables(&self) -> Vec<(String, Value)> {
        let mut vars: Vec<(String, Value)> = self
            .globals
            .iter()
            .filter(|g| g.kind == GlobalKind::Variable)
            .filter_map(|g| g.value.clone().map(|v| (g.name.to_string(), v)))
            .collect();
        vars.sort_by(|a, b| a.0.cmp(&b.0));
        vars
    }

    /// The user subroutines defined so far, sorted by name.
    pub fn subroutines(&self) -> Vec<Arc<UserSubr>> {
        let mut subrs: Vec<Arc<UserSubr>> = self
            .globals
            .iter()
            .filter_map(|g| match (&g.kind, &g.value) {
                (GlobalKind::Subr, Some(Value::Subr(subr))) => Some(subr.clone()),
                _ => None,
            })
            .collect();
        subrs.sort_by(|a, b| a.name.cmp(&b.name));
        subrs
    }

    /// Every name bound to something (for completion).
    pub fn bound_names(&self) -> Vec<String> {
        let mut names: Vec<String> =
            self.globals.iter().filter(|g| g.value.is_some()).map(|g| g.name.to_string()).collect();
        names.sort();
        names
    }

    /// Calls a subroutine value (user or system) with arguments.
    pub fn call(&mut self, callee: &Value, args: Vec<Value>) -> Result<Option<Value>, RuntimeError> {
        let _watch = watch::Watch::new(&self.stop, self.limits.max_steps);
        self.call_value(callee, args, Span::default()).map_err(|exc| exc.into_error())
    }

    /// The global `SPEED` fraction.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Renders an error with its source line and caret.
    pub fn render_error(&self, error: &RuntimeError, color: bool) -> String {
        error.to_diagnostic(&self.sources).render(&self.sources, color)
    }

    /// Renders any diagnostic against this interpreter's sources.
    pub fn render(&self, diagnostic: &Diagnostic, color: bool) -> String {
        diagnostic.render(&self.sources, color)
    }

    // ---- internals shared by the compiler and the evaluator ----

    fn bind(&mut self, name: &str, kind: GlobalKind, value: Value) {
        let id = self.intern(name);
        let global = &mut self.globals[id as usize];
        global.kind = kind;
        global.value = Some(value);
        self.generation = next_generation();
    }

    /// The id of a global name, creating an unbound variable entry if it is new.
    pub(crate) fn intern(&mut self, name: &str) -> ir::GlobalId {
        if let Some(&id) = self.global_index.get(name) {
            return id;
        }
        let name: Arc<str> = Arc::from(name);
        let id = self.globals.len() as ir::GlobalId;
        self.globals.push(Global { name: name.clone(), kind: GlobalKind::Variable, value: None });
        self.global_index.insert(name, id);
        id
    }

    pub(crate) fn location(&self, span: Span) -> Location {
        Location { file: self.file, span }
    }
}

/// Looks up the one-line help of a system subroutine: `(signature, description)`.
pub fn builtin_help(name: &str) -> Option<(&'static str, &'static str)> {
    builtins::lookup(&name.to_ascii_uppercase()).map(|id| (id.signature(), id.doc()))
}

/// The names of all system subroutines.
pub fn builtin_names() -> Vec<&'static str> {
    BuiltinId::all().map(|id| id.name()).collect()
}

pub(crate) fn finding(file: FileId, span: Span, code: &'static str, message: String) -> Diagnostic {
    Diagnostic {
        severity: Severity::Error,
        code,
        message,
        location: Some(Location { file, span }),
        label: Some("here".to_string()),
        notes: Vec::new(),
    }
}

pub(crate) fn compile_error(file: FileId, span: Span, message: String) -> Diagnostic {
    Diagnostic {
        severity: Severity::Error,
        code: "SYNTAX",
        message,
        location: Some(Location { file, span }),
        label: Some("here".to_string()),
        notes: Vec::new(),
    }
}
