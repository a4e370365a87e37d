//! Turns AL source text into tokens.
//!
//! AL as the textbook prints it (section 9.2, Tables 9.2 to 9.7): `{ comments }`, `←` (or
//! `:=`) for assignment, `⊗` for the arm's current location (also as the textbook file spells
//! it, `$\otimes$`), `≤ ≥ ≠` beside `<= >= <>`, double-quoted strings, and names and words
//! in any case (upper-cased here, as AML's are). A character AL has no use for becomes a
//! [`AlTokenKind::Error`] token and lexing goes on, so every mistake in a file is reported.

use crate::source::Span;

/// A token and where it is.
#[derive(Clone, Debug, PartialEq)]
pub struct AlToken {
    /// What it is.
    pub kind: AlTokenKind,
    /// Where it is, as byte offsets.
    pub span: Span,
}

/// The kinds of AL token.
#[derive(Clone, Debug, PartialEq)]
pub enum AlTokenKind {
    /// A name, upper-cased.
    Ident(String),
    /// An integer literal.
    Int(i64),
    /// A real literal.
    Real(f64),
    /// A string literal, its quotes removed (a doubled `""` is one `"`).
    Str(String),
    /// A reserved word.
    Keyword(AlKeyword),
    /// `←` or `:=`
    Assign,
    /// `⊗` (or `$\otimes$`): where the arm is now.
    Here,
    /// `(`
    LParen,
    /// `)`
    RParen,
    /// `,`
    Comma,
    /// `;`
    Semi,
    /// `:`
    Colon,
    /// `.` (the one after the program's last `END name`)
    Dot,
    /// `+`
    Plus,
    /// `-`
    Minus,
    /// `*`
    Star,
    /// `/`
    Slash,
    /// `=`
    Eq,
    /// `≠` or `<>`
    Ne,
    /// `<`
    Lt,
    /// `>`
    Gt,
    /// `≤` or `<=`
    Le,
    /// `≥` or `>=`
    Ge,
    /// Something that is not a token; the message says what.
    Error(String),
    /// The end of the input.
    Eof,
}

crate::lexer::keyword_enum! {
    /// The reserved words of AL.
    AlKeyword {
        Begin => "BEGIN",
        End => "END",
        If => "IF",
        Then => "THEN",
        Else => "ELSE",
        Do => "DO",
        Until => "UNTIL",
        While => "WHILE",
        For => "FOR",
        Step => "STEP",
        To => "TO",
        Via => "VIA",
        With => "WITH",
        On => "ON",
        Move => "MOVE",
        Open => "OPEN",
        Close => "CLOSE",
        Directly => "DIRECTLY",
        Wrt => "WRT",
        Abort => "ABORT",
        Affix => "AFFIX",
        Unfix => "UNFIX",
        Rigidly => "RIGIDLY",
        Cobegin => "COBEGIN",
        Coend => "COEND",
        Signal => "SIGNAL",
        Wait => "WAIT",
        Procedure => "PROCEDURE",
        Return => "RETURN",
        And => "AND",
        Or => "OR",
        Not => "NOT",
    }
}

impl AlTokenKind {
    /// How the token reads in an error message ("'END'", "the name A", "the end of the input").
    pub fn describe(&self) -> String {
        match self {
            AlTokenKind::Ident(name) => format!("the name {name}"),
            AlTokenKind::Int(value) => format!("the number {value}"),
            AlTokenKind::Real(value) => format!("the number {value}"),
            AlTokenKind::Str(_) => "a string".to_string(),
            AlTokenKind::Keyword(k) => format!("'{}'", k.as_str()),
            AlTokenKind::Error(message) => message.clone(),
            AlTokenKind::Eof => "the end of the input".to_string(),
            other => format!("'{}'", other.punct_text()),
        }
    }

    /// A punctuation token as AL writes it.
    pub fn punct_text(&self) -> &'static str {
        match self {
            AlTokenKind::Assign => "←",
            AlTokenKind::Here => "⊗",
            AlTokenKind::LParen => "(",
            AlTokenKind::RParen => ")",
            AlTokenKind::Comma => ",",
            AlTokenKind::Semi => ";",
            AlTokenKind::Colon => ":",
            AlTokenKind::Dot => ".",
            AlTokenKind::Plus => "+",
            AlTokenKind::Minus => "-",
            AlTokenKind::Star => "*",
            AlTokenKind::Slash => "/",
            AlTokenKind::Eq => "=",
            AlTokenKind::Ne => "≠",
            AlTokenKind::Lt => "<",
            AlTokenKind::Gt => ">",
            AlTokenKind::Le => "≤",
            AlTokenKind::Ge => "≥",
            _ => "?",
        }
    }
}

