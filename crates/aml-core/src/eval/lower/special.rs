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
        &Op::JumpIfCompare { a, b: Operand::Int(imm), orders, target, .. } => {
            match (register(&a), IntArc::of(orders, imm)) {
                (Some(register), Some(arc)) => Some(Op::JumpCompareRI { register, arc, target, general }),
                _ => None,
            }
        }
        &Op::JumpIfCompare { a, b, orders, target, .. } if orders != 0 => match (register(&a), register(&b)) {
            (Some(a), Some(b)) => Some(Op::JumpCompareRR { a, b, orders, target, general }),
            _ => None,
        },
        &Op::CallBinary { ref site, op, a, b: Operand::Int(imm), .. } => match (ImmArith::of(op, imm), register(&a)) {
            (Some((op, imm)), Some(register)) => {
                let site = CallSite::new(site.id, site.n_args, site.dst(), site.span);
                Some(Op::CallRI { site, op, register, imm, general })
            }
            _ => None,
        },
        Op::Return(Some(value)) => register(value).map(|register| Op::ReturnR { register, general }),
        &Op::ReturnBinary { op, a, b: Operand::Int(imm), .. } => match (ImmArith::of(op, imm), register(&a)) {
            (Some((op, imm)), Some(register)) => Some(Op::ReturnRI { op, register, imm, general }),
            _ => None,
        },
        &Op::ReturnBinary { op, a, b, .. } => match (IntArith::of(op), register(&a), register(&b)) {
            (Some(op), Some(a), Some(b)) => Some(Op::ReturnRR { op, a, b, general }),
            _ => None,
        },
        &Op::UpdateLocal { slot, op, rhs: Operand::Int(imm), .. } => {
            ImmArith::of(op, imm).map(|(op, imm)| Op::UpdateLocalRI { slot, op, imm, general })
        }
        &Op::UpdateLocal { slot, op, rhs, .. } => match (IntArith::of(op), register(&rhs)) {
            (Some(op), Some(rhs)) => Some(Op::UpdateLocalRR { slot, op, rhs, general }),
            _ => None,
        },
        &Op::Binary { op, dst, a, b: Operand::Int(imm), .. } => match (ImmArith::of(op, imm), register(&a)) {
            (Some((op, imm)), Some(register)) => Some(Op::BinaryRI { op, dst, register, imm, general }),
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
            | Op::BinaryRI { general, .. }
            | Op::UpdateLocalRR { general, .. }
            | Op::UpdateLocalRI { general, .. } => **general = original,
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
            && let Op::JumpCompareRI { register, arc, target, general } =
                std::mem::replace(&mut ops[at - 1], Op::Jump(0))
        {
            ops[at - 1] = Op::ReturnIfRI { register, arc, target, value, general };
        }
    }
}

/// `JumpIfCompare::orders`' bits: the orders of `x` and `y` for which `x op y` jumps.
pub(super) const LESS: u8 = 1;
pub(super) const EQUAL: u8 = 2;
pub(super) const GREATER: u8 = 4;

/// The integers a comparison with a constant jumps for, as one arc of the integers taken
/// round modulo 2^64: `x` is one when `x - lo` (wrapping, unsigned) is at most `width`. Every
/// comparison's set is one (`N NE 3`'s is the arc from 4 round to 2), so the loop decides a
/// jump with a subtraction and a comparison, whatever the operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct IntArc {
    lo: i64,
    width: u64,
}

impl IntArc {
    /// The integers `x` whose order against `imm` is one of `orders` (bit `o + 1` for the
    /// order `o`, as `JumpIfCompare::orders`); none for an empty set (`N LT` the least
    /// integer), which no arc is.
    pub(super) fn of(orders: u8, imm: i64) -> Option<IntArc> {
        let (lo, hi) = match orders {
            LESS => (i64::MIN, imm.checked_sub(1)?),
            x if x == LESS | EQUAL => (i64::MIN, imm),
            EQUAL => (imm, imm),
            x if x == EQUAL | GREATER => (imm, i64::MAX),
            GREATER => (imm.checked_add(1)?, i64::MAX),
            x if x == LESS | GREATER => (imm.wrapping_add(1), imm.wrapping_sub(1)),
            x if x == LESS | EQUAL | GREATER => (i64::MIN, i64::MAX),
            _ => return None,
        };
        Some(IntArc { lo, width: hi.wrapping_sub(lo) as u64 })
    }

    #[inline(always)]
    pub(crate) fn holds(self, x: i64) -> bool {
        (x.wrapping_sub(self.lo) as u64) <= self.width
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

/// An integer operation of a register and a constant, computed in line: a subtraction is
/// the addition of the negated constant (the same result and the same overflows), so
/// the loop tells two operations apart, not three.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ImmArith {
    Add,
    Mul,
}

impl ImmArith {
    /// `x op imm` as `x op' imm'` (none for an operation not in line, and for `x - imm`
    /// whose negated constant overflows).
    fn of(op: BinOp, imm: i64) -> Option<(ImmArith, i64)> {
        match op {
            BinOp::Add => Some((ImmArith::Add, imm)),
            BinOp::Sub => Some((ImmArith::Add, imm.checked_neg()?)),
            BinOp::Mul => Some((ImmArith::Mul, imm)),
            _ => None,
        }
    }

    /// `x op imm`, unless it overflows (as `IntArith::apply`).
    #[inline(always)]
    pub(crate) fn apply(self, x: i64, imm: i64) -> Option<i64> {
        match self {
            ImmArith::Add => x.checked_add(imm),
            ImmArith::Mul => x.checked_mul(imm),
        }
    }
}

/// An integer operation of two registers the loop's specialised forms compute in line.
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

#[cfg(test)]
mod tests {
    use super::{EQUAL, GREATER, IntArc, LESS};

    /// An arc holds exactly the integers whose order against the constant is one of the
    /// orders, for every set of orders and at the ends of the integers, where `x - lo`
    /// wraps.
    #[test]
    fn an_arc_holds_the_integers_a_comparison_jumps_for() {
        let edges =
            [i64::MIN, i64::MIN + 1, i64::MIN + 2, -3, -2, -1, 0, 1, 2, 3, i64::MAX - 2, i64::MAX - 1, i64::MAX];
        for orders in 0..8u8 {
            for imm in edges {
                let arc = IntArc::of(orders, imm);
                let jumps = |x: i64| orders & (1 << (x.cmp(&imm) as i8 + 1)) != 0;
                match arc {
                    Some(arc) => {
                        for x in edges.into_iter().chain(edges.map(|e| e.wrapping_add(imm))) {
                            assert_eq!(arc.holds(x), jumps(x), "orders {orders:03b}, imm {imm}, x {x}");
                        }
                    }
                    // Only a set no integer is in has no arc.
                    None => assert!(edges.iter().all(|&x| !jumps(x)), "orders {orders:03b}, imm {imm}"),
                }
            }
        }
        assert_eq!(IntArc::of(LESS, i64::MIN), None);
        assert_eq!(IntArc::of(GREATER, i64::MAX), None);
        assert_eq!(IntArc::of(0, 0), None);
        assert!(IntArc::of(LESS | EQUAL | GREATER, 5).is_some_and(|arc| arc.holds(i64::MIN) && arc.holds(i64::MAX)));
        assert!(IntArc::of(LESS | GREATER, 5).is_some_and(|arc| !arc.holds(5) && arc.holds(4) && arc.holds(6)));
        assert!(IntArc::of(EQUAL, 5).is_some_and(|arc| arc.holds(5) && !arc.holds(4)));
    }
}
