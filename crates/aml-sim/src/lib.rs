//! The simulated RS-1 and its workcell, and the traces of runs on it.
//!
//! - [`cell`]: a cell from the robot and world files a host names (or the built-ins);
//! - [`description`]: robot descriptions, a URDF (urdf-rs) plus the companion file, checked
//!   once, with the language's view as [`aml_core::robot::RobotInfo`];
//! - [`files`]: reading the files a user names, bounded in size, regular files only;
//! - [`mesh`]: STL and OBJ collision meshes;
//! - [`kinematics`]: forward kinematics over the URDF tree, closed-form and numerical inverse
//!   kinematics;
//! - [`trajectory`]: synchronised trapezoidal profiles that can stop early at the
//!   deceleration limit;
//! - [`world`]: world files (TOML), checked into SI;
//! - [`physics`]: the rapier world, the servoed links, exact contacts on the robot side;
//! - [`sim`]: the simulated cell at the 1 kHz control tick (moves, sensors, monitors,
//!   grasping, protective stops) and [`SimRobot`], its [`aml_core::robot::Robot`];
//! - [`observe`]: the simulation's outward interface, a per-tick [`observe::SimState`] and
//!   the [`observe::SimObserver`]s it tells what happens;
//! - [`trace`]: every run recorded to MCAP by an observer, and read back;
//! - [`session`]: the one host session every host (CLI, REPL, `aml test`, Python) runs AML
//!   through.

pub mod calendar;
pub mod cell;
pub mod description;
pub mod files;
pub mod kinematics;
pub mod mesh;
pub mod observe;
pub mod pace;
pub mod physics;
pub mod session;
pub mod sim;
pub mod sweep;
pub mod teach;
pub mod trace;
pub mod trajectory;
pub mod world;

pub use description::{DescriptionError, RobotModel};
pub use observe::{SimObserver, SimState};
pub use session::Session;
pub use sim::{FreeSpace, Planned, SafetyParams, Sim, SimOptions, SimRobot};
pub use world::{World, WorldError};
