//! The simulated RS-1 and its workcell, and the traces of runs on it.
//!
//! Built so far: robot descriptions ([`description`]: URDF through urdf-rs plus the
//! companion file, checked, with the language's view as [`aml_core::robot::RobotInfo`]),
//! kinematics ([`kinematics`]: forward kinematics of the URDF tree, closed-form and
//! numerical inverse kinematics), and motion planning ([`trajectory`]: synchronised
//! trapezoidal profiles that can stop early at the deceleration limit).
//!
//! Still to come (issue "The simulated RS-1"): the world file loader, the rapier simulation
//! stepped at the 1 kHz control tick, the sensors from the contact solver, and the
//! implementation of [`aml_core::robot::Robot`] on top of them; then (issue "Traces") the
//! MCAP trace writer and reader. Until then the `aml` binary runs without a robot and robot
//! calls fail with `'NOROBOT'`.

pub mod description;
pub mod kinematics;
pub mod physics;
pub mod sim;
pub mod trajectory;
pub mod world;

pub use description::{DescriptionError, RobotModel};
pub use sim::{Sim, SimOptions, SimRobot};
pub use world::{World, WorldError};
