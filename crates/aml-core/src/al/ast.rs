//! The syntax tree of an AL program, as the AL parser builds it: statements and expressions
//! with their spans in the AL source. Names are upper-cased.

use crate::source::Span;
use crate::syntax::ast::Ident;

/// A statement.
#[derive(Clone, Debug, PartialEq)]
pub struct AlStmt {
    /// What kind of statement.
    pub kind: AlStmtKind,
    /// From its first token to its last.
    pub span: Span,
}

/// A `WITH` clause of a `MOVE`.
#[derive(Clone, Debug, PartialEq)]
pub enum WithClause {
    /// `WITH APPROACH = vector`: the arm arrives along this direction.
    Approach(AlExpr),
    /// `WITH DEPARTURE = vector`: the arm leaves along this direction.
    Departure(AlExpr),
    /// `WITH DURATION = time`.
    Duration(AlExpr),
    /// `WITH FORCE(axis) = force` (`torque: false`) or `WITH TORQUE(axis) = torque`: a
    /// compliant axis of the hand held at a set-point.
    Force {
        /// Whether it is a torque.
        torque: bool,
        /// The axis (a vector: `X`, `Y`, `Z`, or one `WRT` a frame).
        axis: AlExpr,
        /// The set-point.
        value: AlExpr,
    },
}

/// An `ON cond DO stmt` clause of a `MOVE`: a condition watched during the move.
#[derive(Clone, Debug, PartialEq)]
pub struct OnClause {
    /// The condition (`FORCE(Z) > 10*ounces`).
    pub cond: AlExpr,
    /// What runs when it becomes true (the move stops first).
    pub action: Box<AlStmt>,
}

/// A parameter of a procedure: its type's words (`SCALAR`, `DISTANCE VECTOR`, `FRAME`)
/// and its name.
#[derive(Clone, Debug, PartialEq)]
pub struct AlParam {
    /// The words of its type, as written (none when it has none).
    pub ty: Vec<Ident>,
    /// Its name.
    pub name: Ident,
}

/// The kinds of statement.
#[derive(Clone, Debug, PartialEq)]
pub enum AlStmtKind {
    /// `name ← value` (or `:=`, or `=` at the start of a statement).
    Assign {
        /// The variable.
        target: Ident,
        /// The new value.
        value: AlExpr,
    },
    /// `BEGIN [name] stmts END [name]`.
    Block {
        /// The block's name, when it has one.
        name: Option<Ident>,
        /// Its statements.
        body: Vec<AlStmt>,
    },
    /// `IF cond THEN stmt [ELSE stmt]`.
    If {
        /// The condition.
        cond: AlExpr,
        /// Run when it holds.
        then_branch: Box<AlStmt>,
        /// Run otherwise.
        else_branch: Option<Box<AlStmt>>,
    },
    /// `DO stmts UNTIL cond`.
    DoUntil {
        /// Run at least once.
        body: Vec<AlStmt>,
        /// The loop ends when it holds.
        cond: AlExpr,
    },
    /// `WHILE cond DO stmt`.
    While {
        /// Tested before each pass.
        cond: AlExpr,
        /// The body.
        body: Box<AlStmt>,
    },
    /// `FOR var ← first STEP step UNTIL last DO stmt`.
    For {
        /// The loop variable.
        var: Ident,
        /// Its first value.
        first: AlExpr,
        /// The increment.
        step: AlExpr,
        /// The bound.
        last: AlExpr,
        /// The body.
        body: Box<AlStmt>,
    },
    /// `MOVE arm TO goal [VIA p, ...] [DIRECTLY] [WITH ...] [ON ... DO ...]`.
    Move {
        /// The arm (`barm`, `yarm`).
        arm: Ident,
        /// Where its hand goes.
        goal: AlExpr,
        /// Points it passes through on the way.
        via: Vec<AlExpr>,
        /// Whether it goes straight there (no via points, no approach or departure).
        directly: bool,
        /// The `WITH` clauses, in order.
        with: Vec<WithClause>,
        /// The `ON` clauses, in order.
        on: Vec<OnClause>,
    },
    /// `OPEN hand TO opening` (`open: true`) or `CLOSE hand TO opening`.
    Hand {
        /// Whether it opens.
        open: bool,
        /// The hand (`bhand`).
        hand: Ident,
        /// The opening.
        to: AlExpr,
    },
    /// `ABORT(message)`.
    Abort(Option<AlExpr>),
    /// `AFFIX a TO b [RIGIDLY]`.
    Affix {
        /// The frame affixed.
        what: Ident,
        /// What it is affixed to.
        to: Ident,
        /// Whether `RIGIDLY` was written.
        rigidly: bool,
    },
    /// `UNFIX a FROM b` or `UNFIX a`.
    Unfix {
        /// The frame.
        what: Ident,
    },
    /// `COBEGIN stmts COEND`.
    Cobegin(Vec<AlStmt>),
    /// `SIGNAL event`.
    Signal(Ident),
    /// `WAIT event`.
    Wait(Ident),
    /// `PROCEDURE name(params); stmt`.
    Procedure {
        /// Its name.
        name: Ident,
        /// Its parameters.
        params: Vec<AlParam>,
        /// Its body (a block).
        body: Box<AlStmt>,
    },
    /// `RETURN [value]`.
    Return(Option<AlExpr>),
    /// A call or another expression used as a statement.
    Expr(AlExpr),
    /// A statement that did not parse; its error is in the parse result.
    Error,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub struct AlExpr {
    /// What kind of expression.
    pub kind: AlExprKind,
    /// Where it was written.
    pub span: Span,
}

/// Binary operators of AL expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlBinOp {
    /// `*`: numbers, a number and a vector, frames composed, a frame on a vector, a unit.
    Mul,
    /// `/`
    Div,
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `v WRT f`: a vector taken in a frame's axes.
    Wrt,
    /// `=`
    Eq,
    /// `≠`
    Ne,
    /// `<`
    Lt,
    /// `≤`
    Le,
    /// `>`
    Gt,
    /// `≥`
    Ge,
    /// `AND`
    And,
    /// `OR`
    Or,
}

