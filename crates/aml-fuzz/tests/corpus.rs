//! The corpus the fuzzer grew (`crates/aml-fuzz/corpus/TARGET/`, kept by `scripts/fuzz`), and
//! the cases it found (`crates/aml-fuzz/found/TARGET/`, each once a crash, a hang or a blow-up),
//! run through their targets as regression tests: none may panic. Also checks that the
//! program generator does what it is for.

use std::path::{Path, PathBuf};

fn folder(kind: &str, target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(kind).join(target)
}

fn inputs(kind: &str, target: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(folder(kind, target))
        .map(|dir| dir.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    files.sort();
    files
}

/// Runs every input of one target kept in `kind`; a panic fails the test, naming the file.
/// Returns how many ran.
fn run_all(kind: &str, target: &str) -> usize {
    let (_, run) =
        aml_fuzz::TARGETS.into_iter().find(|(name, _)| *name == target).unwrap_or_else(|| panic!("no target {target}"));
    let mut failed = Vec::new();
    let files = inputs(kind, target);
    for path in &files {
        let data = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if std::panic::catch_unwind(|| run(&data)).is_err() {
            failed.push(path.display().to_string());
        }
    }
    assert!(failed.is_empty(), "these inputs panic: {failed:#?}");
    files.len()
}

/// The kept corpus of each target (one test each, so that they run side by side): it is
/// committed, so an empty one means it was lost, not that all is well.
macro_rules! corpus_tests {
    ($($target:ident),*) => {$(
        #[test]
        fn $target() {
            let ran = run_all("corpus", stringify!($target));
            assert!(ran >= 10, "only {ran} corpus inputs for {}; run scripts/fuzz to grow it", stringify!($target));
            run_all("found", stringify!($target));
        }
    )*};
}

corpus_tests!(parse_eval, robot_program, generated, robot_files, world_file, trace_file, al_parse);

/// Every target has its test above; the cases that once crashed or hung are kept in
/// `found/` (the fuzzer's, and those issue 17 found by hand: the operator and postfix chains
/// that overflowed the stack, the aggregate of shared halves that grew without bound, the
/// physics' panic on a huge box, traces that claimed more than they held).
#[test]
fn every_target_has_a_corpus_test_and_found_cases_are_kept() {
    assert_eq!(aml_fuzz::TARGETS.len(), 7, "a new target needs its corpus test");
    let found: usize = aml_fuzz::TARGETS.iter().map(|(t, _)| inputs("found", t).len()).sum();
    assert!(found >= 9, "only {found} found cases");
}

/// The generator exists so that most inputs parse: of programs made from 500 pseudo-random
/// inputs, at least 90 % compile, and they use the robot and every statement form.
#[test]
fn generated_programs_mostly_compile() {
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut compiled = 0;
    let mut seen = std::collections::BTreeSet::new();
    let total = 500;
    for _ in 0..total {
        let bytes: Vec<u8> = (0..512)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 24) as u8
            })
            .collect();
        let text = aml_fuzz::grammar::program(&bytes);
        for word in
            ["IF", "WHILE", "REPEAT", "FOR", "BEGIN", "TRY", "SUBR", "MOVE(", "MONITOR(", "BRANCH(", "COBEGIN", "WAIT("]
        {
            if text.contains(word) {
                seen.insert(word);
            }
        }
        let mut interp = aml_core::Interpreter::new();
        interp.bind_robot_names(
            &aml_sim::description::RobotModel::rs1().map(|m| m.info()).unwrap_or_else(|e| panic!("{e}")),
        );
        let _ = interp.load_prelude();
        if interp.compile("<generated>", &text).is_ok() {
            compiled += 1;
        } else if compiled < 3 {
            eprintln!("does not compile:\n{text}");
        }
    }
    assert!(compiled * 10 >= total * 9, "only {compiled} of {total} generated programs compile");
    assert_eq!(seen.len(), 12, "the generator never wrote some statement forms: {seen:?}");
}
