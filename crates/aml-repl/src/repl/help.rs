//! `:help`: the commands, what a builtin, prelude subroutine or keyword takes and does (a
//! subroutine's doc comment), and the robot's sensors.

use super::COMMANDS;
use crate::host;
use aml_core::eval::Interpreter;
use aml_sim::SimRobot;

/// The text `:help` (with `name`, `:help NAME`) prints.
pub(super) fn help(interp: &Interpreter, name: Option<&str>) -> String {
    let Some(name) = name else {
        let mut out = String::from("Type AML statements; they run when complete. Commands:\n");
        for (_, line) in COMMANDS.iter().filter(|(c, _)| !matches!(*c, ":exit" | ":q")) {
            out.push_str(&format!("  {line}\n"));
        }
        out.push_str("System subroutines:\n");
        for family in aml_core::builtins::Family::ALL {
            let names: Vec<&str> =
                aml_core::builtins::BuiltinId::all().filter(|b| b.family() == family).map(|b| b.name()).collect();
            out.push_str(&wrapped(&format!("{}: ", family.title()), &names));
        }
        let prelude: Vec<String> = interp
            .subroutines()
            .into_iter()
            .filter(|s| interp.sources().name(s.file) == "<prelude>")
            .map(|s| s.name.clone())
            .collect();
        let prelude: Vec<&str> = prelude.iter().map(String::as_str).collect();
        out.push_str(&wrapped("the prelude (in AML): ", &prelude));
        out.push_str("`:help NAME` shows what a subroutine or keyword does, e.g. :help MOVE, :help GRASP, :help FOR");
        return out;
    };
    let upper = name.trim_start_matches(':').to_ascii_uppercase();
    if let Some(builtin) = aml_core::builtins::lookup(&upper) {
        return format!("{}\n  {}", builtin.signature(), builtin.doc());
    }
    if let Some(subr) = interp.subroutines().into_iter().find(|s| s.name == upper) {
        let file = interp.sources().name(subr.file);
        let at = interp.sources().line_col(subr.file, subr.span.start);
        let mut out = format!("{}({})\n", subr.name, subr.params.join(", "));
        for line in doc_comment(interp, subr.file, at.line) {
            out.push_str(&format!("  {line}\n"));
        }
        out.push_str(&format!("  a subroutine defined at {file}:{}", at.line));
        return out;
    }
    if let Some(keyword) = aml_core::lexer::Keyword::from_word(&upper) {
        return format!("{upper} (a keyword)\n  {}", keyword.help());
    }
    if let Some(value) = interp.global(&upper) {
        return format!("{upper} = {}", value.repr());
    }
    format!("nothing is called {upper}")
}

/// The comment lines right above line `line` of a source, without their `--`.
fn doc_comment(interp: &Interpreter, file: aml_core::source::FileId, line: u32) -> Vec<String> {
    let Some(source) = interp.sources().get(file) else { return Vec::new() };
    let mut lines = Vec::new();
    for number in (1..line).rev() {
        let Some(comment) = source.line_text(number).trim_start().strip_prefix("--") else { break };
        lines.push(comment.trim().to_string());
    }
    lines.reverse();
    lines
}

/// `head` and the names after it, wrapped at 92 columns and indented.
fn wrapped(head: &str, names: &[&str]) -> String {
    let mut out = format!("  {head}");
    let mut width = out.len();
    for (i, name) in names.iter().enumerate() {
        if i > 0 && width + 2 + name.len() > 92 {
            out.push_str(",\n    ");
            width = 4;
        } else if i > 0 {
            out.push_str(", ");
            width += 2;
        }
        out.push_str(name);
        width += name.len();
    }
    out.push('\n');
    out
}

/// What each of the robot's sensors reads, from its description.
pub(super) fn sensors_help(robot: &SimRobot) -> String {
    use aml_sim::description::{Finger, SensorKind};
    let sim = robot.lock();
    let model = sim.model();
    let beam_in = model.arms[0].gripper.as_ref().map_or(0.0, |g| g.beam_height_in);
    let lines: Vec<String> = model
        .sensors
        .iter()
        .map(|s| {
            let finger = match s.finger {
                Some(Finger::Left) => "left",
                Some(Finger::Right) => "right",
                None => "",
            };
            let axis = ["X", "Y", "Z"][s.axis.map_or(0, |a| a.index())];
            let what = match s.kind {
                SensorKind::Pinch => format!("pinch on the {finger} finger's inside face (ozf)"),
                SensorKind::Tip => format!("force along the {finger} finger onto its tip (ozf)"),
                SensorKind::Side => format!("force across the {finger} finger (ozf)"),
                SensorKind::Beam => {
                    format!(
                        "1 while something breaks the light beam {} in above the fingertips, else 0",
                        host::rounded(beam_in, 4)
                    )
                }
                SensorKind::WristForce => format!("wrist force along the tool frame's {axis} (ozf)"),
                SensorKind::WristTorque => {
                    format!("wrist torque about the tool frame's {axis} at the tool point (ozf·in)")
                }
                SensorKind::Joint => {
                    let joint = s.joint.and_then(|j| sim.info().joints.get(j));
                    joint.map_or("a joint's position".to_string(), |j| {
                        format!("{}'s position ({})", j.name, j.kind.unit())
                    })
                }
            };
            format!("  {:6} {what}", s.name)
        })
        .collect();
    format!("The sensors of {}:\n{}", model.name, lines.join("\n"))
}
