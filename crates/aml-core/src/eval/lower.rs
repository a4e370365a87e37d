//! A subroutine's body lowered to register code, which `vm.rs` runs.
//!
//! The frame's slots (parameters and declarations) are the first registers; temporaries
//! follow them, one per intermediate value of a statement. Expressions become operations on
//! registers and constants (`Binary`, calls of user subroutines with their arguments pushed
//! where the callee's frame begins, compare-and-branch for conditions), statements become
//! jumps. What is not lowered
//! (rarer forms: `FOR`, `TRY`, indexed assignment, aggregates built, `IF` expressions, bare
//! global names, ...) stays a tree of the compiled form and is run by the tree-walking
//! evaluator from within the code (`Eval`, `Exec`), so every program runs, and the two agree
//! by construction on what is not lowered. Evaluation order is the tree-walker's: a variable
//! read as an operand is copied to a temporary before a later operand that runs code.

use super::ir::{Block, Expr, ExprKind, GlobalId, Place, Stmt, StmtKind};
use crate::source::Span;
use crate::syntax::ast::BinOp;
use crate::value::Value;

mod special;

pub(crate) use special::{CallSite, ImmArith, IntArc, IntArith, NO_DST};
use special::{fuse_returns, specialize};

/// Where an operation's input comes from.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Operand {
    /// A parameter or declared variable, read where it stands; unset, an error at the span.
    Local(u32, Span),
    /// A temporary register, taken by its one reader.
    Temp(u32),
    /// `Code::consts[i]` (anything but an integer).
    Const(u32),
    /// An integer constant.
    Int(i64),
}

