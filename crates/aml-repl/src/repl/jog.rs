//! `:jog` (issue 18, part 3): the REPL as a teach pendant. Keys move a joint, or the tool
//! along or about the world's X, Y and Z, a step at a time; the step and the speed have keys
//! of their own; one status line shows what moves, the step, the speed and where the arm is;
//! Esc (or q) leaves. Each step is an AML move run through the session (`DMOVE`, `MOVEF`),
//! so a trace records it and a step the robot cannot make is reported as any error is.

use super::{SharedShell, lock, short};
use crate::host;
use aml_core::Interpreter;
use aml_sim::SimRobot;
use aml_sim::session::{Host, Role};
use aml_sim::teach::{JogTarget, jog_statement};
use nix::sys::termios::{self, LocalFlags, OutputFlags, SetArg, SpecialCharacterIndices, Termios};
use std::io::{IsTerminal, Read, Write};

const STEPS: [f64; 5] = [0.001, 0.01, 0.1, 1.0, 10.0];
const SPEEDS: [f64; 5] = [0.05, 0.1, 0.25, 0.5, 1.0];

const KEYS: &str = "jog: 1-9 a joint, x y z the tool along, X Y Z the tool about the world's axes; \
+ or Right/Up a step forward, - or Left/Down back; [ ] the step, < > the speed; Esc or q leaves";

/// What a robot of several arms adds.
const ARM_KEYS: &str = "     a the next arm (the joint keys and the tool are that arm's)";

/// The terminal in raw mode (keys one at a time, no echo; reads wait 0.1 s at most), put
/// back as it was when dropped.
struct Raw {
    saved: Termios,
}

impl Raw {
    fn enter() -> Result<Raw, String> {
        let stdin = std::io::stdin();
        let saved = termios::tcgetattr(&stdin).map_err(|e| format!("cannot set up the terminal: {e}"))?;
        let mut raw = saved.clone();
        termios::cfmakeraw(&mut raw);
        // Output as usual (a newline starts the next line), Ctrl-C still a signal.
        raw.output_flags |= OutputFlags::OPOST | OutputFlags::ONLCR;
        raw.local_flags |= LocalFlags::ISIG;
        raw.control_chars[SpecialCharacterIndices::VMIN as usize] = 0;
        raw.control_chars[SpecialCharacterIndices::VTIME as usize] = 1;
        termios::tcsetattr(&stdin, SetArg::TCSANOW, &raw).map_err(|e| format!("cannot set up the terminal: {e}"))?;
        Ok(Raw { saved })
    }
}

impl Drop for Raw {
    fn drop(&mut self) {
        let _ = termios::tcsetattr(std::io::stdin(), SetArg::TCSANOW, &self.saved);
    }
}

/// A key, or `None` after 0.1 s without one.
fn key() -> Option<u8> {
    let mut byte = [0u8; 1];
    match std::io::stdin().lock().read(&mut byte) {
        Ok(1) => Some(byte[0]),
        _ => None,
    }
}

/// What a key press asks for.
enum Press {
    Step(f64),
    Choose(JogTarget),
    Finer,
    Coarser,
    Slower,
    Faster,
    NextArm,
    Leave,
    Nothing,
}

/// Reads one key press (an arrow key is three bytes; Esc alone is one). `joints` are the
/// names the number keys choose, `arm` the arm whose tool the axis keys move.
fn press(joints: &[String], arm: usize, arms: usize) -> Press {
    let Some(first) = key() else { return Press::Nothing };
    match first {
        b'+' | b'=' => Press::Step(1.0),
        b'-' | b'_' => Press::Step(-1.0),
        b'1'..=b'9' if usize::from(first - b'1') < joints.len() => {
            Press::Choose(JogTarget::Joint(joints[usize::from(first - b'1')].clone()))
        }
        b'x' | b'y' | b'z' => Press::Choose(JogTarget::Along { axis: usize::from(first - b'x'), arm }),
        b'X' | b'Y' | b'Z' => Press::Choose(JogTarget::About { axis: usize::from(first - b'X'), arm }),
        b'a' | b'A' if arms > 1 => Press::NextArm,
        b'[' => Press::Finer,
        b']' => Press::Coarser,
        b'<' | b',' => Press::Slower,
        b'>' | b'.' => Press::Faster,
        b'q' | b'Q' => Press::Leave,
        0x1b => match key() {
            None => Press::Leave,
            Some(b'[') => match key() {
                Some(b'A' | b'C') => Press::Step(1.0),
                Some(b'B' | b'D') => Press::Step(-1.0),
                _ => Press::Nothing,
            },
            Some(_) => Press::Nothing,
        },
        _ => Press::Nothing,
    }
}

