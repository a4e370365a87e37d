//! The parser: tokens to a [`Program`], never failing.
//!
//! [`parse`] always returns a tree, with every syntax error it found beside it. After an
//! error it skips to the end of the broken statement (keeping `BEGIN ... END` nesting in
//! step) and carries on, so one run reports all the mistakes of a file. Errors caused only
//! by the input ending early are marked `incomplete`, which is how the REPL knows to ask for
//! a continuation line.

use super::ast::*;
use crate::diagnostics::SyntaxError;
use crate::lexer::{Keyword, Token, TokenKind, lex};
use crate::source::Span;

/// Deepest nesting of expressions and statements the parser accepts. Deeper input is an
/// error rather than a stack overflow.
pub const MAX_NESTING: u32 = 200;

/// How deep an expression's tree may be: a chain of operators or calls (`1 + 1 + ... + 1`,
/// `X(1)(1)...(1)`) adds a level for each, without nesting. Every pass over the tree
/// (compiling, evaluating, printing, copying, dropping) recurses once per level, so this bounds
/// them all; a longer chain is a syntax error, not a stack overflow.
pub const MAX_EXPR_DEPTH: u32 = 400;

/// At most this many errors are collected from one source; the rest would be noise.
const MAX_ERRORS: usize = 100;

/// The result of parsing: the tree, and the syntax errors (empty when it parsed cleanly).
#[derive(Clone, Debug, PartialEq)]
pub struct Parsed {
    /// The statements that parsed (broken ones are [`StmtKind::Error`]).
    pub program: Program,
    /// Every syntax error, in source order.
    pub errors: Vec<SyntaxError>,
}

impl Parsed {
    /// True when there are errors and all of them are at the end of the input, so more
    /// input (a continuation line) might complete the program.
    pub fn is_incomplete(&self) -> bool {
        !self.errors.is_empty() && self.errors.iter().all(|e| e.incomplete)
    }
}

/// Parses a whole source.
pub fn parse(text: &str) -> Parsed {
    let (tokens, open_string) = lex(text);
    // Lexical errors are reported here, once; the parser then treats their tokens as
    // already-reported failures.
    let errors = tokens
        .iter()
        .filter_map(|token| match &token.kind {
            TokenKind::Error(message) => Some(SyntaxError {
                span: token.span,
                message: format!("found {message}"),
                incomplete: open_string && token.span.end as usize == text.len(),
            }),
            _ => None,
        })
        .collect();
    let mut parser = Parser { tokens, pos: 0, errors, depth: 0 };
    let stmts = parser.stmt_list(&[]);
    let mut errors = parser.errors;
    errors.sort_by_key(|e| (e.span.start, e.span.end));
    errors.truncate(MAX_ERRORS);
    Parsed { program: Program { stmts }, errors }
}

/// Marks a failure whose error has already been recorded.
struct Failed;

type PResult<T> = Result<T, Failed>;

struct Parser {
    tokens: Vec<Token>,
    pos: usize,
    errors: Vec<SyntaxError>,
    depth: u32,
}

/// Operator precedence, higher binds tighter.
fn binop_of(kind: &TokenKind) -> Option<(BinOp, u8)> {
    let op = match kind {
        TokenKind::StarStar => (BinOp::Pow, 7),
        TokenKind::Star => (BinOp::Mul, 6),
        TokenKind::Slash => (BinOp::Div, 6),
        TokenKind::Plus => (BinOp::Add, 5),
        TokenKind::Minus => (BinOp::Sub, 5),
        TokenKind::Bar => (BinOp::Concat, 4),
        TokenKind::Eq | TokenKind::Keyword(Keyword::EqWord) => (BinOp::Eq, 3),
        TokenKind::Keyword(Keyword::Ne) => (BinOp::Ne, 3),
        TokenKind::Keyword(Keyword::LtWord) => (BinOp::Lt, 3),
        TokenKind::Keyword(Keyword::Le) | TokenKind::LtEq => (BinOp::Le, 3),
        TokenKind::Keyword(Keyword::GtWord) => (BinOp::Gt, 3),
        TokenKind::Keyword(Keyword::Ge) | TokenKind::GtEq => (BinOp::Ge, 3),
        TokenKind::Keyword(Keyword::And) => (BinOp::And, 2),
        TokenKind::Keyword(Keyword::Or) => (BinOp::Or, 1),
        _ => return None,
    };
    Some(op)
}

