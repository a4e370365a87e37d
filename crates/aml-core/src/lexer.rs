//! Turns source text into tokens.
//!
//! Identifiers and keywords are upper-cased here (AML is case-insensitive), so nothing after
//! the lexer compares names without case. A character the language has no use for becomes an
//! [`TokenKind::Error`] token and lexing goes on, so every mistake in a file is reported.

use crate::source::Span;

/// A token and where it is.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    /// What it is.
    pub kind: TokenKind,
    /// Where it is, as byte offsets.
    pub span: Span,
}

/// The kinds of token.
#[derive(Clone, Debug, PartialEq)]
pub enum TokenKind {
    /// A name, upper-cased.
    Ident(String),
    /// An integer literal.
    Int(i64),
    /// A real literal.
    Real(f64),
    /// A string literal with its quotes removed and doubled quotes undone.
    Str(String),
    /// A reserved word.
    Keyword(Keyword),
    /// `(`
    LParen,
    /// `)`
    RParen,
    /// `<`
    Lt,
    /// `>`
    Gt,
    /// `<=`
    LtEq,
    /// `>=`
    GtEq,
    /// `,`
    Comma,
    /// `;`
    Semi,
    /// `:`
    Colon,
    /// `=`
    Eq,
    /// `+`
    Plus,
    /// `-`
    Minus,
    /// `*`
    Star,
    /// `**`
    StarStar,
    /// `/`
    Slash,
    /// `|`
    Bar,
    /// `$`
    Dollar,
    /// Something that is not a token; the message says what.
    Error(String),
    /// The end of the input.
    Eof,
}

/// A language's reserved words as an enum, each with its spelling: `from_word`, `as_str`,
/// `ALL` (AML's here, AL's in `crate::al::lexer`).
macro_rules! keyword_enum {
    ($(#[$meta:meta])* $name:ident { $($variant:ident => $text:literal,)* }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name { $( #[doc = $text] $variant, )* }

        impl $name {
            /// The keyword spelled (upper-case) `word`, if it is one.
            pub fn from_word(word: &str) -> Option<$name> {
                match word { $( $text => Some($name::$variant), )* _ => None }
            }

            /// The keyword as written, upper-case.
            pub fn as_str(self) -> &'static str {
                match self { $( $name::$variant => $text, )* }
            }

            /// Every keyword.
            pub const ALL: &'static [$name] = &[$($name::$variant,)*];
        }
    };
}
pub(crate) use keyword_enum;

keyword_enum! {
    /// The reserved words of AML.
    Keyword {
        If => "IF",
        Then => "THEN",
        Else => "ELSE",
        While => "WHILE",
        Do => "DO",
        Repeat => "REPEAT",
        Until => "UNTIL",
        Begin => "BEGIN",
        End => "END",
        For => "FOR",
        To => "TO",
        By => "BY",
        Return => "RETURN",
        Branch => "BRANCH",
        Try => "TRY",
        Catch => "CATCH",
        Cobegin => "COBEGIN",
        Coend => "COEND",
        Subr => "SUBR",
        New => "NEW",
        Static => "STATIC",
        Opt => "OPT",
        And => "AND",
        Or => "OR",
        Not => "NOT",
        EqWord => "EQ",
        Ne => "NE",
        LtWord => "LT",
        Le => "LE",
        GtWord => "GT",
        Ge => "GE",
    }
}

impl Keyword {
    /// How it is written and what it does, for `:help`.
    pub fn help(self) -> &'static str {
        match self {
            Keyword::If | Keyword::Then | Keyword::Else => {
                "IF cond THEN stmt [ELSE stmt]: runs stmt when cond is a non-zero number; ELSE binds to the nearest IF; IF c THEN a ELSE b is also an expression"
            }
            Keyword::While => "WHILE cond DO stmt: runs stmt as long as cond is non-zero",
            Keyword::Do => "DO: follows the condition of WHILE and the range of FOR",
            Keyword::Repeat | Keyword::Until => {
                "REPEAT stmt; ... UNTIL cond;: runs the statements, then again until cond is non-zero"
            }
            Keyword::Begin => "BEGIN stmt; ... END;: a block, one statement where one is expected",
            Keyword::End => "END: closes BEGIN, SUBR and TRY",
            Keyword::For | Keyword::To | Keyword::By => {
                "FOR I = first TO last [BY step] DO stmt: counts I from first to last (I is local to the subroutine)"
            }
            Keyword::Return => "RETURN; or RETURN(expr);: leaves the subroutine, with a value or without",
            Keyword::Branch => "LABEL: stmt; ... BRANCH(LABEL);: jumps to a labelled statement of the same body",
            Keyword::Try | Keyword::Catch => {
                "TRY stmts CATCH(ERR) stmts END;: runs the second statements if the first raise an error; ERR is <'KIND', 'message', line>"
            }
            Keyword::Cobegin | Keyword::Coend => {
                "COBEGIN stmt; ... COEND;: runs each statement (or BEGIN ... END block) as a branch, all at once in simulated time; ends when all have"
            }
            Keyword::Subr => {
                "NAME: SUBR(A, B OPT 5); stmts END;: defines a subroutine; parameters are values, OPT gives a default"
            }
            Keyword::New => "NAME: NEW value;: declares a variable, initialised each time the declaration runs",
            Keyword::Static => {
                "NAME: STATIC value;: declares a variable initialised once, keeping its value between calls"
            }
            Keyword::Opt => "B OPT 5: an optional parameter of a SUBR, 5 when the call leaves it out",
            Keyword::And | Keyword::Or => "a AND b, a OR b: 1 or 0; b is evaluated only when a does not decide",
            Keyword::Not => "NOT a: 1 if a is 0, else 0",
            Keyword::EqWord | Keyword::Ne | Keyword::LtWord | Keyword::Le | Keyword::GtWord | Keyword::Ge => {
                "a EQ b, NE, LT, LE, GT, GE: comparisons giving 1 or 0 (= is EQ in expressions)"
            }
        }
    }
}

