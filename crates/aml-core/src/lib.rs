//! The AML language: lexer, parser, evaluator, values, system subroutines, and the
//! interface through which programs drive a robot.
//!
//! This crate does no I/O. It reads no files, prints nothing and knows no simulator: a host
//! (the `aml` binary, the Python bindings, a test) hands it source text, gives it an
//! [`eval::Output`] for `DISPLAY`, and attaches a [`robot::Robot`].
//!
//! ```
//! use aml_core::eval::Interpreter;
//! let mut interp = Interpreter::new();
//! let value = interp.eval_source("<example>", "FIB: SUBR(N); RETURN(IF N LT 2 THEN N ELSE FIB(N-1) + FIB(N-2)); END; FIB(10);");
//! assert_eq!(value.ok().flatten().map(|v| v.repr()), Some("55".to_string()));
//! ```

pub mod al;
pub mod builtins;
pub mod diagnostics;
pub mod eval;
pub mod lexer;
pub mod robot;
pub mod source;
pub mod syntax;
pub mod value;

pub use diagnostics::{Diagnostic, ErrorKind, RuntimeError, SyntaxError};
pub use eval::{EvalError, Interpreter, Limits, Unit};
pub use value::Value;
