//! Affixed frames (AL's `AFFIX ... RIGIDLY`, `UNFIX`): named frames attached to an object of
//! the world, to the hand or to the tool, whose place is computed from the physics when it
//! is asked for, so a frame on a part follows the part as the hand carries it, or as it
//! slips, falls or is pushed. The world file's `[[objects.frames]]` are affixed from the
//! start (and again after a reset).

use super::Sim;
use crate::kinematics;
use crate::observe::{FrameParent, SimEvent};
use aml_core::robot::{Affixed, Frame, RobotFault};
use nalgebra::Isometry3;

/// What a frame is attached to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Attach {
    Object(usize),
    Hand,
    Tool,
}

/// One affixed frame: its name, what it is on, and its pose there (m).
#[derive(Clone, Debug)]
pub(super) struct AffixedFrame {
    pub(super) name: String,
    pub(super) to: Attach,
    pub(super) offset: Isometry3<f64>,
}

/// The world file's frames.
pub(super) fn world_frames(world: &crate::World) -> Vec<AffixedFrame> {
    world
        .objects
        .iter()
        .enumerate()
        .flat_map(|(i, object)| {
            object.frames.iter().map(move |(name, offset)| AffixedFrame {
                name: name.clone(),
                to: Attach::Object(i),
                offset: *offset,
            })
        })
        .collect()
}

impl Sim {
    fn find_frame(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name.eq_ignore_ascii_case(name))
    }

    /// The link the hand is: the one the last of the tool's joints moves.
    fn hand_link(&self) -> usize {
        let count = kinematics::tool_joint_count(&self.model);
        count
            .checked_sub(1)
            .and_then(|i| self.model.aml_joints.get(i))
            .map_or(self.model.tool_link, |aml| self.model.joints[aml.urdf_joint].child)
    }

    /// What a frame hangs from in the traces' `/tf`.
    fn parent_of(&self, to: Attach) -> FrameParent {
        match to {
            Attach::Object(i) => FrameParent::Object(i),
            Attach::Hand => FrameParent::Link(self.hand_link()),
            Attach::Tool => FrameParent::Link(self.model.tool_link),
        }
    }

    /// Attaches `name` to an object (by name), `HAND` or `TOOL` at `offset` (in, in its frame).
    pub fn affix(&mut self, name: &str, to: &str, offset: &Frame) -> Result<(), RobotFault> {
        let name = name.trim();
        let attach = if to.eq_ignore_ascii_case("HAND") {
            Attach::Hand
        } else if to.eq_ignore_ascii_case("TOOL") {
            Attach::Tool
        } else {
            match self.world.objects.iter().position(|o| o.name.eq_ignore_ascii_case(to)) {
                Some(i) => Attach::Object(i),
                None => {
                    let names: Vec<&str> = self.world.objects.iter().map(|o| o.name.as_str()).collect();
                    return Err(RobotFault::Other(format!(
                        "AFFIX attaches to 'HAND', 'TOOL' or an object of the world ({}); there is no '{to}'",
                        names.join(", ")
                    )));
                }
            }
        };
        let taken =
            self.world.objects.iter().map(|o| o.name.as_str()).chain(self.model.links.iter().map(|l| l.name.as_str()));
        if let Some(other) = taken.into_iter().find(|n| n.eq_ignore_ascii_case(name)) {
            return Err(RobotFault::Other(format!("a frame cannot be named '{name}': {other} is an object or link")));
        }
        let offset = kinematics::pose_of_frame(offset)?;
        let frame = AffixedFrame { name: name.to_string(), to: attach, offset };
        match self.find_frame(name) {
            Some(i) => self.frames[i] = frame,
            None => self.frames.push(frame),
        }
        let parent = self.parent_of(attach);
        self.notify(&SimEvent::FrameAffixed { name, parent, offset: &offset });
        Ok(())
    }

    /// Detaches the frame `name`.
    pub fn unfix(&mut self, name: &str) -> Result<(), RobotFault> {
        let index = self.find_frame(name).ok_or_else(|| self.no_frame(name))?;
        let frame = self.frames.remove(index);
        self.notify(&SimEvent::FrameUnfixed { name: &frame.name });
        Ok(())
    }

    fn no_frame(&self, name: &str) -> RobotFault {
        let known: Vec<&str> = self.frames.iter().map(|f| f.name.as_str()).collect();
        RobotFault::Other(if known.is_empty() {
            format!("there is no affixed frame '{name}' (none is affixed)")
        } else {
            format!("there is no affixed frame '{name}'; affixed are {}", known.join(", "))
        })
    }

    /// Where the frame `name` is now (world, m), and what it is on.
    pub fn where_frame(&self, name: &str) -> Result<Affixed, RobotFault> {
        let frame = &self.frames[self.find_frame(name).ok_or_else(|| self.no_frame(name))?];
        let (base, to, with_hand) = match frame.to {
            Attach::Object(i) => {
                let pose = self.physics.object_pose(i).unwrap_or(self.world.objects[i].world_pose);
                (pose, self.world.objects[i].name.clone(), self.held.as_ref().is_some_and(|h| h.object == i))
            }
            Attach::Hand => (self.link_poses[self.hand_link()], "HAND".to_string(), true),
            Attach::Tool => (self.link_poses[self.model.tool_link], "TOOL".to_string(), true),
        };
        Ok(Affixed { frame: kinematics::frame_of_pose(&(base * frame.offset)), to, with_hand })
    }

    /// Every affixed frame: its name, what it hangs from in `/tf`, and its pose there (m).
    pub fn affixed_frames(&self) -> Vec<(String, FrameParent, Isometry3<f64>)> {
        self.frames.iter().map(|f| (f.name.clone(), self.parent_of(f.to), f.offset)).collect()
    }
}
