//! `COBEGIN ... COEND`: branches that run at once in simulated time, and the events
//! (`EVENT`, `SIGNAL`, `WAIT`) they synchronise on.
//!
//! Each branch runs on a thread of its own, in an interpreter of its own (its value stack,
//! frames and depth), but only one runs at any moment: the one holding the baton, the
//! program's shared state ([`Shared`]: globals, statics, definitions, the robot, the output,
//! the observer, the events and the slots of the frame `COBEGIN` runs in), which is moved
//! into whichever interpreter runs. A branch runs until it must wait for simulated time (a
//! move, `DELAY`, a `WAIT` on an event not yet signalled) and then hands the baton back to
//! the coordinator (the interpreter that ran `COBEGIN`) with what it waits for. The
//! coordinator runs every branch that can go on, in program order, until none can; then it
//! advances the robot one tick, every branch's move with it ([`Robot::advance`]); and so on
//! until every branch has ended. Scheduling depends only on the program and the simulation,
//! so a concurrent program is as deterministic as a sequential one; the threads are only
//! there to keep each branch's native stack (a branch may be deep in calls when it waits).
//!
//! A branch's statements take no simulated time: only its moves, `DELAY` and `WAIT` do.
//! Two running moves never command the same joint (a conflict is the later move's `'ROBOT'`
//! error). The first error of a branch stops the others (their moves at their deceleration
//! limit) and leaves `COEND`; when every branch left waits on an event no branch can
//! signal, that is a `'DEADLOCK'` error. Ctrl-C stops every branch.

use super::exec::{Exc, Flow, R};
use super::ir::Block;
use super::{Interpreter, Output};
use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::robot::{MoveOutcome, MoveRequest, Robot, RobotFault, Started};
use crate::source::Span;
use crate::value::Value;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

/// The native stack of a branch's thread (what the main thread of a process has).
const BRANCH_STACK_BYTES: usize = 8 << 20;

/// What a branch waits for when it hands the baton back.
#[derive(Debug)]
pub(crate) enum Wait {
    /// A validated move, to run beside the other branches' moves.
    Move(Box<MoveRequest>),
    /// Simulated seconds to let pass.
    Delay(f64),
    /// A signal of the event, or at most `timeout` seconds.
    Event { name: Arc<str>, timeout: Option<f64> },
}

/// What a branch is told when it gets the baton back.
#[derive(Debug)]
pub(crate) enum Reply {
    /// Start the branch.
    Go,
    /// The move it waited for has ended.
    Moved(Result<MoveOutcome, RobotFault>),
    /// The delay is over.
    Delayed,
    /// The event was signalled (`true`) or the time ran out.
    Waited(bool),
    /// The run is being stopped (Ctrl-C, the time limit): raise the stop flag's error.
    Stopped,
    /// Another branch failed: end without running anything more.
    Abandon,
    /// The request was refused (a joint another branch's move is moving).
    Refused(RuntimeError),
}

/// What a branch hands back with the baton.
enum Ask {
    Wait(Wait),
    Done(R<()>),
}

/// The program's state every branch shares, moved into whichever interpreter runs.
#[derive(Default)]
pub(crate) struct Shared {
    globals: Vec<super::Global>,
    global_index: std::collections::HashMap<Arc<str>, super::ir::GlobalId>,
    statics: Vec<Option<Value>>,
    sources: crate::source::SourceMap,
    robot: Option<Box<dyn Robot>>,
    output: Option<Box<dyn Output>>,
    steps: u64,
    speed: f64,
    defs: Arc<Vec<Arc<super::UserSubr>>>,
    surveyed: super::compile::Surveyed,
    observer: Option<Box<dyn super::Observer>>,
    results: Vec<(String, Value)>,
    events: Vec<(Arc<str>, u64)>,
    /// The slots of the frame `COBEGIN` runs in.
    slots: Vec<Option<Value>>,
}

/// Who holds the baton, and what was handed over with it.
struct Baton {
    /// `None`: the coordinator; `Some(i)`: branch `i`.
    turn: Option<usize>,
    shared: Option<Shared>,
    asks: Vec<Option<Ask>>,
    replies: Vec<Option<Reply>>,
}

type Schedule = Arc<(Mutex<Baton>, Condvar)>;

fn lock(schedule: &Schedule) -> MutexGuard<'_, Baton> {
    // Poisoned only by a panic in a branch, which the coordinator then reports.
    schedule.0.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A branch's end of the baton.
