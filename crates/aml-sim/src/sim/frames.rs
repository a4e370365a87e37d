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
    /// An arm's hand (0-based).
    Hand(usize),
    /// An arm's tool.
    Tool(usize),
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

    /// The link an arm's hand is: the one the last of its tool's joints moves.
    fn hand_link(&self, arm: usize) -> usize {
        let arm = &self.model.arms[arm];
        arm.tool_joints
            .last()
            .map_or(arm.tool_link, |&aml| self.model.joints[self.model.aml_joints[aml].urdf_joint].child)
    }

    /// The name AFFIX knows an arm's hand or tool by: `HAND`, `TOOL` for arm 1, `HAND2`,
    /// `TOOL2` for arm 2, and so on.
    fn arm_word(word: &str, arm: usize) -> String {
        if arm == 0 { word.to_string() } else { format!("{word}{}", arm + 1) }
    }

    /// What a frame hangs from in the traces' `/tf`.
    fn parent_of(&self, to: Attach) -> FrameParent {
        match to {
            Attach::Object(i) => FrameParent::Object(i),
            Attach::Hand(arm) => FrameParent::Link(self.hand_link(arm)),
            Attach::Tool(arm) => FrameParent::Link(self.model.arms[arm].tool_link),
        }
    }

    /// Attaches `name` to an object (by name), `HAND` or `TOOL` at `offset` (in, in its frame).
    pub fn affix(&mut self, name: &str, to: &str, offset: &Frame) -> Result<(), RobotFault> {
        let name = name.trim();
        let arms = self.model.arms.len();
        let hand = (0..arms).find(|&arm| to.eq_ignore_ascii_case(&Sim::arm_word("HAND", arm)));
        let tool = (0..arms).find(|&arm| to.eq_ignore_ascii_case(&Sim::arm_word("TOOL", arm)));
        let attach = match (hand, tool) {
            (Some(arm), _) => Attach::Hand(arm),
            (_, Some(arm)) => Attach::Tool(arm),
            _ => match self.world.objects.iter().position(|o| o.name.eq_ignore_ascii_case(to)) {
                Some(i) => Attach::Object(i),
                None => {
                    let names: Vec<&str> = self.world.objects.iter().map(|o| o.name.as_str()).collect();
                    let hands = if arms == 1 {
                        "'HAND', 'TOOL'".to_string()
                    } else {
                        format!("'HAND', 'TOOL', 'HAND2' ... 'TOOL{arms}'")
                    };
                    return Err(RobotFault::Other(format!(
                        "AFFIX attaches to {hands} or an object of the world ({}); there is no '{to}'",
                        names.join(", ")
                    )));
                }
            },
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
        let (base, to, with) = match frame.to {
            Attach::Object(i) => {
                let pose = self.physics.object_pose(i).unwrap_or(self.world.objects[i].world_pose);
                let holder = self.held.iter().find(|h| h.object == i).map(|h| h.arm);
                (pose, self.world.objects[i].name.clone(), holder)
            }
            Attach::Hand(arm) => (self.link_poses[self.hand_link(arm)], Sim::arm_word("HAND", arm), Some(arm)),
            Attach::Tool(arm) => {
                (self.link_poses[self.model.arms[arm].tool_link], Sim::arm_word("TOOL", arm), Some(arm))
            }
        };
        let frame = kinematics::frame_of_pose(&(base * frame.offset));
        Ok(Affixed { frame, to, with_hand: with.is_some(), arm: with.unwrap_or(0) })
    }

    /// Every affixed frame: its name, what it hangs from in `/tf`, and its pose there (m).
    pub fn affixed_frames(&self) -> Vec<(String, FrameParent, Isometry3<f64>)> {
        self.frames.iter().map(|f| (f.name.clone(), self.parent_of(f.to), f.offset)).collect()
    }
}
