//! Golden tests of AL over `test_data/al/`:
//!
//! - `parse/ok/*.al` must parse cleanly (the golden file holds the tree as
//!   `aml_core::al::print` writes it), `parse/err/*.al` must not (the golden file holds its
//!   syntax errors, rendered as `aml check` renders them);
//! - `check/err/*.al` parse but fail the checker of names, types and units (the golden file
//!   holds its errors as `aml check` renders them);
//! - `eval/ok/*.al` run without a robot (the golden file holds what they PRINT);
//!   `eval/err/*.al` end in an error (the golden file holds the output and the error);
//! - Table 9.7, `scripts/table_9_7.al` (the textbook's program as its file prints it): its
//!   tree (`parse/table_9_7.golden`) and the AML tree it lowers to (`lower/table_9_7.golden`).
//!
//! Regenerate with `UPDATE_GOLDEN=1`.

use aml_core::al::lower::{Context, lower};
use aml_core::al::{parse_al, print};
use aml_core::diagnostics::Diagnostic;
use aml_core::eval::{CaptureOutput, Interpreter, Lang, Limits};
use aml_core::source::SourceMap;
use aml_core::syntax::print::program_to_sexpr;
use std::path::Path;

fn parse_case(name: &str, text: &str, expect_errors: bool) -> Result<String, String> {
    let parsed = parse_al(text);
    match (parsed.errors.is_empty(), expect_errors) {
        (true, false) => Ok(print::program(&parsed.stmts)),
        (false, true) => {
            let mut sources = SourceMap::default();
            let id = sources.add(name, text);
            Ok(parsed.errors.iter().map(|e| Diagnostic::syntax(id, e).render(&sources, false)).collect())
        }
        (true, true) => Err("expected syntax errors, found none".to_string()),
        (false, false) => Err(format!("unexpected syntax errors: {:?}", parsed.errors)),
    }
}

fn check_case(name: &str, text: &str) -> Result<String, String> {
    if !parse_al(text).errors.is_empty() {
        return Err("a check case must parse".to_string());
    }
    // As hosts make it: with the prelude, whose names AL may not take.
    let mut interp = Interpreter::new();
    interp.load_prelude().map_err(|e| format!("the prelude does not load: {e:?}"))?;
    match interp.compile_in(Lang::Al, name, text, false) {
        Ok(_) => Err("expected errors of names, types or units, found none".to_string()),
        Err(errors) => Ok(errors.iter().map(|d| interp.render(d, false)).collect()),
    }
}

fn eval_case(name: &str, text: &str, expect_error: bool) -> Result<String, String> {
    let mut interp = Interpreter::new();
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    interp.set_limits(Limits { max_steps: Some(1_000_000), max_call_depth: 500, ..Limits::default() });
    let result = match interp.compile_in(Lang::Al, name, text, false) {
        Err(errors) => Err(errors.iter().map(|d| interp.render(d, false)).collect::<String>()),
        Ok(unit) => interp.run(&unit).map(|_| ()).map_err(|error| interp.render_error(&error, false)),
    };
    let mut out = output.take();
    match (result, expect_error) {
        (Ok(()), false) => Ok(out),
        (Err(rendered), true) => {
            out.push_str("--- error ---\n");
            out.push_str(&rendered);
            Ok(out)
        }
        (Ok(()), true) => Err(format!("expected an error, but it ran; output:\n{out}")),
        (Err(rendered), false) => Err(format!("unexpected error:\n{out}{rendered}")),
    }
}

#[test]
fn golden() {
    let mut golden = aml_golden::Golden::new("cargo test -p aml-core --test al_golden");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data/al");
    type Runner = fn(&str, &str) -> Result<String, String>;
    let runners: [(&str, Runner); 5] = [
        ("parse/ok", |n, t| parse_case(n, t, false)),
        ("parse/err", |n, t| parse_case(n, t, true)),
        ("check/err", check_case),
        ("eval/ok", |n, t| eval_case(n, t, false)),
        ("eval/err", |n, t| eval_case(n, t, true)),
    ];
    for (dir, runner) in runners {
        for path in aml_golden::cases(&root.join(dir), "al") {
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            match runner(&name, &text) {
                Ok(output) => golden.check(&path.with_extension("golden"), &output),
                Err(problem) => golden.fail(format!("al/{dir}/{name}: {problem}")),
            }
        }
    }
    // Table 9.7 as the program the README runs.
    let table = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/table_9_7.al");
    let text = std::fs::read_to_string(&table).unwrap_or_default();
    match parse_case("table_9_7.al", &text, false) {
        Ok(tree) => golden.check(&root.join("parse/table_9_7.golden"), &tree),
        Err(problem) => golden.fail(format!("scripts/table_9_7.al: {problem}")),
    }
    let lowered = lower(&parse_al(&text).stmts, 1, &mut Context::default(), &|_| None);
    if lowered.errors.is_empty() {
        golden.check(&root.join("lower/table_9_7.golden"), &program_to_sexpr(&lowered.program));
    } else {
        golden.fail(format!("scripts/table_9_7.al does not check: {:?}", lowered.errors));
    }
    golden.finish(14);
}
