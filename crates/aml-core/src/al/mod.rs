//! AL, Stanford's arm language (the textbook's section 9.2, Tables 9.2 to 9.7), as a second
//! surface language on AML's runtime: its own lexer and parser ([`lexer`], [`parser`]), a
//! checker of names, types and units that lowers the tree onto AML's ([`lower`], with the
//! types of [`types`]), and the AL runtime those statements call, written in AML
//! (`runtime.aml`, [`RUNTIME`]). [`crate::eval::Interpreter::compile_in`] compiles AL to the
//! same [`crate::eval::Unit`] AML compiles to, so everything that runs AML runs AL.

pub mod ast;
pub mod lexer;
pub mod lower;
pub mod parser;
pub mod print;
pub mod types;

pub use parser::{AlParsed, parse_al};

/// The AL runtime: the AML subroutines AL's statements lower onto (their names begin
/// `AL_`), loaded the first time an AL source is compiled.
pub const RUNTIME: &str = include_str!("runtime.aml");

/// The languages a source can be written in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lang {
    /// AML.
    #[default]
    Aml,
    /// AL.
    Al,
}

impl Lang {
    /// The language of a file by its extension: `.al` is AL, anything else AML.
    pub fn of_path(path: &std::path::Path) -> Lang {
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("al")) { Lang::Al } else { Lang::Aml }
    }

    /// By name: `aml` or `al` (any case).
    pub fn parse(name: &str) -> Option<Lang> {
        match name.to_ascii_lowercase().as_str() {
            "aml" => Some(Lang::Aml),
            "al" => Some(Lang::Al),
            _ => None,
        }
    }

    /// Whether `text` is the beginning of a source in this language that more lines could
    /// complete (its only syntax errors are at its end).
    pub fn is_incomplete(self, text: &str) -> bool {
        match self {
            Lang::Aml => crate::syntax::parse(text).is_incomplete(),
            Lang::Al => parse_al(text).is_incomplete(),
        }
    }

    /// `aml` or `al`.
    pub fn name(self) -> &'static str {
        match self {
            Lang::Aml => "aml",
            Lang::Al => "al",
        }
    }
}