impl TokenKind {
    /// How the token reads in an error message ("'END'", "a name", "the end of the input").
    pub fn describe(&self) -> String {
        match self {
            TokenKind::Ident(name) => format!("the name {name}"),
            TokenKind::Int(value) => format!("the number {value}"),
            TokenKind::Real(value) => format!("the number {value}"),
            TokenKind::Str(_) => "a string".to_string(),
            TokenKind::Keyword(k) => format!("'{}'", k.as_str()),
            TokenKind::Error(message) => message.clone(),
            TokenKind::Eof => "the end of the input".to_string(),
            other => format!("'{}'", other.punct_text()),
        }
    }

    fn punct_text(&self) -> &'static str {
        match self {
            TokenKind::LParen => "(",
            TokenKind::RParen => ")",
            TokenKind::Lt => "<",
            TokenKind::Gt => ">",
            TokenKind::LtEq => "<=",
            TokenKind::GtEq => ">=",
            TokenKind::Comma => ",",
            TokenKind::Semi => ";",
            TokenKind::Colon => ":",
            TokenKind::Eq => "=",
            TokenKind::Plus => "+",
            TokenKind::Minus => "-",
            TokenKind::Star => "*",
            TokenKind::StarStar => "**",
            TokenKind::Slash => "/",
            TokenKind::Bar => "|",
            TokenKind::Dollar => "$",
            _ => "?",
        }
    }

    /// True for the given keyword.
    pub fn is_keyword(&self, keyword: Keyword) -> bool {
        matches!(self, TokenKind::Keyword(k) if *k == keyword)
    }
}

/// Splits `text` into tokens. The last token is always [`TokenKind::Eof`].
///
/// The second value is true when the text ends inside a string literal, which the REPL
/// treats as incomplete input.
pub fn lex(text: &str) -> (Vec<Token>, bool) {
    let mut lexer = Lexer { text, bytes: text.as_bytes(), pos: 0, tokens: Vec::new(), open_string: false };
    lexer.run();
    (lexer.tokens, lexer.open_string)
}

struct Lexer<'a> {
    text: &'a str,
    bytes: &'a [u8],
    pos: usize,
    tokens: Vec<Token>,
    open_string: bool,
}

