//! The forms lowering rewrites operations into after it lowers a body (`specialize`, for
//! operands that are a register and an integer constant or two registers, and
//! `fuse_returns`), and what a call operation carries for the loop (`CallSite`, with the
//! definition it last found in its `CallCache`).

use super::{Op, Operand};
use crate::eval::ir::GlobalId;
use crate::source::Span;
use crate::syntax::ast::BinOp;
use std::sync::atomic::{AtomicU64, Ordering};

/// Rewrites an operation whose operands have a common shape (a register and an integer
/// constant, two registers) into a form the loop runs with fewer tests, keeping the general
/// one for when they do not hold integers.
pub(super) fn specialize(op: &mut Op) {
    let register = |operand: &Operand| match *operand {
        Operand::Local(register, _) | Operand::Temp(register) => Some(register),
        _ => None,
    };
    let general = Box::new(Op::Jump(0));
    let special = match &*op {
        &Op::JumpIfCompare { a, b: Operand::Int(imm), orders, target, .. } if orders != 0 => {
            register(&a).map(|register| Op::JumpCompareRI { register, imm, orders, target, general })
        }
        &Op::JumpIfCompare { a, b, orders, target, .. } if orders != 0 => match (register(&a), register(&b)) {
            (Some(a), Some(b)) => Some(Op::JumpCompareRR { a, b, orders, target, general }),
            _ => None,
        },
        &Op::CallBinary { ref site, op, a, b: Operand::Int(imm), .. } => match (IntArith::of(op), register(&a)) {
            (Some(op), Some(register)) => {
                let site = CallSite::new(site.id, site.n_args, site.dst(), site.span);
                Some(Op::CallRI { site, op, register, imm, general })
            }
            _ => None,
        },
        Op::Return(Some(value)) => register(value).map(|register| Op::ReturnR { register, general }),
        &Op::ReturnBinary { op, a, b: Operand::Int(imm), .. } => match (IntArith::of(op), register(&a)) {
            (Some(op), Some(register)) => Some(Op::ReturnRI { op, register, imm, general }),
            _ => None,
        },
        &Op::ReturnBinary { op, a, b, .. } => match (IntArith::of(op), register(&a), register(&b)) {
            (Some(op), Some(a), Some(b)) => Some(Op::ReturnRR { op, a, b, general }),
            _ => None,
        },
        &Op::Binary { op, dst, a, b: Operand::Int(imm), .. } => match (IntArith::of(op), register(&a)) {
            (Some(op), Some(register)) => Some(Op::BinaryRI { op, dst, register, imm, general }),
            _ => None,
        },
        _ => None,
    };
    if let Some(mut special) = special {
        let original = std::mem::replace(op, Op::Jump(0));
        match &mut special {
            Op::JumpCompareRI { general, .. }
            | Op::JumpCompareRR { general, .. }
            | Op::CallRI { general, .. }
            | Op::ReturnR { general, .. }
            | Op::ReturnRR { general, .. }
            | Op::ReturnRI { general, .. }
            | Op::BinaryRI { general, .. } => **general = original,
            _ => {}
        }
        *op = special;
    }
}

/// Fuses each `JumpCompareRI` that falls through to a `ReturnR` into a `ReturnIfRI` (the
/// `ReturnR` stays, for jumps to it and for values other than integers).
pub(super) fn fuse_returns(ops: &mut [Op]) {
    for at in 1..ops.len() {
        if let (Op::JumpCompareRI { .. }, &Op::ReturnR { register: value, .. }) = (&ops[at - 1], &ops[at])
            && let Op::JumpCompareRI { register, imm, orders, target, general } =
                std::mem::replace(&mut ops[at - 1], Op::Jump(0))
        {
            ops[at - 1] = Op::ReturnIfRI { register, imm, orders, target, value, general };
        }
    }
}

/// What a call operation calls: the global `id`, with the `n_args` arguments on top of the
/// value stack, its value to register `dst` (an error if it returns none; `NO_DST`: the value
/// is dropped), and what the call last found (`cache`). The loop is handed the whole of it
/// by reference.
#[derive(Debug)]
pub(crate) struct CallSite {
    pub(crate) id: GlobalId,
    pub(crate) n_args: u32,
    pub(crate) dst: u32,
    pub(crate) span: Span,
    pub(crate) cache: CallCache,
}

/// `CallSite::dst` of a call whose value is dropped.
pub(crate) const NO_DST: u32 = u32::MAX;

impl CallSite {
    pub(super) fn new(id: GlobalId, n_args: u32, dst: Option<u32>, span: Span) -> CallSite {
        CallSite { id, n_args, dst: dst.unwrap_or(NO_DST), span, cache: CallCache::default() }
    }

    /// The register for the value, if the call keeps it.
    pub(crate) fn dst(&self) -> Option<u32> {
        (self.dst != NO_DST).then_some(self.dst)
    }
}

/// What a call operation found its global bound to when it last ran: a user subroutine's
/// definition that takes its arguments, while the interpreter's bindings were those of
/// `Interpreter::generation` (a number no other bindings of any interpreter have had), so
/// the call needs no look at the global or the arity while they stay so. Atomic (relaxed:
/// a plain load and store) so that code stays shareable between threads.
#[derive(Debug, Default)]
pub(crate) struct CallCache(AtomicU64);

/// The bits of `CallCache` that hold the definition; the generation is above them.
const CACHED_DEF_BITS: u32 = 24;

impl CallCache {
    /// The definition the call found, if the bindings are still those of `generation`.
    #[inline(always)]
    pub(crate) fn get(&self, generation: u64) -> Option<u32> {
        let cached = self.0.load(Ordering::Relaxed);
        (cached >> CACHED_DEF_BITS == generation).then_some((cached & ((1 << CACHED_DEF_BITS) - 1)) as u32)
    }

    /// Notes that the call found definition `def` under the bindings of `generation`
    /// (nothing noted for a definition or generation too large to hold).
    pub(crate) fn set(&self, generation: u64, def: u32) {
        if def < 1 << CACHED_DEF_BITS && generation < 1 << (64 - CACHED_DEF_BITS) {
            self.0.store(generation << CACHED_DEF_BITS | u64::from(def), Ordering::Relaxed);
        }
    }
}

/// An integer operation the loop's specialised forms compute in line.
#[derive(Clone, Copy, Debug)]
pub(crate) enum IntArith {
    Add,
    Sub,
    Mul,
}

impl IntArith {
    fn of(op: BinOp) -> Option<IntArith> {
        match op {
            BinOp::Add => Some(IntArith::Add),
            BinOp::Sub => Some(IntArith::Sub),
            BinOp::Mul => Some(IntArith::Mul),
            _ => None,
        }
    }

    /// `x op y`, unless it overflows (then the general form decides, as AML's arithmetic
    /// does).
    #[inline(always)]
    pub(crate) fn apply(self, x: i64, y: i64) -> Option<i64> {
        match self {
            IntArith::Add => x.checked_add(y),
            IntArith::Sub => x.checked_sub(y),
            IntArith::Mul => x.checked_mul(y),
        }
    }
}
