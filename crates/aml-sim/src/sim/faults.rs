//! Injecting a world file's faults (`[[faults]]`) into the run: each fires once, at its time
//! or after its grasp, and is told to the observers as a [`SimEvent::Fault`].

use super::Sim;
use crate::observe::SimEvent;
use crate::world::{DropWhen, Fault};

/// Where a fault stands in the run.
#[derive(Clone, Debug, Default)]
pub(super) struct FaultState {
    /// It fired (or can no longer: its grasp's part was let go first).
    pub spent: bool,
    /// For a drop after a grasp: when that grasp was made (s).
    pub grasped_at: Option<f64>,
}

impl Sim {
    /// A new grasp (the run's `n`-th) was made now: drops waiting for it start counting.
    pub(super) fn fault_grasp_made(&mut self, n: u32) {
        let now = self.time_now();
        for (fault, state) in self.world.faults.iter().zip(&mut self.fault_states) {
            if let Fault::Drop(DropWhen::Grasp { n: wanted, .. }) = fault
                && *wanted == n
            {
                state.grasped_at = Some(now);
            }
        }
    }

    /// The hand let go of its part: a drop waiting on that grasp can no longer happen.
    pub(super) fn fault_grasp_ended(&mut self) {
        for i in 0..self.fault_states.len() {
            let state = &mut self.fault_states[i];
            if !state.spent && state.grasped_at.is_some() {
                state.spent = true;
                let message = "fault: the part was let go before it could slip";
                self.notify(&SimEvent::Fault { message });
            }
        }
    }

    fn time_now(&self) -> f64 {
        self.ticks as f64 * self.options.physics.dt_s
    }

    /// Fires the faults due at this tick.
    pub(super) fn inject_faults(&mut self) {
        if self.world.faults.is_empty() {
            return;
        }
        let now = self.time_now();
        // Half a tick early, so that a time on a tick's boundary is that tick whatever the
        // rounding.
        let half_tick = 0.5 * self.options.physics.dt_s;
        let due = |t: f64| now + half_tick >= t;
        for i in 0..self.world.faults.len() {
            if self.fault_states[i].spent {
                continue;
            }
            let message = match self.world.faults[i] {
                Fault::Drop(when) => {
                    let time = match when {
                        DropWhen::At(t) => Some(t),
                        DropWhen::Grasp { after_s, .. } => self.fault_states[i].grasped_at.map(|g| g + after_s),
                    };
                    if !time.is_some_and(due) {
                        continue;
                    }
                    self.drop_held()
                }
                Fault::Push { object, at_s, by } => {
                    if !due(at_s) {
                        continue;
                    }
                    let name = self.world.objects.get(object).map_or("?", |o| o.name.as_str()).to_string();
                    let by_in = by / crate::description::M_PER_IN;
                    if self.physics.push(object, &by) {
                        format!(
                            "fault: '{name}' was pushed by <{}, {}, {}> in",
                            aml_core::value::format_real(by_in.x),
                            aml_core::value::format_real(by_in.y),
                            aml_core::value::format_real(by_in.z)
                        )
                    } else {
                        format!("fault: '{name}' is held, so it was not pushed")
                    }
                }
            };
            self.fault_states[i].spent = true;
            self.notify(&SimEvent::Fault { message: &message });
        }
    }

    /// The held part (of several, the one held longest) slips out of the gripper; what
    /// happened, in words.
    fn drop_held(&mut self) -> String {
        if self.held.is_empty() {
            return "fault: a drop was due, but the hand held nothing".into();
        }
        let held = self.held.remove(0);
        let [_, b, c] = self.tool_history[held.arm];
        let velocity = (c - b) / self.options.physics.dt_s;
        self.physics.slip(held.object, &velocity);
        let name = self.world.objects.get(held.object).map_or("?", |o| o.name.as_str());
        format!("fault: '{name}' slipped out of the gripper")
    }
}
