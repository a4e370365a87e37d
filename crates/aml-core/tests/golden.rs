//! Golden tests over `test_data/`: every `*.aml` file is parsed or run and its result compared
//! with the `*.golden` file beside it.
//!
//! - `parse/ok`: must parse cleanly; the golden file holds the tree as S-expressions.
//! - `parse/err`: must have syntax errors; the golden file holds all of them, rendered.
//! - `eval/ok`: must run without error; the golden file holds the `DISPLAY` output and the
//!   value of the last expression statement.
//! - `eval/err`: must fail (syntax, compile or runtime); the golden file holds the output so
//!   far and the rendered error.
//!
//! Eval cases run with the kinematic test robot attached and the prelude loaded; a first line
//! `-- norobot` runs without the robot, `-- robot without part` with nothing between its
//! fingers. Regenerate the golden files with `UPDATE_GOLDEN=1`.

mod common;

use aml_core::eval::{CaptureOutput, Interpreter, Limits};
use aml_core::syntax::{self, print::program_to_sexpr};
use std::fmt::Write;
use std::path::{Path, PathBuf};

fn cases(dir: &str) -> Vec<PathBuf> {
    aml_golden::cases(&Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data").join(dir), "aml")
}

fn parse_case(name: &str, text: &str, expect_errors: bool) -> Result<String, String> {
    let parsed = syntax::parse(text);
    if expect_errors {
        if parsed.errors.is_empty() {
            return Err("expected syntax errors, found none".to_string());
        }
        let mut interp = Interpreter::new();
        match interp.compile(name, text) {
            Ok(_) => Err("the parser reported errors but compile accepted the source".to_string()),
            Err(errors) => Ok(errors.iter().map(|d| interp.render(d, false)).collect()),
        }
    } else if !parsed.errors.is_empty() {
        Err(format!("unexpected syntax errors: {:?}", parsed.errors))
    } else {
        Ok(program_to_sexpr(&parsed.program))
    }
}

fn eval_case(name: &str, text: &str, expect_error: bool) -> Result<String, String> {
    let mut interp = Interpreter::new();
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    interp.set_limits(Limits { max_steps: Some(1_000_000), max_call_depth: 500, ..Limits::default() });
    if text.starts_with("-- robot without part") {
        interp.attach_robot(Box::new(common::TestRobot::without_part()));
    } else if !text.starts_with("-- norobot") {
        interp.attach_robot(Box::new(common::TestRobot::new()));
    }
    if let Err(error) = interp.load_prelude() {
        return Err(format!("the prelude does not load: {error:?}"));
    }
    let result = match interp.compile(name, text) {
        Err(errors) => Err(errors.iter().map(|d| interp.render(d, false)).collect::<String>()),
        Ok(unit) => match interp.run(&unit) {
            Ok(value) => Ok(value),
            Err(error) => Err(interp.render_error(&error, false)),
        },
    };
    let mut out = output.take();
    match (result, expect_error) {
        (Ok(value), false) => {
            if let Some(value) = value {
                let _ = writeln!(out, "=> {}", value.repr());
            }
            Ok(out)
        }
        (Err(rendered), true) => {
            out.push_str("--- error ---\n");
            out.push_str(&rendered);
            Ok(out)
        }
        (Ok(_), true) => Err(format!("expected an error, but it ran; output:\n{out}")),
        (Err(rendered), false) => Err(format!("unexpected error:\n{out}{rendered}")),
    }
}

#[test]
fn golden() {
    let mut golden = aml_golden::Golden::new("cargo test -p aml-core --test golden");
    for (dir, runner) in [
        ("parse/ok", (|n: &str, t: &str| parse_case(n, t, false)) as fn(&str, &str) -> Result<String, String>),
        ("parse/err", |n, t| parse_case(n, t, true)),
        ("eval/ok", |n, t| eval_case(n, t, false)),
        ("eval/err", |n, t| eval_case(n, t, true)),
    ] {
        for path in cases(dir) {
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            match runner(&name, &text) {
                Ok(output) => golden.check(&path.with_extension("golden"), &output),
                Err(problem) => golden.fail(format!("{dir}/{name}: {problem}")),
            }
        }
    }
    golden.finish(150);
}
