//! Errors a user sees: their kinds, their data, and how they are rendered.
//!
//! Syntax errors, check findings and runtime errors all become a [`Diagnostic`] (a message,
//! a location, notes) which [`Diagnostic::render`] turns into text with the source line and a
//! caret (ariadne). Rendering needs the [`SourceMap`]; nothing here prints.

use crate::source::{FileId, SourceMap, Span};
use std::fmt;

/// The kind of a runtime error, as AML code sees it in `CATCH(ERR)`: `ERR(1)` is the code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// An unknown name, a variable read before it was given a value, or an assignment to a
    /// name that cannot be assigned.
    Name,
    /// An operand or argument of the wrong type.
    Type,
    /// Aggregates whose shapes do not fit the operation.
    Shape,
    /// An index outside an aggregate or string.
    Index,
    /// A call with the wrong number of arguments.
    Arity,
    /// Division by zero, integer overflow, or a result that is not a finite number.
    Arith,
    /// An argument of the right type with a value the operation cannot take.
    Value,
    /// A subroutine returned no value where one was needed.
    NoValue,
    /// Raised by `RAISE`.
    User,
    /// An `ASSERT` or `ASSERT_NEAR` that did not hold.
    Assert,
    /// Too many nested calls.
    Recursion,
    /// A robot call without a robot attached.
    NoRobot,
    /// A target outside a joint's travel, refused before the arm moved.
    Limit,
    /// A protective stop: the arm touched something during an unguarded move.
    Collision,
    /// No joint solution for a frame.
    Reach,
    /// No collision-free path to the goal within the planning limit (`FREEMOVE`).
    NoPath,
    /// Any other fault the robot reports.
    Robot,
    /// No plan: the task is unsolvable, or the search gave up (`PLAN`, `PLANEX`).
    Plan,
    /// Every branch of a `COBEGIN` left waits on an event no branch can signal (or a
    /// `WAIT` outside `COBEGIN` on an event with no signal, which nothing could give).
    Deadlock,
    /// `ABORT`: ends the program; not catchable.
    Abort,
    /// Stopped by the user (Ctrl-C); not catchable.
    Interrupt,
    /// Stopped by the wall-time limit; not catchable.
    Timeout,
    /// The evaluation step budget ran out; not catchable.
    StepLimit,
}

