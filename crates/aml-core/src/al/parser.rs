//! The AL parser: tokens to an [`AlStmt`] tree, every syntax error collected (as AML's
//! parser does, each a [`SyntaxError`] with its span, what was expected and what was found).
//!
//! Statements are separated by `;` (a `;` before `END`, `UNTIL`, `COEND` or `ELSE` is
//! allowed, as the textbook writes it); the program is usually one `BEGIN name ... END name`
//! block, with an optional `.` after it. At the start of a statement `name = value` is an
//! assignment, as `←` and `:=` are (Table 9.7 writes `grasped = true;`); elsewhere `=` compares.

use super::ast::{AlBinOp, AlExpr, AlExprKind, AlParam, AlStmt, AlStmtKind, OnClause, WithClause};
use super::lexer::{AlKeyword as K, AlToken, AlTokenKind as T, tokenize};
use crate::diagnostics::SyntaxError;
use crate::source::Span;
use crate::syntax::ast::Ident;

/// How deep statements and expressions may nest (AL programs nest a few levels): half the
/// depth at which a debug build's 2 MiB thread overflowed, calls in calls being the deepest
/// per level.
pub const MAX_NESTING: u32 = 100;

/// The most errors one parse reports.
const MAX_ERRORS: usize = 100;

/// The result of parsing AL: the statements, and the syntax errors (empty when it parsed).
#[derive(Clone, Debug, PartialEq)]
pub struct AlParsed {
    /// The statements that parsed (broken ones are [`AlStmtKind::Error`]).
    pub stmts: Vec<AlStmt>,
    /// Every syntax error, in source order.
    pub errors: Vec<SyntaxError>,
}

impl AlParsed {
    /// Whether the only errors are at the end of the text, so that more could complete it
    /// (the REPL then reads another line).
    pub fn is_incomplete(&self) -> bool {
        !self.errors.is_empty() && self.errors.iter().all(|e| e.incomplete)
    }
}

/// Parses a whole AL source.
pub fn parse_al(text: &str) -> AlParsed {
    let tokens = tokenize(text);
    let errors = tokens
        .iter()
        .filter_map(|token| match &token.kind {
            T::Error(message) => Some(SyntaxError {
                span: token.span,
                message: format!("found {message}"),
                incomplete: token.span.end as usize == text.len(),
            }),
            _ => None,
        })
        .collect();
    let mut parser = Parser { tokens, pos: 0, errors, depth: 0 };
    let mut stmts = parser.stmt_list(&[]);
    // The full stop after the program's last `END name`.
    if parser.kind() == &T::Dot {
        parser.bump();
    }
    if parser.kind() != &T::Eof {
        let found = parser.kind().describe();
        let span = parser.current().span;
        parser.error(span, format!("expected a statement, found {found}"));
        stmts.push(AlStmt { kind: AlStmtKind::Error, span });
    }
    let mut errors = parser.errors;
    errors.sort_by_key(|e| (e.span.start, e.span.end));
    errors.dedup();
    errors.truncate(MAX_ERRORS);
    AlParsed { stmts, errors }
}

/// Marks a failure whose error has already been recorded.
struct Failed;

type PResult<T> = Result<T, Failed>;

struct Parser {
    tokens: Vec<AlToken>,
    pos: usize,
    errors: Vec<SyntaxError>,
    depth: u32,
}

/// The words that end a list of statements.
const CLOSERS: [T; 5] = [T::Keyword(K::End), T::Keyword(K::Until), T::Keyword(K::Coend), T::Keyword(K::Else), T::Eof];

impl Parser {
    fn current(&self) -> &AlToken {
        // The token list always ends with Eof, and `bump` never moves past it.
        &self.tokens[self.pos.min(self.tokens.len() - 1)]
    }

    fn kind(&self) -> &T {
        &self.current().kind
    }

    fn peek(&self, ahead: usize) -> &T {
        &self.tokens[(self.pos + ahead).min(self.tokens.len() - 1)].kind
    }

