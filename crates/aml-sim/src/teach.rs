//! Teaching by pointing, for every host (the REPL's `:jog`, `:teach` and `:save`; Python's
//! `Shell.jog` and `Shell.teach`): what a jog step runs, which names a taught point may take,
//! and how a taught pose is written as AML.

use crate::sim::Sim;
use aml_core::robot::Frame;
use aml_core::value::Value;

/// What a jog step moves.
#[derive(Clone, Debug, PartialEq)]
pub enum JogTarget {
    /// A joint, by its AML name.
    Joint(String),
    /// An arm's tool (`arm` 0-based) along a world axis (0 X, 1 Y, 2 Z), in inches.
    Along { axis: usize, arm: usize },
    /// An arm's tool about a world axis through its point, in degrees.
    About { axis: usize, arm: usize },
}

const AXES: [&str; 3] = ["X", "Y", "Z"];

impl JogTarget {
    /// A joint's name (any case), `X`, `Y`, `Z` (arm 1's tool along) or `RX`, `RY`, `RZ`
    /// (about), or on a robot of `arms` arms the same with the arm's number (`X2`, `RZ2`).
    pub fn parse(word: &str, joints: &[String], arms: usize) -> Option<JogTarget> {
        let upper = word.to_ascii_uppercase();
        if let Some(joint) = joints.iter().find(|j| j.eq_ignore_ascii_case(&upper)) {
            return Some(JogTarget::Joint(joint.clone()));
        }
        let (name, arm) = match upper.find(|c: char| c.is_ascii_digit()) {
            Some(at) => {
                let arm = upper[at..].parse::<usize>().ok().filter(|n| (2..=arms).contains(n))?;
                (&upper[..at], arm - 1)
            }
            None => (upper.as_str(), 0),
        };
        let axis = |name: &str| AXES.iter().position(|a| *a == name);
        match name.strip_prefix('R') {
            Some(rest) if axis(rest).is_some() => axis(rest).map(|axis| JogTarget::About { axis, arm }),
            _ => axis(name).map(|axis| JogTarget::Along { axis, arm }),
        }
    }

    /// As a status line names it: `JX`, `tool along Z`, `tool about X`, `tool 2 along Y`.
    pub fn describe(&self) -> String {
        let tool = |arm: usize| if arm == 0 { "tool".to_string() } else { format!("tool {}", arm + 1) };
        match self {
            JogTarget::Joint(name) => name.clone(),
            JogTarget::Along { axis, arm } => format!("{} along {}", tool(*arm), AXES[*axis]),
            JogTarget::About { axis, arm } => format!("{} about {}", tool(*arm), AXES[*axis]),
        }
    }
}