const COMPARISON_PREC: u8 = 3;

impl Parser {
    // ---- token access ----

    fn current(&self) -> &Token {
        // The token list always ends with Eof, and `bump` never moves past it.
        &self.tokens[self.pos.min(self.tokens.len() - 1)]
    }

    fn kind(&self) -> &TokenKind {
        &self.current().kind
    }

    fn peek_kind(&self, ahead: usize) -> &TokenKind {
        let idx = (self.pos + ahead).min(self.tokens.len() - 1);
        &self.tokens[idx].kind
    }

    fn span(&self) -> Span {
        self.current().span
    }

    fn prev_end(&self) -> u32 {
        if self.pos == 0 { 0 } else { self.tokens[self.pos - 1].span.end }
    }

    fn bump(&mut self) -> Token {
        let token = self.current().clone();
        if self.pos < self.tokens.len() - 1 {
            self.pos += 1;
        }
        token
    }

    fn at_keyword(&self, keyword: Keyword) -> bool {
        self.kind().is_keyword(keyword)
    }

    fn eat_keyword(&mut self, keyword: Keyword) -> bool {
        if self.at_keyword(keyword) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn eat(&mut self, kind: &TokenKind) -> bool {
        if self.kind() == kind {
            self.bump();
            true
        } else {
            false
        }
    }

    // ---- errors ----

    fn error_here(&mut self, expected: &str) -> Failed {
        let token = self.current().clone();
        if matches!(token.kind, TokenKind::Error(_)) {
            // Reported by the lexer already.
            return Failed;
        }
        let incomplete = token.kind == TokenKind::Eof;
        // A missing ';' is reported where it belongs, right after the previous token.
        let span = if expected.starts_with("';'") && self.pos > 0 {
            Span::new(self.prev_end(), self.prev_end())
        } else {
            token.span
        };
        self.errors.push(SyntaxError {
            span,
            message: format!("expected {expected}, found {}", token.kind.describe()),
            incomplete,
        });
        Failed
    }

    fn error_at(&mut self, span: Span, message: impl Into<String>) -> Failed {
        self.errors.push(SyntaxError { span, message: message.into(), incomplete: false });
        Failed
    }

    fn expect_token(&mut self, kind: &TokenKind, expected: &str) -> PResult<Span> {
        if self.kind() == kind { Ok(self.bump().span) } else { Err(self.error_here(expected)) }
    }

    fn expect_keyword(&mut self, keyword: Keyword, expected: &str) -> PResult<Span> {
        if self.at_keyword(keyword) { Ok(self.bump().span) } else { Err(self.error_here(expected)) }
    }

    fn ident(&mut self, expected: &str) -> PResult<Ident> {
        if let TokenKind::Ident(name) = self.kind() {
            let name = name.clone();
            let span = self.bump().span;
            Ok(Ident { name, span })
        } else {
            Err(self.error_here(expected))
        }
    }

    /// Skips the rest of a broken statement: up to and including its `;`, keeping block
    /// nesting in step, and stopping before a keyword that ends an enclosing block.
    fn recover(&mut self) {
        let mut nesting = 0u32;
        loop {
            match self.kind() {
                TokenKind::Eof => return,
                TokenKind::Semi if nesting == 0 => {
                    self.bump();
                    return;
                }
                TokenKind::Keyword(
                    Keyword::Begin | Keyword::Repeat | Keyword::Try | Keyword::Subr | Keyword::Cobegin,
                ) => nesting += 1,
                TokenKind::Keyword(Keyword::End | Keyword::Until | Keyword::Coend) => {
                    if nesting == 0 {
                        return;
                    }
                    nesting -= 1;
                }
                TokenKind::Keyword(Keyword::Catch) if nesting == 0 => return,
                _ => {}
            }
            self.bump();
        }
    }

    /// An expression, or an error when its tree is deeper than [`MAX_EXPR_DEPTH`].
    fn bounded(&mut self, expr: Expr) -> PResult<Expr> {
        if expr.depth > MAX_EXPR_DEPTH {
            let message = format!(
                "expression too deep (more than {MAX_EXPR_DEPTH} levels: a chain of that many operators or calls); split it into statements"
            );
            // At the operand or call that went one level too deep, not the whole chain.
            let at = match &expr.kind {
                ExprKind::Binary(_, _, rhs) => rhs.span,
                _ => Span::new(expr.span.end.saturating_sub(1).max(expr.span.start), expr.span.end),
            };
            return Err(self.error_at(at, message));
        }
        Ok(expr)
    }

    fn nested<T>(&mut self, span: Span, f: impl FnOnce(&mut Self) -> PResult<T>) -> PResult<T> {
        if self.depth >= MAX_NESTING {
            return Err(self.error_at(span, format!("nesting too deep (more than {MAX_NESTING} levels)")));
        }
        self.depth += 1;
        let result = f(self);
        self.depth -= 1;
        result
    }

    // ---- statements ----

    /// Statements up to (not including) one of `terminators` or the end of the input.
    fn stmt_list(&mut self, terminators: &[Keyword]) -> Vec<Stmt> {
        let mut stmts = Vec::new();
        loop {
            match self.kind() {
                TokenKind::Eof => break,
                TokenKind::Keyword(k) if terminators.contains(k) => break,
                TokenKind::Semi => {
                    // An empty statement.
                    self.bump();
                    continue;
                }
                // Inside a block, a closing keyword that is not its own ends it; the block
                // then reports what it expected.
                TokenKind::Keyword(Keyword::End | Keyword::Until | Keyword::Catch | Keyword::Coend)
                    if !terminators.is_empty() =>
                {
                    break;
                }
                TokenKind::Keyword(
                    k @ (Keyword::End | Keyword::Until | Keyword::Catch | Keyword::Coend | Keyword::Else),
                ) => {
                    let k = *k;
                    let span = self.span();
                    let message = match k {
                        Keyword::Else => "'ELSE' without a matching 'IF ... THEN'".to_string(),
                        _ => format!("'{}' without a matching opening statement", k.as_str()),
                    };
                    self.error_at(span, message);
                    self.bump();
                    if self.kind() == &TokenKind::Semi {
                        self.bump();
                    }
                    continue;
                }
                _ => {}
            }
            if self.errors.len() >= MAX_ERRORS {
                while self.kind() != &TokenKind::Eof {
                    self.bump();
                }
                break;
            }
            let before = self.pos;
            stmts.push(self.statement());
            if self.pos == before {
                // Never loop without consuming input.
                self.bump();
            }
        }
        stmts
    }

    fn statement(&mut self) -> Stmt {
        let start = self.span();
        match self.nested(start, |p| p.statement_inner()) {
            Ok(stmt) => stmt,
            Err(Failed) => {
                self.recover();
                Stmt { kind: StmtKind::Error, span: start.to(Span::new(start.start, self.prev_end())) }
            }
        }
    }

    fn statement_inner(&mut self) -> PResult<Stmt> {
        let mut stmt = self.stmt_body()?;
        if self.kind() == &TokenKind::Semi {
            stmt.span = stmt.span.to(self.bump().span);
        } else if matches!(self.kind(), TokenKind::Error(_)) {
            // A bad token (reported by the lexer) in the middle: skip the rest.
            return Err(Failed);
        } else {
            // A statement that is whole but for its ';' is kept, and parsing goes on at the
            // next token, so the statement after it is checked too.
            let _ = self.error_here("';' at the end of the statement");
        }
        Ok(stmt)
    }

    /// A statement without its terminating `;`.
    fn stmt_body(&mut self) -> PResult<Stmt> {
        let start = self.span();
        let kind = match self.kind().clone() {
            TokenKind::Ident(_) if self.peek_kind(1) == &TokenKind::Colon => self.declaration_or_label()?,
            TokenKind::Keyword(Keyword::If) => self.if_stmt()?,
            TokenKind::Keyword(Keyword::While) => {
                self.bump();
                let cond = self.expr()?;
                self.expect_keyword(Keyword::Do, "'DO' after the condition of WHILE")?;
                let body = self.nested_body()?;
                StmtKind::While { cond, body }
            }
            TokenKind::Keyword(Keyword::Repeat) => {
                self.bump();
                let body = self.stmt_list(&[Keyword::Until]);
                self.expect_keyword(Keyword::Until, "'UNTIL' to close REPEAT")?;
                let cond = self.expr()?;
                StmtKind::Repeat { body, cond }
            }
            TokenKind::Keyword(Keyword::Begin) => {
                self.bump();
                let body = self.stmt_list(&[Keyword::End]);
                self.expect_keyword(Keyword::End, "'END' to close BEGIN")?;
                StmtKind::Block(body)
            }
            TokenKind::Keyword(Keyword::Cobegin) => {
                self.bump();
                let branches = self.stmt_list(&[Keyword::Coend]);
                self.expect_keyword(Keyword::Coend, "'COEND' to close COBEGIN")?;
                StmtKind::Cobegin(branches)
            }
            TokenKind::Keyword(Keyword::For) => self.for_stmt()?,
            TokenKind::Keyword(Keyword::Return) => {
                self.bump();
                let value = if matches!(self.kind(), TokenKind::Semi | TokenKind::Keyword(Keyword::Else)) {
                    None
                } else {
                    Some(self.expr()?)
                };
                StmtKind::Return(value)
            }
            TokenKind::Keyword(Keyword::Branch) => {
                self.bump();
                let parens = self.eat(&TokenKind::LParen);
                let label = self.ident("the label to branch to")?;
                if parens {
                    self.expect_token(&TokenKind::RParen, "')' after the label")?;
                }
                StmtKind::Branch(label)
            }
            TokenKind::Keyword(Keyword::Try) => {
                self.bump();
                let body = self.stmt_list(&[Keyword::Catch]);
                self.expect_keyword(Keyword::Catch, "'CATCH' to go with TRY")?;
                let var = if self.eat(&TokenKind::LParen) {
                    let var = self.ident("the name of the error variable")?;
                    self.expect_token(&TokenKind::RParen, "')' after the error variable")?;
                    Some(var)
                } else {
                    None
                };
                let handler = self.stmt_list(&[Keyword::End]);
                self.expect_keyword(Keyword::End, "'END' to close TRY ... CATCH")?;
                StmtKind::Try { body, var, handler }
            }
            TokenKind::Keyword(Keyword::Subr | Keyword::New | Keyword::Static) => {
                return Err(self.error_here("a name and ':' before the declaration (for example 'X: NEW 0;')"));
            }
            _ => self.expr_or_assign()?,
        };
        Ok(Stmt { kind, span: start.to(Span::new(start.start, self.prev_end())) })
    }

    fn nested_body(&mut self) -> PResult<Box<Stmt>> {
        let span = self.span();
        Ok(Box::new(self.nested(span, |p| p.stmt_body())?))
    }

    fn declaration_or_label(&mut self) -> PResult<StmtKind> {
        let name = self.ident("a name")?;
        self.bump(); // ':'
        match self.kind() {
            TokenKind::Keyword(Keyword::Subr) => {
                self.bump();
                let params = if self.eat(&TokenKind::LParen) { self.params()? } else { Vec::new() };
                self.expect_token(&TokenKind::Semi, "';' after the SUBR heading")?;
                let body = self.stmt_list(&[Keyword::End]);
                self.expect_keyword(Keyword::End, &format!("'END' to close SUBR {}", name.name))?;
                Ok(StmtKind::Subr { name, params, body })
            }
            TokenKind::Keyword(k @ (Keyword::New | Keyword::Static)) => {
                let kind = if *k == Keyword::New { DeclKind::New } else { DeclKind::Static };
                self.bump();
                let init = self.expr()?;
                Ok(StmtKind::Decl { name, kind, init })
            }
            _ => {
                let stmt = self.nested_body()?;
                if matches!(stmt.kind, StmtKind::Subr { .. } | StmtKind::Decl { .. }) {
                    return Err(self.error_at(name.span, "a declaration cannot be labelled"));
                }
                Ok(StmtKind::Label { name, stmt })
            }
        }
    }

    fn params(&mut self) -> PResult<Vec<Param>> {
        let mut params = Vec::new();
        if self.eat(&TokenKind::RParen) {
            return Ok(params);
        }
        loop {
            let name = self.ident("a parameter name")?;
            let default = if self.eat_keyword(Keyword::Opt) { Some(self.expr()?) } else { None };
            params.push(Param { name, default });
            if self.eat(&TokenKind::Comma) {
                continue;
            }
            self.expect_token(&TokenKind::RParen, "',' or ')' in the parameter list")?;
            return Ok(params);
        }
    }

    fn if_stmt(&mut self) -> PResult<StmtKind> {
        self.bump(); // IF
        let cond = self.expr()?;
        self.expect_keyword(Keyword::Then, "'THEN' after the condition of IF")?;
        let then_branch = self.nested_body()?;
        // The THEN statement's ';' may stand before ELSE: `IF c THEN s1; ELSE s2;`.
        if self.kind() == &TokenKind::Semi && self.peek_kind(1).is_keyword(Keyword::Else) {
            self.bump();
        }
        let else_branch = if self.eat_keyword(Keyword::Else) { Some(self.nested_body()?) } else { None };
        Ok(StmtKind::If { cond, then_branch, else_branch })
    }

    fn for_stmt(&mut self) -> PResult<StmtKind> {
        self.bump(); // FOR
        let var = self.ident("the loop variable after FOR")?;
        self.expect_token(&TokenKind::Eq, "'=' after the loop variable")?;
        let first = self.expr()?;
        self.expect_keyword(Keyword::To, "'TO' in FOR")?;
        let last = self.expr()?;
        let step = if self.eat_keyword(Keyword::By) { Some(self.expr()?) } else { None };
        self.expect_keyword(Keyword::Do, "'DO' in FOR")?;
        let body = self.nested_body()?;
        Ok(StmtKind::For { var, first, last, step, body })
    }

    fn expr_or_assign(&mut self) -> PResult<StmtKind> {
        if !matches!(self.kind(), TokenKind::Ident(_)) {
            return Ok(StmtKind::Expr(self.expr()?));
        }
        let target = self.postfix()?;
        if self.kind() == &TokenKind::Eq {
            if !is_assignable(&target) {
                return Err(self.error_at(target.span, "only a name or an indexed name can be assigned to"));
            }
            self.bump();
            let value = self.expr()?;
            return Ok(StmtKind::Assign { target, value });
        }
        let expr = self.binary_rest(target, 0)?;
        Ok(StmtKind::Expr(expr))
    }

    // ---- expressions ----

    fn expr(&mut self) -> PResult<Expr> {
        let span = self.span();
        self.nested(span, |p| {
            if p.at_keyword(Keyword::If) {
                return p.if_expr();
            }
            let lhs = p.unary()?;
            p.binary_rest(lhs, 0)
        })
    }

    fn if_expr(&mut self) -> PResult<Expr> {
        let start = self.bump().span;
        let cond = self.expr()?;
        self.expect_keyword(Keyword::Then, "'THEN' after the condition of IF")?;
        let then_value = self.expr()?;
        self.expect_keyword(Keyword::Else, "'ELSE' (an IF expression needs both branches)")?;
        let else_value = self.expr()?;
        let span = start.to(else_value.span);
        self.bounded(Expr::new(ExprKind::If(Box::new(cond), Box::new(then_value), Box::new(else_value)), span))
    }

    fn binary_rest(&mut self, mut lhs: Expr, min_prec: u8) -> PResult<Expr> {
        while let Some((op, prec)) = binop_of(self.kind()) {
            if prec < min_prec {
                break;
            }
            let op_span = self.bump().span;
            let rhs = self.unary()?;
            // `**` is right-associative; the others group to the left.
            let next_min = if op == BinOp::Pow { prec } else { prec + 1 };
            let rhs = self.nested(op_span, |p| p.binary_rest(rhs, next_min))?;
            if prec == COMPARISON_PREC && binop_of(self.kind()).is_some_and(|(_, p)| p == COMPARISON_PREC) {
                let span = self.span();
                return Err(self.error_at(span, "comparisons cannot be chained; combine them with AND"));
            }
            let span = lhs.span.to(rhs.span);
            lhs = self.bounded(Expr::new(ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)), span))?;
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> PResult<Expr> {
        let op = match self.kind() {
            TokenKind::Minus => UnOp::Neg,
            TokenKind::Keyword(Keyword::Not) => UnOp::Not,
            _ => return self.postfix(),
        };
        let start = self.bump().span;
        let operand = self.nested(start, |p| p.unary())?;
        let span = start.to(operand.span);
        self.bounded(Expr::new(ExprKind::Unary(op, Box::new(operand)), span))
    }

    fn postfix(&mut self) -> PResult<Expr> {
        let mut expr = self.primary()?;
        while self.kind() == &TokenKind::LParen {
            self.bump();
            let args = self.comma_list(&TokenKind::RParen, "')' to close the argument list")?;
            let span = expr.span.to(Span::new(expr.span.start, self.prev_end()));
            expr = self.bounded(Expr::new(ExprKind::Call(Box::new(expr), args), span))?;
        }
        Ok(expr)
    }

    /// Expressions separated by commas up to `close` (consumed).
    fn comma_list(&mut self, close: &TokenKind, expected_close: &str) -> PResult<Vec<Expr>> {
        let mut items = Vec::new();
        if self.eat(close) {
            return Ok(items);
        }
        loop {
            items.push(self.expr()?);
            if self.eat(&TokenKind::Comma) {
                continue;
            }
            if self.eat(close) {
                return Ok(items);
            }
            return Err(self.error_here(&format!("',' or {expected_close}")));
        }
    }

    fn primary(&mut self) -> PResult<Expr> {
        let token = self.current().clone();
        let kind = match token.kind {
            TokenKind::Int(value) => {
                self.bump();
                ExprKind::Int(value)
            }
            TokenKind::Real(value) => {
                self.bump();
                ExprKind::Real(value)
            }
            TokenKind::Str(text) => {
                self.bump();
                ExprKind::Str(text)
            }
            TokenKind::Ident(name) => {
                self.bump();
                ExprKind::Name(Ident { name, span: token.span })
            }
            TokenKind::Dollar => {
                self.bump();
                let name = self.ident("a subroutine name after '$'")?;
                let span = token.span.to(name.span);
                return Ok(Expr::new(ExprKind::Quote(name), span));
            }
            TokenKind::Lt => {
                self.bump();
                let items = self.comma_list(&TokenKind::Gt, "'>' to close the aggregate")?;
                ExprKind::Agg(items)
            }
            TokenKind::LParen => {
                self.bump();
                let inner = self.expr()?;
                self.expect_token(&TokenKind::RParen, "')'")?;
                let span = token.span.to(Span::new(token.span.start, self.prev_end()));
                return Ok(Expr { span, ..inner });
            }
            TokenKind::Error(_) => {
                // Already reported by the lexer; stand in for the bad token and go on.
                self.bump();
                ExprKind::Error
            }
            _ => return Err(self.error_here("an expression")),
        };
        self.bounded(Expr::new(kind, token.span.to(Span::new(token.span.start, self.prev_end()))))
    }
}

fn is_assignable(expr: &Expr) -> bool {
    match &expr.kind {
        ExprKind::Name(_) => true,
        ExprKind::Call(base, args) => !args.is_empty() && is_assignable(base),
        _ => false,
    }
}
