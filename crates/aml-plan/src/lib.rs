//! The task level (textbook chapter 10): STRIPS planning. PDDL in ([`pddl`]: the STRIPS
//! subset with typing, negative preconditions, equality and constants, every error located),
//! a grounded task out ([`task`]: facts as bits, actions pruned to what is reachable), and
//! state-space search over it ([`search`]) with the classic heuristics ([`heuristic`]),
//! means-ends analysis as GPS did it ([`gps`]), AO* over AND/OR graphs ([`ao`]), and
//! a plan's triangle table with the execution monitoring its kernels allow ([`triangle`]).
//! Tasks in the textbook's own form (operators with precondition, delete and add lists) are
//! made into the same domain and problem ([`strips`]). The geometric side starts with motion
//! planning in configuration space ([`motion`]: RRT-Connect with shortcutting over any test
//! of clearance).
//!
//! Pure: no I/O, no clocks but the one a search is given to respect its time limit.

pub mod ao;
pub mod gps;
pub mod heuristic;
pub mod motion;
pub mod pddl;
pub mod search;
pub mod strips;
pub mod task;
pub mod triangle;

pub use heuristic::Heuristic;
pub use pddl::{Domain, PddlError, Problem};
pub use search::{Outcome, Plan, Search, SearchLimits, Stats, search};
pub use task::Task;
pub use triangle::{Execution, Notation, TriangleTable};
