//! Compiles a syntax tree into the evaluator's form, resolving names and checking what can
//! be checked without running.
//!
//! Inside a subroutine, its parameters and every name it declares (`NEW`, `STATIC`, a `FOR`
//! variable, a `CATCH` variable) get slots; every other name is a global, looked up by id at
//! run time. Compile errors (a misplaced `SUBR`, a `BRANCH` to a label that is not in an
//! enclosing block) stop the source from running; findings (an unknown name, a call with the
//! wrong number of arguments) are what `aml check` adds.

use super::ir::{AssertCompare, Block, Expr, ExprKind, GlobalId, Place, Stmt, StmtKind};
use super::{GlobalKind, Interpreter, Unit, UserSubr, compile_error, finding};
use crate::diagnostics::Diagnostic;
use crate::source::{FileId, Span};
use crate::syntax::ast::{self, BinOp, DeclKind, ExprKind as AstExpr, Ident, StmtKind as AstStmt, UnOp};
use crate::value::Value;
use std::collections::{HashMap, HashSet};
use std::sync::Arc;

mod findings;

/// Compiles a parsed source. Returns the unit (with its findings) and the compile errors.
/// With `frame` (an index into the interpreter's frames, at a paused program's prompt), the
/// top-level statements see that frame's names (see [`Interpreter::inspect_frame`]).
pub(super) fn compile(
    interp: &mut Interpreter,
    file: FileId,
    program: &ast::Program,
    frame: Option<usize>,
) -> (Unit, Vec<Diagnostic>) {
    let Surveyed { subrs: unit_subrs, vars: unit_vars } = interp.surveyed.clone();
    let mut compiler = Compiler {
        interp,
        file,
        errors: Vec::new(),
        findings: Vec::new(),
        reported_unknown: HashSet::new(),
        unit_subrs,
        unit_vars,
        body: Body::default(),
    };
    compiler.survey(&program.stmts);
    compiler.interp.surveyed = Surveyed { subrs: compiler.unit_subrs.clone(), vars: compiler.unit_vars.clone() };
    let mut subrs = Vec::new();
    let mut main = Vec::new();
    // Subroutines first, so their definitions are known; then the top-level statements.
    for stmt in &program.stmts {
        if let AstStmt::Subr { name, params, body } = &stmt.kind
            && let Some(subr) = compiler.subr(name, params, body, stmt.span)
        {
            let id = compiler.interp.intern(&name.name);
            subrs.push((id, subr));
        }
    }
    let frame = frame.and_then(|index| {
        let def = compiler.interp.frames.get(index)?.def;
        Some((index, compiler.interp.defs.get(def as usize)?.clone()))
    });
    compiler.body = match &frame {
        Some((_, subr)) => Body { scope: Some(Scope::of(subr)), in_frame: true, ..Body::default() },
        None => Body::default(),
    };
    let top_level: Vec<ast::Stmt> =
        program.stmts.iter().filter(|s| !matches!(s.kind, AstStmt::Subr { .. })).cloned().collect();
    compiler.collect_labels(&top_level);
    let labels = compiler.open_block(&program.stmts);
    for stmt in &program.stmts {
        if matches!(stmt.kind, AstStmt::Subr { .. }) {
            main.push(Stmt { kind: StmtKind::Nop, span: stmt.span });
        } else {
            main.push(compiler.block_stmt(stmt));
        }
    }
    compiler.body.open_blocks.pop();
    let frame = frame.map(|(index, subr)| (index, subr.def_id));
    let unit = Unit { file, subrs, main: Block { stmts: main, labels }, frame, findings: compiler.findings };
    (unit, compiler.errors)
}

/// The names the top levels of compiled sources define: subroutines with their arity
/// (required, total) and variables.
#[derive(Clone, Debug, Default)]
pub(crate) struct Surveyed {
    subrs: HashMap<String, (usize, usize)>,
    vars: HashSet<String>,
}

struct Compiler<'a> {
    interp: &'a mut Interpreter,
    file: FileId,
    errors: Vec<Diagnostic>,
    findings: Vec<Diagnostic>,
    reported_unknown: HashSet<String>,
    /// Arity (required, total) of each subroutine this source (or an earlier one) defines.
    unit_subrs: HashMap<String, (usize, usize)>,
    /// Names this source's top level (or an earlier one's) assigns or declares.
    unit_vars: HashSet<String>,
    body: Body,
}

