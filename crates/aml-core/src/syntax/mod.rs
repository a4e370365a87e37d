//! The syntax layer: the tree ([`ast`]), the parser that never fails ([`parser`]), and a
//! printer for the tree ([`print`]). It knows nothing of values or evaluation.

pub mod ast;
pub mod parser;
pub mod print;

pub use parser::{Parsed, parse};
