//! What connects an interpreter to the trace of the simulation it drives: its program
//! events and its output go to the recorder of the [`SimRobot`] it runs on.

use crate::sim::SimRobot;
use aml_core::eval::{Observer, Output, ProgramEvent};

/// Sends the program's events to the robot's trace (when one is being written).
#[derive(Debug)]
pub struct ProgramTracer(pub SimRobot);

impl Observer for ProgramTracer {
    fn program_event(&mut self, event: &ProgramEvent<'_>) {
        if let Some(recorder) = self.0.lock().recorder() {
            recorder.program_event(event);
        }
    }
}

/// Program output to `inner`, and to the trace's `/log` as well.
pub struct TracedOutput<O> {
    /// Where the output goes first.
    pub inner: O,
    /// The robot whose trace also gets it.
    pub robot: SimRobot,
}

impl<O: Output> Output for TracedOutput<O> {
    fn write(&mut self, text: &str) {
        self.inner.write(text);
        if let Some(recorder) = self.robot.lock().recorder() {
            recorder.output(text);
        }
    }
}
