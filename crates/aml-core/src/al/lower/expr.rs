//! The lowering of AL's expressions: each one's type and units worked out, and the AML
//! operation its types call for (`*` composing frames, rotating vectors or scaling).

use super::*;

impl Lowerer<'_> {
    /// An expression lowered, with its type.
    pub(super) fn expr(&mut self, x: &AlExpr) -> (Expr, Ty) {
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

    pub(super) fn name(&mut self, id: &Ident) -> (Expr, Ty) {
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

    pub(super) fn call(&mut self, f: &Ident, args: &[AlExpr], span: Span) -> (Expr, Ty) {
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

    pub(super) fn binary(&mut self, op: AlBinOp, a: &AlExpr, b: &AlExpr, span: Span) -> (Expr, Ty) {
        let (la, ta) = self.expr(a);
        let (lb, tb) = self.expr(b);
        use Ty::{Bool, Frame, Rot, Scalar, Str, Unknown, Vector};
        if ta == Unknown || tb == Unknown {
            // Not known until it runs (a recursive procedure's value): AML's operation on
            // numbers and vectors, unchecked; after an error it is never run.
            let Some(aml) = op.aml() else { return (wrt(la, lb, span), Unknown) };
            let ty =
                if matches!(op, AlBinOp::Add | AlBinOp::Sub | AlBinOp::Mul | AlBinOp::Div) { Unknown } else { Bool };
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
                let aml = op.aml().unwrap_or(BinOp::Add);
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
                (Vector(d), Frame) => (wrt(la, lb, span), Vector(d)),
                (Vector(d), Rot) => (call("DOT", vec![lb, la], span), Vector(d)),
                _ => mismatch(self),
            },
            AlBinOp::Eq | AlBinOp::Ne | AlBinOp::Lt | AlBinOp::Le | AlBinOp::Gt | AlBinOp::Ge => {
                let aml = op.aml().unwrap_or(BinOp::Eq);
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
                (binary(op.aml().unwrap_or(BinOp::And), la, lb, span), Bool)
            }
        }
    }

    /// A unit written as an operand of `*` (`inches` in `2*inches`), unless a variable has
    /// its name.
    pub(super) fn unit_operand(&self, x: &AlExpr) -> Option<(f64, Dim)> {
        match &x.kind {
            AlExprKind::Name(id) if self.var(&id.name).is_none() => unit(&id.name),
            _ => None,
        }
    }
}

/// `v WRT f`: the vector in the frame's axes, `DOT(f(2), v)`.
pub(super) fn wrt(v: Expr, f: Expr, span: Span) -> Expr {
    call("DOT", vec![e(ExprKind::Call(Box::new(f), vec![int(2, span)]), span), v], span)
}

/// `value * factor`, or `value` itself for a factor of 1 (inches, degrees, ounces, seconds).
pub(super) fn scaled(value: Expr, factor: f64, span: Span) -> Expr {
    if factor == 1.0 { value } else { binary(BinOp::Mul, value, e(ExprKind::Real(factor), span), span) }
}

pub(super) fn describe(op: AlBinOp) -> String {
    format!("`{}`", op.as_str())
}
