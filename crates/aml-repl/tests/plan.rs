//! `aml plan`: the IPC plan format on standard output and the exit statuses (0 a plan, 1 none,
//! 2 bad PDDL or arguments, 4 the time limit), on the planner's own test tasks.

use std::path::{Path, PathBuf};
use std::process::Command;

fn data(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../aml-plan/test_data").join(path)
}

fn plan(args: &[&str], domain: &str, problem: &str) -> (Option<i32>, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_aml"))
        .arg("plan")
        .args(args)
        .arg(data(domain))
        .arg(data(problem))
        .output()
        .unwrap_or_else(|e| panic!("cannot run aml: {e}"));
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn a_plan_is_printed_in_the_ipc_format() {
    let (code, out, err) = plan(&[], "blocks/domain.pddl", "blocks/sussman.pddl");
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        out,
        "(unstack c a)\n(put-down c)\n(pick-up b)\n(stack b c)\n(pick-up a)\n(stack a b)\n; cost = 6 (unit cost)\n"
    );
    assert!(err.contains("expanded"), "{err}");
    // With its triangle table as comments: seven rows, the goal's last.
    let (code, out, _) = plan(&["--triangle"], "blocks/domain.pddl", "blocks/sussman.pddl");
    assert_eq!(code, Some(0));
    let table: Vec<&str> = out
        .lines()
        .filter(|l| l.strip_prefix(';').is_some_and(|r| r.trim_start().starts_with(|c: char| c.is_ascii_digit())))
        .collect();
    assert_eq!(table.len(), 7, "{out}");
    assert!(table[6].contains("(on b c)") && table[6].contains("(on a b)"), "{out}");
    let (code, out, _) = plan(&["--search", "gbfs"], "gripper/domain.pddl", "gripper/task01.pddl");
    assert_eq!(code, Some(0));
    assert!(out.lines().last().is_some_and(|l| l.starts_with("; cost = ")), "{out}");
}

#[test]
fn exit_statuses_say_how_planning_ended() {
    let (code, out, err) = plan(&[], "blocks/domain.pddl", "blocks/impossible.pddl");
    assert_eq!((code, out.as_str()), (Some(1), ""), "{err}");
    assert!(err.contains("no plan"), "{err}");
    let (code, _, err) = plan(&[], "blocks/domain.pddl", "err/problem_unknown_object.pddl");
    assert_eq!(code, Some(2));
    assert!(err.contains("problem_unknown_object.pddl: line 1, column 76: unknown object or constant 'z'"), "{err}");
    let (code, _, err) = plan(&["--search", "dfs"], "blocks/domain.pddl", "blocks/task01.pddl");
    assert_eq!(code, Some(2));
    assert!(err.contains("--search is bfs, ucs, astar, gbfs or gps"), "{err}");
    // Means-ends analysis giving up proves nothing: not 1.
    let (code, _, err) = plan(&["--search", "gps"], "blocks/domain.pddl", "blocks/impossible.pddl");
    assert_eq!(code, Some(4), "{err}");
    assert!(err.contains("proves nothing"), "{err}");
    let (code, _, err) = plan(&[], "blocks/domain.pddl", "blocks/missing.pddl");
    assert_eq!(code, Some(2), "{err}");
    // The limit is looked at every 256 expansions; blind search on 6 blocks needs thousands,
    // and 256 take longer than a nanosecond.
    let (code, _, err) = plan(&["--search", "bfs", "--time-limit", "1e-9"], "blocks/domain.pddl", "blocks/task06.pddl");
    assert_eq!(code, Some(4), "{err}");
    assert!(err.contains("time limit"), "{err}");
}