    fn bump(&mut self) -> AlToken {
        let token = self.current().clone();
        if self.pos < self.tokens.len() - 1 {
            self.pos += 1;
        }
        token
    }

    fn at(&self, kind: &T) -> bool {
        self.kind() == kind
    }

    fn at_keyword(&self, keyword: K) -> bool {
        self.at(&T::Keyword(keyword))
    }

    fn error(&mut self, span: Span, message: String) {
        if self.errors.len() < MAX_ERRORS {
            let incomplete = self.current().kind == T::Eof;
            self.errors.push(SyntaxError { span, message, incomplete });
        }
    }

    /// An error at the current token: `expected WHAT, found ...`. Error tokens were
    /// reported by the lexer already.
    fn expected<X>(&mut self, what: &str) -> PResult<X> {
        if !matches!(self.kind(), T::Error(_)) {
            let found = self.kind().describe();
            let span = self.current().span;
            self.error(span, format!("expected {what}, found {found}"));
        }
        Err(Failed)
    }

    fn expect_token(&mut self, kind: &T, what: &str) -> PResult<Span> {
        if self.at(kind) { Ok(self.bump().span) } else { self.expected(what) }
    }

    fn ident(&mut self, what: &str) -> PResult<Ident> {
        match self.kind().clone() {
            T::Ident(name) => {
                let span = self.bump().span;
                Ok(Ident { name, span })
            }
            _ => self.expected(what),
        }
    }

    fn previous_end(&self) -> u32 {
        self.tokens[self.pos.saturating_sub(1)].span.end
    }

