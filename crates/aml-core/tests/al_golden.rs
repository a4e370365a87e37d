//! Golden tests of the AL parser over `test_data/al/`: every `parse/ok/*.al` must parse
//! cleanly (the golden file holds the tree as `aml_core::al::print` writes it), every
//! `parse/err/*.al` must not (the golden file holds its syntax errors, rendered as `aml
//! check` renders them). `table_9_7.al` is the textbook's Table 9.7 as its file prints it.
//! Regenerate with `UPDATE_GOLDEN=1`.

use aml_core::al::{parse_al, print};
use aml_core::diagnostics::Diagnostic;
use aml_core::source::SourceMap;
use std::path::Path;

fn case(name: &str, text: &str, expect_errors: bool) -> Result<String, String> {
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

#[test]
fn golden() {
    let mut golden = aml_golden::Golden::new("cargo test -p aml-core --test al_golden");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data/al/parse");
    for (dir, expect_errors) in [("ok", false), ("err", true)] {
        for path in aml_golden::cases(&root.join(dir), "al") {
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            match case(&name, &text, expect_errors) {
                Ok(output) => golden.check(&path.with_extension("golden"), &output),
                Err(problem) => golden.fail(format!("al/parse/{dir}/{name}: {problem}")),
            }
        }
    }
    golden.finish(8);
}
