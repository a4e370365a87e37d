//! AL checked and lowered onto AML's syntax tree, which AML's compiler then compiles and
//! its evaluator runs (so traces, the step budget, Ctrl-C and errors with carets work as
//! for AML). One pass in program order: each expression's type and units are worked out
//! as it is lowered; a variable's type is that of its first assignment (AL's declarations
//! are optional here), and a use before any assignment is an error. What the statements
//! lower onto is the AL runtime, `runtime.aml`, written in AML.
//!
//! The AML tree keeps the AL spans, so a runtime error points into the AL source and the
//! trace's `/program` records AL lines.

use super::ast::{AlBinOp, AlExpr, AlExprKind, AlParam, AlStmt, AlStmtKind, WithClause};
use super::types::{Dim, Ty, declared, unit};
use crate::source::Span;
use crate::syntax::ast::{BinOp, DeclKind, Expr, ExprKind, Ident, Param, Program, Stmt, StmtKind, UnOp};
use std::collections::{BTreeSet, HashMap, HashSet};

mod expr;
mod motion;

/// A problem the checker found in an AL program.
#[derive(Clone, Debug, PartialEq)]
pub struct AlError {
    /// Where.
    pub span: Span,
    /// What: "`+` needs the same unit on both sides, found inches and degrees".
    pub message: String,
}

/// An AL program lowered: the AML tree, and every problem found (the tree runs only when
/// there is none).
#[derive(Debug)]
pub struct Lowered {
    /// The program as AML's tree.
    pub program: Program,
    /// The problems, in program order.
    pub errors: Vec<AlError>,
}

/// What earlier AL sources defined (at the REPL, each entry is a source): the types of the
/// global variables and the procedures.
#[derive(Clone, Debug, Default)]
pub struct Context {
    globals: HashMap<String, Ty>,
    procs: HashMap<String, Proc>,
}

/// What a name AL may not define is, or `None` for one it may.
pub type Reserved<'a> = dyn Fn(&str) -> Option<String> + 'a;

/// Checks and lowers an AL program for a robot with `arms` arms (`barm` is arm 1, `yarm`
/// arm 2), knowing what earlier sources defined; `context` takes in what this one defines
/// when it has no errors. `reserved` says what a name the program may not define is (AML's
/// system subroutines and the robot's names, say), or `None` for one it may.
pub fn lower(stmts: &[AlStmt], arms: usize, context: &mut Context, reserved: &Reserved<'_>) -> Lowered {
    let mut lowerer = Lowerer {
        arms,
        globals: context.globals.clone(),
        procs: context.procs.clone(),
        reserved: Some(reserved),
        ..Lowerer::default()
    };
    let mut assigned = HashSet::new();
    stmts.iter().for_each(|s| assignments(s, &mut assigned));
    for stmt in stmts {
        lowerer.survey(stmt, &assigned);
    }
    let mut body = Vec::new();
    for stmt in stmts {
        if let Some(s) = lowerer.stmt(stmt) {
            body.push(s);
        }
    }
    let mut program = Vec::new();
    if let Some(span) = lowerer.first_event {
        for event in &lowerer.events {
            program.push(expr_stmt(call("EVENT", vec![string(event, span)], span), span));
        }
    }
    program.append(&mut lowerer.subrs);
    program.extend(body);
    if lowerer.errors.is_empty() {
        context.globals = lowerer.globals;
        context.procs = lowerer.procs;
    }
    Lowered { program: Program { stmts: program }, errors: lowerer.errors }
}

/// A procedure as calls see it.
#[derive(Clone, Debug)]
struct Proc {
    params: Vec<Ty>,
    returns: Option<Ty>,
}

/// The procedure being lowered: its parameters and locals.
#[derive(Debug, Default)]
struct Scope {
    name: String,
    vars: HashMap<String, Ty>,
    /// Locals assigned in it (not parameters), declared at its start.
    locals: Vec<(String, Span)>,
    returns: Option<Ty>,
}

#[derive(Default)]
struct Lowerer<'r> {
    arms: usize,
    reserved: Option<&'r Reserved<'r>>,
    globals: HashMap<String, Ty>,
    procs: HashMap<String, Proc>,
    scope: Option<Scope>,
    /// Variables some AFFIX names, and what it affixes them to: their reads ask the runtime
    /// where they are now.
    affixed: HashMap<String, Parent>,
    /// Affixed variables being read (a chain of affixments), against a cycle.
    reading: Vec<String>,
    events: BTreeSet<String>,
    first_event: Option<Span>,
    /// The arm `⊗`, `FORCE(axis)` and `TORQUE(axis)` are of: the MOVE's, else barm.
    arm_now: usize,
    subrs: Vec<Stmt>,
    errors: Vec<AlError>,
    /// Names for the temporaries of MOVEs with several ON clauses.
    temps: usize,
}