/// A number as taught points and jog steps write it: 6 decimals at most, no trailing zeros.
pub fn number(value: f64) -> String {
    let text = format!("{value:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" { "0".to_string() } else { text.to_string() }
}

/// `<a, b, c>`.
pub fn list(values: impl IntoIterator<Item = f64>) -> String {
    format!("<{}>", values.into_iter().map(number).collect::<Vec<_>>().join(", "))
}

/// A frame as AML: `<<x, y, z>, EULERROT(<rx, ry, rz>)>` (EULERROT's angles: Rz · Ry · Rx,
/// degrees).
pub fn frame_aml(frame: &Frame) -> String {
    let rotation = nalgebra::Rotation3::from_matrix(&frame.rotation);
    let (rx, ry, rz) = rotation.euler_angles();
    let p = frame.position;
    format!("<{}, EULERROT({})>", list([p.x, p.y, p.z]), list([rx.to_degrees(), ry.to_degrees(), rz.to_degrees()]))
}

/// A pose taught: the tool frame, or the joint positions.
#[derive(Clone, Debug, PartialEq)]
pub enum Pose {
    Tool(Frame),
    Joints(Vec<f64>),
}

impl Pose {
    /// Where `sim`'s robot is now: its joint positions with `joints`, else the tool frame of
    /// arm `arm` (0-based).
    pub fn of(sim: &Sim, joints: bool, arm: usize) -> Pose {
        if joints { Pose::Joints(sim.positions().to_vec()) } else { Pose::Tool(sim.tool_frame(arm)) }
    }

    /// As AML source: [`frame_aml`], or the positions as an aggregate.
    pub fn aml(&self) -> String {
        match self {
            Pose::Tool(frame) => frame_aml(frame),
            Pose::Joints(positions) => list(positions.iter().copied()),
        }
    }

    /// As the AML value a taught variable holds (what `QFRAME()` or `QPOSITION()` gives).
    pub fn value(&self) -> Value {
        match self {
            Pose::Tool(frame) => aml_core::builtins::frames::frame_value(frame),
            Pose::Joints(positions) => Value::reals(positions.iter().copied()),
        }
    }
}

/// The AML statements of one jog step of `step` (in or deg) at speed fraction `speed`. They
/// set the global speed (`SPEED`); the host puts the session's own back afterwards.
pub fn jog_statement(target: &JogTarget, step: f64, speed: f64) -> String {
    let (step, speed) = (number(step), number(speed));
    let mut three = ["0"; 3];
    // Arm 1's tool with the prelude's MOVEF; another arm's with the subroutines MOVEF2 is
    // written on (the prelude has commands for arm 2 only).
    let moved = |arm: usize, frame: String| {
        if arm == 0 {
            format!("SPEED({speed}); MOVEF({frame});")
        } else {
            let n = arm + 1;
            format!("SPEED({speed}); MOVE(ARMJOINTS({n}), JOINTS({frame}, {n}));")
        }
    };
    let qframe = |arm: usize| if arm == 0 { "QFRAME()".to_string() } else { format!("QFRAME({})", arm + 1) };
    match target {
        JogTarget::Joint(name) => format!("SPEED({speed}); DMOVE({name}, {step});"),
        JogTarget::Along { axis, arm } => {
            three[*axis] = &step;
            let q = qframe(*arm);
            moved(*arm, format!("<{q}(1) + <{}>, {q}(2)>", three.join(", ")))
        }
        JogTarget::About { axis, arm } => {
            three[*axis] = &step;
            let q = qframe(*arm);
            moved(*arm, format!("<{q}(1), DOT(EULERROT(<{}>), {q}(2))>", three.join(", ")))
        }
    }
}

/// A taught point's name, upper-case: a letter, then letters, digits and `_`, and not a word
/// of the language. (Whether it may be a variable, rather than a system subroutine or a
/// robot's name, the interpreter says when it is set.)
pub fn point_name(name: &str) -> Result<String, String> {
    let mut chars = name.chars();
    let is_name =
        chars.next().is_some_and(|c| c.is_ascii_alphabetic()) && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !is_name {
        return Err(format!("{name} is not a name for a variable (a letter, then letters, digits and _)"));
    }
    let upper = name.to_ascii_uppercase();
    if aml_core::lexer::Keyword::ALL.iter().any(|k| k.as_str() == upper) {
        return Err(format!("{upper} is a word of the language, not a name for a variable"));
    }
    Ok(upper)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_and_names() {
        let joints = vec!["JX".to_string(), "GRIPPER".to_string()];
        assert_eq!(JogTarget::parse("jx", &joints, 1), Some(JogTarget::Joint("JX".into())));
        assert_eq!(JogTarget::parse("z", &joints, 1), Some(JogTarget::Along { axis: 2, arm: 0 }));
        assert_eq!(JogTarget::parse("RX", &joints, 1), Some(JogTarget::About { axis: 0, arm: 0 }));
        assert_eq!(JogTarget::parse("W", &joints, 1), None);
        // Another arm's tool by its number, on a robot that has it.
        assert_eq!(JogTarget::parse("y2", &joints, 2), Some(JogTarget::Along { axis: 1, arm: 1 }));
        assert_eq!(JogTarget::parse("RZ2", &joints, 2), Some(JogTarget::About { axis: 2, arm: 1 }));
        assert_eq!(JogTarget::parse("X2", &joints, 1), None);
        assert_eq!(JogTarget::parse("X1", &joints, 2), None);
        assert_eq!(JogTarget::parse("X3", &joints, 2), None);
        assert_eq!(JogTarget::About { axis: 2, arm: 1 }.describe(), "tool 2 about Z");
        assert_eq!(point_name("pick_1"), Ok("PICK_1".into()));
        assert!(point_name("1P").is_err() && point_name("A-B").is_err() && point_name("").is_err());
        assert!(point_name("while").is_err_and(|e| e.contains("word of the language")));
        assert_eq!((number(20.0), number(-0.0000001), number(0.1 + 0.2)), ("20".into(), "0".into(), "0.3".into()));
    }

    #[test]
    fn jog_statements() {
        assert_eq!(jog_statement(&JogTarget::Joint("JX".into()), -0.1, 0.5), "SPEED(0.5); DMOVE(JX, -0.1);");
        assert_eq!(
            jog_statement(&JogTarget::Along { axis: 2, arm: 0 }, 1.0, 1.0),
            "SPEED(1); MOVEF(<QFRAME()(1) + <0, 0, 1>, QFRAME()(2)>);"
        );
        assert_eq!(
            jog_statement(&JogTarget::About { axis: 0, arm: 1 }, 5.0, 0.25),
            "SPEED(0.25); MOVE(ARMJOINTS(2), JOINTS(<QFRAME(2)(1), DOT(EULERROT(<5, 0, 0>), QFRAME(2)(2))>, 2));"
        );
    }
}
