//! The Python exceptions of `aml.errors`, built from the interpreter's diagnostics.
//!
//! The classes are defined in Python (`python/aml/errors.py`), where their attributes are
//! plain and typed; this module only fills them in.

use aml_core::diagnostics::{Diagnostic, ErrorKind, RuntimeError};
use aml_core::eval::Interpreter;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A failed compile or run, with everything the exception needs taken out of the
/// interpreter (so it can be made after the interpreter is released).
#[derive(Debug)]
pub enum Failure {
    Syntax {
        text: String,
        file: String,
        problems: Vec<(String, u32, u32, String)>,
    },
    Runtime {
        text: String,
        kind: ErrorKind,
        message: String,
        file: String,
        line: u32,
        column: u32,
        stack: Vec<(String, String, u32, u32)>,
    },
}

impl Failure {
    /// The syntax errors of a source.
    pub fn syntax(interp: &Interpreter, diagnostics: &[Diagnostic]) -> Failure {
        let sources = interp.sources();
        let text: String = diagnostics.iter().map(|d| interp.render(d, false)).collect();
        let problems: Vec<(String, u32, u32, String)> = diagnostics
            .iter()
            .map(|d| match d.location {
                Some(at) => {
                    let pos = sources.line_col(at.file, at.span.start);
                    (sources.name(at.file).to_string(), pos.line, pos.column, d.message.clone())
                }
                None => (String::new(), 0, 0, d.message.clone()),
            })
            .collect();
        let file = problems.first().map(|p| p.0.clone()).unwrap_or_default();
        Failure::Syntax { text: text.trim_end().to_string(), file, problems }
    }

    /// An uncaught runtime error.
    pub fn runtime(interp: &Interpreter, error: &RuntimeError) -> Failure {
        let sources = interp.sources();
        let (file, line, column) = match error.location {
            Some(at) => {
                let pos = sources.line_col(at.file, at.span.start);
                (sources.name(at.file).to_string(), pos.line, pos.column)
            }
            None => (String::new(), 0, 0),
        };
        let stack = error
            .stack
            .iter()
            .map(|entry| {
                let pos = sources.line_col(entry.location.file, entry.location.span.start);
                (entry.subr.clone(), sources.name(entry.location.file).to_string(), pos.line, pos.column)
            })
            .collect();
        Failure::Runtime {
            text: interp.render_error(error, false).trim_end().to_string(),
            kind: error.kind,
            message: error.message.clone(),
            file,
            line,
            column,
            stack,
        }
    }

    /// The error's kind, for a runtime error.
    pub fn kind(&self) -> Option<ErrorKind> {
        match self {
            Failure::Runtime { kind, .. } => Some(*kind),
            Failure::Syntax { .. } => None,
        }
    }

    /// The runtime error's message.
    pub fn message(&self) -> &str {
        match self {
            Failure::Runtime { message, .. } => message,
            Failure::Syntax { text, .. } => text,
        }
    }

    /// The exception: `AmlSyntaxError`, `ProtectiveStop` for a protective stop, `LimitError`
    /// for a refused target, `AmlRuntimeError` for any other.
    pub fn into_py_err(self, py: Python<'_>) -> PyErr {
        let build = || -> PyResult<PyErr> {
            let errors = py.import("aml.errors")?;
            let kwargs = PyDict::new(py);
            let (class, text) = match self {
                Failure::Syntax { text, file, problems } => {
                    let problem = errors.getattr("Problem")?;
                    let (line, column, message) =
                        problems.first().map_or((0, 0, String::new()), |p| (p.1, p.2, p.3.clone()));
                    let list = problems.into_iter().map(|p| problem.call1(p)).collect::<PyResult<Vec<_>>>()?;
                    kwargs.set_item("file", file)?;
                    kwargs.set_item("line", line)?;
                    kwargs.set_item("column", column)?;
                    kwargs.set_item("message", message)?;
                    kwargs.set_item("problems", list)?;
                    ("AmlSyntaxError", text)
                }
                Failure::Runtime { text, kind, message, file, line, column, stack } => {
                    let entry = errors.getattr("StackEntry")?;
                    let list = stack.into_iter().map(|e| entry.call1(e)).collect::<PyResult<Vec<_>>>()?;
                    kwargs.set_item("kind", kind.code())?;
                    kwargs.set_item("message", message)?;
                    kwargs.set_item("file", file)?;
                    kwargs.set_item("line", line)?;
                    kwargs.set_item("column", column)?;
                    kwargs.set_item("stack", list)?;
                    let class = match kind {
                        ErrorKind::Collision => "ProtectiveStop",
                        ErrorKind::Limit => "LimitError",
                        _ => "AmlRuntimeError",
                    };
                    (class, text)
                }
            };
            let error = errors.getattr(class)?.call((text,), Some(&kwargs))?;
            Ok(PyErr::from_value(error))
        };
        build().unwrap_or_else(|err| err)
    }
}

/// An `aml.errors` exception of class `class` with a message.
pub fn aml_error(py: Python<'_>, class: &str, message: impl Into<String>) -> PyErr {
    let message = message.into();
    let build = || -> PyResult<PyErr> {
        let error = py.import("aml.errors")?.getattr(class)?.call1((message,))?;
        Ok(PyErr::from_value(error))
    };
    build().unwrap_or_else(|err| err)
}

/// The Python exception for a file that exists but is refused (not a regular file, too
/// large, not text): `OSError` saying why.
pub fn unreadable(path: &std::path::Path, reason: &str, what: &str) -> PyErr {
    PyOSError::new_err(format!("cannot read {what} {}: {reason}", path.display()))
}

/// The Python exception for a file that cannot be read: `FileNotFoundError` (with the file
/// name) when it does not exist, else `OSError` saying why.
pub fn file_error(path: &std::path::Path, error: &std::io::Error, what: &str) -> PyErr {
    let name = path.display().to_string();
    match error.kind() {
        std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err((2, format!("{what} {name} does not exist"), name))
        }
        _ => PyOSError::new_err(format!("cannot read {what} {name}: {error}")),
    }
}