/// What an AFFIX attaches a frame to.
#[derive(Clone, Debug, PartialEq)]
enum Parent {
    /// The hand of an arm (1, 2): the simulator's affixed frame follows it.
    Hand(usize),
    /// An object of the world, by name.
    Object,
    /// Another frame variable: its value follows that one's.
    Frame(String),
}

/// The names AL gives to things other than variables.
const ARMS: [&str; 2] = ["BARM", "YARM"];
const HANDS: [&str; 2] = ["BHAND", "YHAND"];

fn e(kind: ExprKind, span: Span) -> Expr {
    Expr::new(kind, span)
}

fn ident(name: &str, span: Span) -> Ident {
    Ident { name: name.to_string(), span }
}

fn name(n: &str, span: Span) -> Expr {
    e(ExprKind::Name(ident(n, span)), span)
}

fn call(f: &str, args: Vec<Expr>, span: Span) -> Expr {
    e(ExprKind::Call(Box::new(name(f, span)), args), span)
}

fn int(value: i64, span: Span) -> Expr {
    e(ExprKind::Int(value), span)
}

fn string(text: &str, span: Span) -> Expr {
    e(ExprKind::Str(text.to_string()), span)
}

fn agg(items: Vec<Expr>, span: Span) -> Expr {
    e(ExprKind::Agg(items), span)
}

fn binary(op: BinOp, a: Expr, b: Expr, span: Span) -> Expr {
    e(ExprKind::Binary(op, Box::new(a), Box::new(b)), span)
}

fn neg(a: Expr, span: Span) -> Expr {
    e(ExprKind::Unary(UnOp::Neg, Box::new(a)), span)
}

fn expr_stmt(value: Expr, span: Span) -> Stmt {
    Stmt { kind: StmtKind::Expr(value), span }
}

fn stmt(kind: StmtKind, span: Span) -> Stmt {
    Stmt { kind, span }
}

/// `X`, `Y`, `Z`, `-X` ...: the axis (0, 1, 2) and its sign, when `expr` is one.
fn unit_axis(expr: &AlExpr) -> Option<(usize, i64)> {
    match &expr.kind {
        AlExprKind::Name(id) => ["X", "Y", "Z"].iter().position(|a| *a == id.name).map(|i| (i, 1)),
        AlExprKind::Neg(inner) => unit_axis(inner).map(|(i, s)| (i, -s)),
        _ => None,
    }
}

fn arm_of(word: &str) -> Option<usize> {
    ARMS.iter().position(|a| *a == word).map(|i| i + 1)
}

fn hand_of(word: &str) -> Option<usize> {
    HANDS.iter().position(|a| *a == word).map(|i| i + 1)
}

/// Names AL predefines, which a program cannot assign.
fn predefined(word: &str) -> bool {
    matches!(word, "NILROT" | "NILVECT" | "X" | "Y" | "Z" | "TRUE" | "FALSE" | "PI")
        || unit(word).is_some()
        || arm_of(word).is_some()
        || hand_of(word).is_some()
}