/// The state of the body being compiled (a subroutine's, or the top level's).
#[derive(Default)]
struct Body {
    /// `None` at top level.
    scope: Option<Scope>,
    subr_name: Option<String>,
    labels: HashMap<String, u32>,
    /// The label ids of each block enclosing the statement being compiled.
    open_blocks: Vec<Vec<u32>>,
    /// Top-level statements compiled in a paused frame: its names are `scope`, and
    /// otherwise they are the top level's (no slots of their own; every other name global).
    in_frame: bool,
    /// Inside a `COBEGIN` branch: how many of `open_blocks` enclose the branch's
    /// `COBEGIN` (their labels cannot be reached from it).
    branch_floor: Option<usize>,
}

impl Body {
    /// Whether statements compile as the top level's (names not in scope are globals, made
    /// by assignment; an expression statement's value is shown).
    fn top_level(&self) -> bool {
        self.scope.is_none() || self.in_frame
    }
}

#[derive(Default)]
struct Scope {
    names: HashMap<String, Binding>,
    n_slots: u32,
}

impl Scope {
    /// The names a compiled subroutine's body sees: its slots and statics.
    fn of(subr: &UserSubr) -> Scope {
        let mut names: HashMap<String, Binding> = subr
            .slot_names
            .iter()
            .enumerate()
            .map(|(slot, name)| (name.clone(), Binding::Local(slot as u32)))
            .collect();
        for (name, cell) in &subr.static_names {
            names.insert(name.clone(), Binding::Static(*cell));
        }
        Scope { names, n_slots: subr.n_slots as u32 }
    }
}

#[derive(Clone, Copy)]
enum Binding {
    Local(u32),
    Static(u32),
}

