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

    /// `AFFIX what TO to`: to a hand or an object, the simulator's affixed frame; to a frame
    /// variable, the runtime's link (from where `what` is, or from its next assignment).
    fn affix(&mut self, what: &Ident, to: &Ident, span: Span) -> Option<Stmt> {
        let parent = self.affixed.get(&what.name).cloned().unwrap_or(Parent::Object);
        if let Parent::Frame(p) = &parent {
            let Some(parent_ty) = self.var(p) else {
                self.error(to.span, format!("{p} is not assigned before a frame is affixed to it"));
                return None;
            };
            self.want(parent_ty, Ty::Frame, to.span, "AFFIX ... TO");
            let has_value = match self.var(&what.name) {
                Some(ty) => {
                    self.want(ty, Ty::Frame, what.span, "AFFIX");
                    true
                }
                None => {
                    // Affixed first and placed by its next assignment (the textbook's example).
                    self.bind(what, Ty::Frame);
                    false
                }
            };
            let (parent_now, _) = self.name(to);
            let value = if has_value { name(&what.name, what.span) } else { int(0, what.span) };
            let args = vec![string(&what.name, what.span), value, parent_now, int(i64::from(has_value), span)];
            return Some(expr_stmt(call("AL_LINK", args, span), span));
        }
        let Some(ty) = self.var(&what.name) else {
            self.error(what.span, format!("{} is not assigned before it is affixed", what.name));
            return None;
        };
        self.want(ty, Ty::Frame, what.span, "AFFIX");
        let (arm, object) = match parent {
            Parent::Hand(n) => (n, String::new()),
            _ => (0, to.name.to_lowercase()),
        };
        if arm > self.arms {
            self.error(to.span, format!("{}: the robot has {} arm{}", to.name, self.arms, plural(self.arms)));
        }
        let args = vec![
            string(&what.name, what.span),
            int(arm as i64, to.span),
            string(&object, to.span),
            name(&what.name, what.span),
        ];
        Some(expr_stmt(call("AL_AFFIX", args, span), span))
    }

    /// The arm whose hand carries a frame: the hand it is affixed to, through any frames it
    /// is affixed to in turn.
    fn carrier(&self, frame: &str) -> Result<usize, String> {
        let mut at = frame.to_string();
        for _ in 0..=self.affixed.len() {
            match self.affixed.get(&at) {
                Some(Parent::Hand(n)) => return Ok(*n),
                Some(Parent::Frame(p)) => at = p.clone(),
                Some(Parent::Object) => {
                    return Err(format!("{frame} is affixed to an object, not to a hand: MOVE cannot move it"));
                }
                None if at == frame => break,
                None => return Err(format!("{frame} is affixed to {at}, which no hand carries: MOVE cannot move it")),
            }
        }
        Err(format!("{frame} is not an arm (barm, yarm) nor a frame affixed to a hand"))
    }

    /// A `MOVE` statement.
    fn move_stmt(&mut self, s: &AlStmt) -> Option<Stmt> {
        let AlStmtKind::Move { arm, .. } = &s.kind else { return None };
        // An arm moves its hand; a frame affixed to a hand moves with it (AL's MOVE bolt TO
        // beam_bore: the arm moves so that the frame arrives).
        let (n, carried) = match arm_of(&arm.name) {
            Some(n) => (n, None),
            None => match self.carrier(&arm.name) {
                Ok(n) => (n, Some(arm)),
                Err(message) => {
                    self.error(arm.span, message);
                    return None;
                }
            },
        };
        if n > self.arms {
            self.error(arm.span, format!("{}: the robot has {} arm{}", arm.name, self.arms, self.plural_arms()));
            return None;
        }
        let outer = std::mem::replace(&mut self.arm_now, n);
        // Where the carried frame is as the move starts.
        let carried = match carried {
            Some(frame) => self.name(frame).0,
            None => agg(Vec::new(), s.span),
        };
        let lowered = self.move_parts(n, carried, s);
        self.arm_now = outer;
        lowered
    }

    fn frame_expr(&mut self, value: &AlExpr, what: &str) -> Expr {
        let (lowered, ty) = self.expr(value);
        self.want(ty, Ty::Frame, value.span, what);
        lowered
    }

    /// A displacement of APPROACH or DEPARTURE: in inches, or a direction with no unit for
    /// the default of 1 inch (so its numbers are the same).
    fn displacement(&mut self, value: &AlExpr, what: &str) -> Expr {
        let (lowered, ty) = self.expr(value);
        if !matches!(ty, Ty::Vector(Dim::NONE) | Ty::Vector(Dim::LENGTH) | Ty::Unknown) {
            self.error(
                value.span,
                format!("{what} needs a vector in inches (or a direction with no unit), found {ty}"),
            );
        }
        lowered
    }

    /// A `MOVE` of arm `n`'s hand (`carried` is `<>`) or of a frame it carries (`carried` is
    /// where it is).
    fn move_parts(&mut self, n: usize, carried: Expr, s: &AlStmt) -> Option<Stmt> {
        let AlStmtKind::Move { goal, via, with, on, .. } = &s.kind else { return None };
        let span = s.span;
        let goal = self.frame_expr(goal, "MOVE's goal");
        let vias: Vec<Expr> = via.iter().map(|v| self.frame_expr(v, "a VIA point")).collect();
        let (mut departure, mut approach, mut duration) = (None, None, None);
        let (mut axes, mut setpoints) = (Vec::new(), Vec::new());
        for clause in with {
            match clause {
                WithClause::Approach(v) => approach = Some(self.displacement(v, "APPROACH")),
                WithClause::Departure(v) => departure = Some(self.displacement(v, "DEPARTURE")),
                WithClause::Duration(t) => {
                    let (lowered, ty) = self.expr(t);
                    self.want(ty, Ty::Scalar(Dim::TIME), t.span, "DURATION");
                    duration = Some(lowered);
                }
                WithClause::Force { torque, axis, value } => {
                    let what = if *torque { "TORQUE" } else { "FORCE" };
                    let Some((index, sign)) = unit_axis(axis) else {
                        self.error(axis.span, format!("WITH {what} takes an axis of the hand: X, Y, Z, -X, -Y or -Z"));
                        continue;
                    };
                    let code = index as i64 + 1 + if *torque { 3 } else { 0 };
                    if axes.contains(&code) {
                        self.error(axis.span, format!("WITH {what} gives this axis twice"));
                    }
                    let (lowered, ty) = self.expr(value);
                    let unit = if *torque { Dim::TORQUE } else { Dim::FORCE };
                    self.want(ty, Ty::Scalar(unit), value.span, &format!("WITH {what}"));
                    axes.push(code);
                    setpoints.push(if sign < 0 { neg(lowered, value.span) } else { lowered });
                }
            }
        }
        let mut monitors = Vec::new();
        let mut actions = Vec::new();
        for clause in on {
            if let Some(monitor) = self.watch(n, &clause.cond) {
                monitors.push(monitor);
                actions.push(self.boxed(&clause.action));
            }
        }
        let none = || agg(Vec::new(), span);
        let forces = if axes.is_empty() {
            none()
        } else {
            let codes = axes.iter().map(|&c| int(c, span)).collect();
            call("AL_COMPLY", vec![int(n as i64, span), agg(codes, span), agg(setpoints, span)], span)
        };
        let args = vec![
            int(n as i64, span),
            carried,
            goal,
            agg(vias, span),
            departure.unwrap_or_else(none),
            approach.unwrap_or_else(none),
            duration.unwrap_or_else(|| int(0, span)),
            forces,
            agg(monitors, span),
        ];
        let moved = call("AL_MOVE", args, span);
        Some(match actions.len() {
            0 => expr_stmt(moved, span),
            1 => {
                let action = actions.pop()?;
                stmt(StmtKind::If { cond: moved, then_branch: action, else_branch: None }, span)
            }
            _ => {
                self.temps += 1;
                let temp = format!("AL_ON{}", self.temps);
                let mut body =
                    vec![stmt(StmtKind::Decl { name: ident(&temp, span), kind: DeclKind::New, init: moved }, span)];
                for (i, action) in actions.into_iter().enumerate() {
                    let cond = binary(BinOp::Eq, name(&temp, span), int(i as i64 + 1, span), span);
                    body.push(stmt(StmtKind::If { cond, then_branch: action, else_branch: None }, span));
                }
                stmt(StmtKind::Block(body), span)
            }
        })
    }

    /// `ON FORCE(axis) > value` (or `<`, `≥`, `≤`, either way round): the monitor.
    fn watch(&mut self, n: usize, cond: &AlExpr) -> Option<Expr> {
        let usage =
            "ON needs FORCE(axis) or TORQUE(axis) compared with a value (>, <, ≥ or ≤), the axis X, Y or Z of the hand";
        let AlExprKind::Binary(op, a, b) = &cond.kind else {
            self.error(cond.span, usage);
            return None;
        };
        let (above, (torque, axis), value) = match (op, sensed(a), sensed(b)) {
            (AlBinOp::Gt | AlBinOp::Ge, Some(s), None) | (AlBinOp::Lt | AlBinOp::Le, None, Some(s)) => {
                (1, s, if sensed(a).is_some() { b } else { a })
            }
            (AlBinOp::Lt | AlBinOp::Le, Some(s), None) | (AlBinOp::Gt | AlBinOp::Ge, None, Some(s)) => {
                (0, s, if sensed(a).is_some() { b } else { a })
            }
            _ => {
                self.error(cond.span, usage);
                return None;
            }
        };
        let Some((index, sign)) = unit_axis(axis) else {
            self.error(axis.span, usage);
            return None;
        };
        let (lowered, ty) = self.expr(value);
        let unit = if torque { Dim::TORQUE } else { Dim::FORCE };
        self.want(ty, Ty::Scalar(unit), value.span, if torque { "a TORQUE limit" } else { "a FORCE limit" });
        let code = (index as i64 + 1 + if torque { 3 } else { 0 }) * sign;
        Some(call(
            "AL_WATCH",
            vec![int(n as i64, cond.span), int(code, axis.span), int(above, cond.span), lowered],
            cond.span,
        ))
    }

    /// An expression lowered, with its type.
    fn expr(&mut self, x: &AlExpr) -> (Expr, Ty) {
        let span = x.span;
        match &x.kind {
            AlExprKind::Int(v) => (int(*v, span), Ty::Scalar(Dim::NONE)),
            AlExprKind::Real(v) => (e(ExprKind::Real(*v), span), Ty::Scalar(Dim::NONE)),
            AlExprKind::Str(s) => (string(s, span), Ty::Str),
            AlExprKind::Name(id) => self.name(id),
            AlExprKind::Here => (call("AL_HERE", vec![int(self.arm_now.max(1) as i64, span)], span), Ty::Frame),
            AlExprKind::Call(f, args) => self.call(f, args, span),
            AlExprKind::Neg(inner) => {
                let (v, ty) = self.expr(inner);
                if !matches!(ty, Ty::Scalar(_) | Ty::Vector(_) | Ty::Unknown) {
                    self.error(span, format!("- negates scalars and vectors, not {ty}"));
                }
                (neg(v, span), ty)
            }
            AlExprKind::Not(inner) => {
                let v = self.condition(inner);
                (e(ExprKind::Unary(UnOp::Not, Box::new(v)), span), Ty::Bool)
            }
            AlExprKind::Binary(op, a, b) => self.binary(*op, a, b, span),
            AlExprKind::Error => (int(0, span), Ty::Unknown),
        }
    }

    fn name(&mut self, id: &Ident) -> (Expr, Ty) {
        let span = id.span;
        let n = id.name.as_str();
        if let Some(ty) = self.var(n) {
            return match self.affixed.get(n).cloned() {
                None => (name(n, span), ty),
                Some(Parent::Frame(parent)) => {
                    if self.reading.iter().any(|r| r == n) {
                        self.error(span, format!("{n} is affixed to itself, through {}", self.reading.join(", ")));
                        return (name(n, span), ty);
                    }
                    self.reading.push(n.to_string());
                    let (parent, _) = self.name(&Ident { name: parent, span });
                    self.reading.pop();
                    (call("AL_FOLLOW", vec![string(n, span), name(n, span), parent], span), ty)
                }
                Some(_) => (call("AL_VALUE", vec![string(n, span), name(n, span)], span), ty),
            };
        }
        let axis = |v: [i64; 3]| agg(v.iter().map(|&c| int(c, span)).collect(), span);
        match n {
            "X" => (axis([1, 0, 0]), Ty::Vector(Dim::NONE)),
            "Y" => (axis([0, 1, 0]), Ty::Vector(Dim::NONE)),
            "Z" => (axis([0, 0, 1]), Ty::Vector(Dim::NONE)),
            "NILVECT" => (axis([0, 0, 0]), Ty::Vector(Dim::LENGTH)),
            "NILROT" => (name("AL_NILROT", span), Ty::Rot),
            "TRUE" | "FALSE" => (name(n, span), Ty::Bool),
            "PI" => (e(ExprKind::Real(std::f64::consts::PI), span), Ty::Scalar(Dim::NONE)),
            _ => {
                if let Some((factor, dim)) = unit(n) {
                    return (e(ExprKind::Real(factor), span), Ty::Scalar(dim));
                }
                if let Some(arm) = arm_of(n) {
                    return (call("AL_HERE", vec![int(arm as i64, span)], span), Ty::Frame);
                }
                if let Some(hand) = hand_of(n) {
                    return (call("AL_HAND", vec![int(hand as i64, span)], span), Ty::Scalar(Dim::LENGTH));
                }
                if self.procs.contains_key(n) {
                    return self.call(id, &[], span);
                }
                self.error(span, format!("{n} is not assigned before it is used here"));
                (int(0, span), Ty::Unknown)
            }
        }
    }

    fn call(&mut self, f: &Ident, args: &[AlExpr], span: Span) -> (Expr, Ty) {
        let lowered: Vec<(Expr, Ty)> = args.iter().map(|a| self.expr(a)).collect();
        let n = f.name.as_str();
        let arity = |this: &mut Lowerer<'_>, want: usize| {
            if lowered.len() != want {
                this.error(span, format!("{n} takes {want} argument{}, found {}", plural(want), lowered.len()));
                false
            } else {
                true
            }
        };
        let (exprs, tys): (Vec<Expr>, Vec<Ty>) = lowered.iter().cloned().unzip();
        let unknown = (int(0, span), Ty::Unknown);
        match n {
            "FRAME" | "TRANS" => {
                if !arity(self, 2) {
                    return unknown;
                }
                self.want(tys[0], Ty::Rot, args[0].span, &format!("{n}'s rotation"));
                self.want(tys[1], Ty::Vector(Dim::LENGTH), args[1].span, &format!("{n}'s displacement"));
                let mut exprs = exprs;
                let rot = exprs.remove(0);
                (agg(vec![exprs.remove(0), rot], span), Ty::Frame)
            }
            "ROT" => {
                if !arity(self, 2) {
                    return unknown;
                }
                self.want(tys[0], Ty::Vector(Dim::NONE), args[0].span, "ROT's axis");
                self.want(tys[1], Ty::Scalar(Dim::ANGLE), args[1].span, "ROT's angle");
                let mut exprs = exprs;
                let angle = exprs.remove(1);
                // About X, Y or Z: EULERROT, the same numbers as an AML program's.
                if let Some((index, 1)) = unit_axis(&args[0])
                    && self.var(["X", "Y", "Z"][index]).is_none()
                {
                    let mut angles: Vec<Expr> = (0..3).map(|_| int(0, span)).collect();
                    angles[index] = angle;
                    return (call("EULERROT", vec![agg(angles, span)], span), Ty::Rot);
                }
                (call("AL_ROT", vec![exprs.remove(0), angle], span), Ty::Rot)
            }
            "VECTOR" => {
                if !arity(self, 3) {
                    return unknown;
                }
                let dim = tys.iter().find_map(|t| t.dim()).unwrap_or(Dim::NONE);
                for (ty, a) in tys.iter().zip(args) {
                    self.want(*ty, Ty::Scalar(dim), a.span, "VECTOR's components (all in one unit)");
                }
                (agg(exprs, span), Ty::Vector(dim))
            }
            "FORCE" | "TORQUE" => {
                if !arity(self, 1) {
                    return unknown;
                }
                self.want(tys[0], Ty::Vector(Dim::NONE), args[0].span, &format!("{n}'s axis"));
                let unit = if n == "FORCE" { Dim::FORCE } else { Dim::TORQUE };
                let arm = int(self.arm_now.max(1) as i64, span);
                let mut exprs = exprs;
                (
                    call(if n == "FORCE" { "AL_FORCE" } else { "AL_TORQUE" }, vec![arm, exprs.remove(0)], span),
                    Ty::Scalar(unit),
                )
            }
            "SIN" | "COS" | "TAN" => {
                if !arity(self, 1) {
                    return unknown;
                }
                self.want(tys[0], Ty::Scalar(Dim::ANGLE), args[0].span, n);
                (call(n, exprs, span), Ty::Scalar(Dim::NONE))
            }
            "ATAN2" => {
                if !arity(self, 2) {
                    return unknown;
                }
                if let (Some(a), Some(b)) = (tys[0].dim(), tys[1].dim())
                    && a != b
                {
                    self.error(span, format!("ATAN2's two sides must have one unit, found {a} and {b}"));
                }
                (call(n, exprs, span), Ty::Scalar(Dim::ANGLE))
            }
            "ABS" | "SQRT" => {
                if !arity(self, 1) {
                    return unknown;
                }
                let d = match tys[0] {
                    Ty::Scalar(d) => d,
                    Ty::Unknown => return (call(n, exprs, span), Ty::Unknown),
                    other => {
                        self.error(args[0].span, format!("{n} needs a scalar, found {other}"));
                        return unknown;
                    }
                };
                let d = if n == "SQRT" {
                    d.sqrt().unwrap_or_else(|| {
                        self.error(args[0].span, format!("SQRT of a scalar in {d}: its unit has no square root"));
                        Dim::NONE
                    })
                } else {
                    d
                };
                (call(n, exprs, span), Ty::Scalar(d))
            }
            "NORM" | "MAGNITUDE" => {
                if !arity(self, 1) {
                    return unknown;
                }
                match tys[0] {
                    Ty::Vector(d) => (call("NORM", exprs, span), Ty::Scalar(d)),
                    Ty::Unknown => (call("NORM", exprs, span), Ty::Unknown),
                    other => {
                        self.error(args[0].span, format!("{n} needs a vector, found {other}"));
                        unknown
                    }
                }
            }
            "INV" => {
                if !arity(self, 1) {
                    return unknown;
                }
                self.want(tys[0], Ty::Frame, args[0].span, "INV");
                (call("INVERSE", exprs, span), Ty::Frame)
            }
            "PRINT" => (call("DISPLAY", exprs, span), Ty::Unknown),
            _ => {
                let Some(proc) = self.procs.get(n).cloned() else {
                    self.error(f.span, format!("{n} is not a procedure of the program nor one of AL's"));
                    return unknown;
                };
                if proc.params.len() != exprs.len() {
                    let want = proc.params.len();
                    self.error(span, format!("{n} takes {want} argument{}, found {}", plural(want), exprs.len()));
                }
                for ((want, found), a) in proc.params.iter().zip(&tys).zip(args) {
                    self.want(*found, *want, a.span, &format!("{n}'s argument"));
                }
                (call(n, exprs, span), proc.returns.unwrap_or(Ty::Unknown))
            }
        }
    }

    fn binary(&mut self, op: AlBinOp, a: &AlExpr, b: &AlExpr, span: Span) -> (Expr, Ty) {
        let (la, ta) = self.expr(a);
        let (lb, tb) = self.expr(b);
        use Ty::{Bool, Frame, Rot, Scalar, Str, Unknown, Vector};
        if ta == Unknown || tb == Unknown {
            // Not known until it runs (a recursive procedure's value): AML's operation on
            // numbers and vectors, unchecked; after an error it is never run.
            let (ty, aml) = match op {
                AlBinOp::Eq => (Bool, BinOp::Eq),
                AlBinOp::Ne => (Bool, BinOp::Ne),
                AlBinOp::Lt => (Bool, BinOp::Lt),
                AlBinOp::Le => (Bool, BinOp::Le),
                AlBinOp::Gt => (Bool, BinOp::Gt),
                AlBinOp::Ge => (Bool, BinOp::Ge),
                AlBinOp::And => (Bool, BinOp::And),
                AlBinOp::Or => (Bool, BinOp::Or),
                AlBinOp::Add => (Unknown, BinOp::Add),
                AlBinOp::Sub => (Unknown, BinOp::Sub),
                AlBinOp::Mul => (Unknown, BinOp::Mul),
                AlBinOp::Div => (Unknown, BinOp::Div),
                AlBinOp::Wrt => {
                    return (
                        call("DOT", vec![e(ExprKind::Call(Box::new(lb), vec![int(2, span)]), span), la], span),
                        Unknown,
                    );
                }
            };
            return (binary(aml, la, lb, span), ty);
        }
        let mismatch = |this: &mut Lowerer<'_>| {
            this.error(span, format!("{} of {ta} and {tb}: AL has no such operation", describe(op)));
            (int(0, span), Unknown)
        };
        let units = |this: &mut Lowerer<'_>, da: Dim, db: Dim| {
            if da != db {
                this.error(span, format!("{} needs the same unit on both sides, found {da} and {db}", describe(op)));
            }
        };
        match op {
            AlBinOp::Add | AlBinOp::Sub => {
                let aml = if op == AlBinOp::Add { BinOp::Add } else { BinOp::Sub };
                match (ta, tb) {
                    (Scalar(da), Scalar(db)) | (Vector(da), Vector(db)) => {
                        units(self, da, db);
                        (binary(aml, la, lb, span), ta)
                    }
                    (Frame, Vector(db)) => {
                        if db != Dim::LENGTH {
                            self.error(b.span, format!("a frame moves by a vector in inches, found {tb}"));
                        }
                        let by = if op == AlBinOp::Sub { neg(lb, b.span) } else { lb };
                        (call("AL_SHIFT", vec![la, by], span), Frame)
                    }
                    _ => mismatch(self),
                }
            }
            AlBinOp::Mul => {
                // A unit after (or before) a value: converted, its dimension multiplied.
                let unit_side = match (self.unit_operand(b), self.unit_operand(a)) {
                    (Some(u), _) => Some((true, u)),
                    (None, Some(u)) => Some((false, u)),
                    (None, None) => None,
                };
                if let Some((left, (factor, unit_dim))) = unit_side {
                    let (value, ty) = if left { (la, ta) } else { (lb, tb) };
                    return match ty {
                        Scalar(d) => (scaled(value, factor, span), Scalar(d.times(unit_dim))),
                        Vector(d) => (scaled(value, factor, span), Vector(d.times(unit_dim))),
                        _ => {
                            self.error(span, format!("a unit multiplies scalars and vectors, not {ty}"));
                            (int(0, span), Unknown)
                        }
                    };
                }
                match (ta, tb) {
                    (Scalar(da), Scalar(db)) => (binary(BinOp::Mul, la, lb, span), Scalar(da.times(db))),
                    (Scalar(da), Vector(db)) | (Vector(da), Scalar(db)) => {
                        (binary(BinOp::Mul, la, lb, span), Vector(da.times(db)))
                    }
                    (Rot, Rot) => (call("DOT", vec![la, lb], span), Rot),
                    (Rot, Vector(d)) => (call("DOT", vec![la, lb], span), Vector(d)),
                    (Frame, Frame) => (call("DOT", vec![la, lb], span), Frame),
                    (Frame, Vector(d)) => {
                        if d != Dim::LENGTH {
                            self.error(b.span, format!("a frame transforms a point in inches, found {tb}"));
                        }
                        (call("DOT", vec![la, lb], span), Vector(Dim::LENGTH))
                    }
                    _ => mismatch(self),
                }
            }
            AlBinOp::Div => match (ta, tb) {
                (Scalar(da), Scalar(db)) => (binary(BinOp::Div, la, lb, span), Scalar(da.over(db))),
                (Vector(da), Scalar(db)) => (binary(BinOp::Div, la, lb, span), Vector(da.over(db))),
                _ => mismatch(self),
            },
            AlBinOp::Wrt => match (ta, tb) {
                (Vector(d), Frame) => {
                    let rotation = e(ExprKind::Call(Box::new(lb), vec![int(2, span)]), span);
                    (call("DOT", vec![rotation, la], span), Vector(d))
                }
                (Vector(d), Rot) => (call("DOT", vec![lb, la], span), Vector(d)),
                _ => mismatch(self),
            },
            AlBinOp::Eq | AlBinOp::Ne | AlBinOp::Lt | AlBinOp::Le | AlBinOp::Gt | AlBinOp::Ge => {
                let aml = match op {
                    AlBinOp::Eq => BinOp::Eq,
                    AlBinOp::Ne => BinOp::Ne,
                    AlBinOp::Lt => BinOp::Lt,
                    AlBinOp::Le => BinOp::Le,
                    AlBinOp::Gt => BinOp::Gt,
                    _ => BinOp::Ge,
                };
                let ordered = !matches!(op, AlBinOp::Eq | AlBinOp::Ne);
                match (ta, tb) {
                    (Scalar(da), Scalar(db)) => units(self, da, db),
                    (Bool, Bool) | (Str, Str) if !ordered => {}
                    _ => return mismatch(self),
                }
                (binary(aml, la, lb, span), Bool)
            }
            AlBinOp::And | AlBinOp::Or => {
                for (ty, side) in [(ta, a), (tb, b)] {
                    if ty != Bool {
                        self.error(side.span, format!("{} needs truth values, found {ty}", describe(op)));
                    }
                }
                (binary(if op == AlBinOp::And { BinOp::And } else { BinOp::Or }, la, lb, span), Bool)
            }
        }
    }

    /// A unit written as an operand of `*` (`inches` in `2*inches`), unless a variable has
    /// its name.
    fn unit_operand(&self, x: &AlExpr) -> Option<(f64, Dim)> {
        match &x.kind {
            AlExprKind::Name(id) if self.var(&id.name).is_none() => unit(&id.name),
            _ => None,
        }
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

/// `FORCE(axis)` or `TORQUE(axis)`: whether it is a torque, and the axis.
fn sensed(x: &AlExpr) -> Option<(bool, &AlExpr)> {
    match &x.kind {
        AlExprKind::Call(f, args) if (f.name == "FORCE" || f.name == "TORQUE") && args.len() == 1 => {
            Some((f.name == "TORQUE", &args[0]))
        }
        _ => None,
    }
}

/// `value * factor`, or `value` itself for a factor of 1 (inches, degrees, ounces, seconds).
fn scaled(value: Expr, factor: f64, span: Span) -> Expr {
    if factor == 1.0 { value } else { binary(BinOp::Mul, value, e(ExprKind::Real(factor), span), span) }
}

fn describe(op: AlBinOp) -> String {
    format!("`{}`", op.as_str())
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}