/// How the textbook's file spells `⊗` (a LaTeX formula in its Markdown).
const OTIMES_LATEX: &str = "$\\otimes$";

/// Tokenises a whole source; the last token is [`AlTokenKind::Eof`].
pub fn tokenize(text: &str) -> Vec<AlToken> {
    let mut tokens = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    let span = |start: usize, end: usize| Span::new(start as u32, end as u32);
    while i < text.len() {
        let c = text[i..].chars().next().unwrap_or(' ');
        let start = i;
        let mut push = |kind: AlTokenKind, end: usize| tokens.push(AlToken { kind, span: span(start, end) });
        if c.is_whitespace() {
            i += c.len_utf8();
            continue;
        }
        if c == '{' {
            // A comment runs to the next `}`; one left open is an error at its `{`.
            match text[i + 1..].find('}') {
                Some(close) => i += close + 2,
                None => {
                    push(AlTokenKind::Error("a comment '{' that is never closed with '}'".to_string()), i + 1);
                    i = text.len();
                }
            }
            continue;
        }
        if text[i..].starts_with(OTIMES_LATEX) {
            push(AlTokenKind::Here, i + OTIMES_LATEX.len());
            i += OTIMES_LATEX.len();
            continue;
        }
        if c.is_ascii_alphabetic() || c == '_' {
            let end =
                text[i..].find(|ch: char| !(ch.is_ascii_alphanumeric() || ch == '_')).map_or(text.len(), |n| i + n);
            let word = text[i..end].to_ascii_uppercase();
            let kind = match AlKeyword::from_word(&word) {
                Some(keyword) => AlTokenKind::Keyword(keyword),
                None => AlTokenKind::Ident(word),
            };
            push(kind, end);
            i = end;
            continue;
        }
        if c.is_ascii_digit() || (c == '.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let (kind, end) = number(text, i);
            push(kind, end);
            i = end;
            continue;
        }
        if c == '"' {
            let (kind, end) = string(text, i);
            push(kind, end);
            i = end;
            continue;
        }
        let two = text.get(i..i + 2).unwrap_or("");
        let (kind, len) = match (c, two) {
            (_, ":=") => (AlTokenKind::Assign, 2),
            (_, "<=") => (AlTokenKind::Le, 2),
            (_, ">=") => (AlTokenKind::Ge, 2),
            (_, "<>") => (AlTokenKind::Ne, 2),
            ('←', _) => (AlTokenKind::Assign, c.len_utf8()),
            ('⊗', _) => (AlTokenKind::Here, c.len_utf8()),
            ('≤', _) => (AlTokenKind::Le, c.len_utf8()),
            ('≥', _) => (AlTokenKind::Ge, c.len_utf8()),
            ('≠', _) => (AlTokenKind::Ne, c.len_utf8()),
            ('(', _) => (AlTokenKind::LParen, 1),
            (')', _) => (AlTokenKind::RParen, 1),
            (',', _) => (AlTokenKind::Comma, 1),
            (';', _) => (AlTokenKind::Semi, 1),
            (':', _) => (AlTokenKind::Colon, 1),
            ('.', _) => (AlTokenKind::Dot, 1),
            ('+', _) => (AlTokenKind::Plus, 1),
            ('-', _) => (AlTokenKind::Minus, 1),
            ('*', _) => (AlTokenKind::Star, 1),
            ('/', _) => (AlTokenKind::Slash, 1),
            ('=', _) => (AlTokenKind::Eq, 1),
            ('<', _) => (AlTokenKind::Lt, 1),
            ('>', _) => (AlTokenKind::Gt, 1),
            ('}', _) => (AlTokenKind::Error("a '}' with no '{' opening a comment before it".to_string()), 1),
            _ => (AlTokenKind::Error(format!("the character '{c}', which AL does not use")), c.len_utf8()),
        };
        push(kind, i + len);
        i += len;
    }
    tokens.push(AlToken { kind: AlTokenKind::Eof, span: span(text.len(), text.len()) });
    tokens
}

