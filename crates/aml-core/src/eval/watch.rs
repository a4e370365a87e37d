//! Noticing a stop (Ctrl-C, the time limit, the step budget) inside one long operation: an
//! element-wise operation, `DISPLAY` or `DOT` over a large aggregate runs without passing a
//! statement, so the evaluator's own polling would not see the stop until it ended. While a
//! program runs ([`Interpreter::run`], [`Interpreter::call`]) its stop flag and step budget
//! are the ones this thread watches; walks over aggregates count their work here, and every
//! [`EVERY`] values look at the flag (an atomic load) and take one step of the budget, so a
//! stop acts within a few milliseconds of work.

use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::robot::StopFlag;
use std::cell::{Cell, RefCell};

/// Values visited between two looks at the flag: one step of the step budget.
const EVERY: u64 = 1 << 14;

/// What this thread watches while a program runs.
struct Watched {
    flag: StopFlag,
    /// Steps of [`crate::eval::Limits::max_steps`] left for walks (`None`: no budget), and
    /// the budget.
    steps: Option<(u64, u64)>,
    /// The budget was spent: every further look says so.
    spent: bool,
}

thread_local! {
    static WATCHED: RefCell<Option<Watched>> = const { RefCell::new(None) };
    /// Values visited so far, and whether a stop was seen (then every further look says so
    /// at once, so a walk that cannot fail, a value's text, stops at its next aggregate).
    static WORK: Cell<(u64, bool)> = const { Cell::new((0, false)) };
}

/// While it lives, long operations on this thread look at `flag` and spend `max_steps`;
/// dropped, what was watched before (a nested run's caller's) is watched again.
pub(crate) struct Watch(Option<Watched>);

impl Watch {
    pub(crate) fn new(flag: &StopFlag, max_steps: Option<u64>) -> Watch {
        WORK.with(|work| work.set((work.get().0, false)));
        let watched = Watched { flag: flag.clone(), steps: max_steps.map(|max| (max, max)), spent: false };
        Watch(WATCHED.with(|w| w.replace(Some(watched))))
    }
}

impl Drop for Watch {
    fn drop(&mut self) {
        let previous = self.0.take();
        WATCHED.with(|watched| *watched.borrow_mut() = previous);
    }
}

/// Counts `values` visited; the stop's error when one was asked for or the step budget is
/// spent (looked at whenever the count passes a multiple of [`EVERY`], a step each time).
pub(crate) fn work(values: u64) -> Result<(), RuntimeError> {
    let (before, seen) = WORK.with(|work| {
        let (before, seen) = work.get();
        work.set((before.wrapping_add(values), seen));
        (before, seen)
    });
    let steps = before.wrapping_add(values) / EVERY - before / EVERY;
    if steps == 0 && !seen {
        return Ok(());
    }
    spend(steps)?;
    check()
}

/// Takes `steps` from the step budget; once it is spent, every look says so.
fn spend(steps: u64) -> Result<(), RuntimeError> {
    WATCHED.with(|watched| {
        let mut watched = watched.borrow_mut();
        let Some(w) = watched.as_mut() else { return Ok(()) };
        let Some((left, _)) = w.steps.as_mut() else { return Ok(()) };
        if steps > *left {
            *left = 0;
            w.spent = true;
            WORK.with(|work| work.set((work.get().0, true)));
        } else {
            *left -= steps;
        }
        Ok(())
    })
}

/// The stop's error, if one was asked for now, or the step budget's once it is spent.
pub(crate) fn check() -> Result<(), RuntimeError> {
    WATCHED.with(|watched| match &*watched.borrow() {
        Some(w) if w.flag.is_set() => {
            WORK.with(|work| work.set((work.get().0, true)));
            Err(w.flag.error())
        }
        Some(Watched { spent: true, steps: Some((_, max)), .. }) => {
            let message = format!("the program ran more than {max} steps (an operation walked {EVERY} values a step)");
            Err(RuntimeError::new(ErrorKind::StepLimit, message))
        }
        _ => Ok(()),
    })
}
