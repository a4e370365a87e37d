//! [`SimRobot`]: the simulated cell as the language drives it, a shared handle on a [`Sim`]
//! implementing [`Robot`], each job that steps the physics guarded against a panic in it.

use super::{Sim, SimOptions};
use crate::description::RobotModel;
use crate::kinematics;
use crate::observe::SimEvent;
use crate::physics::PhysicsError;
use crate::world::World;
use aml_core::robot::{Affixed, Frame, MoveOutcome, MoveRequest, Robot, RobotFault, RobotInfo, Started, StopFlag};
use std::sync::{Arc, Mutex, MutexGuard};

/// The simulated robot as the language drives it: a shared handle on a [`Sim`], so the
/// host (the REPL, Python, a test) can look at the world while a program runs on it.
#[derive(Clone, Debug)]
pub struct SimRobot {
    info: RobotInfo,
    sim: Arc<Mutex<Sim>>,
}

impl SimRobot {
    /// A simulated robot in a world.
    pub fn new(model: &RobotModel, world: &World, options: &SimOptions) -> Result<SimRobot, PhysicsError> {
        let sim = Sim::new(model, world, options)?;
        Ok(SimRobot { info: sim.info.clone(), sim: Arc::new(Mutex::new(sim)) })
    }

    /// The simulation, locked.
    pub fn lock(&self) -> MutexGuard<'_, Sim> {
        // Poisoned only if a thread panicked mid-tick; the state is still the last tick's.
        self.sim.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

impl SimRobot {
    /// Runs a job that steps the physics. A panic inside it (rapier or parry on a geometry
    /// they cannot hold, which reading the files should have refused) is a `'ROBOT'` error
    /// for the program, not the end of the process; the cell may be left in a bad state.
    fn physics_job<T>(&self, job: impl FnOnce(&mut Sim) -> Result<T, RobotFault>) -> Result<T, RobotFault> {
        let mut sim = self.lock();
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(&mut sim))) {
            Ok(result) => result,
            Err(panic) => Err(RobotFault::Other(format!(
                "the physics failed ({}): the cell may be in a bad state; :reset it or start again",
                panic_message(&*panic)
            ))),
        }
    }
}

/// What a panic says: its message, or "a panic".
pub fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".to_string())
}

impl Robot for SimRobot {
    fn info(&self) -> &RobotInfo {
        &self.info
    }

    fn positions(&self) -> Vec<f64> {
        self.lock().positions.clone()
    }

    fn read_sensor(&self, index: usize) -> f64 {
        self.lock().readings.get(index).copied().unwrap_or(0.0)
    }

    fn tool_frame(&self, arm: usize) -> Frame {
        self.lock().tool_frame(arm)
    }

    fn solve(&self, arm: usize, frame: &Frame) -> Result<Vec<f64>, RobotFault> {
        let sim = self.lock();
        kinematics::solve(&sim.model, arm, frame, &sim.positions)
    }

    fn execute_move(&mut self, request: &MoveRequest, stop: &StopFlag) -> Result<MoveOutcome, RobotFault> {
        self.physics_job(|sim| sim.execute_move(request, stop))
    }

    fn plan_path(&mut self, joints: &[usize], targets: &[f64], stop: &StopFlag) -> Result<Vec<Vec<f64>>, RobotFault> {
        self.physics_job(|sim| sim.plan_path(joints, targets, stop)).map(|planned| planned.via)
    }

    fn grasps(&self, arm: usize, name: &str) -> Result<Vec<aml_core::robot::Grasp>, RobotFault> {
        self.physics_job(|sim| sim.grasps(arm, name))
    }

    fn objects(&self) -> Vec<(String, bool)> {
        self.lock().world().objects.iter().map(|o| (o.name.clone(), o.fixed)).collect()
    }

    fn bounds(&self, name: &str) -> Result<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>), RobotFault> {
        self.physics_job(|sim| sim.bounds(name))
    }

    fn delay(&mut self, seconds: f64, stop: &StopFlag) -> Result<(), RobotFault> {
        self.physics_job(|sim| sim.delay(seconds, stop))
    }

    fn time(&self) -> f64 {
        self.lock().time()
    }

    fn start_move(&mut self, request: &MoveRequest) -> Result<Started, RobotFault> {
        self.physics_job(|sim| sim.start_move(request))
    }

    fn advance(&mut self, stop: &StopFlag) -> Vec<(usize, Result<MoveOutcome, RobotFault>)> {
        // A panic in the physics ends every running move with it.
        let mut ended = Vec::new();
        let result = self.physics_job(|sim| {
            ended = sim.advance(stop);
            Ok(())
        });
        if let Err(fault) = result {
            let mut sim = self.lock();
            ended = sim.abandon_moves().into_iter().map(|id| (id, Err(fault.clone()))).collect();
        }
        ended
    }

    fn halt_move(&mut self, id: usize) {
        self.lock().halt_move(id);
    }

    fn tick_seconds(&self) -> f64 {
        self.lock().options().physics.dt_s
    }

    fn affix(&mut self, name: &str, to: &str, offset: &Frame) -> Result<(), RobotFault> {
        self.lock().affix(name, to, offset)
    }

    fn unfix(&mut self, name: &str) -> Result<(), RobotFault> {
        self.lock().unfix(name)
    }

    fn where_frame(&self, name: &str) -> Result<Affixed, RobotFault> {
        self.lock().where_frame(name)
    }

    fn move_refused(&mut self, joints: &[usize], goals: &[f64], message: &str) {
        self.lock().notify(&SimEvent::MoveRefused { joints, goals, message });
    }

    fn locate(&self, name: &str) -> Result<Frame, RobotFault> {
        let mut sim = self.lock();
        match sim.locate(name) {
            Some(pose) => Ok(kinematics::frame_of_pose(&pose)),
            None => {
                let names: Vec<&str> = sim.world.objects.iter().map(|o| o.name.as_str()).collect();
                Err(RobotFault::Other(format!(
                    "there is no object '{name}' in the world (it has {})",
                    names.join(", ")
                )))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A panic while the physics steps (a library bug) reaches the program as a `'ROBOT'`
    /// fault with its message, and the robot can still be used.
    #[test]
    fn a_panic_in_the_physics_is_a_robot_fault() {
        let (Ok(model), Ok(world)) = (RobotModel::rs1(), World::workcell()) else { panic!("the built-in cell") };
        let robot = SimRobot::new(&model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let failed = robot.physics_job(|_| -> Result<(), RobotFault> { panic!("index out of bounds in EPA") });
        match failed {
            Err(fault @ RobotFault::Other(_)) => {
                assert!(fault.to_string().contains("the physics failed (index out of bounds in EPA)"), "{fault}");
                let error = fault.into_runtime_error(&StopFlag::default());
                assert_eq!(error.kind, aml_core::diagnostics::ErrorKind::Robot);
            }
            other => panic!("{other:?}"),
        }
        let mut robot = robot;
        assert!(robot.delay(0.01, &StopFlag::default()).is_ok());
    }
}
