//! What `aml check` adds to a compile: what the source's top level defines (surveyed before
//! its statements are compiled, so that a use before the definition is known), and the
//! findings it gives: an unknown name, a call with the wrong number of arguments.

use super::Compiler;
use crate::builtins::BuiltinId;
use crate::eval::{GlobalKind, finding};
use crate::source::Span;
use crate::syntax::ast::{self, ExprKind as AstExpr, Ident, StmtKind as AstStmt};
use crate::value::Value;

impl Compiler<'_> {
    /// Records what the top level defines, for the findings.
    pub(super) fn survey(&mut self, stmts: &[ast::Stmt]) {
        for stmt in stmts {
            match &stmt.kind {
                AstStmt::Subr { name, params, .. } => {
                    let required = params.iter().take_while(|p| p.default.is_none()).count();
                    self.unit_subrs.insert(name.name.clone(), (required, params.len()));
                }
                _ => self.survey_vars(stmt),
            }
        }
    }

    fn survey_vars(&mut self, stmt: &ast::Stmt) {
        match &stmt.kind {
            AstStmt::Assign { target, .. } => {
                if let Some(base) = assign_base(target) {
                    self.unit_vars.insert(base.name.clone());
                }
            }
            AstStmt::Decl { name, .. } => {
                self.unit_vars.insert(name.name.clone());
            }
            AstStmt::Label { stmt, .. } => self.survey_vars(stmt),
            AstStmt::If { then_branch, else_branch, .. } => {
                self.survey_vars(then_branch);
                if let Some(else_branch) = else_branch {
                    self.survey_vars(else_branch);
                }
            }
            AstStmt::While { body, .. } => self.survey_vars(body),
            AstStmt::For { var, body, .. } => {
                self.unit_vars.insert(var.name.clone());
                self.survey_vars(body);
            }
            AstStmt::Repeat { body, .. } | AstStmt::Block(body) | AstStmt::Cobegin(body) => {
                for stmt in body {
                    self.survey_vars(stmt);
                }
            }
            AstStmt::Try { body, var, handler } => {
                if let Some(var) = var {
                    self.unit_vars.insert(var.name.clone());
                }
                for stmt in body.iter().chain(handler) {
                    self.survey_vars(stmt);
                }
            }
            _ => {}
        }
    }

    /// Whether a global name will be bound to something when the source runs.
    pub(super) fn is_known(&self, name: &str) -> bool {
        if self.unit_subrs.contains_key(name) || self.unit_vars.contains(name) {
            return true;
        }
        self.interp.global_index.get(name).is_some_and(|&id| self.interp.globals[id as usize].value.is_some())
    }

    pub(super) fn note_global_use(&mut self, ident: &Ident) {
        if !self.is_known(&ident.name) && self.reported_unknown.insert(ident.name.clone()) {
            let message = format!("unknown name {}: it is not a variable, a subroutine or a constant", ident.name);
            self.findings.push(finding(self.file, ident.span, "NAME", message));
        }
    }

    pub(super) fn check_arity(&mut self, ident: &Ident, n_args: usize, span: Span) {
        if self.unit_vars.contains(&ident.name) {
            return;
        }
        let (min, max, what) = if let Some(&(required, total)) = self.unit_subrs.get(&ident.name) {
            (required, Some(total), "SUBR")
        } else {
            match self.global_kind(&ident.name) {
                Some(GlobalKind::Builtin) => match crate::builtins::lookup(&ident.name) {
                    Some(id) => {
                        let (min, max) = BuiltinId::arity(id);
                        (min, max, "system subroutine")
                    }
                    None => return,
                },
                Some(GlobalKind::Subr) => {
                    let Some(id) = self.interp.global_index.get(ident.name.as_str()) else {
                        return;
                    };
                    match &self.interp.globals[*id as usize].value {
                        Some(Value::Subr(subr)) => (subr.n_required, Some(subr.params.len()), "SUBR"),
                        Some(Value::Host(host)) => (host.min_args, host.max_args, "host function"),
                        _ => return,
                    }
                }
                _ => return,
            }
        };
        if n_args >= min && max.is_none_or(|max| n_args <= max) {
            return;
        }
        let message = format!("{what} {}", crate::eval::exec::arity_message(&ident.name, min, max, n_args));
        self.findings.push(finding(self.file, span, "ARITY", message));
    }
}

/// The name at the root of an assignment target (`A` in `A(1)(2) = 0`).
fn assign_base(target: &ast::Expr) -> Option<&Ident> {
    match &target.kind {
        AstExpr::Name(ident) => Some(ident),
        AstExpr::Call(base, _) => assign_base(base),
        _ => None,
    }
}
