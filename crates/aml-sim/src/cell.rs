//! Building a simulated cell from what a host names: a robot file or the built-in RS-1, a
//! world file or the built-in workcell, and a noise seed. One place for `aml run`, `aml test`
//! and Python, so that their messages agree.

use crate::{RobotModel, SimOptions, SimRobot, World};
use std::path::Path;

/// Why a cell cannot be built: the message names the file (or the built-in) and the reason.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct CellError(pub String);

/// The robot description at `path` (a URDF, or its companion `.toml`), or the built-in RS-1.
pub fn robot_model(path: Option<&Path>) -> Result<RobotModel, CellError> {
    match path {
        None => RobotModel::rs1().map_err(|e| CellError(format!("the built-in RS-1 is not usable: {e}"))),
        Some(path) => RobotModel::load_file(path)
            .map_err(|e| CellError(format!("the robot description {} is not usable: {e}", path.display()))),
    }
}

/// The world file at `path`, or the built-in workcell.
pub fn world(path: Option<&Path>) -> Result<World, CellError> {
    match path {
        None => World::workcell().map_err(|e| CellError(format!("the built-in workcell is not usable: {e}"))),
        Some(path) => {
            World::load_file(path).map_err(|e| CellError(format!("the world {} is not usable: {e}", path.display())))
        }
    }
}

/// The simulated robot in its world, its noise seeded with `seed`.
pub fn simulate(model: &RobotModel, world: &World, seed: u64) -> Result<SimRobot, CellError> {
    let options = SimOptions { seed, ..SimOptions::default() };
    SimRobot::new(model, world, &options)
        .map_err(|e| CellError(format!("cannot simulate {} in {}: {e}", model.name, world.name)))
}