impl Lexer<'_> {
    fn run(&mut self) {
        while self.pos < self.bytes.len() {
            let start = self.pos;
            let byte = self.bytes[start];
            match byte {
                b' ' | b'\t' | b'\r' | b'\n' | 0x0c => self.pos += 1,
                b'-' if self.peek(1) == Some(b'-') => self.skip_comment(),
                b'a'..=b'z' | b'A'..=b'Z' => self.ident(),
                b'0'..=b'9' => self.number(),
                b'.' if self.peek(1).is_some_and(|b| b.is_ascii_digit()) => self.number(),
                b'\'' | b'"' => self.string(byte),
                _ => self.punct(),
            }
        }
        let end = self.bytes.len() as u32;
        self.tokens.push(Token { kind: TokenKind::Eof, span: Span::new(end, end) });
    }

    fn peek(&self, ahead: usize) -> Option<u8> {
        self.bytes.get(self.pos + ahead).copied()
    }

    fn push(&mut self, kind: TokenKind, start: usize) {
        self.tokens.push(Token { kind, span: Span::new(start as u32, self.pos as u32) });
    }

    fn skip_comment(&mut self) {
        while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
            self.pos += 1;
        }
    }

    fn ident(&mut self) {
        let start = self.pos;
        while self.pos < self.bytes.len()
            && (self.bytes[self.pos].is_ascii_alphanumeric() || self.bytes[self.pos] == b'_')
        {
            self.pos += 1;
        }
        let word = self.text[start..self.pos].to_ascii_uppercase();
        let kind = match Keyword::from_word(&word) {
            Some(keyword) => TokenKind::Keyword(keyword),
            None => TokenKind::Ident(word),
        };
        self.push(kind, start);
    }

    fn digits(&mut self) {
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_digit() {
            self.pos += 1;
        }
    }

    fn number(&mut self) {
        let start = self.pos;
        self.digits();
        let mut is_real = false;
        if self.peek(0) == Some(b'.') {
            is_real = true;
            self.pos += 1;
            self.digits();
        }
        if matches!(self.peek(0), Some(b'e' | b'E')) {
            let after_sign = if matches!(self.peek(1), Some(b'+' | b'-')) { 2 } else { 1 };
            if self.peek(after_sign).is_some_and(|b| b.is_ascii_digit()) {
                is_real = true;
                self.pos += after_sign;
                self.digits();
            }
        }
        // A number running straight into letters ("12AB") is one bad token, not two.
        if self.peek(0).is_some_and(|b| b.is_ascii_alphabetic() || b == b'_') {
            while self.peek(0).is_some_and(|b| b.is_ascii_alphanumeric() || b == b'_') {
                self.pos += 1;
            }
            let text = &self.text[start..self.pos];
            self.push(TokenKind::Error(format!("'{text}', which is not a number or a name")), start);
            return;
        }
        let text = &self.text[start..self.pos];
        let kind = if is_real {
            match text.parse::<f64>() {
                Ok(value) if value.is_finite() => TokenKind::Real(value),
                _ => TokenKind::Error(format!("the number {text}, which is too large")),
            }
        } else {
            match text.parse::<i64>() {
                Ok(value) => TokenKind::Int(value),
                Err(_) => TokenKind::Error(format!("the integer {text}, which does not fit in 64 bits")),
            }
        };
        self.push(kind, start);
    }

    fn string(&mut self, quote: u8) {
        let start = self.pos;
        self.pos += 1;
        let mut value = String::new();
        let mut chunk_start = self.pos;
        loop {
            match self.bytes.get(self.pos) {
                None => {
                    self.open_string = true;
                    self.push(TokenKind::Error("a string with no closing quote".to_string()), start);
                    return;
                }
                Some(&b) if b == quote => {
                    value.push_str(&self.text[chunk_start..self.pos]);
                    if self.peek(1) == Some(quote) {
                        value.push(quote as char);
                        self.pos += 2;
                        chunk_start = self.pos;
                    } else {
                        self.pos += 1;
                        break;
                    }
                }
                Some(_) => self.pos += 1,
            }
        }
        self.push(TokenKind::Str(value), start);
    }

    fn punct(&mut self) {
        let start = self.pos;
        let byte = self.bytes[start];
        let two = self.peek(1);
        let (kind, len) = match byte {
            b'(' => (TokenKind::LParen, 1),
            b')' => (TokenKind::RParen, 1),
            b'<' if two == Some(b'=') => (TokenKind::LtEq, 2),
            b'<' => (TokenKind::Lt, 1),
            b'>' if two == Some(b'=') => (TokenKind::GtEq, 2),
            b'>' => (TokenKind::Gt, 1),
            b',' => (TokenKind::Comma, 1),
            b';' => (TokenKind::Semi, 1),
            b':' => (TokenKind::Colon, 1),
            b'=' => (TokenKind::Eq, 1),
            b'+' => (TokenKind::Plus, 1),
            b'-' => (TokenKind::Minus, 1),
            b'*' if two == Some(b'*') => (TokenKind::StarStar, 2),
            b'*' => (TokenKind::Star, 1),
            b'/' => (TokenKind::Slash, 1),
            b'|' => (TokenKind::Bar, 1),
            b'$' => (TokenKind::Dollar, 1),
            _ => {
                // Take the whole (possibly multi-byte) character.
                let ch = self.text[start..].chars().next().unwrap_or('?');
                let len = ch.len_utf8();
                (TokenKind::Error(format!("the character '{ch}', which AML does not use")), len)
            }
        };
        self.pos += len;
        self.push(kind, start);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<TokenKind> {
        lex(text).0.into_iter().map(|t| t.kind).collect()
    }

    #[test]
    fn numbers_of_every_form() {
        assert_eq!(
            kinds("12 0.5 .25 2. 1.5E3 1e-2"),
            vec![
                TokenKind::Int(12),
                TokenKind::Real(0.5),
                TokenKind::Real(0.25),
                TokenKind::Real(2.0),
                TokenKind::Real(1500.0),
                TokenKind::Real(0.01),
                TokenKind::Eof
            ]
        );
    }

    #[test]
    fn strings_double_their_quotes() {
        assert_eq!(
            kinds("'it''s' \"a\""),
            vec![TokenKind::Str("it's".into()), TokenKind::Str("a".into()), TokenKind::Eof]
        );
        assert!(lex("'open").1);
    }

    #[test]
    fn names_are_upper_cased_and_comments_skipped() {
        assert_eq!(
            kinds("fMons -- a comment\n if"),
            vec![TokenKind::Ident("FMONS".into()), TokenKind::Keyword(Keyword::If), TokenKind::Eof]
        );
    }
}