/// One operation. Registers are indices from the frame's base on the value stack. (`u8`:
/// a tag of its own at the start, which the loop dispatches on in one jump.)
#[derive(Debug)]
#[repr(u8)]
pub(crate) enum Op {
    /// `dst = a op b`, the error at `span`.
    Binary {
        op: BinOp,
        dst: u32,
        a: Operand,
        b: Operand,
        span: Span,
    },
    /// `dst =` the operand's value.
    Load {
        dst: u32,
        src: Operand,
    },
    /// `dst =` `Code::exprs[expr]`, evaluated by the tree-walker.
    Eval {
        dst: u32,
        expr: u32,
    },
    /// The expression statement `Code::exprs[expr]`, by the tree-walker.
    EvalStmt {
        expr: u32,
    },
    /// The statement `Code::stmts[stmt]`, by the tree-walker; a `BRANCH` out of it goes to
    /// the labels of the blocks in `Code::chains[chain]`, innermost first.
    Exec {
        stmt: u32,
        chain: u32,
    },
    /// Stores a value: in a local's register, or as `Interpreter::store` does.
    Store {
        place: Place,
        src: Operand,
        span: Span,
    },
    /// Before a call's arguments run: the callee of `Code::exprs[call]` (`CallGlobal(id,
    /// args)`) as a user subroutine with `n_args` in its arity goes on to the arguments and
    /// `Call`; its arity wrong, the error; anything else (a system subroutine, a host
    /// function, an index of a variable) runs the whole call by the tree-walker, its value to
    /// `dst`, and goes on at `skip`.
    CallCheck {
        id: GlobalId,
        n_args: u32,
        call: u32,
        dst: Option<u32>,
        skip: u32,
        span: Span,
    },
    /// `X = X op rhs` for a local `X` and a constant or local `rhs`: computed in `X`'s
    /// storage when it has a value; otherwise the statement `Code::stmts[stmt]` as the
    /// tree-walker runs it.
    UpdateLocal {
        slot: u32,
        op: BinOp,
        rhs: Operand,
        span: Span,
        stmt: u32,
    },
    /// Before the right side of an `UpdateLocal` that is computed: a variable `slot` with no
    /// value runs the statement `Code::stmts[stmt]` as the tree-walker does (and its error),
    /// and goes on at `skip`.
    UpdateCheck {
        slot: u32,
        stmt: u32,
        skip: u32,
    },
    /// Pushes an argument of the call being made onto the value stack, above the frame.
    Push(Operand),
    /// Pushes `a op b` as an argument.
    PushBinary {
        op: BinOp,
        a: Operand,
        b: Operand,
        span: Span,
    },
    /// Calls the user subroutine `CallSite::id` is bound to with its arguments on top of
    /// the value stack.
    Call(CallSite),
    /// `Push(a op b)` (the error at `arg_span`) and `Call` in one: a call whose last argument
    /// is a binary operation, such as a recursion's `N - 1`.
    CallBinary {
        site: CallSite,
        op: BinOp,
        a: Operand,
        b: Operand,
        arg_span: Span,
    },
    Jump(u32),
    /// `JumpIfCompare` of a comparison of a register with an integer constant: when the
    /// register holds an integer, jumps if it is one of `arc` (the integers for which the
    /// comparison jumps); else runs `general`.
    JumpCompareRI {
        register: u32,
        arc: IntArc,
        target: u32,
        general: Box<Op>,
    },
    /// `JumpCompareRI` before a `ReturnR` of register `value` (`IF N LT 2 THEN RETURN(N)`):
    /// when the comparison does not jump and `value` holds an integer, returns it, as the
    /// next operation would; otherwise as `JumpCompareRI`, on to the `ReturnR` when it does
    /// not jump.
    ReturnIfRI {
        register: u32,
        arc: IntArc,
        target: u32,
        value: u32,
        general: Box<Op>,
    },
    /// `JumpIfCompare` of a comparison of two registers (as `JumpCompareRI`).
    JumpCompareRR {
        a: u32,
        b: u32,
        orders: u8,
        target: u32,
        general: Box<Op>,
    },
    /// `CallBinary` whose last argument is a register `op` an integer constant: pushed
    /// and called when the register holds an integer and the result is one; else `general`.
    CallRI {
        site: CallSite,
        op: ImmArith,
        register: u32,
        imm: i64,
        general: Box<Op>,
    },
    /// `Return` of a register: its integer delivered to a caller in the loop, else `general`.
    ReturnR {
        register: u32,
        general: Box<Op>,
    },
    /// `ReturnBinary` of `a op b` on two registers (as `ReturnR`).
    ReturnRR {
        op: IntArith,
        a: u32,
        b: u32,
        general: Box<Op>,
    },
    /// `ReturnBinary` of a register `op` an integer constant (as `ReturnR`): `RETURN(N + 1)`.
    ReturnRI {
        op: ImmArith,
        register: u32,
        imm: i64,
        general: Box<Op>,
    },
    /// `UpdateLocal` of variable `slot` `op` a register (`S = S + X`), on integers in
    /// place; else `general`.
    UpdateLocalRR {
        slot: u32,
        op: IntArith,
        rhs: u32,
        general: Box<Op>,
    },
    /// `UpdateLocal` of variable `slot` `op` an integer constant (`I = I + 1`), in place.
    UpdateLocalRI {
        slot: u32,
        op: ImmArith,
        imm: i64,
        general: Box<Op>,
    },
    /// `Binary` of a register and an integer constant into `dst` (integers; else
    /// `general`).
    BinaryRI {
        op: ImmArith,
        dst: u32,
        register: u32,
        imm: i64,
        general: Box<Op>,
    },
    /// Jumps to `target` when the value of `a op b` (a condition, the error at `span`) is
    /// `when`. For a comparison, `orders` says the same of two integers by their order:
    /// bit `o + 1` set for each `o` of `x.cmp(&y)` (-1, 0, 1) that jumps (0 for any other
    /// operator).
    JumpIfCompare {
        op: BinOp,
        a: Operand,
        b: Operand,
        when: bool,
        orders: u8,
        target: u32,
        span: Span,
    },
    /// A `FOR` loop begins: `first`, `last` and `step` (1 without one) checked to be
    /// numbers (the errors at their spans) and the step not 0 (at `span`), the loop's state
    /// in the four registers from `state`; no pass to make, on to `exit`; else the pass's
    /// tick and the variable stored (at `span`), on to the body.
    ForPrep {
        first: Operand,
        last: Operand,
        step: Option<Operand>,
        spans: [Span; 3],
        var: Place,
        state: u32,
        exit: u32,
        span: Span,
    },
    /// A `FOR` loop's pass is over: the variable's next value, and if there is a pass to
    /// make, its tick, the variable stored and back to `body`; else on.
    ForNext {
        var: Place,
        state: u32,
        body: u32,
        span: Span,
    },
    /// Jumps to `target` when the condition `cond` is `when`.
    JumpIf {
        cond: Operand,
        when: bool,
        target: u32,
        span: Span,
    },
    /// A loop's pass or a `BRANCH`: polls the stop flag and the step budget.
    Tick(Span),
    /// A `BRANCH` to a label of no block of the body: the flow leaves the subroutine.
    BranchOut {
        label: u32,
        span: Span,
    },
    Return(Option<Operand>),
    /// `RETURN(a op b)`.
    ReturnBinary {
        op: BinOp,
        a: Operand,
        b: Operand,
        span: Span,
    },
}

