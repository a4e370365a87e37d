//! The syntax tree the parser builds: statements and expressions with their spans.
//!
//! Names are already upper-cased. The tree keeps what was written (a call and an index look
//! the same here); the compiler in `eval::compile` decides what each name means.

use crate::source::Span;

/// A whole source: its top-level statements.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Program {
    /// The statements in order, `SUBR` declarations among them.
    pub stmts: Vec<Stmt>,
}

/// A name as written, upper-cased, with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The upper-cased name.
    pub name: String,
    /// Where it was written.
    pub span: Span,
}

/// A statement.
#[derive(Clone, Debug, PartialEq)]
pub struct Stmt {
    /// What kind of statement.
    pub kind: StmtKind,
    /// From its first token to its terminating `;` (or its last token).
    pub span: Span,
}

/// A parameter of a `SUBR`, with its default value when it is optional.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The parameter's name.
    pub name: Ident,
    /// The `OPT` default, if any.
    pub default: Option<Expr>,
}

/// Whether a declaration initialises every time it runs (`NEW`) or once (`STATIC`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeclKind {
    /// `NAME: NEW init;`
    New,
    /// `NAME: STATIC init;`
    Static,
}

/// The kinds of statement.
#[derive(Clone, Debug, PartialEq)]
pub enum StmtKind {
    /// `expr;`: a call, or at the REPL any expression whose value is shown.
    Expr(Expr),
    /// `target = value;` where `target` is a name or an indexed name (`A(1)(2)`).
    Assign {
        /// A name, or a call-shaped expression on a name.
        target: Expr,
        /// The new value.
        value: Expr,
    },
    /// `NAME: SUBR(params); body END;`
    Subr {
        /// The subroutine's name.
        name: Ident,
        /// Its parameters.
        params: Vec<Param>,
        /// Its statements.
        body: Vec<Stmt>,
    },
    /// `NAME: NEW init;` or `NAME: STATIC init;`
    Decl {
        /// The declared name.
        name: Ident,
        /// `NEW` or `STATIC`.
        kind: DeclKind,
        /// The initial value.
        init: Expr,
    },
    /// `LABEL: stmt`
    Label {
        /// The label.
        name: Ident,
        /// The labelled statement.
        stmt: Box<Stmt>,
    },
    /// `IF cond THEN stmt [ELSE stmt]`
    If {
        /// The condition.
        cond: Expr,
        /// Run when the condition is non-zero.
        then_branch: Box<Stmt>,
        /// Run otherwise.
        else_branch: Option<Box<Stmt>>,
    },
    /// `WHILE cond DO stmt`
    While {
        /// Tested before each pass.
        cond: Expr,
        /// The loop body.
        body: Box<Stmt>,
    },
    /// `REPEAT stmts UNTIL cond;`
    Repeat {
        /// The loop body, run at least once.
        body: Vec<Stmt>,
        /// Tested after each pass; the loop ends when it is non-zero.
        cond: Expr,
    },
    /// `BEGIN stmts END;`
    Block(Vec<Stmt>),
    /// `FOR var = first TO last [BY step] DO stmt`
    For {
        /// The loop variable.
        var: Ident,
        /// Its first value.
        first: Expr,
        /// The bound it may reach.
        last: Expr,
        /// The increment (1 when absent).
        step: Option<Expr>,
        /// The loop body.
        body: Box<Stmt>,
    },
    /// `RETURN;` or `RETURN(expr);`
    Return(Option<Expr>),
    /// `BRANCH(LABEL);`
    Branch(Ident),
    /// `TRY stmts CATCH(ERR) stmts END;`
    Try {
        /// The guarded statements.
        body: Vec<Stmt>,
        /// The variable that receives `<kind, message, line>`.
        var: Option<Ident>,
        /// Run when the body raises a catchable error.
        handler: Vec<Stmt>,
    },
    /// `COBEGIN stmt; ... COEND;`: each statement a branch, run concurrently.
    Cobegin(Vec<Stmt>),
    /// A statement that did not parse; its error is in the parse result.
    Error,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// What kind of expression.
    pub kind: ExprKind,
    /// Where it was written.
    pub span: Span,
    /// How deep its tree is (1 for a leaf): the parser bounds it by
    /// [`crate::syntax::parser::MAX_EXPR_DEPTH`], so every pass over a tree recurses a bounded
    /// number of times.
    pub depth: u32,
}

impl Expr {
    /// An expression of `kind` at `span`, its depth from its operands'.
    pub fn new(kind: ExprKind, span: Span) -> Expr {
        let below = match &kind {
            ExprKind::Agg(items) => items.iter().map(|e| e.depth).max().unwrap_or(0),
            ExprKind::Unary(_, operand) => operand.depth,
            ExprKind::Binary(_, lhs, rhs) => lhs.depth.max(rhs.depth),
            ExprKind::If(cond, then_value, else_value) => cond.depth.max(then_value.depth).max(else_value.depth),
            ExprKind::Call(callee, args) => args.iter().map(|e| e.depth).fold(callee.depth, u32::max),
            _ => 0,
        };
        Expr { kind, span, depth: below.saturating_add(1) }
    }
}

/// Unary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnOp {
    /// `-`
    Neg,
    /// `NOT`
    Not,
}

/// Binary operators, from `**` down to `OR`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `**`
    Pow,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `|`
    Concat,
    /// `=` or `EQ`
    Eq,
    /// `NE`
    Ne,
    /// `LT`
    Lt,
    /// `LE` or `<=`
    Le,
    /// `GT`
    Gt,
    /// `GE` or `>=`
    Ge,
    /// `AND`
    And,
    /// `OR`
    Or,
}

impl BinOp {
    /// `+ - * / **`.
    pub fn is_arithmetic(self) -> bool {
        matches!(self, BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div | BinOp::Pow)
    }

    /// The operator as written in AML.
    pub fn as_str(self) -> &'static str {
        match self {
            BinOp::Pow => "**",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Concat => "|",
            BinOp::Eq => "=",
            BinOp::Ne => "NE",
            BinOp::Lt => "LT",
            BinOp::Le => "LE",
            BinOp::Gt => "GT",
            BinOp::Ge => "GE",
            BinOp::And => "AND",
            BinOp::Or => "OR",
        }
    }
}

/// The kinds of expression.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// An integer literal.
    Int(i64),
    /// A real literal.
    Real(f64),
    /// A string literal.
    Str(String),
    /// A bare name: a variable's value, or a call of a subroutine with no arguments.
    Name(Ident),
    /// `$NAME`: a subroutine as a value.
    Quote(Ident),
    /// `<e1, e2, ...>`
    Agg(Vec<Expr>),
    /// `-e`, `NOT e`
    Unary(UnOp, Box<Expr>),
    /// `a op b`
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `IF c THEN a ELSE b` as an expression.
    If(Box<Expr>, Box<Expr>, Box<Expr>),
    /// `f(args)`: a call or an index, decided by what `f` is.
    Call(Box<Expr>, Vec<Expr>),
    /// An expression that did not parse.
    Error,
}