#[derive(Clone)]
pub(crate) struct BranchLink {
    schedule: Schedule,
    index: usize,
    /// How many slots of the `COBEGIN`'s frame the branch shares (at the bottom of its stack).
    slots: usize,
}

impl BranchLink {
    /// Hands the baton (and `ask`) to the coordinator.
    fn hand_back(&self, shared: Shared, ask: Ask) {
        let mut baton = lock(&self.schedule);
        baton.shared = Some(shared);
        baton.asks[self.index] = Some(ask);
        baton.turn = None;
        self.schedule.1.notify_all();
    }

    /// Waits for the baton to come back to this branch.
    fn wait_turn(&self) -> (Shared, Reply) {
        let mut baton = lock(&self.schedule);
        loop {
            if baton.turn == Some(self.index)
                && let Some(shared) = baton.shared.take()
            {
                let reply = baton.replies[self.index].take().unwrap_or(Reply::Abandon);
                return (shared, reply);
            }
            baton = self.schedule.1.wait(baton).unwrap_or_else(|poisoned| poisoned.into_inner());
        }
    }
}

/// Where a branch stands, for the coordinator.
enum State {
    /// It can run, and is told this when it does.
    Ready(Reply),
    /// Its move, by the robot's number, and the joints it commands.
    Moving(usize, Vec<usize>),
    /// Until this tick.
    Sleeping(u64),
    /// On this event, until this tick at most.
    Waiting(Arc<str>, Option<u64>),
    Done,
}

impl Interpreter {
    /// The shared state, moved out (`slots` of the frame from `base` with it).
    fn take_shared(&mut self, base: usize, slots: usize) -> Shared {
        Shared {
            globals: std::mem::take(&mut self.globals),
            global_index: std::mem::take(&mut self.global_index),
            statics: std::mem::take(&mut self.statics),
            sources: std::mem::take(&mut self.sources),
            robot: self.robot.take(),
            output: Some(std::mem::replace(&mut self.output, Box::new(super::DiscardOutput))),
            steps: self.steps,
            speed: self.speed,
            defs: std::mem::take(&mut self.defs),
            surveyed: std::mem::take(&mut self.surveyed),
            observer: self.observer.take(),
            results: std::mem::take(&mut self.results),
            events: std::mem::take(&mut self.events),
            slots: self.stack[base..base + slots].iter_mut().map(Option::take).collect(),
        }
    }

    /// The shared state, moved in (its slots to the frame from `base`).
    fn put_shared(&mut self, shared: Shared, base: usize) {
        self.globals = shared.globals;
        self.global_index = shared.global_index;
        self.statics = shared.statics;
        self.sources = shared.sources;
        self.robot = shared.robot;
        if let Some(output) = shared.output {
            self.output = output;
        }
        self.steps = shared.steps;
        self.speed = shared.speed;
        self.defs = shared.defs;
        self.surveyed = shared.surveyed;
        self.observer = shared.observer;
        // Bindings (and an observer) from elsewhere: what calls found no longer holds.
        self.generation = super::next_generation();
        self.results = shared.results;
        self.events = shared.events;
        for (slot, value) in self.stack[base..].iter_mut().zip(shared.slots) {
            *slot = value;
        }
    }

    /// The interpreter branch `index` runs in: its own stack (the shared slots at its
    /// bottom), frames as the coordinator's, no error hook (a branch's error leaves
    /// `COEND`, where the hook is offered it).
    fn fork(&self, index: usize, link: BranchLink) -> Interpreter {
        let mut child = Interpreter::blank();
        child.stack = vec![None; link.slots];
        child.file = self.file;
        child.depth = self.depth;
        child.frames = self.frames.clone();
        if let Some(frame) = child.frames.last_mut()
            && frame.base == self.base
        {
            frame.base = 0;
        }
        child.stop = self.stop.clone();
        child.limits = self.limits.clone();
        child.register_code = self.register_code;
        child.call_span = self.call_span;
        child.branch = index as u32 + 1;
        child.link = Some(link);
        child
    }