/// A lowered body.
#[derive(Debug, Default)]
pub(crate) struct Code {
    pub ops: Vec<Op>,
    /// Registers of a frame: slots, then temporaries.
    pub n_regs: u32,
    /// The registers before the temporaries: the slots and the loops' state (which start
    /// unset; temporaries are written before they are read).
    pub n_locals: u32,
    pub consts: Vec<Value>,
    pub exprs: Vec<Expr>,
    pub stmts: Vec<Stmt>,
    /// Each `Exec`'s enclosing blocks, innermost first (indices into `labels`).
    pub chains: Vec<Vec<u32>>,
    /// Each block's labels and where their statements start.
    pub labels: Vec<Vec<(u32, u32)>>,
    /// Where each statement of a block starts and ends: what an error hook's retry runs
    /// again, or its skip passes.
    pub statements: Vec<(u32, u32)>,
}

/// Lowers a subroutine body whose frame has `n_slots` slots. `checked(id, n)` says whether a
/// call of the global `id` with `n` arguments is known, when the body is compiled, to call a
/// user subroutine that takes them (its arity checked already): such a call needs no
/// `CallCheck` before its arguments.
pub(crate) fn lower(body: &Block, n_slots: usize, checked: &dyn Fn(GlobalId, usize) -> bool) -> Code {
    // Each `FOR` keeps its state in registers of its own, after the slots and before the
    // temporaries (which every statement reuses).
    let n_loops = body.stmts.iter().map(count_loops).sum::<u32>();
    let mut lowering = Lowering {
        code: Code::default(),
        n_slots: n_slots as u32 + LOOP_REGISTERS * n_loops,
        next_loop: n_slots as u32,
        next_temp: 0,
        max_temps: 0,
        open: Vec::new(),
        checked,
    };
    let mut unresolved = Vec::new();
    lowering.block(body, &mut unresolved);
    for (pc, label, span) in unresolved {
        lowering.code.ops[pc] = Op::BranchOut { label, span };
    }
    lowering.code.n_regs = lowering.n_slots + lowering.max_temps;
    lowering.code.n_locals = lowering.n_slots;
    for op in &mut lowering.code.ops {
        specialize(op);
    }
    fuse_returns(&mut lowering.code.ops);
    lowering.code
}

/// `JumpIfCompare::orders`: the orders of two integers for which `x op y` is `when`, bit
/// `o + 1` for the order `o` (-1, 0, 1); 0 when `op` is not a comparison.
fn jumping_orders(op: BinOp, when: bool) -> u8 {
    use special::{EQUAL, GREATER, LESS};
    let holds = match op {
        BinOp::Lt => LESS,
        BinOp::Le => LESS | EQUAL,
        BinOp::Gt => GREATER,
        BinOp::Ge => GREATER | EQUAL,
        BinOp::Eq => EQUAL,
        BinOp::Ne => LESS | GREATER,
        _ => return 0,
    };
    if when { holds } else { !holds & (LESS | EQUAL | GREATER) }
}

/// Registers a `FOR` loop's state takes: the current value, the last, the step, and the
/// count of passes (for a loop over reals).
pub(crate) const LOOP_REGISTERS: u32 = 4;

/// How many `FOR` loops a statement has, its own and those in it.
fn count_loops(stmt: &Stmt) -> u32 {
    match &stmt.kind {
        StmtKind::For { body, .. } => 1 + count_loops(body),
        StmtKind::If { then_branch, else_branch, .. } => {
            count_loops(then_branch) + else_branch.as_deref().map_or(0, count_loops)
        }
        StmtKind::While { body, .. } => count_loops(body),
        StmtKind::Repeat { body, .. } | StmtKind::Block(body) => body.stmts.iter().map(count_loops).sum(),
        _ => 0,
    }
}

