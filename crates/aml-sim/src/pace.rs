//! Pacing: simulated time run at a chosen rate of real time (1: real time), by an observer
//! that sleeps at the end of a tick that is ahead of the clock. It changes only when things
//! happen on the wall clock, never what happens: the run is the same at every pace.
//!
//! The pacer measures from where it last caught up: when the run falls behind by more than
//! [`SLACK`] (the REPL waiting at its prompt, a simulation slower than the pace asked), it
//! starts measuring afresh from the tick at hand instead of rushing to catch up.

use crate::observe::{SimEvent, SimObserver, SimState};
use std::time::{Duration, Instant};

/// How far behind the clock a run may fall before the pacer starts afresh.
const SLACK: Duration = Duration::from_millis(100);

/// Sleeps only once at least this far ahead (fewer, longer sleeps than one a tick).
const MIN_SLEEP: Duration = Duration::from_millis(2);

/// A pace: how many simulated seconds a second of real time runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pace(f64);

impl Pace {
    /// The fastest pace that is still paced (`1e6`: a microsecond a second).
    pub const MAX_RATE: f64 = 1e6;

    /// `rate` times real time; `None` unless 0 < rate <= [`Pace::MAX_RATE`].
    pub fn new(rate: f64) -> Option<Pace> {
        (rate.is_finite() && rate > 0.0 && rate <= Pace::MAX_RATE).then_some(Pace(rate))
    }

    /// Reads `max` (no pacing: `None` inside) or a rate such as `1` or `0.5`.
    pub fn parse(text: &str) -> Result<Option<Pace>, String> {
        if text.eq_ignore_ascii_case("max") {
            return Ok(None);
        }
        text.trim().parse::<f64>().ok().and_then(Pace::new).map(Some).ok_or_else(|| {
            format!("a pace is a rate of real time above 0 and up to 1e6 (1 is real time) or max, not '{text}'")
        })
    }

    /// The rate.
    pub fn rate(self) -> f64 {
        self.0
    }
}

/// The observer that paces a simulation.
#[derive(Debug)]
pub struct Pacer {
    pace: Pace,
    dt_s: f64,
    /// The wall time and the tick it was measured from.
    origin: Option<(Instant, u64)>,
}

impl Pacer {
    /// Paces a simulation of control period `dt_s` at `pace`.
    pub fn new(pace: Pace, dt_s: f64) -> Pacer {
        Pacer { pace, dt_s, origin: None }
    }
}

impl SimObserver for Pacer {
    fn tick(&mut self, state: &SimState<'_>) {
        let now = Instant::now();
        let (wall, tick) = match self.origin {
            Some((wall, tick)) if state.ticks >= tick => (wall, tick),
            _ => {
                self.origin = Some((now, state.ticks));
                return;
            }
        };
        let due = wall + Duration::from_secs_f64((state.ticks - tick) as f64 * self.dt_s / self.pace.0);
        if due > now {
            let ahead = due - now;
            if ahead >= MIN_SLEEP {
                std::thread::sleep(ahead);
            }
        } else if now - due > SLACK {
            self.origin = Some((now, state.ticks));
        }
    }

    fn event(&mut self, _: &SimState<'_>, event: &SimEvent<'_>) {
        if matches!(event, SimEvent::Restarted) {
            self.origin = None;
        }
    }
}