    /// Runs `COBEGIN`'s branches to their ends (the frame's first `slots` slots theirs).
    pub(super) fn exec_cobegin(&mut self, branches: &[(Block, Span)], slots: u32, span: Span) -> R<Flow> {
        if self.link.is_some() {
            return Err(self.fail(span, ErrorKind::Robot, "COBEGIN cannot run inside a COBEGIN branch"));
        }
        if branches.is_empty() {
            return Ok(Flow::Next);
        }
        let slots = (slots as usize).min(self.stack.len().saturating_sub(self.base));
        let n = branches.len();
        let schedule: Schedule = Arc::new((
            Mutex::new(Baton {
                turn: None,
                shared: None,
                asks: (0..n).map(|_| None).collect(),
                replies: (0..n).map(|_| None).collect(),
            }),
            Condvar::new(),
        ));
        std::thread::scope(|scope| {
            let mut states: Vec<State> = Vec::with_capacity(n);
            let mut failed: Option<Box<Exc>> = None;
            for (index, (block, _)) in branches.iter().enumerate() {
                let link = BranchLink { schedule: schedule.clone(), index, slots };
                let child = self.fork(index, link.clone());
                let spawned = std::thread::Builder::new()
                    .name(format!("aml-branch-{}", index + 1))
                    .stack_size(BRANCH_STACK_BYTES)
                    .spawn_scoped(scope, move || run_branch(child, block, link));
                match spawned {
                    Ok(_) => states.push(State::Ready(Reply::Go)),
                    Err(error) => {
                        let message = format!("could not start branch {} of COBEGIN: {error}", index + 1);
                        failed = Some(self.fail(span, ErrorKind::Robot, message));
                        break;
                    }
                }
            }
            if failed.is_some() {
                // The branches started end at once.
                for state in &mut states {
                    *state = State::Ready(Reply::Abandon);
                }
            }
            self.coordinate(&schedule, &mut states, failed, branches, slots, span)
        })
    }

    /// The coordinator's loop: every branch that can run runs (in program order) until none
    /// can, then one tick passes; until every branch has ended.
    fn coordinate(
        &mut self,
        schedule: &Schedule,
        states: &mut [State],
        mut failed: Option<Box<Exc>>,
        branches: &[(Block, Span)],
        slots: usize,
        span: Span,
    ) -> R<Flow> {
        let base = self.base;
        let mut tick: u64 = 0;
        let dt = self.robot.as_deref().map_or(0.001, Robot::tick_seconds);
        loop {
            // Every branch that can go on, in program order, until none can.
            while let Some(index) = states.iter().position(|s| matches!(s, State::Ready(_))) {
                let State::Ready(reply) = std::mem::replace(&mut states[index], State::Done) else { continue };
                let shared = self.take_shared(base, slots);
                let ask = {
                    let mut baton = lock(schedule);
                    baton.shared = Some(shared);
                    baton.replies[index] = Some(reply);
                    baton.turn = Some(index);
                    schedule.1.notify_all();
                    while baton.turn.is_some() {
                        baton = schedule.1.wait(baton).unwrap_or_else(|poisoned| poisoned.into_inner());
                    }
                    let shared = baton.shared.take().unwrap_or_default();
                    let ask = baton.asks[index].take();
                    drop(baton);
                    self.put_shared(shared, base);
                    ask
                };
                states[index] = match ask {
                    Some(Ask::Done(Ok(()))) => State::Done,
                    Some(Ask::Done(Err(exc))) => {
                        if failed.is_none() {
                            failed = Some(exc);
                            self.abandon(states);
                        }
                        State::Done
                    }
                    Some(Ask::Wait(_)) if failed.is_some() => State::Ready(Reply::Abandon),
                    Some(Ask::Wait(wait)) => self.accept(states, index, wait, tick, dt, branches),
                    // The branch's thread ended without a word: it panicked.
                    None => {
                        if failed.is_none() {
                            let message = format!("branch {} of COBEGIN failed inside the interpreter", index + 1);
                            failed = Some(self.fail(branches[index].1, ErrorKind::Robot, message));
                            self.abandon(states);
                        }
                        State::Done
                    }
                };
                self.wake_waiters(states);
            }
            if states.iter().all(|s| matches!(s, State::Done)) {
                break;
            }
            let passes = states.iter().any(|s| matches!(s, State::Moving(..) | State::Sleeping(_)))
                || states.iter().any(|s| matches!(s, State::Waiting(_, Some(_))));
            if !passes {
                // Every branch left waits for a signal no branch can give.
                let waits: Vec<String> = states
                    .iter()
                    .enumerate()
                    .filter_map(|(i, s)| match s {
                        State::Waiting(name, _) => {
                            Some(format!("branch {} (line {}) waits for '{name}'", i + 1, self.line_of(branches[i].1)))
                        }
                        _ => None,
                    })
                    .collect();
                let message = format!("{}, and no branch is left to signal", waits.join(", "));
                failed = Some(self.fail(span, ErrorKind::Deadlock, message));
                self.abandon(states);
                continue;
            }
            let stop = self.stop.clone();
            if !states.iter().any(|s| matches!(s, State::Moving(..))) {
                // Nothing moves: time passes at once up to the first branch's deadline, as
                // the robot lets it (ticks of the arm holding still, like `DELAY`'s).
                let next = states
                    .iter()
                    .filter_map(|s| match s {
                        State::Sleeping(until) | State::Waiting(_, Some(until)) => Some(*until),
                        _ => None,
                    })
                    .min()
                    .unwrap_or(tick + 1)
                    .max(tick + 1);
                let passed = match self.robot.as_deref_mut() {
                    Some(robot) => robot.delay((next - tick) as f64 * dt, &stop),
                    None => Ok(()),
                };
                tick = next;
                if let Err(fault) = passed
                    && fault != RobotFault::Stopped
                    && failed.is_none()
                {
                    failed = Some(fault.into_runtime_error(&stop).at(self.location(span)).into());
                    self.abandon(states);
                }
                self.wake_expired(states, tick, &stop);
                continue;
            }
            // One tick of every branch's move.
            let ended = match self.robot.as_deref_mut() {
                Some(robot) => robot.advance(&stop),
                None => Vec::new(),
            };
            tick += 1;
            for (id, outcome) in ended {
                if let Some(state) = states.iter_mut().find(|s| matches!(s, State::Moving(m, _) if *m == id)) {
                    *state = State::Ready(if failed.is_some() { Reply::Abandon } else { Reply::Moved(outcome) });
                }
            }
            self.wake_expired(states, tick, &stop);
        }
        match failed {
            Some(exc) => Err(exc),
            None => Ok(Flow::Next),
        }
    }