struct Lowering<'c> {
    code: Code,
    checked: &'c dyn Fn(GlobalId, usize) -> bool,
    /// The registers before the temporaries: the frame's slots and the loops' state.
    n_slots: u32,
    /// The next loop's state registers.
    next_loop: u32,
    next_temp: u32,
    max_temps: u32,
    /// The blocks being lowered, innermost last (indices into `Code::labels`).
    open: Vec<u32>,
}

/// A jump to a label not yet placed: the op's index, the label and the branch's span.
type Fixup = (usize, u32, Span);

impl Lowering<'_> {
    fn pc(&self) -> u32 {
        self.code.ops.len() as u32
    }

    fn emit(&mut self, op: Op) -> usize {
        self.code.ops.push(op);
        self.code.ops.len() - 1
    }

    fn temp(&mut self) -> u32 {
        let register = self.n_slots + self.next_temp;
        self.next_temp += 1;
        self.max_temps = self.max_temps.max(self.next_temp);
        register
    }

    /// Gives back the temporaries an operation has just read (the last ones taken, as
    /// operands are evaluated in order), for its result or the next operation.
    fn release(&mut self, operands: &[Operand]) {
        for operand in operands.iter().rev() {
            if let Operand::Temp(register) = operand
                && *register + 1 == self.n_slots + self.next_temp
            {
                self.next_temp -= 1;
            }
        }
    }

    fn constant(&mut self, value: Value) -> Operand {
        if let Value::Int(x) = value {
            return Operand::Int(x);
        }
        self.code.consts.push(value);
        Operand::Const(self.code.consts.len() as u32 - 1)
    }

    fn fallback_expr(&mut self, expr: &Expr) -> u32 {
        self.code.exprs.push(expr.clone());
        self.code.exprs.len() as u32 - 1
    }

    fn patch(&mut self, at: usize, target: u32) {
        match &mut self.code.ops[at] {
            Op::Jump(t) | Op::JumpIf { target: t, .. } | Op::JumpIfCompare { target: t, .. } => *t = target,
            _ => {}
        }
    }

    // ---- statements ----

    fn block(&mut self, block: &Block, outer: &mut Vec<Fixup>) {
        let id = self.code.labels.len() as u32;
        self.code.labels.push(Vec::new());
        self.open.push(id);
        let mut starts = Vec::with_capacity(block.stmts.len());
        let mut fixups = Vec::new();
        for stmt in &block.stmts {
            let start = self.pc();
            starts.push(start);
            self.next_temp = 0;
            self.stmt(stmt, &mut fixups);
            let end = self.pc();
            if end > start {
                self.code.statements.push((start, end));
            }
        }
        self.open.pop();
        let labels: Vec<(u32, u32)> = block.labels.iter().map(|&(label, idx)| (label, starts[idx])).collect();
        for (at, label, span) in fixups {
            match labels.iter().find(|(l, _)| *l == label) {
                Some(&(_, target)) => self.patch(at, target),
                None => outer.push((at, label, span)),
            }
        }
        self.code.labels[id as usize] = labels;
    }

    fn stmt(&mut self, stmt: &Stmt, fixups: &mut Vec<Fixup>) {
        match &stmt.kind {
            StmtKind::Expr(expr) => match &expr.kind {
                ExprKind::CallGlobal(id, args) => {
                    let check = self.call_arguments(expr, *id, args);
                    self.finish_call(expr, *id, args.len(), None, check);
                }
                _ => {
                    let expr = self.fallback_expr(expr);
                    self.emit(Op::EvalStmt { expr });
                }
            },
            StmtKind::Assign(place, expr) | StmtKind::InitNew(place, expr) => {
                let src = self.expr(expr);
                self.emit(Op::Store { place: *place, src, span: stmt.span });
            }
            StmtKind::If { cond, then_branch, else_branch } => {
                let to_else = self.condition(cond, false);
                self.stmt(then_branch, fixups);
                match else_branch {
                    Some(else_branch) => {
                        let to_end = self.emit(Op::Jump(0));
                        let here = self.pc();
                        self.patch(to_else, here);
                        self.stmt(else_branch, fixups);
                        let end = self.pc();
                        self.patch(to_end, end);
                    }
                    None => {
                        let end = self.pc();
                        self.patch(to_else, end);
                    }
                }
            }
            StmtKind::While { cond, body } => {
                let top = self.pc();
                self.emit(Op::Tick(stmt.span));
                self.next_temp = 0;
                let to_end = self.condition(cond, false);
                self.stmt(body, fixups);
                self.emit(Op::Jump(top));
                let end = self.pc();
                self.patch(to_end, end);
            }
            StmtKind::Repeat { body, cond } => {
                let top = self.pc();
                self.emit(Op::Tick(stmt.span));
                self.block(body, fixups);
                self.next_temp = 0;
                let back = self.condition(cond, false);
                self.patch(back, top);
            }
            StmtKind::Block(block) => self.block(block, fixups),
            StmtKind::Return(value) => match value.as_ref().map(|expr| (expr, &expr.kind)) {
                Some((expr, ExprKind::Binary(op, lhs, rhs))) => {
                    let (a, b) = self.pair(lhs, rhs);
                    self.emit(Op::ReturnBinary { op: *op, a, b, span: expr.span });
                }
                _ => {
                    let value = value.as_ref().map(|expr| self.expr(expr));
                    self.emit(Op::Return(value));
                }
            },
            StmtKind::Branch(label) => {
                self.emit(Op::Tick(stmt.span));
                let at = self.emit(Op::Jump(0));
                fixups.push((at, *label, stmt.span));
            }
            StmtKind::Update { place: Place::Local(slot), op, rhs, span, .. } => {
                self.code.stmts.push(stmt.clone());
                let stmt = self.code.stmts.len() as u32 - 1;
                // The variable is looked at before a computed right side, as the
                // tree-walker does.
                let check = (!is_operand(rhs)).then(|| self.emit(Op::UpdateCheck { slot: *slot, stmt, skip: 0 }));
                let rhs = self.expr(rhs);
                self.emit(Op::UpdateLocal { slot: *slot, op: *op, rhs, span: *span, stmt });
                if let Some(check) = check {
                    let end = self.pc();
                    if let Op::UpdateCheck { skip, .. } = &mut self.code.ops[check] {
                        *skip = end;
                    }
                }
            }
            StmtKind::For { var, first, last, step, body } => {
                // Operands in order, each variable read copied when a later one runs code.
                let later_runs_code = |rest: &[Option<&Expr>]| rest.iter().flatten().any(|e| !is_operand(e));
                let a = self.expr(first);
                let a = self.hold(a, later_runs_code(&[Some(last), step.as_ref()]));
                let b = self.expr(last);
                let b = self.hold(b, later_runs_code(&[step.as_ref()]));
                let c = step.as_ref().map(|step| self.expr(step));
                let spans = [first.span, last.span, step.as_ref().map_or(first.span, |step| step.span)];
                let state = self.next_loop;
                self.next_loop += LOOP_REGISTERS;
                let prep = self.emit(Op::ForPrep {
                    first: a,
                    last: b,
                    step: c,
                    spans,
                    var: *var,
                    state,
                    exit: 0,
                    span: stmt.span,
                });
                let top = self.pc();
                self.next_temp = 0;
                self.stmt(body, fixups);
                self.emit(Op::ForNext { var: *var, state, body: top, span: stmt.span });
                let exit = self.pc();
                if let Op::ForPrep { exit: at, .. } = &mut self.code.ops[prep] {
                    *at = exit;
                }
            }
            StmtKind::Nop => {}
            StmtKind::TopExpr(_)
            | StmtKind::Update { .. }
            | StmtKind::AssignIndex { .. }
            | StmtKind::InitStatic(..)
            | StmtKind::Try { .. }
            | StmtKind::Cobegin { .. } => {
                self.code.stmts.push(stmt.clone());
                self.code.chains.push(self.open.iter().rev().copied().collect());
                let (stmt, chain) = (self.code.stmts.len() as u32 - 1, self.code.chains.len() as u32 - 1);
                self.emit(Op::Exec { stmt, chain });
            }
        }
    }

    /// A jump taken when `cond` is `when`, to be patched with its target.
    fn condition(&mut self, cond: &Expr, when: bool) -> usize {
        match &cond.kind {
            ExprKind::Binary(op, lhs, rhs) => {
                let (a, b) = self.pair(lhs, rhs);
                self.release(&[a, b]);
                let orders = jumping_orders(*op, when);
                self.emit(Op::JumpIfCompare { op: *op, a, b, when, orders, target: 0, span: cond.span })
            }
            _ => {
                let value = self.expr(cond);
                self.release(&[value]);
                self.emit(Op::JumpIf { cond: value, when, target: 0, span: cond.span })
            }
        }
    }

    // ---- expressions ----

    fn expr(&mut self, expr: &Expr) -> Operand {
        match &expr.kind {
            ExprKind::Const(value) => self.constant(value.clone()),
            ExprKind::Local(slot) => Operand::Local(*slot, expr.span),
            ExprKind::Binary(op, lhs, rhs) => {
                let (a, b) = self.pair(lhs, rhs);
                self.release(&[a, b]);
                let dst = self.temp();
                self.emit(Op::Binary { op: *op, dst, a, b, span: expr.span });
                Operand::Temp(dst)
            }
            ExprKind::CallGlobal(id, args) => {
                let check = self.call_arguments(expr, *id, args);
                let dst = self.temp();
                self.finish_call(expr, *id, args.len(), Some(dst), check);
                Operand::Temp(dst)
            }
            _ => {
                let dst = self.temp();
                let expr = self.fallback_expr(expr);
                self.emit(Op::Eval { dst, expr });
                Operand::Temp(dst)
            }
        }
    }

    /// Evaluation order is the tree-walker's, left to right: a variable read as an operand
    /// is copied to a temporary when an operand after it runs code (a call could otherwise
    /// run before the variable's "has no value yet").
    fn hold(&mut self, operand: Operand, later_runs_code: bool) -> Operand {
        match operand {
            Operand::Local(..) if later_runs_code => {
                let dst = self.temp();
                self.emit(Op::Load { dst, src: operand });
                Operand::Temp(dst)
            }
            other => other,
        }
    }

    fn pair(&mut self, lhs: &Expr, rhs: &Expr) -> (Operand, Operand) {
        let a = self.expr(lhs);
        let a = self.hold(a, !is_operand(rhs));
        (a, self.expr(rhs))
    }

    /// A call of the global `id`, up to its arguments: its `CallCheck`, when it needs one
    /// (returned, to be finished), and each argument pushed in its turn, so that a variable
    /// is read where the tree-walker reads it.
    fn call_arguments(&mut self, expr: &Expr, id: GlobalId, args: &[Expr]) -> Call {
        let check = (!(self.checked)(id, args.len())).then(|| {
            let call = self.fallback_expr(expr);
            self.emit(Op::CallCheck { id, n_args: args.len() as u32, call, dst: None, skip: 0, span: expr.span })
        });
        for (idx, arg) in args.iter().enumerate() {
            match &arg.kind {
                ExprKind::Binary(op, lhs, rhs) => {
                    let (a, b) = self.pair(lhs, rhs);
                    self.release(&[a, b]);
                    if idx + 1 == args.len() {
                        // Pushed by the call.
                        return Call { check, last: Some((*op, a, b, arg.span)) };
                    }
                    self.emit(Op::PushBinary { op: *op, a, b, span: arg.span });
                }
                _ => {
                    let operand = self.expr(arg);
                    self.release(&[operand]);
                    self.emit(Op::Push(operand));
                }
            }
        }
        Call { check, last: None }
    }

    /// The `Call` itself, its value to `dst` (or dropped); the `CallCheck` told where it is.
    fn finish_call(&mut self, expr: &Expr, id: GlobalId, n_args: usize, dst: Option<u32>, call: Call) {
        let site = CallSite::new(id, n_args as u32, dst, expr.span);
        match call.last {
            Some((op, a, b, arg_span)) => self.emit(Op::CallBinary { site, op, a, b, arg_span }),
            None => self.emit(Op::Call(site)),
        };
        if let Some(check) = call.check {
            let end = self.pc();
            if let Op::CallCheck { dst: check_dst, skip, .. } = &mut self.code.ops[check] {
                *check_dst = dst;
                *skip = end;
            }
        }
    }
}

/// A call lowered up to its `Call`: its `CallCheck`, if it has one, and its last argument,
/// when that is a binary operation the call computes and pushes itself.
struct Call {
    check: Option<usize>,
    last: Option<(BinOp, Operand, Operand, Span)>,
}

/// Whether an expression is read without running anything (a constant or a local).
fn is_operand(expr: &Expr) -> bool {
    matches!(expr.kind, ExprKind::Const(_) | ExprKind::Local(_))
}
