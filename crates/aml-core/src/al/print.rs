//! The AL syntax tree as text, one statement a line, expressions fully parenthesised: what
//! the golden parse tests compare.

use super::ast::{AlExpr, AlExprKind, AlStmt, AlStmtKind, WithClause};

/// Every statement, indented by nesting.
pub fn program(stmts: &[AlStmt]) -> String {
    let mut out = String::new();
    for stmt in stmts {
        statement(&mut out, stmt, 0);
    }
    out
}

fn line(out: &mut String, depth: usize, text: &str) {
    out.push_str(&"  ".repeat(depth));
    out.push_str(text);
    out.push('\n');
}

fn statement(out: &mut String, stmt: &AlStmt, depth: usize) {
    let body = |out: &mut String, stmts: &[AlStmt]| {
        for s in stmts {
            statement(out, s, depth + 1);
        }
    };
    match &stmt.kind {
        AlStmtKind::Assign { target, value } => line(out, depth, &format!("{} ← {}", target.name, expr(value))),
        AlStmtKind::Block { name, body: stmts } => {
            let name = name.as_ref().map_or(String::new(), |n| format!(" {}", n.name));
            line(out, depth, &format!("BEGIN{name}"));
            body(out, stmts);
            line(out, depth, "END");
        }
        AlStmtKind::If { cond, then_branch, else_branch } => {
            line(out, depth, &format!("IF {} THEN", expr(cond)));
            statement(out, then_branch, depth + 1);
            if let Some(other) = else_branch {
                line(out, depth, "ELSE");
                statement(out, other, depth + 1);
            }
        }
        AlStmtKind::DoUntil { body: stmts, cond } => {
            line(out, depth, "DO");
            body(out, stmts);
            line(out, depth, &format!("UNTIL {}", expr(cond)));
        }
        AlStmtKind::While { cond, body: inner } => {
            line(out, depth, &format!("WHILE {} DO", expr(cond)));
            statement(out, inner, depth + 1);
        }
        AlStmtKind::For { var, first, step, last, body: inner } => {
            line(
                out,
                depth,
                &format!("FOR {} ← {} STEP {} UNTIL {} DO", var.name, expr(first), expr(step), expr(last)),
            );
            statement(out, inner, depth + 1);
        }
        AlStmtKind::Move { arm, goal, via, directly, with, on } => {
            line(out, depth, &format!("MOVE {} TO {}", arm.name, expr(goal)));
            for point in via {
                line(out, depth + 1, &format!("VIA {}", expr(point)));
            }
            if *directly {
                line(out, depth + 1, "DIRECTLY");
            }
            for clause in with {
                let text = match clause {
                    WithClause::Approach(v) => format!("WITH APPROACH = {}", expr(v)),
                    WithClause::Departure(v) => format!("WITH DEPARTURE = {}", expr(v)),
                    WithClause::Duration(v) => format!("WITH DURATION = {}", expr(v)),
                    WithClause::Force { torque, axis, value } => {
                        format!("WITH {}({}) = {}", if *torque { "TORQUE" } else { "FORCE" }, expr(axis), expr(value))
                    }
                };
                line(out, depth + 1, &text);
            }
            for clause in on {
                line(out, depth + 1, &format!("ON {} DO", expr(&clause.cond)));
                statement(out, &clause.action, depth + 2);
            }
        }
        AlStmtKind::Hand { open, hand, to } => {
            line(out, depth, &format!("{} {} TO {}", if *open { "OPEN" } else { "CLOSE" }, hand.name, expr(to)));
        }
        AlStmtKind::Abort(message) => {
            line(out, depth, &format!("ABORT({})", message.as_ref().map_or(String::new(), expr)));
        }
        AlStmtKind::Affix { what, to, rigidly } => {
            line(out, depth, &format!("AFFIX {} TO {}{}", what.name, to.name, if *rigidly { " RIGIDLY" } else { "" }))
        }
        AlStmtKind::Unfix { what } => line(out, depth, &format!("UNFIX {}", what.name)),
        AlStmtKind::Cobegin(stmts) => {
            line(out, depth, "COBEGIN");
            body(out, stmts);
            line(out, depth, "COEND");
        }
        AlStmtKind::Signal(event) => line(out, depth, &format!("SIGNAL {}", event.name)),
        AlStmtKind::Wait(event) => line(out, depth, &format!("WAIT {}", event.name)),
        AlStmtKind::Procedure { name, params, body: inner } => {
            let params: Vec<String> = params
                .iter()
                .map(|p| p.ty.iter().chain([&p.name]).map(|w| w.name.as_str()).collect::<Vec<_>>().join(" "))
                .collect();
            line(out, depth, &format!("PROCEDURE {}({})", name.name, params.join(", ")));
            statement(out, inner, depth + 1);
        }
        AlStmtKind::Return(value) => {
            line(out, depth, &format!("RETURN{}", value.as_ref().map_or(String::new(), |v| format!(" {}", expr(v)))));
        }
        AlStmtKind::Expr(value) => line(out, depth, &expr(value)),
        AlStmtKind::Error => line(out, depth, "<error>"),
    }
}

/// An expression, every operation in parentheses.
pub fn expr(e: &AlExpr) -> String {
    match &e.kind {
        AlExprKind::Int(v) => v.to_string(),
        AlExprKind::Real(v) => format!("{v:?}"),
        AlExprKind::Str(s) => format!("{s:?}"),
        AlExprKind::Name(n) => n.name.clone(),
        AlExprKind::Here => "⊗".to_string(),
        AlExprKind::Call(f, args) => {
            format!("{}({})", f.name, args.iter().map(expr).collect::<Vec<_>>().join(", "))
        }
        AlExprKind::Neg(v) => format!("(-{})", expr(v)),
        AlExprKind::Not(v) => format!("(NOT {})", expr(v)),
        AlExprKind::Binary(op, a, b) => format!("({} {} {})", expr(a), op.as_str(), expr(b)),
        AlExprKind::Error => "<error>".to_string(),
    }
}