    /// What the coordinator does with a branch's wait: its new state.
    fn accept(
        &mut self,
        states: &[State],
        index: usize,
        wait: Wait,
        tick: u64,
        dt: f64,
        branches: &[(Block, Span)],
    ) -> State {
        let ticks = |seconds: f64| (seconds / dt).round().max(0.0) as u64;
        match wait {
            Wait::Move(request) => {
                for (other, state) in states.iter().enumerate() {
                    if let State::Moving(_, joints) = state
                        && let Some(&joint) = request.joints.iter().find(|j| joints.contains(j))
                    {
                        let name = self.robot.as_deref().map_or(String::new(), |r| r.info().joints[joint].name.clone());
                        let message = format!(
                            "branch {} (line {}) moves joint {} ({name}), which branch {} (line {}) is moving: branches of COBEGIN must command joints of their own",
                            index + 1,
                            self.line_of(branches[index].1),
                            joint + 1,
                            other + 1,
                            self.line_of(branches[other].1),
                        );
                        return State::Ready(Reply::Refused(RuntimeError::new(ErrorKind::Robot, message)));
                    }
                }
                let Some(robot) = self.robot.as_deref_mut() else {
                    let error = RuntimeError::new(ErrorKind::NoRobot, "no robot is attached");
                    return State::Ready(Reply::Refused(error));
                };
                match robot.start_move(&request) {
                    Ok(Started::Running(id)) => State::Moving(id, request.joints.clone()),
                    Ok(Started::Ended(outcome)) => State::Ready(Reply::Moved(Ok(outcome))),
                    Err(fault) => State::Ready(Reply::Moved(Err(fault))),
                }
            }
            Wait::Delay(seconds) if ticks(seconds) == 0 => State::Ready(Reply::Delayed),
            Wait::Delay(seconds) => State::Sleeping(tick + ticks(seconds)),
            Wait::Event { name, timeout } => {
                if self.take_signal(&name) {
                    return State::Ready(Reply::Waited(true));
                }
                match timeout {
                    Some(seconds) if ticks(seconds) == 0 => State::Ready(Reply::Waited(false)),
                    Some(seconds) => State::Waiting(name, Some(tick + ticks(seconds))),
                    None => State::Waiting(name, None),
                }
            }
        }
    }

    /// At `tick`: branches whose delay or wait is over go on, and with the stop flag set
    /// every sleeping or waiting branch.
    fn wake_expired(&self, states: &mut [State], tick: u64, stop: &crate::robot::StopFlag) {
        for state in states.iter_mut() {
            match state {
                State::Sleeping(until) if *until <= tick => *state = State::Ready(Reply::Delayed),
                State::Waiting(_, Some(until)) if *until <= tick => *state = State::Ready(Reply::Waited(false)),
                State::Sleeping(_) | State::Waiting(..) if stop.is_set() => *state = State::Ready(Reply::Stopped),
                _ => {}
            }
        }
    }