/// The joints (0-based) the number keys choose on arm `arm`: every joint of a robot with one
/// arm, else the joints that move with that arm.
fn arm_joints(robot: &SimRobot, arm: usize) -> Vec<usize> {
    let sim = robot.lock();
    let model = sim.model();
    let count = model.aml_joints.len();
    if model.arms.len() == 1 {
        return (0..count).collect();
    }
    (0..count).filter(|&j| model.arms[arm].links[model.joints[model.aml_joints[j].urdf_joint].child]).collect()
}

/// The status line: what moves, the step, the speed, the arm's joints and its tool's point.
fn status(shell: &SharedShell, target: &JogTarget, arm: usize, step: f64, speed: f64) -> String {
    let robot = lock(shell).robot.clone();
    let shown = arm_joints(&robot, arm);
    let sim = robot.lock();
    let info = sim.info();
    let unit = match target {
        JogTarget::Joint(name) => info.joints.iter().find(|j| &j.name == name).map_or("", |j| j.kind.unit()),
        JogTarget::Along { .. } => "in",
        JogTarget::About { .. } => "deg",
    };
    let what = target.describe();
    let positions = sim.positions();
    let joints: Vec<String> =
        shown.iter().map(|&j| format!("{} {}", info.joints[j].name, host::rounded(positions[j], 3))).collect();
    let p = sim.tool_frame(arm).position;
    let tool = if info.arms.len() == 1 { "tool".to_string() } else { format!("tool {}", arm + 1) };
    format!(
        "{what}, step {} {unit}, speed {:.0} % | {} | {tool} <{}, {}, {}>",
        short(step),
        speed * 100.0,
        joints.join(" "),
        host::rounded(p.x, 3),
        host::rounded(p.y, 3),
        host::rounded(p.z, 3)
    )
}

/// `:jog`: runs the pendant until Esc or q.
pub(super) fn jog(shell: &SharedShell, interp: &mut Interpreter) -> Result<(), String> {
    if !std::io::stdin().is_terminal() {
        return Err(":jog needs a terminal (the keys are read one at a time)".to_string());
    }
    let robot = lock(shell).robot.clone();
    let all: Vec<String> = robot.lock().info().joints.iter().map(|j| j.name.clone()).collect();
    let arms = robot.lock().model().arms.len();
    let names_of =
        |arm: usize| -> Vec<String> { arm_joints(&robot, arm).into_iter().map(|j| all[j].clone()).collect() };
    let mut arm = 0;
    let mut names = names_of(arm);
    let Some(first) = names.first() else { return Err("the robot has no joints to jog".to_string()) };
    let (mut target, mut step, mut speed) = (JogTarget::Joint(first.clone()), 3, 3);
    let was = run(interp, &robot, "SPEED();").ok().flatten().map(|v| v.repr());
    println!("{KEYS}");
    if arms > 1 {
        println!("{ARM_KEYS}");
    }
    let raw = Raw::enter()?;
    let mut out = std::io::stdout();
    let mut show = |text: String| {
        let _ = write!(out, "\r\x1b[K{text}");
        let _ = out.flush();
    };
    show(status(shell, &target, arm, STEPS[step], SPEEDS[speed]));
    loop {
        match press(&names, arm, arms) {
            Press::Nothing => continue,
            Press::Leave => break,
            Press::Choose(next) => target = next,
            Press::NextArm => {
                arm = (arm + 1) % arms;
                names = names_of(arm);
                target = names.first().map_or(target, |first| JogTarget::Joint(first.clone()));
            }
            Press::Finer => step = step.saturating_sub(1),
            Press::Coarser => step = (step + 1).min(STEPS.len() - 1),
            Press::Slower => speed = speed.saturating_sub(1),
            Press::Faster => speed = (speed + 1).min(SPEEDS.len() - 1),
            Press::Step(sign) => {
                let statement = jog_statement(&target, sign * STEPS[step], SPEEDS[speed]);
                if let Err(error) = run(interp, &robot, &statement) {
                    println!();
                    host::report_error(interp, &error);
                }
            }
        }
        show(status(shell, &target, arm, STEPS[step], SPEEDS[speed]));
    }
    drop(raw);
    println!();
    // The session's own speed again.
    if let Some(was) = was {
        let _ = run(interp, &robot, &format!("SPEED({was});"));
    }
    Ok(())
}

/// Runs one line of AML through the session (so that a trace records it).
fn run(
    interp: &mut Interpreter,
    robot: &SimRobot,
    text: &str,
) -> Result<Option<aml_core::Value>, aml_core::RuntimeError> {
    let mut host = Host::new(interp, robot);
    let Ok(unit) = host.compile("<jog>", text, Role::Program) else { return Ok(None) };
    host.interp().stop_flag().clear();
    let result = host.run(&unit);
    host.interp().stop_flag().clear();
    host::interrupt_handled();
    result
}
