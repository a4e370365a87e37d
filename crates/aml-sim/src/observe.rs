//! The simulator's outward interface: what it tells whoever watches a run (a trace recorder,
//! a live viewer, a test's own recorder), without knowing who they are.
//!
//! A [`Sim`](crate::Sim) owns a list of [`SimObserver`]s (zero, one or several). At the end
//! of every control tick each is handed a [`SimState`], a snapshot that borrows the
//! simulation's own numbers; around the ticks it is told what happened as a [`SimEvent`]:
//! a move started, ended or was refused, a monitor tripped, a protective stop, a restart,
//! and what the host reports of the program running on it ([`HostEvent`]: statements,
//! output, errors, sources). Observers are called in the order they were added, on the
//! simulation's thread, so they must be quick; one that needs to do real work (formatting,
//! compressing, sending) copies what it needs and hands it to a thread of its own.
//!
//! Architecture invariant: this module and `sim` know no observer's type; `trace/` (and any
//! later consumer) depends on them, never the other way.

use crate::physics::{Body, Physics};
use aml_core::diagnostics::RuntimeError;
use aml_core::eval::ProgramEvent;
use aml_core::robot::{MoveRequest, Trip};
use aml_core::source::SourceMap;
use nalgebra::Isometry3;
use std::any::Any;

/// The simulation at the end of a tick (or when an event happens), borrowed.
#[derive(Clone, Copy)]
pub struct SimState<'a> {
    /// Control ticks since the start (or since the last restart).
    pub ticks: u64,
    /// The control period (s).
    pub dt_s: f64,
    /// Joint positions (in, deg), in AML's joint order.
    pub positions: &'a [f64],
    /// Every sensor's reading, in the robot's sensor order.
    pub readings: &'a [f64],
    /// Every link's world pose (m), in [`RobotModel::links`](crate::RobotModel) order.
    pub link_poses: &'a [Isometry3<f64>],
    pub(crate) physics: &'a Physics,
    pub(crate) held: &'a [crate::sim::Held],
}

impl SimState<'_> {
    /// Simulated seconds since the start (or since the last restart).
    pub fn time_s(&self) -> f64 {
        self.physics.time_s()
    }

    /// An object's world pose (m) by its index in the world.
    pub fn object_pose(&self, index: usize) -> Option<Isometry3<f64>> {
        self.physics.object_pose(index)
    }

    /// The object the hand holds, by name.
    pub fn held_object(&self) -> Option<&str> {
        let first = self.held.iter().min_by_key(|h| h.arm)?;
        Some(self.physics.body_name(Body::Object(first.object)))
    }
}

/// How a move ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveEnd {
    /// It reached its goals.
    Done,
    /// A monitor tripped and the arm stopped.
    Monitor,
    /// A protective stop (`'COLLISION'`).
    Collision,
    /// Interrupted (Ctrl-C, the time limit).
    Interrupt,
    /// Any other fault of the robot.
    Error,
}

impl MoveEnd {
    /// The name traces use: `done`, `monitor`, `collision`, `interrupt`, `error`.
    pub fn name(self) -> &'static str {
        match self {
            MoveEnd::Done => "done",
            MoveEnd::Monitor => "monitor",
            MoveEnd::Collision => "collision",
            MoveEnd::Interrupt => "interrupt",
            MoveEnd::Error => "error",
        }
    }
}

