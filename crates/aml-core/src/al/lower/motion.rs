//! The lowering of AL's motion statements: `MOVE` (of an arm's hand or of a frame it
//! carries) with its VIA points, WITH and ON clauses, and `AFFIX`.

use super::*;

impl Lowerer<'_> {
    /// `AFFIX what TO to`: to a hand or an object, the simulator's affixed frame; to a frame
    /// variable, the runtime's link (from where `what` is, or from its next assignment).
    pub(super) fn affix(&mut self, what: &Ident, to: &Ident, span: Span) -> Option<Stmt> {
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
    pub(super) fn carrier(&self, frame: &str) -> Result<usize, String> {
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
    pub(super) fn move_stmt(&mut self, s: &AlStmt) -> Option<Stmt> {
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

    pub(super) fn frame_expr(&mut self, value: &AlExpr, what: &str) -> Expr {
        let (lowered, ty) = self.expr(value);
        self.want(ty, Ty::Frame, value.span, what);
        lowered
    }

    /// A displacement of APPROACH or DEPARTURE: in inches, or a direction with no unit for
    /// the default of 1 inch (so its numbers are the same).
    pub(super) fn displacement(&mut self, value: &AlExpr, what: &str) -> Expr {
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
    pub(super) fn move_parts(&mut self, n: usize, carried: Expr, s: &AlStmt) -> Option<Stmt> {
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
    pub(super) fn watch(&mut self, n: usize, cond: &AlExpr) -> Option<Expr> {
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
}

/// `FORCE(axis)` or `TORQUE(axis)`: whether it is a torque, and the axis.
pub(super) fn sensed(x: &AlExpr) -> Option<(bool, &AlExpr)> {
    match &x.kind {
        AlExprKind::Call(f, args) if (f.name == "FORCE" || f.name == "TORQUE") && args.len() == 1 => {
            Some((f.name == "TORQUE", &args[0]))
        }
        _ => None,
    }
}