/// A number at `start`: digits, an optional fraction, an optional exponent (`1.5E-3`).
fn number(text: &str, start: usize) -> (AlTokenKind, usize) {
    let bytes = text.as_bytes();
    let digits = |mut at: usize| {
        while bytes.get(at).is_some_and(u8::is_ascii_digit) {
            at += 1;
        }
        at
    };
    let mut end = digits(start);
    let mut real = false;
    if bytes.get(end) == Some(&b'.') && bytes.get(end + 1).is_some_and(u8::is_ascii_digit) {
        end = digits(end + 1);
        real = true;
    }
    if matches!(bytes.get(end), Some(b'e' | b'E')) {
        let sign = usize::from(matches!(bytes.get(end + 1), Some(b'+' | b'-')));
        if bytes.get(end + 1 + sign).is_some_and(u8::is_ascii_digit) {
            end = digits(end + 1 + sign);
            real = true;
        }
    }
    let written = &text[start..end];
    let kind = if real {
        match written.parse::<f64>() {
            Ok(value) if value.is_finite() => AlTokenKind::Real(value),
            _ => AlTokenKind::Error(format!("the number {written} is too large")),
        }
    } else {
        match written.parse::<i64>() {
            Ok(value) => AlTokenKind::Int(value),
            Err(_) => AlTokenKind::Error(format!("the number {written} is too large for an integer")),
        }
    };
    (kind, end)
}

/// A string at `start` (its opening `"`): to the closing `"`, `""` standing for one `"`.
fn string(text: &str, start: usize) -> (AlTokenKind, usize) {
    let mut value = String::new();
    let mut chars = text[start + 1..].char_indices().peekable();
    while let Some((offset, c)) = chars.next() {
        if c == '"' {
            if chars.peek().is_some_and(|&(_, next)| next == '"') {
                value.push('"');
                chars.next();
                continue;
            }
            return (AlTokenKind::Str(value), start + 1 + offset + 1);
        }
        if c == '\n' {
            break;
        }
        value.push(c);
    }
    let end = text[start..].find('\n').map_or(text.len(), |n| start + n);
    (AlTokenKind::Error("a string that is not closed on its line".to_string()), end)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<AlTokenKind> {
        tokenize(text).into_iter().map(|t| t.kind).collect()
    }

    #[test]
    fn the_textbooks_symbols() {
        use AlTokenKind as T;
        assert_eq!(
            kinds("tries ← tries + 1; x := 2.5E1 { a comment } ⊗ $\\otimes$ ≤ >= ≠ <>"),
            [
                T::Ident("TRIES".into()),
                T::Assign,
                T::Ident("TRIES".into()),
                T::Plus,
                T::Int(1),
                T::Semi,
                T::Ident("X".into()),
                T::Assign,
                T::Real(25.0),
                T::Here,
                T::Here,
                T::Le,
                T::Ge,
                T::Ne,
                T::Ne,
                T::Eof
            ]
        );
        assert_eq!(
            kinds("MOVE barm TO bolt_grasp VIA A"),
            [
                T::Keyword(AlKeyword::Move),
                T::Ident("BARM".into()),
                T::Keyword(AlKeyword::To),
                T::Ident("BOLT_GRASP".into()),
                T::Keyword(AlKeyword::Via),
                T::Ident("A".into()),
                T::Eof
            ]
        );
        assert_eq!(kinds("ABORT(\"No \"\"hole\"\"\")")[2], T::Str("No \"hole\"".into()));
    }

    #[test]
    fn mistakes_are_tokens_and_lexing_goes_on() {
        let tokens = kinds("a ← 1 { never closed");
        assert!(matches!(&tokens[3], AlTokenKind::Error(m) if m.contains("never closed")), "{tokens:?}");
        let tokens = kinds("a ← \"open\nb ← 2 } # 99999999999999999999");
        let errors: Vec<&AlTokenKind> = tokens.iter().filter(|t| matches!(t, AlTokenKind::Error(_))).collect();
        assert_eq!(errors.len(), 4, "{tokens:?}");
        assert!(tokens.contains(&AlTokenKind::Ident("B".into())));
        // Spans are byte offsets into the text, multi-byte characters included.
        let spanned = tokenize("x ← ⊗");
        assert_eq!((spanned[1].span, spanned[2].span), (Span::new(2, 5), Span::new(6, 9)));
    }
}