impl ErrorKind {
    /// The upper-case code AML code sees (`'TYPE'`, `'LIMIT'`, ...).
    pub fn code(self) -> &'static str {
        match self {
            ErrorKind::Name => "NAME",
            ErrorKind::Type => "TYPE",
            ErrorKind::Shape => "SHAPE",
            ErrorKind::Index => "INDEX",
            ErrorKind::Arity => "ARITY",
            ErrorKind::Arith => "ARITH",
            ErrorKind::Value => "VALUE",
            ErrorKind::NoValue => "NOVALUE",
            ErrorKind::User => "USER",
            ErrorKind::Assert => "ASSERT",
            ErrorKind::Recursion => "RECURSION",
            ErrorKind::NoRobot => "NOROBOT",
            ErrorKind::Limit => "LIMIT",
            ErrorKind::Collision => "COLLISION",
            ErrorKind::Reach => "REACH",
            ErrorKind::NoPath => "NOPATH",
            ErrorKind::Robot => "ROBOT",
            ErrorKind::Plan => "PLAN",
            ErrorKind::Deadlock => "DEADLOCK",
            ErrorKind::Abort => "ABORT",
            ErrorKind::Interrupt => "INTERRUPT",
            ErrorKind::Timeout => "TIMEOUT",
            ErrorKind::StepLimit => "STEPS",
        }
    }

    /// The kind with this code, for `RAISE` of a caught error.
    pub fn from_code(code: &str) -> Option<ErrorKind> {
        ErrorKind::ALL.iter().copied().find(|kind| kind.code().eq_ignore_ascii_case(code))
    }

    /// Every kind, in declaration order.
    pub const ALL: [ErrorKind; 23] = [
        ErrorKind::Name,
        ErrorKind::Type,
        ErrorKind::Shape,
        ErrorKind::Index,
        ErrorKind::Arity,
        ErrorKind::Arith,
        ErrorKind::Value,
        ErrorKind::NoValue,
        ErrorKind::User,
        ErrorKind::Assert,
        ErrorKind::Recursion,
        ErrorKind::NoRobot,
        ErrorKind::Limit,
        ErrorKind::Collision,
        ErrorKind::Reach,
        ErrorKind::NoPath,
        ErrorKind::Robot,
        ErrorKind::Plan,
        ErrorKind::Deadlock,
        ErrorKind::Abort,
        ErrorKind::Interrupt,
        ErrorKind::Timeout,
        ErrorKind::StepLimit,
    ];

    /// Whether `TRY ... CATCH` can catch it. `ABORT`, interrupts, the time limit and the
    /// step budget end the program whatever it does.
    pub fn is_catchable(self) -> bool {
        !matches!(self, ErrorKind::Abort | ErrorKind::Interrupt | ErrorKind::Timeout | ErrorKind::StepLimit)
    }

    /// A short lower-case description used as the headline prefix.
    pub fn describe(self) -> &'static str {
        match self {
            ErrorKind::Name => "name error",
            ErrorKind::Type => "type error",
            ErrorKind::Shape => "shape error",
            ErrorKind::Index => "index error",
            ErrorKind::Arity => "wrong number of arguments",
            ErrorKind::Arith => "arithmetic error",
            ErrorKind::Value => "bad value",
            ErrorKind::NoValue => "no value",
            ErrorKind::User => "raised",
            ErrorKind::Assert => "assertion failed",
            ErrorKind::Recursion => "recursion too deep",
            ErrorKind::NoRobot => "no robot",
            ErrorKind::Limit => "joint limit",
            ErrorKind::Collision => "protective stop",
            ErrorKind::Reach => "out of reach",
            ErrorKind::NoPath => "no path",
            ErrorKind::Robot => "robot fault",
            ErrorKind::Plan => "no plan",
            ErrorKind::Deadlock => "deadlock",
            ErrorKind::Abort => "aborted",
            ErrorKind::Interrupt => "interrupted",
            ErrorKind::Timeout => "time limit",
            ErrorKind::StepLimit => "step budget exhausted",
        }
    }
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.code())
    }
}

/// A place in a loaded source.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Location {
    /// Which source.
    pub file: FileId,
    /// Where in it.
    pub span: Span,
}

/// One entry of a runtime error's call stack: the subroutine that was running and where it
/// was when the error passed through it (innermost first).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StackEntry {
    /// The subroutine's name (`<top level>` for a file's own statements).
    pub subr: String,
    /// The call or statement that was running in it.
    pub location: Location,
}

/// A runtime error: its kind, a sentence saying what was expected and found, where it
/// happened, and the call stack it unwound.
#[derive(Clone, Debug, PartialEq)]
pub struct RuntimeError {
    /// What went wrong, as a kind AML code can test.
    pub kind: ErrorKind,
    /// Lower case, no trailing period: "expected a number, found a string".
    pub message: String,
    /// The expression or statement that failed, when known.
    pub location: Option<Location>,
    /// The calls the error passed through, innermost first.
    pub stack: Vec<StackEntry>,
}

impl RuntimeError {
    /// An error with no location yet; the evaluator adds one as it unwinds.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> RuntimeError {
        RuntimeError { kind, message: message.into(), location: None, stack: Vec::new() }
    }

    /// Sets the location unless one is already set.
    pub fn at(mut self, location: Location) -> RuntimeError {
        self.location.get_or_insert(location);
        self
    }

    /// The diagnostic to render for this error.
    pub fn to_diagnostic(&self, sources: &SourceMap) -> Diagnostic {
        // Consecutive identical entries (deep recursion) are shown once with a count, and a
        // long stack keeps its innermost and outermost calls.
        let mut groups: Vec<(&StackEntry, usize)> = Vec::new();
        for entry in &self.stack {
            match groups.last_mut() {
                Some((last, count)) if *last == entry => *count += 1,
                _ => groups.push((entry, 1)),
            }
        }
        const SHOWN: usize = 8;
        let mut notes = Vec::new();
        for (idx, (entry, count)) in groups.iter().enumerate() {
            if groups.len() > 2 * SHOWN && idx == SHOWN {
                notes.push(format!("... {} more calls ...", groups.len() - 2 * SHOWN));
            }
            if groups.len() > 2 * SHOWN && idx >= SHOWN && idx < groups.len() - SHOWN {
                continue;
            }
            let pos = sources.line_col(entry.location.file, entry.location.span.start);
            let repeat = if *count > 1 { format!(" ({count} times)") } else { String::new() };
            notes.push(format!(
                "in {} at {}:{}:{}{repeat}",
                entry.subr,
                sources.name(entry.location.file),
                pos.line,
                pos.column
            ));
        }
        Diagnostic {
            severity: Severity::Error,
            code: self.kind.code(),
            message: format!("{}: {}", self.kind.describe(), self.message),
            location: self.location,
            label: Some("here".to_string()),
            notes,
        }
    }
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.kind.describe(), self.message)
    }
}

