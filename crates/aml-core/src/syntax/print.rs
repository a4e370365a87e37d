//! A compact S-expression rendering of the syntax tree, used by the golden parse tests and
//! by anyone who wants to see how a line was understood.

use super::ast::*;
use std::fmt::Write;

/// Renders a program, one top-level statement per line.
pub fn program_to_sexpr(program: &Program) -> String {
    let mut out = String::new();
    for stmt in &program.stmts {
        stmt_sexpr(stmt, &mut out);
        out.push('\n');
    }
    out
}

fn stmts(list: &[Stmt], out: &mut String) {
    for stmt in list {
        out.push(' ');
        stmt_sexpr(stmt, out);
    }
}

fn stmt_sexpr(stmt: &Stmt, out: &mut String) {
    match &stmt.kind {
        StmtKind::Expr(expr) => expr_sexpr(expr, out),
        StmtKind::Assign { target, value } => {
            out.push_str("(set ");
            expr_sexpr(target, out);
            out.push(' ');
            expr_sexpr(value, out);
            out.push(')');
        }
        StmtKind::Subr { name, params, body } => {
            let _ = write!(out, "(subr {} (", name.name);
            for (idx, param) in params.iter().enumerate() {
                if idx > 0 {
                    out.push(' ');
                }
                match &param.default {
                    Some(default) => {
                        let _ = write!(out, "(opt {} ", param.name.name);
                        expr_sexpr(default, out);
                        out.push(')');
                    }
                    None => out.push_str(&param.name.name),
                }
            }
            out.push(')');
            stmts(body, out);
            out.push(')');
        }
        StmtKind::Decl { name, kind, init } => {
            let word = match kind {
                DeclKind::New => "new",
                DeclKind::Static => "static",
            };
            let _ = write!(out, "({word} {} ", name.name);
            expr_sexpr(init, out);
            out.push(')');
        }
        StmtKind::Label { name, stmt } => {
            let _ = write!(out, "(label {} ", name.name);
            stmt_sexpr(stmt, out);
            out.push(')');
        }
        StmtKind::If { cond, then_branch, else_branch } => {
            out.push_str("(if ");
            expr_sexpr(cond, out);
            out.push(' ');
            stmt_sexpr(then_branch, out);
            if let Some(else_branch) = else_branch {
                out.push(' ');
                stmt_sexpr(else_branch, out);
            }
            out.push(')');
        }
        StmtKind::While { cond, body } => {
            out.push_str("(while ");
            expr_sexpr(cond, out);
            out.push(' ');
            stmt_sexpr(body, out);
            out.push(')');
        }
        StmtKind::Repeat { body, cond } => {
            out.push_str("(repeat");
            stmts(body, out);
            out.push_str(" (until ");
            expr_sexpr(cond, out);
            out.push_str("))");
        }
        StmtKind::Block(body) => {
            out.push_str("(begin");
            stmts(body, out);
            out.push(')');
        }
        StmtKind::For { var, first, last, step, body } => {
            let _ = write!(out, "(for {} ", var.name);
            expr_sexpr(first, out);
            out.push(' ');
            expr_sexpr(last, out);
            if let Some(step) = step {
                out.push_str(" (by ");
                expr_sexpr(step, out);
                out.push(')');
            }
            out.push(' ');
            stmt_sexpr(body, out);
            out.push(')');
        }
        StmtKind::Return(value) => {
            out.push_str("(return");
            if let Some(value) = value {
                out.push(' ');
                expr_sexpr(value, out);
            }
            out.push(')');
        }
        StmtKind::Branch(label) => {
            let _ = write!(out, "(branch {})", label.name);
        }
        StmtKind::Try { body, var, handler } => {
            out.push_str("(try");
            stmts(body, out);
            let _ = write!(out, " (catch {}", var.as_ref().map_or("_", |v| v.name.as_str()));
            stmts(handler, out);
            out.push_str("))");
        }
        StmtKind::Cobegin(branches) => {
            out.push_str("(cobegin");
            stmts(branches, out);
            out.push(')');
        }
        StmtKind::Error => out.push_str("(error)"),
    }
}

fn expr_sexpr(expr: &Expr, out: &mut String) {
    match &expr.kind {
        ExprKind::Int(value) => {
            let _ = write!(out, "{value}");
        }
        ExprKind::Real(value) => {
            let _ = write!(out, "{value:?}");
        }
        ExprKind::Str(text) => {
            let _ = write!(out, "'{}'", text.replace('\'', "''"));
        }
        ExprKind::Name(ident) => out.push_str(&ident.name),
        ExprKind::Quote(ident) => {
            let _ = write!(out, "${}", ident.name);
        }
        ExprKind::Agg(items) => {
            out.push('<');
            for (idx, item) in items.iter().enumerate() {
                if idx > 0 {
                    out.push(' ');
                }
                expr_sexpr(item, out);
            }
            out.push('>');
        }
        ExprKind::Unary(op, operand) => {
            out.push_str(match op {
                UnOp::Neg => "(neg ",
                UnOp::Not => "(not ",
            });
            expr_sexpr(operand, out);
            out.push(')');
        }
        ExprKind::Binary(op, lhs, rhs) => {
            let _ = write!(out, "({} ", op.as_str());
            expr_sexpr(lhs, out);
            out.push(' ');
            expr_sexpr(rhs, out);
            out.push(')');
        }
        ExprKind::If(cond, then_value, else_value) => {
            out.push_str("(if-expr ");
            expr_sexpr(cond, out);
            out.push(' ');
            expr_sexpr(then_value, out);
            out.push(' ');
            expr_sexpr(else_value, out);
            out.push(')');
        }
        ExprKind::Call(callee, args) => {
            out.push_str("(call ");
            expr_sexpr(callee, out);
            for arg in args {
                out.push(' ');
                expr_sexpr(arg, out);
            }
            out.push(')');
        }
        ExprKind::Error => out.push_str("(error)"),
    }
}
