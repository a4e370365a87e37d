//! The compiled form the evaluator runs: the syntax tree with every name resolved.
//!
//! A name becomes a frame slot (parameters and declarations of a subroutine), a static cell,
//! or a global id; constant sub-expressions are folded into values; labels become indices
//! into their block. Nothing here is looked up by string at run time.

use crate::source::Span;
use crate::syntax::ast::BinOp;
use crate::value::Value;

/// Index into the interpreter's global table.
pub(crate) type GlobalId = u32;

/// A compiled expression.
#[derive(Clone, Debug)]
pub(crate) struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub(crate) enum ExprKind {
    Const(Value),
    /// A parameter or declared variable of the running subroutine.
    Local(u32),
    /// A `STATIC` variable of a subroutine.
    Static(u32),
    /// A bare global name: its value, or a call with no arguments of the subroutine it names.
    Global(GlobalId),
    /// `$NAME`.
    Quote(GlobalId),
    Agg(Vec<Expr>),
    Neg(Box<Expr>),
    Not(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    And(Box<Expr>, Box<Expr>),
    Or(Box<Expr>, Box<Expr>),
    If(Box<Expr>, Box<Expr>, Box<Expr>),
    /// `NAME(args)` for a global name: a call, or an index of the variable's value.
    CallGlobal(GlobalId, Vec<Expr>),
    /// `expr(args)`: a call if the value is a subroutine, else an index.
    CallValue(Box<Expr>, Vec<Expr>),
    /// `ASSERT(a op b [, message])` with a comparison: both sides are kept for the report.
    AssertCompare(Box<AssertCompare>),
}

/// The parts of an `ASSERT` of a comparison.
#[derive(Clone, Debug)]
pub(crate) struct AssertCompare {
    pub op: BinOp,
    pub lhs: Expr,
    pub rhs: Expr,
    pub message: Option<Expr>,
    /// The condition as written, for the report.
    pub condition: Span,
}

/// Somewhere a value can be stored.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Place {
    Local(u32),
    Static(u32),
    /// A global; `create` is true at top level, where assignment makes a new global, and
    /// false inside a subroutine, where the global must already exist.
    Global {
        id: GlobalId,
        create: bool,
    },
}

/// A compiled statement.
#[derive(Clone, Debug)]
pub(crate) struct Stmt {
    pub kind: StmtKind,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub(crate) enum StmtKind {
    /// An expression statement inside a subroutine: its value is dropped.
    Expr(Expr),
    /// An expression statement at top level: its value is kept for the REPL to show.
    TopExpr(Expr),
    Assign(Place, Expr),
    /// `X = X op rhs` for arithmetic `op` and an `rhs` that runs no code: the right side is
    /// evaluated, then the variable's value is combined with it where it stands (in its own
    /// storage when nothing else holds it), so a loop's `V = V + D` allocates nothing. If the
    /// variable has no value, it runs as `Assign(place, Binary(op, lhs, rhs))` would.
    Update {
        place: Place,
        op: BinOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
        /// The span of `lhs op rhs`.
        span: Span,
    },
    AssignIndex {
        place: Place,
        indices: Vec<Expr>,
        value: Expr,
    },
    InitNew(Place, Expr),
    InitStatic(Place, Expr),
    If {
        cond: Expr,
        then_branch: Box<Stmt>,
        else_branch: Option<Box<Stmt>>,
    },
    While {
        cond: Expr,
        body: Box<Stmt>,
    },
    Repeat {
        body: Block,
        cond: Expr,
    },
    Block(Block),
    For {
        var: Place,
        first: Expr,
        last: Expr,
        step: Option<Expr>,
        body: Box<Stmt>,
    },
    Return(Option<Expr>),
    Branch(u32),
    Try {
        body: Block,
        var: Option<Place>,
        handler: Block,
    },
    /// `COBEGIN ... COEND`: each branch (a block of one statement, with its span) runs on
    /// its own, all at once in simulated time (`cobegin.rs`); the running frame's first
    /// `slots` slots are theirs to share.
    Cobegin {
        branches: Vec<(Block, Span)>,
        slots: u32,
    },
    /// A `SUBR` declaration (bound before the file runs) or nothing at all.
    Nop,
}

/// A statement list and the labels that stand on its statements.
#[derive(Clone, Debug, Default)]
pub(crate) struct Block {
    pub stmts: Vec<Stmt>,
    /// (label id, index of the labelled statement).
    pub labels: Vec<(u32, usize)>,
}