impl std::error::Error for RuntimeError {}

/// A syntax error. The parser collects all of them; `incomplete` marks one caused only by
/// the input ending early, so the REPL can ask for another line instead.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SyntaxError {
    /// Where, in the source being parsed.
    pub span: Span,
    /// "expected ';' after the statement, found 'END'".
    pub message: String,
    /// True when the error is at the end of the input (more text could fix it).
    pub incomplete: bool,
}

/// How serious a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The program cannot run, or did not run to its end.
    Error,
    /// Worth a look; the program may still be right.
    Warning,
}

/// Anything shown to a user about a place in a source.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// The kind's code: `SYNTAX`, `NAME`, `TYPE`, ...
    pub code: &'static str,
    /// The headline.
    pub message: String,
    /// Where, if known.
    pub location: Option<Location>,
    /// Text under the caret (defaults to nothing).
    pub label: Option<String>,
    /// Further lines: the call stack, a hint.
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// A syntax error in `file` as a diagnostic.
    pub fn syntax(file: FileId, error: &SyntaxError) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            code: "SYNTAX",
            message: format!("syntax error: {}", error.message),
            location: Some(Location { file, span: error.span }),
            label: Some("here".to_string()),
            notes: Vec::new(),
        }
    }

    /// A problem of an AL program's names, types or units, found before it runs.
    pub fn al(file: FileId, error: &crate::al::lower::AlError) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            code: "TYPE",
            message: error.message.clone(),
            location: Some(Location { file, span: error.span }),
            label: Some("here".to_string()),
            notes: Vec::new(),
        }
    }

    /// The `file:line:column` of the diagnostic, if it has a location.
    pub fn position(&self, sources: &SourceMap) -> Option<String> {
        let location = self.location?;
        let pos = sources.line_col(location.file, location.span.start);
        Some(format!("{}:{}:{}", sources.name(location.file), pos.line, pos.column))
    }

    /// Renders the diagnostic with the source line and a caret. `color` adds ANSI colours.
    pub fn render(&self, sources: &SourceMap, color: bool) -> String {
        use ariadne::{Config, IndexType, Label, Report, ReportKind};
        let kind = match self.severity {
            Severity::Error => ReportKind::Error,
            Severity::Warning => ReportKind::Warning,
        };
        let config = Config::default().with_color(color).with_index_type(IndexType::Byte);
        let source = self.location.and_then(|loc| sources.get(loc.file).map(|s| (loc, s)));
        let Some((location, source)) = source else {
            let mut text = format!("[{}] {}\n", self.code, self.message);
            for note in &self.notes {
                text.push_str(&format!("  = {note}\n"));
            }
            return text;
        };
        let len = source.text.len();
        let start = (location.span.start as usize).min(len);
        let end = (location.span.end as usize).clamp(start, len);
        let id = source.name.as_str();
        let mut label = Label::new((id, start..end));
        if let Some(text) = &self.label {
            label = label.with_message(text);
        }
        let mut report = Report::build(kind, (id, start..end))
            .with_config(config)
            .with_code(self.code)
            .with_message(&self.message)
            .with_label(label);
        for note in &self.notes {
            report = report.with_note(note);
        }
        let mut out = Vec::new();
        let cache = (id, ariadne::Source::from(source.text.as_ref()));
        if report.finish().write(cache, &mut out).is_err() {
            return format!("[{}] {}\n", self.code, self.message);
        }
        String::from_utf8_lossy(&out).into_owned()
    }
}
