//! AL, Stanford's arm language (the textbook's section 9.2, Tables 9.2 to 9.7), as a second
//! surface language: its own lexer and parser here, beside AML's (`crate::lexer`,
//! `crate::syntax`). What is built so far: the tokens and the syntax tree with every syntax
//! error located, and the tree printed back for golden tests ([`print`]); `aml check` reads
//! `.al` files with them. Running AL (the checker of types and units, and the lowering onto
//! the compiled form AML runs) is not built yet.

pub mod ast;
pub mod lexer;
pub mod parser;
pub mod print;

pub use parser::{AlParsed, parse_al};