    /// Branches waiting on an event that has a signal now take it, in program order.
    fn wake_waiters(&mut self, states: &mut [State]) {
        for state in states.iter_mut() {
            if let State::Waiting(name, _) = state {
                let name = name.clone();
                if self.take_signal(&name) {
                    *state = State::Ready(Reply::Waited(true));
                }
            }
        }
    }

    /// After a branch's error: every other branch ends, its move stopped at its
    /// deceleration limit first.
    fn abandon(&mut self, states: &mut [State]) {
        for state in states.iter_mut() {
            match state {
                State::Moving(id, _) => {
                    if let Some(robot) = self.robot.as_deref_mut() {
                        robot.halt_move(*id);
                    }
                }
                State::Sleeping(_) | State::Waiting(..) | State::Ready(_) => *state = State::Ready(Reply::Abandon),
                State::Done => {}
            }
        }
    }

    fn line_of(&self, span: Span) -> u32 {
        self.sources.line_col(self.file, span.start).line
    }

    /// Takes one signal of the event `name`, if it has one.
    fn take_signal(&mut self, name: &str) -> bool {
        match self.events.iter_mut().find(|(n, _)| &**n == name) {
            Some((_, count)) if *count > 0 => {
                *count -= 1;
                true
            }
            _ => false,
        }
    }

    /// In a branch: hands the baton back until `wait` is over, and what the branch is
    /// told then (`None` outside a branch).
    pub(crate) fn wait_in_branch(&mut self, wait: Wait) -> Option<Reply> {
        let link = self.link.clone()?;
        let shared = self.take_shared(0, link.slots);
        link.hand_back(shared, Ask::Wait(wait));
        let (shared, reply) = link.wait_turn();
        self.put_shared(shared, 0);
        Some(reply)
    }

    /// The error a branch raises when told to stop or to end.
    pub(crate) fn branch_stopped(&self, reply: &Reply) -> RuntimeError {
        match reply {
            Reply::Abandon => RuntimeError::new(ErrorKind::Interrupt, "stopped: another branch of COBEGIN failed"),
            _ => self.stop.error(),
        }
    }

    /// `EVENT(name)`: the event, made (or made again) with no signal.
    pub(crate) fn make_event(&mut self, name: &str) {
        match self.events.iter_mut().find(|(n, _)| &**n == name) {
            Some((_, count)) => *count = 0,
            None => self.events.push((Arc::from(name), 0)),
        }
    }

    /// `SIGNAL(name)`: one signal more; `false` if there is no such event.
    pub(crate) fn signal_event(&mut self, name: &str) -> bool {
        match self.events.iter_mut().find(|(n, _)| &**n == name) {
            Some((_, count)) => {
                *count = count.saturating_add(1);
                true
            }
            None => false,
        }
    }

    /// Whether the event `name` exists.
    pub(crate) fn has_event(&self, name: &str) -> bool {
        self.events.iter().any(|(n, _)| &**n == name)
    }

    /// `WAIT(name)` outside a branch: takes a signal if there is one.
    pub(crate) fn try_wait(&mut self, name: &str) -> bool {
        self.take_signal(name)
    }
}

/// A branch's thread: waits for its first turn, runs its block, hands back how it ended.
fn run_branch(mut interp: Interpreter, block: &Block, link: BranchLink) {
    // Walks over aggregates in the branch watch the stop flag and a work budget as the
    // program's own thread does (the budget counts on each branch's thread apart).
    let _watch = super::watch::Watch::new(&interp.stop, interp.limits.max_steps);
    let (shared, reply) = link.wait_turn();
    interp.put_shared(shared, 0);
    let result = match reply {
        // A panic (a bug) ends the branch with an error, the shared state kept.
        Reply::Go => match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| interp.exec_block(block))) {
            Ok(result) => result.map(|_| ()),
            Err(panic) => {
                let message = format!("the branch failed inside the interpreter: {}", panic_text(&*panic));
                Err(RuntimeError::new(ErrorKind::Robot, message).into())
            }
        },
        other => Err(interp.branch_stopped(&other).into()),
    };
    let shared = interp.take_shared(0, link.slots);
    link.hand_back(shared, Ask::Done(result));
}

fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".to_string())
}