impl AlBinOp {
    /// AML's operator of the same meaning on numbers (and, for `+ - * /`, on vectors);
    /// `None` for `WRT`, which AML has no operator for.
    pub fn aml(self) -> Option<crate::syntax::ast::BinOp> {
        use crate::syntax::ast::BinOp;
        Some(match self {
            AlBinOp::Mul => BinOp::Mul,
            AlBinOp::Div => BinOp::Div,
            AlBinOp::Add => BinOp::Add,
            AlBinOp::Sub => BinOp::Sub,
            AlBinOp::Wrt => return None,
            AlBinOp::Eq => BinOp::Eq,
            AlBinOp::Ne => BinOp::Ne,
            AlBinOp::Lt => BinOp::Lt,
            AlBinOp::Le => BinOp::Le,
            AlBinOp::Gt => BinOp::Gt,
            AlBinOp::Ge => BinOp::Ge,
            AlBinOp::And => BinOp::And,
            AlBinOp::Or => BinOp::Or,
        })
    }

    /// As AL writes it.
    pub fn as_str(self) -> &'static str {
        match self {
            AlBinOp::Mul => "*",
            AlBinOp::Div => "/",
            AlBinOp::Add => "+",
            AlBinOp::Sub => "-",
            AlBinOp::Wrt => "WRT",
            AlBinOp::Eq => "=",
            AlBinOp::Ne => "≠",
            AlBinOp::Lt => "<",
            AlBinOp::Le => "≤",
            AlBinOp::Gt => ">",
            AlBinOp::Ge => "≥",
            AlBinOp::And => "AND",
            AlBinOp::Or => "OR",
        }
    }
}

/// The kinds of expression.
#[derive(Clone, Debug, PartialEq)]
pub enum AlExprKind {
    /// An integer literal.
    Int(i64),
    /// A real literal.
    Real(f64),
    /// A string literal.
    Str(String),
    /// A name: a variable, a unit (`inches`), a constant (`nilrot`, `X`, `true`).
    Name(Ident),
    /// `⊗`: where the arm is now.
    Here,
    /// `f(args)`: `FRAME`, `ROT`, `VECTOR`, `TRANS`, `FORCE`, a procedure.
    Call(Ident, Vec<AlExpr>),
    /// `-e`
    Neg(Box<AlExpr>),
    /// `NOT e`
    Not(Box<AlExpr>),
    /// `a op b`
    Binary(AlBinOp, Box<AlExpr>, Box<AlExpr>),
    /// An expression that did not parse.
    Error,
}
