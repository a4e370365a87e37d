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
    /// The tool along a world axis (0 X, 1 Y, 2 Z), in inches.
    Along(usize),
    /// The tool about a world axis through its point, in degrees.
    About(usize),
}

const AXES: [&str; 3] = ["X", "Y", "Z"];

impl JogTarget {
    /// A joint's name (any case), `X`, `Y`, `Z` (the tool along) or `RX`, `RY`, `RZ` (about).
    pub fn parse(word: &str, joints: &[String]) -> Option<JogTarget> {
        let upper = word.to_ascii_uppercase();
        if let Some(joint) = joints.iter().find(|j| j.eq_ignore_ascii_case(&upper)) {
            return Some(JogTarget::Joint(joint.clone()));
        }
        let axis = |name: &str| AXES.iter().position(|a| *a == name);
        match upper.strip_prefix('R') {
            Some(rest) if axis(rest).is_some() => axis(rest).map(JogTarget::About),
            _ => axis(&upper).map(JogTarget::Along),
        }
    }

    /// As a status line names it: `JX`, `tool along Z`, `tool about X`.
    pub fn describe(&self) -> String {
        match self {
            JogTarget::Joint(name) => name.clone(),
            JogTarget::Along(axis) => format!("tool along {}", AXES[*axis]),
            JogTarget::About(axis) => format!("tool about {}", AXES[*axis]),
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
    match target {
        JogTarget::Joint(name) => format!("SPEED({speed}); DMOVE({name}, {step});"),
        JogTarget::Along(axis) => {
            three[*axis] = &step;
            format!("SPEED({speed}); MOVEF(<QFRAME()(1) + <{}>, QFRAME()(2)>);", three.join(", "))
        }
        JogTarget::About(axis) => {
            three[*axis] = &step;
            format!("SPEED({speed}); MOVEF(<QFRAME()(1), DOT(EULERROT(<{}>), QFRAME()(2))>);", three.join(", "))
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
        assert_eq!(JogTarget::parse("jx", &joints), Some(JogTarget::Joint("JX".into())));
        assert_eq!(JogTarget::parse("z", &joints), Some(JogTarget::Along(2)));
        assert_eq!(JogTarget::parse("RX", &joints), Some(JogTarget::About(0)));
        assert_eq!(JogTarget::parse("W", &joints), None);
        assert_eq!(point_name("pick_1"), Ok("PICK_1".into()));
        assert!(point_name("1P").is_err() && point_name("A-B").is_err() && point_name("").is_err());
        assert!(point_name("while").is_err_and(|e| e.contains("word of the language")));
        assert_eq!((number(20.0), number(-0.0000001), number(0.1 + 0.2)), ("20".into(), "0".into(), "0.3".into()));
    }

    #[test]
    fn jog_statements() {
        assert_eq!(jog_statement(&JogTarget::Joint("JX".into()), -0.1, 0.5), "SPEED(0.5); DMOVE(JX, -0.1);");
        assert_eq!(
            jog_statement(&JogTarget::Along(2), 1.0, 1.0),
            "SPEED(1); MOVEF(<QFRAME()(1) + <0, 0, 1>, QFRAME()(2)>);"
        );
    }
}