/// What the host running a program on the simulation reports of it.
#[derive(Clone, Copy, Debug)]
pub enum HostEvent<'a> {
    /// A statement started or ended, a subroutine was called or returned.
    Program(&'a ProgramEvent<'a>),
    /// Program output (`DISPLAY`), as written (a line includes its newline).
    Output(&'a str),
    /// An error that ended a run (or anything else worth an error line), as rendered.
    Error(&'a str),
    /// An uncaught runtime error: as rendered, and in its parts (kind, message, where, the
    /// calls it unwound), with the sources its locations point into.
    Uncaught {
        /// The error as the host shows it (plain text).
        rendered: &'a str,
        /// The error.
        error: &'a RuntimeError,
        /// The sources of the run, for the error's locations.
        sources: &'a SourceMap,
    },
    /// A source that the run met (a REPL entry, a loaded file).
    Source {
        /// Its display name.
        name: &'a str,
        /// Its text.
        text: &'a str,
    },
}

/// What happens in the simulation besides ticks.
#[derive(Clone, Copy, Debug)]
pub enum SimEvent<'a> {
    /// A validated move is about to run its first tick.
    MoveStarted(&'a MoveRequest),
    /// A move has ended (after its last tick): the one started last, or among moves
    /// running beside each other the one of these joints.
    MoveEnded {
        /// How.
        end: MoveEnd,
        /// The fault's message, for a move that ended with a fault.
        message: Option<&'a str>,
        /// The joints it moved (AML indices, as its request named them).
        joints: &'a [usize],
    },
    /// A move was refused before it started (`'LIMIT'`).
    MoveRefused {
        /// The joints it named (AML indices).
        joints: &'a [usize],
        /// Their goals.
        goals: &'a [f64],
        /// Why.
        message: &'a str,
    },
    /// A monitor of the running move tripped at the tick just ended.
    MonitorTripped {
        /// The move's request (its monitors).
        request: &'a MoveRequest,
        /// What tripped.
        trip: &'a Trip,
    },
    /// The safety function halted the arm; the move then ends with [`MoveEnd::Collision`].
    ProtectiveStop {
        /// The two bodies pressing on each other.
        bodies: [&'a str; 2],
        /// Their contact force (ozf).
        force_ozf: f64,
    },
    /// The robot and the world went back to the start, time to 0 (`:reset`); the state is
    /// the new starting one (with the world file's affixed frames only).
    Restarted,
    /// A frame was affixed (`AFFIX`), or affixed again elsewhere.
    FrameAffixed {
        /// Its name.
        name: &'a str,
        /// What it hangs from.
        parent: FrameParent,
        /// Its pose in the parent's frame (m).
        offset: &'a Isometry3<f64>,
    },
    /// A frame was detached (`UNFIX`).
    FrameUnfixed {
        /// Its name.
        name: &'a str,
    },
    /// A fault of the world file's (`[[faults]]`) happened.
    Fault {
        /// What happened, in words (`fault: 'b' slipped out of the gripper`).
        message: &'a str,
    },
    /// Something the host reports.
    Host(HostEvent<'a>),
}

/// What an affixed frame hangs from: a link of the robot, or an object of the world (by
/// their indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameParent {
    /// A link ([`RobotModel::links`](crate::RobotModel)).
    Link(usize),
    /// An object of the world.
    Object(usize),
}

/// Watches a simulation. Both methods are called on the simulation's thread, in the order
/// observers were added.
pub trait SimObserver: Any + Send {
    /// The tick that just ended.
    fn tick(&mut self, state: &SimState<'_>);

    /// Something else that happened, with the state at that moment.
    fn event(&mut self, state: &SimState<'_>, event: &SimEvent<'_>);
}

/// A simulation's observers, in the order they were added.
#[derive(Default)]
pub(crate) struct Observers(pub(crate) Vec<Box<dyn SimObserver>>);

impl std::fmt::Debug for Observers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Observers({})", self.0.len())
    }
}

impl Observers {
    pub(crate) fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub(crate) fn tick(&mut self, state: &SimState<'_>) {
        for observer in &mut self.0 {
            observer.tick(state);
        }
    }

    pub(crate) fn event(&mut self, state: &SimState<'_>, event: &SimEvent<'_>) {
        for observer in &mut self.0 {
            observer.event(state, event);
        }
    }

    /// Takes out the first observer of type `T`.
    pub(crate) fn remove<T: SimObserver>(&mut self) -> Option<Box<T>> {
        let index = self.0.iter().position(|observer| (&**observer as &dyn Any).is::<T>())?;
        let observer: Box<dyn Any> = self.0.remove(index);
        observer.downcast::<T>().ok()
    }
}
