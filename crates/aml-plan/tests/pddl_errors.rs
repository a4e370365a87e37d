//! Every kind of bad PDDL is refused with the line, column and what was expected:
//! `test_data/err/NAME.pddl` against `NAME.golden` (regenerate with `UPDATE_GOLDEN=1`). A case
//! that defines a problem is read against the blocks domain.

use aml_plan::{Domain, Problem};
use std::path::Path;

#[test]
fn bad_pddl_is_refused_with_its_place() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data");
    let blocks = std::fs::read_to_string(root.join("blocks/domain.pddl")).unwrap_or_else(|e| panic!("{e}"));
    let blocks = Domain::parse(&blocks).unwrap_or_else(|e| panic!("the blocks domain: {e}"));
    let mut golden = aml_golden::Golden::new("cargo test -p aml-plan --test pddl_errors");
    for path in aml_golden::cases(&root.join("err"), "pddl") {
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{e}"));
        let result = if text.contains("(problem") {
            Problem::parse(&text, &blocks).map(|_| ())
        } else {
            Domain::parse(&text).map(|_| ())
        };
        match result {
            Ok(()) => golden.fail(format!("{}: read, but should have been refused", path.display())),
            Err(error) => golden.check(&path.with_extension("golden"), &format!("{error}\n")),
        }
    }
    golden.finish(15);
}
