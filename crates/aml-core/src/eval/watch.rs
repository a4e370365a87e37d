//! Noticing a stop (Ctrl-C, the time limit) inside one long operation: an element-wise
//! operation, `DISPLAY` or `DOT` over a large aggregate runs without passing a statement, so
//! the evaluator's own polling would not see the stop until it ended. While a program runs
//! ([`Interpreter::run`], [`Interpreter::call`]) its stop flag is the one this thread
//! watches; walks over aggregates count their work here, and every [`EVERY`] values look at
//! the flag (an atomic load), so a stop acts within a few milliseconds of work.

use crate::diagnostics::RuntimeError;
use crate::robot::StopFlag;
use std::cell::{Cell, RefCell};

/// Values visited between two looks at the flag.
const EVERY: u64 = 1 << 14;

thread_local! {
    static WATCHED: RefCell<Option<StopFlag>> = const { RefCell::new(None) };
    /// Values visited so far, and whether a stop was seen (then every further look says so
    /// at once, so a walk that cannot fail, a value's text, stops at its next aggregate).
    static WORK: Cell<(u64, bool)> = const { Cell::new((0, false)) };
}

/// While it lives, long operations on this thread look at `flag`; dropped, the flag watched
/// before (a nested run's caller's) is watched again.
pub(crate) struct Watch(Option<StopFlag>);

impl Watch {
    pub(crate) fn new(flag: &StopFlag) -> Watch {
        WORK.with(|work| work.set((work.get().0, false)));
        Watch(WATCHED.with(|watched| watched.replace(Some(flag.clone()))))
    }
}

impl Drop for Watch {
    fn drop(&mut self) {
        let previous = self.0.take();
        WATCHED.with(|watched| *watched.borrow_mut() = previous);
    }
}

/// Counts `values` visited; the stop's error when one was asked for (looked at whenever the
/// count passes a multiple of [`EVERY`]).
pub(crate) fn work(values: u64) -> Result<(), RuntimeError> {
    let (before, seen) = WORK.with(|work| {
        let (before, seen) = work.get();
        work.set((before.wrapping_add(values), seen));
        (before, seen)
    });
    if before / EVERY == before.wrapping_add(values) / EVERY && !seen {
        return Ok(());
    }
    check()
}

/// The stop's error, if one was asked for now.
pub(crate) fn check() -> Result<(), RuntimeError> {
    WATCHED.with(|watched| match &*watched.borrow() {
        Some(flag) if flag.is_set() => {
            WORK.with(|work| work.set((work.get().0, true)));
            Err(flag.error())
        }
        _ => Ok(()),
    })
}
