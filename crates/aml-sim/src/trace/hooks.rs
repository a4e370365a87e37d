//! What connects an interpreter to the trace of the simulation it drives: its program
//! events and its output go to the recorder of the [`SimRobot`] it runs on.

use super::{RecordError, TraceInfo};
use crate::sim::SimRobot;
use aml_core::eval::{Interpreter, Observer, Output, ProgramEvent};
use std::path::Path;

/// Starts recording `robot`'s run to `path` and connects `interp` to the trace: its program
/// events go to `/program`, its output to `output` and to `/log`. On failure the
/// interpreter is left as it was.
pub fn record<O: Output + 'static>(
    interp: &mut Interpreter,
    robot: &SimRobot,
    path: &Path,
    info: &TraceInfo,
    output: O,
) -> Result<(), RecordError> {
    robot.lock().start_trace(path, info)?;
    interp.set_observer(Some(Box::new(ProgramTracer(robot.clone()))));
    interp.set_output(Box::new(TracedOutput { inner: output, robot: robot.clone() }));
    Ok(())
}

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