    /// Enters one level of nesting, or an error when the source nests too deep to parse
    /// without risking the stack.
    fn nest(&mut self) -> PResult<()> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            let span = self.current().span;
            self.error(span, format!("nested more than {MAX_NESTING} levels deep; split it up"));
            return Err(Failed);
        }
        Ok(())
    }

    // ---- statements ----

    /// Statements separated by `;` up to one of `CLOSERS` (or `stop`), not consumed.
    fn stmt_list(&mut self, stop: &[T]) -> Vec<AlStmt> {
        let mut stmts = Vec::new();
        loop {
            while self.at(&T::Semi) {
                self.bump();
            }
            if CLOSERS.contains(self.kind()) || stop.contains(self.kind()) || self.at(&T::Dot) {
                return stmts;
            }
            let start = self.current().span.start;
            match self.stmt() {
                Ok(stmt) => stmts.push(stmt),
                Err(Failed) => {
                    self.recover();
                    stmts.push(AlStmt { kind: AlStmtKind::Error, span: Span::new(start, self.previous_end()) });
                }
            }
            // A statement ends at `;` or where a list closes.
            if !self.at(&T::Semi) && !CLOSERS.contains(self.kind()) && !stop.contains(self.kind()) && !self.at(&T::Dot)
            {
                let found = self.kind().describe();
                let span = self.current().span;
                if !matches!(self.kind(), T::Error(_)) {
                    self.error(span, format!("expected ';' after the statement, found {found}"));
                }
                self.recover();
            }
        }
    }

    /// Skips to the next `;` or list closer, across nested `BEGIN ... END`.
    fn recover(&mut self) {
        let mut depth = 0usize;
        loop {
            match self.kind() {
                T::Eof => return,
                T::Semi if depth == 0 => return,
                T::Keyword(K::Begin | K::Cobegin) => depth += 1,
                T::Keyword(K::End | K::Coend) if depth > 0 => depth -= 1,
                kind if depth == 0 && CLOSERS.contains(kind) => return,
                _ => {}
            }
            self.bump();
        }
    }

    fn stmt(&mut self) -> PResult<AlStmt> {
        self.nest()?;
        let result = self.stmt_inner();
        self.depth -= 1;
        result
    }

    fn stmt_inner(&mut self) -> PResult<AlStmt> {
        let start = self.current().span.start;
        let kind = match self.kind().clone() {
            T::Keyword(K::Begin) => self.block()?,
            T::Keyword(K::If) => {
                self.bump();
                let cond = self.expr()?;
                self.expect_token(&T::Keyword(K::Then), "'THEN' after the IF's condition")?;
                let then_branch = Box::new(self.stmt()?);
                let else_branch = if self.at_keyword(K::Else) {
                    self.bump();
                    Some(Box::new(self.stmt()?))
                } else {
                    None
                };
                AlStmtKind::If { cond, then_branch, else_branch }
            }
            T::Keyword(K::Do) => {
                self.bump();
                let body = self.stmt_list(&[]);
                self.expect_token(&T::Keyword(K::Until), "'UNTIL' to end the DO loop")?;
                let cond = self.expr()?;
                AlStmtKind::DoUntil { body, cond }
            }
            T::Keyword(K::While) => {
                self.bump();
                let cond = self.expr()?;
                self.expect_token(&T::Keyword(K::Do), "'DO' after the WHILE's condition")?;
                AlStmtKind::While { cond, body: Box::new(self.stmt()?) }
            }
            T::Keyword(K::For) => self.for_loop()?,
            T::Keyword(K::Move) => self.move_stmt()?,
            T::Keyword(open @ (K::Open | K::Close)) => {
                self.bump();
                let word = open.as_str();
                let hand = self.ident(&format!("the hand to {word} (bhand)"))?;
                self.expect_token(&T::Keyword(K::To), &format!("'TO' after {word} {}", hand.name))?;
                AlStmtKind::Hand { open: open == K::Open, hand, to: self.expr()? }
            }
            T::Keyword(K::Abort) => {
                self.bump();
                let message = if self.at(&T::LParen) {
                    self.bump();
                    let message = self.expr()?;
                    self.expect_token(&T::RParen, "')' after ABORT's message")?;
                    Some(message)
                } else {
                    None
                };
                AlStmtKind::Abort(message)
            }
            T::Keyword(K::Affix) => {
                self.bump();
                let what = self.ident("the frame to affix")?;
                self.expect_token(&T::Keyword(K::To), &format!("'TO' after AFFIX {}", what.name))?;
                let to = self.ident("the frame it is affixed to")?;
                let rigidly = self.at_keyword(K::Rigidly);
                if rigidly {
                    self.bump();
                }
                AlStmtKind::Affix { what, to, rigidly }
            }
            T::Keyword(K::Unfix) => {
                self.bump();
                let what = self.ident("the frame to unfix")?;
                if matches!(self.kind(), T::Ident(word) if word == "FROM") {
                    self.bump();
                    self.ident("the frame it was affixed to")?;
                }
                AlStmtKind::Unfix { what }
            }
            T::Keyword(K::Cobegin) => {
                self.bump();
                let body = self.stmt_list(&[]);
                self.expect_token(&T::Keyword(K::Coend), "'COEND' to close COBEGIN")?;
                AlStmtKind::Cobegin(body)
            }
            T::Keyword(K::Signal) => {
                self.bump();
                AlStmtKind::Signal(self.ident("the event to signal")?)
            }
            T::Keyword(K::Wait) => {
                self.bump();
                AlStmtKind::Wait(self.ident("the event to wait for")?)
            }
            T::Keyword(K::Procedure) => self.procedure()?,
            T::Keyword(K::Return) => {
                self.bump();
                let value = if self.at(&T::Semi) || CLOSERS.contains(self.kind()) { None } else { Some(self.expr()?) };
                AlStmtKind::Return(value)
            }
            T::Ident(_) if matches!(self.peek(1), T::Assign | T::Eq) => {
                let target = self.ident("a variable")?;
                self.bump();
                AlStmtKind::Assign { target, value: self.expr()? }
            }
            T::Ident(_) => AlStmtKind::Expr(self.expr()?),
            _ => return self.expected("a statement"),
        };
        Ok(AlStmt { kind, span: Span::new(start, self.previous_end()) })
    }

    /// `BEGIN [name] stmts END [name]`.
    fn block(&mut self) -> PResult<AlStmtKind> {
        self.bump();
        // A name follows BEGIN when the word after it cannot continue a statement.
        let name = match (self.kind().clone(), self.peek(1)) {
            (T::Ident(_), T::Assign | T::Eq | T::LParen | T::Semi) => None,
            (T::Ident(_), _) => Some(self.ident("the block's name")?),
            _ => None,
        };
        let body = self.stmt_list(&[]);
        self.expect_token(&T::Keyword(K::End), "'END' to close BEGIN")?;
        if let T::Ident(closing) = self.kind().clone() {
            let span = self.bump().span;
            match &name {
                Some(open) if open.name != closing => {
                    self.error(span, format!("END {closing} closes the block BEGIN {}", open.name));
                }
                None => self.error(span, format!("END {closing} closes a block that has no name")),
                _ => {}
            }
        }
        Ok(AlStmtKind::Block { name, body })
    }

    /// `FOR var ← first STEP step UNTIL last DO stmt` (or `... TO last DO stmt`, step 1).
    fn for_loop(&mut self) -> PResult<AlStmtKind> {
        self.bump();
        let var = self.ident("the FOR loop's variable")?;
        if !matches!(self.kind(), T::Assign | T::Eq) {
            return self.expected(&format!("'←' after FOR {}", var.name));
        }
        self.bump();
        let first = self.expr()?;
        let (step, last) = if self.at_keyword(K::Step) {
            self.bump();
            let step = self.expr()?;
            self.expect_token(&T::Keyword(K::Until), "'UNTIL' after the FOR loop's STEP")?;
            (step, self.expr()?)
        } else {
            self.expect_token(&T::Keyword(K::To), "'STEP' or 'TO' after the FOR loop's first value")?;
            let last = self.expr()?;
            (AlExpr { kind: AlExprKind::Int(1), span: Span::new(first.span.end, first.span.end) }, last)
        };
        self.expect_token(&T::Keyword(K::Do), "'DO' after the FOR loop's bound")?;
        Ok(AlStmtKind::For { var, first, step, last, body: Box::new(self.stmt()?) })
    }

    /// `MOVE arm TO goal [VIA p, ...] [DIRECTLY] [WITH ...]* [ON cond DO stmt]*`.
    fn move_stmt(&mut self) -> PResult<AlStmtKind> {
        self.bump();
        let arm = self.ident("the arm to move (barm)")?;
        self.expect_token(&T::Keyword(K::To), &format!("'TO' after MOVE {}", arm.name))?;
        let goal = self.expr()?;
        let mut via = Vec::new();
        let mut directly = false;
        let mut with = Vec::new();
        let mut on = Vec::new();
        loop {
            match self.kind() {
                T::Keyword(K::Via) => {
                    self.bump();
                    via.push(self.expr()?);
                    while self.at(&T::Comma) {
                        self.bump();
                        via.push(self.expr()?);
                    }
                }
                T::Keyword(K::Directly) => {
                    self.bump();
                    directly = true;
                }
                T::Keyword(K::With) => {
                    self.bump();
                    with.push(self.with_clause()?);
                }
                T::Keyword(K::On) => {
                    self.bump();
                    let cond = self.expr()?;
                    self.expect_token(&T::Keyword(K::Do), "'DO' after the ON's condition")?;
                    on.push(OnClause { cond, action: Box::new(self.stmt()?) });
                }
                _ => break,
            }
        }
        Ok(AlStmtKind::Move { arm, goal, via, directly, with, on })
    }

    /// What follows `WITH`: `APPROACH = v`, `DEPARTURE = v`, `DURATION = t`, `FORCE(axis) =
    /// f`, `TORQUE(axis) = t`.
    fn with_clause(&mut self) -> PResult<WithClause> {
        let what = "APPROACH, DEPARTURE, DURATION, FORCE(axis) or TORQUE(axis) after WITH";
        let T::Ident(word) = self.kind().clone() else { return self.expected(what) };
        self.bump();
        let clause = match word.as_str() {
            "APPROACH" | "DEPARTURE" | "DURATION" => {
                self.expect_token(&T::Eq, &format!("'=' after WITH {word}"))?;
                let value = self.expr()?;
                match word.as_str() {
                    "APPROACH" => WithClause::Approach(value),
                    "DEPARTURE" => WithClause::Departure(value),
                    _ => WithClause::Duration(value),
                }
            }
            "FORCE" | "TORQUE" => {
                self.expect_token(&T::LParen, &format!("'(' and the axis after WITH {word}"))?;
                let axis = self.expr()?;
                self.expect_token(&T::RParen, &format!("')' after WITH {word}'s axis"))?;
                self.expect_token(&T::Eq, &format!("'=' and the set-point after WITH {word}(...)"))?;
                WithClause::Force { torque: word == "TORQUE", axis, value: self.expr()? }
            }
            _ => {
                self.pos -= 1;
                return self.expected(what);
            }
        };
        Ok(clause)
    }

    /// `PROCEDURE name[(params)]; body` (a parameter may be preceded by its type's word,
    /// `SCALAR x`, `DISTANCE VECTOR v`, kept for the checker).
    fn procedure(&mut self) -> PResult<AlStmtKind> {
        self.bump();
        let name = self.ident("the procedure's name")?;
        let mut params = Vec::new();
        if self.at(&T::LParen) {
            self.bump();
            if !self.at(&T::RParen) {
                loop {
                    let mut ty = Vec::new();
                    let mut name = self.ident("a parameter's name")?;
                    while matches!(self.kind(), T::Ident(_)) && ty.len() < 2 {
                        ty.push(name);
                        name = self.ident("a parameter's name")?;
                    }
                    params.push(AlParam { ty, name });
                    if !self.at(&T::Comma) {
                        break;
                    }
                    self.bump();
                }
            }
            self.expect_token(&T::RParen, "')' after the procedure's parameters")?;
        }
        if self.at(&T::Semi) {
            self.bump();
        }
        Ok(AlStmtKind::Procedure { name, params, body: Box::new(self.stmt()?) })
    }

    // ---- expressions ----

    fn expr(&mut self) -> PResult<AlExpr> {
        self.nest()?;
        let result = self.or_expr();
        self.depth -= 1;
        result
    }

    fn binary(lhs: AlExpr, op: AlBinOp, rhs: AlExpr) -> AlExpr {
        let span = Span::new(lhs.span.start, rhs.span.end);
        AlExpr { kind: AlExprKind::Binary(op, Box::new(lhs), Box::new(rhs)), span }
    }

    fn or_expr(&mut self) -> PResult<AlExpr> {
        let mut lhs = self.and_expr()?;
        while self.at_keyword(K::Or) {
            self.bump();
            let rhs = self.and_expr()?;
            lhs = Parser::binary(lhs, AlBinOp::Or, rhs);
        }
        Ok(lhs)
    }

    fn and_expr(&mut self) -> PResult<AlExpr> {
        let mut lhs = self.not_expr()?;
        while self.at_keyword(K::And) {
            self.bump();
            let rhs = self.not_expr()?;
            lhs = Parser::binary(lhs, AlBinOp::And, rhs);
        }
        Ok(lhs)
    }

    fn not_expr(&mut self) -> PResult<AlExpr> {
        if self.at_keyword(K::Not) {
            let start = self.bump().span.start;
            self.nest()?;
            let operand = self.not_expr();
            self.depth -= 1;
            let operand = operand?;
            let span = Span::new(start, operand.span.end);
            return Ok(AlExpr { kind: AlExprKind::Not(Box::new(operand)), span });
        }
        self.comparison()
    }

    fn comparison(&mut self) -> PResult<AlExpr> {
        let lhs = self.wrt_expr()?;
        let op = match self.kind() {
            T::Eq => AlBinOp::Eq,
            T::Ne => AlBinOp::Ne,
            T::Lt => AlBinOp::Lt,
            T::Le => AlBinOp::Le,
            T::Gt => AlBinOp::Gt,
            T::Ge => AlBinOp::Ge,
            _ => return Ok(lhs),
        };
        self.bump();
        let rhs = self.wrt_expr()?;
        Ok(Parser::binary(lhs, op, rhs))
    }

    fn wrt_expr(&mut self) -> PResult<AlExpr> {
        let mut lhs = self.additive()?;
        while self.at_keyword(K::Wrt) {
            self.bump();
            let rhs = self.additive()?;
            lhs = Parser::binary(lhs, AlBinOp::Wrt, rhs);
        }
        Ok(lhs)
    }

    fn additive(&mut self) -> PResult<AlExpr> {
        let mut lhs = self.term()?;
        loop {
            let op = match self.kind() {
                T::Plus => AlBinOp::Add,
                T::Minus => AlBinOp::Sub,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.term()?;
            lhs = Parser::binary(lhs, op, rhs);
        }
    }

    fn term(&mut self) -> PResult<AlExpr> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.kind() {
                T::Star => AlBinOp::Mul,
                T::Slash => AlBinOp::Div,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.unary()?;
            lhs = Parser::binary(lhs, op, rhs);
        }
    }

    fn unary(&mut self) -> PResult<AlExpr> {
        if self.at(&T::Minus) {
            let start = self.bump().span.start;
            self.nest()?;
            let operand = self.unary();
            self.depth -= 1;
            let operand = operand?;
            let span = Span::new(start, operand.span.end);
            return Ok(AlExpr { kind: AlExprKind::Neg(Box::new(operand)), span });
        }
        if self.at(&T::Plus) {
            self.bump();
            return self.unary();
        }
        self.primary()
    }

    fn primary(&mut self) -> PResult<AlExpr> {
        let token = self.current().clone();
        let kind = match token.kind {
            T::Int(value) => AlExprKind::Int(value),
            T::Real(value) => AlExprKind::Real(value),
            T::Str(text) => AlExprKind::Str(text),
            T::Here => AlExprKind::Here,
            T::LParen => {
                self.bump();
                let inner = self.expr()?;
                let close = self.expect_token(&T::RParen, "')' to close '('")?;
                return Ok(AlExpr { kind: inner.kind, span: Span::new(token.span.start, close.end) });
            }
            T::Ident(name) => {
                self.bump();
                let ident = Ident { name, span: token.span };
                if !self.at(&T::LParen) {
                    return Ok(AlExpr { kind: AlExprKind::Name(ident), span: token.span });
                }
                self.bump();
                let mut args = Vec::new();
                if !self.at(&T::RParen) {
                    loop {
                        args.push(self.expr()?);
                        if !self.at(&T::Comma) {
                            break;
                        }
                        self.bump();
                    }
                }
                let close = self.expect_token(&T::RParen, &format!("',' or ')' in the arguments of {}", ident.name))?;
                return Ok(AlExpr {
                    kind: AlExprKind::Call(ident, args),
                    span: Span::new(token.span.start, close.end),
                });
            }
            _ => return self.expected("an expression"),
        };
        self.bump();
        Ok(AlExpr { kind, span: token.span })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nesting is bounded before the stack is: 95 levels of parentheses, `NOT`, `-`, calls
    /// or blocks parse (on a test's 2 MiB thread, in a debug build, where calls 180 deep
    /// still fitted and 200 did not), 250 are an error.
    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        let nested = |open: &str, close: &str, n: usize| format!("x ← {}1{};", open.repeat(n), close.repeat(n));
        for (open, close) in [("(", ")"), ("NOT ", ""), ("-", ""), ("F(", ")")] {
            assert!(parse_al(&nested(open, close, 95)).errors.is_empty(), "{open} 95 deep");
            let deep = parse_al(&nested(open, close, 250));
            assert!(deep.errors.iter().any(|e| e.message.contains("nested more than")), "{open}: {:?}", deep.errors);
        }
        let blocks = |n: usize| format!("{}x ← 1{}", "BEGIN ".repeat(n), " END".repeat(n));
        assert!(parse_al(&blocks(95)).errors.is_empty());
        assert!(parse_al(&blocks(250)).errors.iter().any(|e| e.message.contains("nested more than")));
    }
}