impl Lowerer<'_> {
    fn error(&mut self, span: Span, message: impl Into<String>) {
        self.errors.push(AlError { span, message: message.into() });
    }

    /// Events and affixed variables, found before lowering (a WAIT may come before its SIGNAL
    /// in the text; a read of a variable before its AFFIX must already ask the runtime).
    fn survey(&mut self, s: &AlStmt, assigned: &HashSet<String>) {
        match &s.kind {
            AlStmtKind::Signal(ev) | AlStmtKind::Wait(ev) => {
                self.events.insert(ev.name.clone());
                self.first_event.get_or_insert(s.span);
            }
            AlStmtKind::Affix { what, to, .. } => {
                let parent = match arm_of(&to.name).or_else(|| hand_of(&to.name)) {
                    Some(n) => Parent::Hand(n),
                    None if assigned.contains(&to.name) || self.globals.contains_key(&to.name) => {
                        Parent::Frame(to.name.clone())
                    }
                    None => Parent::Object,
                };
                match self.affixed.get(&what.name) {
                    Some(before) if *before != parent => self.error(
                        to.span,
                        format!(
                            "{} is affixed to something else elsewhere: a frame is affixed to one thing",
                            what.name
                        ),
                    ),
                    _ => {
                        self.affixed.insert(what.name.clone(), parent);
                    }
                }
            }
            AlStmtKind::Block { body, .. } | AlStmtKind::DoUntil { body, .. } | AlStmtKind::Cobegin(body) => {
                body.iter().for_each(|s| self.survey(s, assigned));
            }
            AlStmtKind::If { then_branch, else_branch, .. } => {
                self.survey(then_branch, assigned);
                if let Some(other) = else_branch {
                    self.survey(other, assigned);
                }
            }
            AlStmtKind::While { body, .. } | AlStmtKind::For { body, .. } | AlStmtKind::Procedure { body, .. } => {
                self.survey(body, assigned)
            }
            AlStmtKind::Move { on, .. } => on.iter().for_each(|c| self.survey(&c.action, assigned)),
            _ => {}
        }
    }

    /// Why a variable or procedure cannot have this name, when it cannot.
    fn taken(&self, n: &str) -> Option<String> {
        if n.starts_with("AL_") {
            return Some(format!("{n}: names beginning AL_ belong to the AL runtime"));
        }
        // A procedure of this program (or an earlier entry) may be defined again.
        if self.procs.contains_key(n) {
            return None;
        }
        let what = self.reserved.and_then(|r| r(n))?;
        Some(format!("{n} is {what}: an AL variable or procedure cannot have its name"))
    }

    fn var(&self, n: &str) -> Option<Ty> {
        self.scope.as_ref().and_then(|s| s.vars.get(n).copied()).or_else(|| self.globals.get(n).copied())
    }

    fn stmts(&mut self, body: &[AlStmt]) -> Vec<Stmt> {
        body.iter().filter_map(|s| self.stmt(s)).collect()
    }

    fn boxed(&mut self, s: &AlStmt) -> Box<Stmt> {
        Box::new(self.stmt(s).unwrap_or_else(|| stmt(StmtKind::Block(Vec::new()), s.span)))
    }

    fn condition(&mut self, cond: &AlExpr) -> Expr {
        let (value, ty) = self.expr(cond);
        if !ty.fits(Ty::Bool) {
            self.error(cond.span, format!("a condition must be true or false, found {ty}"));
        }
        value
    }

    /// A statement lowered; `None` for a procedure (hoisted to the top) and for what did not
    /// parse.
    fn stmt(&mut self, s: &AlStmt) -> Option<Stmt> {
        let span = s.span;
        let kind = match &s.kind {
            AlStmtKind::Assign { target, value } => return Some(self.assign(target, value, span)),
            AlStmtKind::Block { body, .. } => StmtKind::Block(self.stmts(body)),
            AlStmtKind::If { cond, then_branch, else_branch } => {
                let cond = self.condition(cond);
                let then_branch = self.boxed(then_branch);
                let else_branch = else_branch.as_ref().map(|b| self.boxed(b));
                StmtKind::If { cond, then_branch, else_branch }
            }
            AlStmtKind::DoUntil { body, cond } => {
                let body = self.stmts(body);
                StmtKind::Repeat { body, cond: self.condition(cond) }
            }
            AlStmtKind::While { cond, body } => {
                let cond = self.condition(cond);
                StmtKind::While { cond, body: self.boxed(body) }
            }
            AlStmtKind::For { var, first, step, last, body } => {
                let (first, first_ty) = self.expr(first);
                let (step, step_ty) = self.expr(step);
                let (last, last_ty) = self.expr(last);
                let d = first_ty.dim();
                if !matches!(first_ty, Ty::Scalar(_) | Ty::Unknown) {
                    self.error(first.span, format!("a FOR loop counts with a scalar, found {first_ty}"));
                }
                for (what, ty, at) in [("step", step_ty, step.span), ("bound", last_ty, last.span)] {
                    if let (Some(d), Some(other)) = (d, ty.dim())
                        && d != other
                    {
                        self.error(at, format!("the FOR loop's {what} is in {other}, its variable in {d}"));
                    }
                }
                self.bind(var, first_ty);
                let body = self.boxed(body);
                StmtKind::For { var: var.clone(), first, last, step: Some(step), body }
            }
            AlStmtKind::Move { .. } => return self.move_stmt(s),
            AlStmtKind::Hand { open, hand, to } => {
                let n = self.hand(hand)?;
                let (to, ty) = self.expr(to);
                self.want(ty, Ty::Scalar(Dim::LENGTH), to.span, "a hand's opening");
                StmtKind::Expr(call(if *open { "AL_OPEN" } else { "AL_CLOSE" }, vec![int(n as i64, span), to], span))
            }
            AlStmtKind::Abort(message) => {
                let message = match message {
                    Some(m) => self.expr(m).0,
                    None => string("ABORT", span),
                };
                StmtKind::Expr(call("ABORT", vec![message], span))
            }
            AlStmtKind::Affix { what, to, rigidly: _ } => return self.affix(what, to, span),
            AlStmtKind::Unfix { what } => {
                let Some(ty) = self.var(&what.name) else {
                    self.error(what.span, format!("{} is not assigned before it is unfixed", what.name));
                    return None;
                };
                self.want(ty, Ty::Frame, what.span, "UNFIX");
                let here = string(&what.name, what.span);
                let value = match self.affixed.get(&what.name).cloned() {
                    Some(Parent::Frame(parent)) => {
                        let (parent, _) = self.name(&Ident { name: parent, span: what.span });
                        call("AL_UNLINK", vec![here, name(&what.name, what.span), parent], span)
                    }
                    _ => call("AL_UNFIX", vec![here, name(&what.name, what.span)], span),
                };
                StmtKind::Assign { target: name(&what.name, what.span), value }
            }
            AlStmtKind::Cobegin(branches) => StmtKind::Cobegin(self.stmts(branches)),
            AlStmtKind::Signal(ev) => StmtKind::Expr(call("SIGNAL", vec![string(&ev.name, ev.span)], span)),
            AlStmtKind::Wait(ev) => StmtKind::Expr(call("WAIT", vec![string(&ev.name, ev.span)], span)),
            AlStmtKind::Procedure { name: proc_name, params, body } => {
                self.procedure(proc_name, params, body, span);
                return None;
            }
            AlStmtKind::Return(value) => {
                let value = value.as_ref().map(|v| {
                    let (lowered, ty) = self.expr(v);
                    match self.scope.as_mut() {
                        Some(scope) => match scope.returns {
                            None => scope.returns = Some(ty),
                            Some(before) if !ty.fits(before) => {
                                let message = format!("{} returned {before} before; this returns {ty}", scope.name);
                                self.error(v.span, message);
                            }
                            Some(_) => {}
                        },
                        None => self.error(v.span, "RETURN with a value belongs in a procedure"),
                    }
                    lowered
                });
                StmtKind::Return(value)
            }
            AlStmtKind::Expr(value) => {
                if !matches!(value.kind, AlExprKind::Call(..) | AlExprKind::Error) {
                    self.error(value.span, "an expression is not a statement (a procedure call is)");
                }
                StmtKind::Expr(self.expr(value).0)
            }
            AlStmtKind::Error => return None,
        };
        Some(stmt(kind, span))
    }

    fn plural_arms(&self) -> &'static str {
        plural(self.arms)
    }

    fn want(&mut self, found: Ty, want: Ty, span: Span, what: &str) {
        if !found.fits(want) {
            self.error(span, format!("{what} needs {want}, found {found}"));
        }
    }

    fn hand(&mut self, hand: &Ident) -> Option<usize> {
        let Some(n) = hand_of(&hand.name).or_else(|| arm_of(&hand.name)) else {
            self.error(hand.span, format!("{} is not a hand (bhand, yhand)", hand.name));
            return None;
        };
        if n > self.arms {
            self.error(hand.span, format!("{}: the robot has {} arm{}", hand.name, self.arms, self.plural_arms()));
            return None;
        }
        Some(n)
    }

    /// Records a variable's type at its first assignment (in the procedure being lowered,
    /// unless it is a global already).
    fn bind(&mut self, target: &Ident, ty: Ty) {
        if let Some(before) = self.var(&target.name) {
            if !ty.fits(before) {
                self.error(target.span, format!("{} is {before}; this assigns it {ty}", target.name));
            }
            return;
        }
        match self.scope.as_mut() {
            Some(scope) => {
                scope.vars.insert(target.name.clone(), ty);
                scope.locals.push((target.name.clone(), target.span));
            }
            None => {
                self.globals.insert(target.name.clone(), ty);
            }
        }
    }

    fn assign(&mut self, target: &Ident, value: &AlExpr, span: Span) -> Stmt {
        let (lowered, ty) = self.expr(value);
        if predefined(&target.name) {
            self.error(target.span, format!("{} is AL's own and cannot be assigned", target.name));
        } else if let Some(problem) = self.taken(&target.name) {
            self.error(target.span, problem);
        } else {
            self.bind(target, ty);
        }
        let assigned = stmt(StmtKind::Assign { target: name(&target.name, target.span), value: lowered }, span);
        // An affixed frame assigned: it is affixed from where it is put now (it follows the
        // hand, the object or the other frame from there).
        let here = string(&target.name, span);
        let value = name(&target.name, target.span);
        let moved = match self.affixed.get(&target.name).cloned() {
            None => return assigned,
            Some(Parent::Frame(parent)) => {
                let (parent, _) = self.name(&Ident { name: parent, span: target.span });
                call("AL_RELINK", vec![here, value, parent], span)
            }
            Some(_) => call("AL_REAFFIX", vec![here, value], span),
        };
        stmt(StmtKind::Block(vec![assigned, expr_stmt(moved, span)]), span)
    }

    fn procedure(&mut self, proc_name: &Ident, params: &[AlParam], body: &AlStmt, span: Span) {
        if self.scope.is_some() {
            self.error(proc_name.span, "a procedure cannot be declared inside another");
            return;
        }
        if let Some(problem) = self.taken(&proc_name.name).or_else(|| {
            (predefined(&proc_name.name) || self.globals.contains_key(&proc_name.name))
                .then(|| format!("{} is a name already: a procedure needs its own", proc_name.name))
        }) {
            self.error(proc_name.span, problem);
        }
        let mut scope = Scope { name: proc_name.name.clone(), ..Scope::default() };
        let mut types = Vec::new();
        for p in params {
            let words: Vec<&str> = p.ty.iter().map(|w| w.name.as_str()).collect();
            let ty = declared(&words).unwrap_or_else(|| {
                let at = p.ty.first().map_or(p.name.span, |w| w.span);
                self.error(
                    at,
                    format!(
                        "{}'s type: write SCALAR, VECTOR, ROT, FRAME, BOOLEAN or STRING (or DISTANCE, ANGLE, TIME, TORQUE before SCALAR or VECTOR) before it",
                        p.name.name
                    ),
                );
                Ty::Unknown
            });
            scope.vars.insert(p.name.name.clone(), ty);
            types.push(ty);
        }
        self.procs.insert(proc_name.name.clone(), Proc { params: types, returns: None });
        self.scope = Some(scope);
        let lowered = self.stmt(body);
        let scope = self.scope.take().unwrap_or_default();
        if let Some(p) = self.procs.get_mut(&proc_name.name) {
            p.returns = scope.returns;
        }
        let mut stmts: Vec<Stmt> = scope
            .locals
            .iter()
            .map(|(local, at)| {
                stmt(StmtKind::Decl { name: ident(local, *at), kind: DeclKind::New, init: int(0, *at) }, *at)
            })
            .collect();
        stmts.extend(lowered);
        let params = params.iter().map(|p| Param { name: p.name.clone(), default: None }).collect();
        self.subrs.push(stmt(StmtKind::Subr { name: proc_name.clone(), params, body: stmts }, span));
    }
}

/// The names a statement assigns, anywhere in it.
fn assignments(s: &AlStmt, names: &mut HashSet<String>) {
    match &s.kind {
        AlStmtKind::Assign { target, .. } => {
            names.insert(target.name.clone());
        }
        AlStmtKind::For { var, body, .. } => {
            names.insert(var.name.clone());
            assignments(body, names);
        }
        AlStmtKind::Block { body, .. } | AlStmtKind::DoUntil { body, .. } | AlStmtKind::Cobegin(body) => {
            body.iter().for_each(|s| assignments(s, names));
        }
        AlStmtKind::If { then_branch, else_branch, .. } => {
            assignments(then_branch, names);
            if let Some(other) = else_branch {
                assignments(other, names);
            }
        }
        AlStmtKind::While { body, .. } | AlStmtKind::Procedure { body, .. } => assignments(body, names),
        AlStmtKind::Move { on, .. } => on.iter().for_each(|c| assignments(&c.action, names)),
        _ => {}
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}
