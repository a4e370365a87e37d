//! The simulated RS-1 and its workcell, and the traces of runs on it.
//!
//! This crate will hold (issues "The simulated RS-1" and "Traces"): the robot description
//! loader (URDF through urdf-rs plus the companion sensor and gripper file), the world file
//! loader, the rapier simulation stepped at the 1 kHz control tick with trapezoidal motion
//! profiles, the sensors computed from the contact solver, and the implementation of
//! [`aml_core::robot::Robot`] on top of them; and the MCAP trace writer and reader.
//!
//! Today it holds nothing yet: the language core and the `aml` binary run without a robot,
//! and robot calls fail with a `'NOROBOT'` error.
