//! The fuzz targets of `aml`, one function each, shared by the libFuzzer binaries
//! (`crates/aml-fuzz/fuzz/`, run by `scripts/fuzz`) and by the regression test that runs the
//! corpus they grew (`tests/corpus.rs`, part of `cargo test`). A target takes any bytes; a
//! panic, a stack overflow, a hang (libFuzzer's `-timeout`) or a memory blow-up
//! (`-rss_limit_mb`) is a finding. What each one reaches:
//!
//! - [`parse_eval`]: bytes as a program: lexed, parsed, checked, compiled, run (no robot);
//! - [`robot_program`]: the same with the kinematic test robot attached and the prelude;
//! - [`generated`]: a program made from the bytes by the grammar ([`grammar`]), so that most
//!   inputs parse, run with the robot;
//! - [`robot_files`]: a URDF and a companion file (split at the first NUL byte), loaded as a
//!   robot, and when that succeeds simulated on the workcell for a few ticks;
//! - [`world_file`]: a world file, loaded for the RS-1, and simulated for a few ticks;
//! - [`trace_file`]: a trace, read back as `aml replay` reads one;
//! - [`al_parse`]: bytes as an AL program: lexed and parsed by the AL front end, the tree
//!   printed and every syntax error rendered.

pub mod grammar;

#[path = "../../aml-core/tests/common/mod.rs"]
mod kinematic;

use aml_core::eval::{Interpreter, Limits};
use aml_core::robot::{Robot, StopFlag};
use aml_sim::description::RobotModel;
use aml_sim::world::World;
use std::path::Path;

/// A fuzz target: any bytes in, nothing out; a panic is a finding.
pub type Target = fn(&[u8]);

/// The targets, by the names of their libFuzzer binaries and corpus folders.
pub const TARGETS: [(&str, Target); 7] = [
    ("parse_eval", parse_eval),
    ("robot_program", robot_program),
    ("generated", generated),
    ("robot_files", robot_files),
    ("world_file", world_file),
    ("trace_file", trace_file),
    ("al_parse", al_parse),
];

/// The bounds every program runs under: a step budget (each step a statement, a call, or
/// 16384 values of one long operation), a call depth, an aggregate size.
fn limits() -> Limits {
    Limits { max_call_depth: 200, max_agg_len: 100_000, max_steps: Some(20_000) }
}

/// Compiles and runs `text`, rendering any error (rendering must not panic either).
fn run(mut interp: Interpreter, text: &str) {
    let _ = interp.check("<fuzz>", text);
    match interp.compile("<fuzz>", text) {
        Ok(unit) => {
            if let Err(error) = interp.run(&unit) {
                let _ = interp.render_error(&error, false);
            }
        }
        Err(diagnostics) => {
            for diagnostic in &diagnostics {
                let _ = interp.render(diagnostic, false);
            }
        }
    }
}

/// An interpreter with the bounds set, the kinematic robot attached and the prelude loaded.
fn with_robot() -> Interpreter {
    let mut interp = Interpreter::new();
    interp.set_limits(limits());
    interp.attach_robot(Box::new(kinematic::TestRobot::new()));
    let _ = interp.load_prelude();
    interp
}

/// Bytes as a program, no robot.
pub fn parse_eval(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let mut interp = Interpreter::new();
    interp.set_limits(limits());
    run(interp, text);
}

/// Bytes as a program, with the kinematic robot and the prelude.
pub fn robot_program(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    run(with_robot(), text);
}

/// A program the grammar makes from the bytes, with the kinematic robot and the prelude.
pub fn generated(data: &[u8]) {
    run(with_robot(), &grammar::program(data));
}

/// Where a robot's or world's relative paths lead: nowhere (a file the input names by an
/// absolute path is read, through the same size caps as any).
fn nowhere() -> &'static Path {
    Path::new("/nonexistent/aml-fuzz")
}

/// Runs a loaded robot in a loaded world for a few ticks: the physics must take whatever
/// the files let through.
fn simulate(model: &RobotModel, world: &World) {
    if let Ok(mut robot) = aml_sim::cell::simulate(model, world, 0) {
        let _ = robot.delay(0.003, &StopFlag::default());
    }
}

/// A URDF, then after the first NUL byte (if any) a companion file: loaded, then simulated.
pub fn robot_files(data: &[u8]) {
    let (urdf, companion) = match data.iter().position(|&b| b == 0) {
        Some(at) => (&data[..at], Some(&data[at + 1..])),
        None => (data, None),
    };
    let Ok(urdf) = std::str::from_utf8(urdf) else { return };
    let companion = match companion.map(std::str::from_utf8) {
        Some(Ok(text)) => Some(text),
        Some(Err(_)) => return,
        None => None,
    };
    if let Ok(model) = RobotModel::load(urdf, companion, nowhere())
        && let Ok(world) = World::workcell()
    {
        simulate(&model, &world);
    }
}

/// A world file for the RS-1: loaded, then simulated.
pub fn world_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(world) = World::load(text, nowhere())
        && let Ok(model) = RobotModel::rs1()
    {
        simulate(&model, &world);
    }
}

/// A trace, read as `aml replay` and Python read one (also one cut short or damaged).
pub fn trace_file(data: &[u8]) {
    let _ = aml_sim::trace::TraceFile::from_bytes(data, "<fuzz>");
}

/// An AL program: parsed, printed, its syntax errors rendered; checked, lowered and compiled.
pub fn al_parse(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let parsed = aml_core::al::parse_al(text);
    let _ = aml_core::al::print::program(&parsed.stmts);
    let mut sources = aml_core::source::SourceMap::default();
    let id = sources.add("<fuzz>", text);
    for error in &parsed.errors {
        let _ = aml_core::diagnostics::Diagnostic::syntax(id, error).render(&sources, false);
    }
    // The checker and lowering, then AML's compiler on the tree: errors, never a panic.
    let mut interp = aml_core::eval::Interpreter::new();
    if let Err(errors) = interp.compile_in(aml_core::eval::Lang::Al, "<fuzz>", text, false) {
        for error in &errors {
            let _ = interp.render(error, false);
        }
    }
}