impl Compiler<'_> {
    fn error(&mut self, span: Span, message: String) {
        self.errors.push(compile_error(self.file, span, message));
    }

    fn global_kind(&self, name: &str) -> Option<GlobalKind> {
        let id = *self.interp.global_index.get(name)?;
        let global = &self.interp.globals[id as usize];
        global.value.as_ref().map(|_| global.kind)
    }

    // ---- subroutines ----

    fn subr(&mut self, name: &Ident, params: &[ast::Param], body: &[ast::Stmt], span: Span) -> Option<Arc<UserSubr>> {
        match self.global_kind(&name.name) {
            Some(GlobalKind::Constant) => {
                self.error(name.span, format!("cannot define SUBR {}: {} is a constant", name.name, name.name));
                return None;
            }
            Some(GlobalKind::Builtin) => {
                let message = format!(
                    "cannot define SUBR {0}: {0} is a system subroutine, which a program cannot replace; give yours another name",
                    name.name
                );
                self.error(name.span, message);
                return None;
            }
            _ => {}
        }
        self.body = Body { scope: Some(Scope::default()), subr_name: Some(name.name.clone()), ..Body::default() };
        let mut seen_optional = false;
        for param in params {
            let scope = self.body.scope.get_or_insert_with(Scope::default);
            if scope.names.contains_key(&param.name.name) {
                let message = format!("parameter {} appears twice in SUBR {}", param.name.name, name.name);
                self.error(param.name.span, message);
                continue;
            }
            let slot = scope.n_slots;
            scope.n_slots += 1;
            scope.names.insert(param.name.name.clone(), Binding::Local(slot));
            if param.default.is_some() {
                seen_optional = true;
            } else if seen_optional {
                let message = format!("required parameter {} follows an optional one", param.name.name);
                self.error(param.name.span, message);
            }
        }
        for stmt in body {
            self.declare_locals(stmt);
        }
        let defaults = params.iter().map(|p| p.default.as_ref().map(|d| self.expr(d))).collect();
        self.collect_labels(body);
        let labels = self.open_block(body);
        let mut stmts = Vec::with_capacity(body.len());
        for stmt in body {
            stmts.push(self.block_stmt(stmt));
        }
        self.body.open_blocks.pop();
        let n_slots = self.body.scope.as_ref().map_or(0, |s| s.n_slots) as usize;
        let mut slot_names = vec![String::new(); n_slots];
        let mut static_names = Vec::new();
        if let Some(scope) = &self.body.scope {
            for (name, binding) in &scope.names {
                match binding {
                    Binding::Local(slot) => slot_names[*slot as usize] = name.clone(),
                    Binding::Static(cell) => static_names.push((name.clone(), *cell)),
                }
            }
        }
        static_names.sort_by_key(|(_, cell)| *cell);
        let def_id = self.interp.defs.len() as u32;
        let body = Block { stmts, labels };
        let subr = Arc::new(UserSubr {
            def_id,
            name: name.name.clone(),
            params: params.iter().map(|p| p.name.name.clone()).collect(),
            defaults,
            n_required: params.iter().take_while(|p| p.default.is_none()).count(),
            n_slots,
            slot_names,
            static_names,
            code: super::lower::lower(&body, n_slots, &|id, n_args| self.calls_user_subr(id, n_args)),
            body,
            file: self.file,
            span,
        });
        Arc::make_mut(&mut self.interp.defs).push(subr.clone());
        Some(subr)
    }

    /// Gives a slot to every name a subroutine body declares.
    fn declare_locals(&mut self, stmt: &ast::Stmt) {
        match &stmt.kind {
            AstStmt::Decl { name, kind, .. } => {
                let existing = self.body.scope.as_ref().and_then(|s| s.names.get(&name.name).copied());
                match (existing, kind) {
                    (None, DeclKind::New) => self.new_local(&name.name),
                    (None, DeclKind::Static) => {
                        let id = self.interp.statics.len() as u32;
                        self.interp.statics.push(None);
                        if let Some(scope) = &mut self.body.scope {
                            scope.names.insert(name.name.clone(), Binding::Static(id));
                        }
                    }
                    (Some(Binding::Local(_)), DeclKind::New) | (Some(Binding::Static(_)), DeclKind::Static) => {}
                    (Some(_), _) => {
                        let message = format!("{} is declared both NEW and STATIC, or is also a parameter", name.name);
                        self.error(name.span, message);
                    }
                }
            }
            AstStmt::For { var, body, .. } => {
                self.local_if_new(&var.name);
                self.declare_locals(body);
            }
            AstStmt::Try { body, var, handler } => {
                if let Some(var) = var {
                    self.local_if_new(&var.name);
                }
                for stmt in body.iter().chain(handler) {
                    self.declare_locals(stmt);
                }
            }
            AstStmt::Label { stmt, .. } => self.declare_locals(stmt),
            AstStmt::If { then_branch, else_branch, .. } => {
                self.declare_locals(then_branch);
                if let Some(else_branch) = else_branch {
                    self.declare_locals(else_branch);
                }
            }
            AstStmt::While { body, .. } => self.declare_locals(body),
            AstStmt::Repeat { body, .. } | AstStmt::Block(body) | AstStmt::Cobegin(body) => {
                for stmt in body {
                    self.declare_locals(stmt);
                }
            }
            _ => {}
        }
    }

    fn new_local(&mut self, name: &str) {
        if let Some(scope) = &mut self.body.scope {
            let slot = scope.n_slots;
            scope.n_slots += 1;
            scope.names.insert(name.to_string(), Binding::Local(slot));
        }
    }

    fn local_if_new(&mut self, name: &str) {
        let exists = self.body.scope.as_ref().is_some_and(|s| s.names.contains_key(name));
        if !exists {
            self.new_local(name);
        }
    }

    // ---- statements ----

    /// Gives every label of a body an id, so a `BRANCH` can name a label that comes later.
    fn collect_labels(&mut self, stmts: &[ast::Stmt]) {
        for stmt in stmts {
            self.collect_labels_in(stmt);
        }
    }

    fn collect_labels_in(&mut self, stmt: &ast::Stmt) {
        match &stmt.kind {
            AstStmt::Label { name, stmt } => {
                if self.body.labels.contains_key(&name.name) {
                    self.error(name.span, format!("label {} is defined twice", name.name));
                } else {
                    let id = self.body.labels.len() as u32;
                    self.body.labels.insert(name.name.clone(), id);
                }
                self.collect_labels_in(stmt);
            }
            AstStmt::If { then_branch, else_branch, .. } => {
                self.collect_labels_in(then_branch);
                if let Some(else_branch) = else_branch {
                    self.collect_labels_in(else_branch);
                }
            }
            AstStmt::While { body, .. } | AstStmt::For { body, .. } => self.collect_labels_in(body),
            AstStmt::Repeat { body, .. } | AstStmt::Block(body) | AstStmt::Cobegin(body) => self.collect_labels(body),
            AstStmt::Try { body, handler, .. } => {
                self.collect_labels(body);
                self.collect_labels(handler);
            }
            _ => {}
        }
    }

    /// Opens a block: the labels standing on its own statements become reachable.
    fn open_block(&mut self, stmts: &[ast::Stmt]) -> Vec<(u32, usize)> {
        let mut labels = Vec::new();
        let mut ids = Vec::new();
        for (idx, stmt) in stmts.iter().enumerate() {
            let mut current = stmt;
            while let AstStmt::Label { name, stmt } = &current.kind {
                if let Some(&id) = self.body.labels.get(&name.name)
                    && !labels.iter().any(|&(known, _)| known == id)
                {
                    labels.push((id, idx));
                    ids.push(id);
                }
                current = stmt;
            }
        }
        self.body.open_blocks.push(ids);
        labels
    }

    fn block(&mut self, stmts: &[ast::Stmt]) -> Block {
        let labels = self.open_block(stmts);
        let stmts = stmts.iter().map(|s| self.block_stmt(s)).collect();
        self.body.open_blocks.pop();
        Block { stmts, labels }
    }

    /// A statement that stands directly in a block, where labels are allowed.
    fn block_stmt(&mut self, stmt: &ast::Stmt) -> Stmt {
        let mut current = stmt;
        while let AstStmt::Label { stmt, .. } = &current.kind {
            current = stmt;
        }
        let compiled = self.stmt(current);
        Stmt { kind: compiled.kind, span: stmt.span }
    }

    fn boxed(&mut self, stmt: &ast::Stmt) -> Box<Stmt> {
        Box::new(self.stmt(stmt))
    }

    fn stmt(&mut self, stmt: &ast::Stmt) -> Stmt {
        let kind = match &stmt.kind {
            AstStmt::Expr(expr) => {
                let expr = self.expr(expr);
                if self.body.top_level() { StmtKind::TopExpr(expr) } else { StmtKind::Expr(expr) }
            }
            AstStmt::Assign { target, value } => self.assign(target, value),
            AstStmt::Subr { name, .. } => {
                self.error(name.span, format!("SUBR {} must be declared at the top level of a file", name.name));
                StmtKind::Nop
            }
            AstStmt::Decl { name, kind, init } => {
                let init = self.expr(init);
                let place = match self.body.scope.as_ref().and_then(|s| s.names.get(&name.name).copied()) {
                    Some(Binding::Local(slot)) => Place::Local(slot),
                    Some(Binding::Static(id)) => Place::Static(id),
                    None => Place::Global { id: self.interp.intern(&name.name), create: true },
                };
                match kind {
                    DeclKind::New => StmtKind::InitNew(place, init),
                    DeclKind::Static => StmtKind::InitStatic(place, init),
                }
            }
            AstStmt::Label { name, .. } => {
                let message = format!(
                    "label {} must start a statement of a block, not stand inside another statement",
                    name.name
                );
                self.error(name.span, message);
                StmtKind::Nop
            }
            AstStmt::If { cond, then_branch, else_branch } => StmtKind::If {
                cond: self.expr(cond),
                then_branch: self.boxed(then_branch),
                else_branch: else_branch.as_ref().map(|s| self.boxed(s)),
            },
            AstStmt::While { cond, body } => StmtKind::While { cond: self.expr(cond), body: self.boxed(body) },
            AstStmt::Repeat { body, cond } => {
                let body = self.block(body);
                StmtKind::Repeat { body, cond: self.expr(cond) }
            }
            AstStmt::Block(body) => StmtKind::Block(self.block(body)),
            AstStmt::For { var, first, last, step, body } => {
                let var_place = self.place(var);
                StmtKind::For {
                    var: var_place,
                    first: self.expr(first),
                    last: self.expr(last),
                    step: step.as_ref().map(|s| self.expr(s)),
                    body: self.boxed(body),
                }
            }
            AstStmt::Return(value) => {
                if self.body.branch_floor.is_some() {
                    self.return_in_branch(stmt.span);
                }
                StmtKind::Return(value.as_ref().map(|v| self.expr(v)))
            }
            AstStmt::Branch(label) => self.branch(label),
            AstStmt::Try { body, var, handler } => {
                let body = self.block(body);
                let var = var.as_ref().map(|v| self.place(v));
                StmtKind::Try { body, var, handler: self.block(handler) }
            }
            AstStmt::Cobegin(branches) => self.cobegin(branches),
            AstStmt::Error => StmtKind::Nop,
        };
        Stmt { kind, span: stmt.span }
    }

    /// `BRANCH(label)`: to a label of a block around it (not out of a `COBEGIN` branch).
    #[inline(never)]
    fn branch(&mut self, label: &Ident) -> StmtKind {
        match self.body.labels.get(&label.name).copied() {
            Some(id)
                if self.body.open_blocks[..self.body.branch_floor.unwrap_or(0)].iter().any(|ids| ids.contains(&id)) =>
            {
                let message = format!("BRANCH({}) leaves a COBEGIN branch: a branch ends only at its end", label.name);
                self.error(label.span, message);
                StmtKind::Nop
            }
            Some(id) if self.body.open_blocks.iter().any(|ids| ids.contains(&id)) => StmtKind::Branch(id),
            Some(_) => {
                let message = format!(
                    "BRANCH({}) jumps into a block; a label can only be reached from its own block or one inside it",
                    label.name
                );
                self.error(label.span, message);
                StmtKind::Nop
            }
            None => {
                let place = match &self.body.subr_name {
                    Some(name) => format!("SUBR {name}"),
                    None => "this file's top level".to_string(),
                };
                self.error(label.span, format!("BRANCH to {}, which is not a label of {place}", label.name));
                StmtKind::Nop
            }
        }
    }

    /// `COBEGIN ... COEND`: each branch a block of its own, whose `BRANCH`es stay in it.
    #[inline(never)]
    fn cobegin(&mut self, branches: &[ast::Stmt]) -> StmtKind {
        let floor = self.body.branch_floor.replace(self.body.open_blocks.len());
        let branches = branches.iter().map(|b| (self.block(std::slice::from_ref(b)), b.span)).collect();
        self.body.branch_floor = floor;
        let slots = match &self.body.scope {
            Some(scope) => scope.n_slots,
            None => 0,
        };
        StmtKind::Cobegin { branches, slots }
    }

    #[cold]
    #[inline(never)]
    fn return_in_branch(&mut self, span: Span) {
        self.error(span, "RETURN cannot leave a COBEGIN branch: a branch ends at its end".to_string());
    }

    fn assign(&mut self, target: &ast::Expr, value: &ast::Expr) -> StmtKind {
        let value = self.expr(value);
        let mut indices = Vec::new();
        let mut current = target;
        while let AstExpr::Call(base, args) = &current.kind {
            for arg in args.iter().rev() {
                indices.push(arg);
            }
            current = base;
        }
        let AstExpr::Name(ident) = &current.kind else {
            self.error(target.span, "only a name or an indexed name can be assigned to".to_string());
            return StmtKind::Nop;
        };
        let place = self.place(ident);
        if indices.is_empty() {
            match value.kind {
                ExprKind::Binary(op, lhs, rhs) if updates_in_place(place, op, &lhs, &rhs) => {
                    StmtKind::Update { place, op, lhs, rhs, span: value.span }
                }
                kind => StmtKind::Assign(place, Expr { kind, span: value.span }),
            }
        } else {
            let indices = indices.into_iter().rev().map(|e| self.expr(e)).collect();
            StmtKind::AssignIndex { place, indices, value }
        }
    }

    /// Where an assignment to `ident` stores its value.
    fn place(&mut self, ident: &Ident) -> Place {
        if let Some(scope) = &self.body.scope {
            match scope.names.get(&ident.name) {
                Some(Binding::Local(slot)) => return Place::Local(*slot),
                Some(Binding::Static(id)) => return Place::Static(*id),
                None => {}
            }
        }
        if let Some(kind @ (GlobalKind::Constant | GlobalKind::Builtin | GlobalKind::Subr)) =
            self.global_kind(&ident.name)
        {
            let what = if kind == GlobalKind::Constant { "a constant" } else { "a subroutine" };
            let message = format!("cannot assign to {}: it is {what}", ident.name);
            self.findings.push(finding(self.file, ident.span, "NAME", message));
        }
        let id = self.interp.intern(&ident.name);
        let create = self.body.top_level();
        if !create && !self.is_known(&ident.name) {
            let subr = self.body.subr_name.clone().unwrap_or_default();
            let message = format!(
                "{} is assigned in SUBR {subr} but is not its parameter, not declared in it and not a global; \
                 declare it with '{}: NEW ...;'",
                ident.name, ident.name
            );
            self.findings.push(finding(self.file, ident.span, "NAME", message));
        }
        Place::Global { id, create }
    }

    // ---- expressions ----

    fn expr(&mut self, expr: &ast::Expr) -> Expr {
        let span = expr.span;
        let kind = match &expr.kind {
            AstExpr::Int(value) => ExprKind::Const(Value::Int(*value)),
            AstExpr::Real(value) => ExprKind::Const(Value::Real(*value)),
            AstExpr::Str(text) => ExprKind::Const(Value::str(text)),
            AstExpr::Name(ident) => self.name(ident),
            AstExpr::Quote(ident) => {
                self.note_global_use(ident);
                ExprKind::Quote(self.interp.intern(&ident.name))
            }
            AstExpr::Agg(items) => {
                let items: Vec<Expr> = items.iter().map(|e| self.expr(e)).collect();
                if items.iter().all(|e| matches!(e.kind, ExprKind::Const(_))) {
                    let values = items
                        .into_iter()
                        .filter_map(|e| match e.kind {
                            ExprKind::Const(value) => Some(value),
                            _ => None,
                        })
                        .collect();
                    match Value::agg(values) {
                        Ok(value) => ExprKind::Const(value),
                        Err(error) => {
                            self.error(span, error.message);
                            ExprKind::Const(Value::Int(0))
                        }
                    }
                } else {
                    ExprKind::Agg(items)
                }
            }
            AstExpr::Unary(op, operand) => {
                let operand = self.expr(operand);
                match (op, operand.kind) {
                    (UnOp::Neg, ExprKind::Const(Value::Int(value))) if value != i64::MIN => {
                        ExprKind::Const(Value::Int(-value))
                    }
                    (UnOp::Neg, ExprKind::Const(Value::Real(value))) => ExprKind::Const(Value::Real(-value)),
                    (UnOp::Neg, kind) => ExprKind::Neg(Box::new(Expr { kind, span: operand.span })),
                    (UnOp::Not, kind) => ExprKind::Not(Box::new(Expr { kind, span: operand.span })),
                }
            }
            AstExpr::Binary(op, lhs, rhs) => {
                let lhs = Box::new(self.expr(lhs));
                let rhs = Box::new(self.expr(rhs));
                match (op, &lhs.kind, &rhs.kind) {
                    (BinOp::And, ..) => ExprKind::And(lhs, rhs),
                    (BinOp::Or, ..) => ExprKind::Or(lhs, rhs),
                    // Arithmetic and comparison of constants is done once, here; where it
                    // fails (`1 / 0`), the error is left to happen when the code runs.
                    (_, ExprKind::Const(a), ExprKind::Const(b)) if *op != BinOp::Concat => {
                        match crate::builtins::arith::binary(*op, a.clone(), b.clone(), &self.interp.limits) {
                            Ok(value) => ExprKind::Const(value),
                            Err(_) => ExprKind::Binary(*op, lhs, rhs),
                        }
                    }
                    _ => ExprKind::Binary(*op, lhs, rhs),
                }
            }
            AstExpr::If(cond, then_value, else_value) => ExprKind::If(
                Box::new(self.expr(cond)),
                Box::new(self.expr(then_value)),
                Box::new(self.expr(else_value)),
            ),
            AstExpr::Call(callee, args) if self.is_assert_of_comparison(callee, args) => {
                let AstExpr::Binary(op, lhs, rhs) = &args[0].kind else { unreachable!("checked above") };
                if let AstExpr::Name(ident) = &callee.kind {
                    self.note_global_use(ident);
                }
                ExprKind::AssertCompare(Box::new(AssertCompare {
                    op: *op,
                    lhs: self.expr(lhs),
                    rhs: self.expr(rhs),
                    message: args.get(1).map(|m| self.expr(m)),
                    condition: args[0].span,
                }))
            }
            AstExpr::Call(callee, args) => {
                let compiled_args: Vec<Expr> = args.iter().map(|a| self.expr(a)).collect();
                match &callee.kind {
                    AstExpr::Name(ident) if !self.is_local(&ident.name) => {
                        self.note_global_use(ident);
                        self.check_arity(ident, args.len(), span);
                        ExprKind::CallGlobal(self.interp.intern(&ident.name), compiled_args)
                    }
                    _ => ExprKind::CallValue(Box::new(self.expr(callee)), compiled_args),
                }
            }
            AstExpr::Error => ExprKind::Const(Value::Int(0)),
        };
        Expr { kind, span }
    }

    /// `ASSERT(a op b [, message])` of the system `ASSERT` with a comparison: compiled so
    /// that a failure can report both sides.
    fn is_assert_of_comparison(&self, callee: &ast::Expr, args: &[ast::Expr]) -> bool {
        matches!(&callee.kind, AstExpr::Name(ident) if ident.name == "ASSERT" && !self.is_local(&ident.name))
            && self.global_kind("ASSERT") == Some(GlobalKind::Builtin)
            && (1..=2).contains(&args.len())
            && matches!(
                args[0].kind,
                AstExpr::Binary(BinOp::Eq | BinOp::Ne | BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge, ..)
            )
    }

    fn is_local(&self, name: &str) -> bool {
        self.body.scope.as_ref().is_some_and(|s| s.names.contains_key(name))
    }

    fn name(&mut self, ident: &Ident) -> ExprKind {
        if let Some(scope) = &self.body.scope {
            match scope.names.get(&ident.name) {
                Some(Binding::Local(slot)) => return ExprKind::Local(*slot),
                Some(Binding::Static(id)) => return ExprKind::Static(*id),
                None => {}
            }
        }
        self.note_global_use(ident);
        let id: GlobalId = self.interp.intern(&ident.name);
        ExprKind::Global(id)
    }

    /// Whether a call of the global `id` with `n_args` arguments calls, as far as this
    /// compilation knows, a user subroutine that takes them: one this unit defines, or one
    /// bound already (and not a variable of this unit).
    fn calls_user_subr(&self, id: GlobalId, n_args: usize) -> bool {
        let Some(global) = self.interp.globals.get(id as usize) else { return false };
        let name: &str = &global.name;
        if self.unit_vars.contains(name) {
            return false;
        }
        if let Some(&(required, total)) = self.unit_subrs.get(name) {
            return (required..=total).contains(&n_args);
        }
        match (global.kind, &global.value) {
            (GlobalKind::Subr, Some(Value::Subr(subr))) => (subr.n_required..=subr.params.len()).contains(&n_args),
            _ => false,
        }
    }
}

/// Whether `place = lhs op rhs` can be an [`StmtKind::Update`]: arithmetic whose left side
/// reads the place itself and whose right side runs no code (no call, no global that could
/// name a subroutine), so that evaluating the right side first cannot be told apart.
fn updates_in_place(place: Place, op: BinOp, lhs: &Expr, rhs: &Expr) -> bool {
    let reads_place = match (place, &lhs.kind) {
        (Place::Local(a), ExprKind::Local(b)) | (Place::Static(a), ExprKind::Static(b)) => a == *b,
        (Place::Global { id, .. }, ExprKind::Global(b)) => id == *b,
        _ => false,
    };
    reads_place && matches!(op, BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div | BinOp::Pow) && runs_no_code(rhs)
}

/// An expression of constants, locals and statics under operators only.
fn runs_no_code(expr: &Expr) -> bool {
    match &expr.kind {
        ExprKind::Const(_) | ExprKind::Local(_) | ExprKind::Static(_) => true,
        ExprKind::Neg(e) | ExprKind::Not(e) => runs_no_code(e),
        ExprKind::Binary(_, a, b) | ExprKind::And(a, b) | ExprKind::Or(a, b) => runs_no_code(a) && runs_no_code(b),
        ExprKind::If(c, a, b) => runs_no_code(c) && runs_no_code(a) && runs_no_code(b),
        ExprKind::Agg(items) => items.iter().all(runs_no_code),
        _ => false,
    }
}
