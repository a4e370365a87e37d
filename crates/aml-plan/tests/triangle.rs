//! The triangle table of the textbook's blocks-world plan (Fig. 10.14) and PLANEX's
//! monitoring on it: the error of section 10.5 (picking up B instead of A) is undone by
//! re-running STACK(B, C); luck skips steps; a state no kernel matches asks for a replan.

use aml_plan::{Domain, Execution, Heuristic, Outcome, Problem, Search, SearchLimits, Task, TriangleTable};
use std::cell::RefCell;
use std::path::Path;

fn sussman() -> (Task, Vec<usize>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data/blocks");
    let read = |p: &str| std::fs::read_to_string(root.join(p)).unwrap_or_else(|e| panic!("{p}: {e}"));
    let domain = Domain::parse(&read("domain.pddl")).unwrap_or_else(|e| panic!("{e}"));
    let problem = Problem::parse(&read("sussman.pddl"), &domain).unwrap_or_else(|e| panic!("{e}"));
    let task = Task::ground(&domain, &problem).unwrap_or_else(|e| panic!("{e}"));
    let Outcome::Plan(plan) = aml_plan::search(&task, Search::Astar, Heuristic::HMax, &SearchLimits::default()).0
    else {
        panic!("no plan")
    };
    (task, plan.actions)
}

fn names(task: &Task, facts: &[usize]) -> Vec<String> {
    let mut names: Vec<String> = facts.iter().map(|&f| task.facts[f].clone()).collect();
    names.sort();
    names
}

fn action(task: &Task, name: &str) -> usize {
    task.actions.iter().position(|a| a.name == name).unwrap_or_else(|| panic!("no action {name}"))
}

#[test]
fn the_table_holds_what_each_step_needs_from_whom() {
    let (task, plan) = sussman();
    let table = TriangleTable::new(&task, &plan);
    // Row 1, UNSTACK(C, A): all from the initial state.
    assert_eq!(names(&task, &table.cells[0][0]), ["clear c", "handempty", "on c a"]);
    // Row 4, STACK(B, C): HOLDING(B) from PICKUP(B) (step 3), CLEAR(C) from PUTDOWN(C) (step 2).
    assert_eq!(names(&task, &table.cells[3][3]), ["holding b"]);
    assert_eq!(names(&task, &table.cells[3][2]), ["clear c"]);
    // Row 7, the goal: ON(B, C) from step 4, ON(A, B) from step 6.
    assert_eq!(names(&task, &table.cells[6][4]), ["on b c"]);
    assert_eq!(names(&task, &table.cells[6][6]), ["on a b"]);
    // Kernel 1 is what the plan needs of the initial state; kernel 7 is the goal.
    assert_eq!(names(&task, &table.kernel(7)), ["on a b", "on b c"]);
    assert!(table.kernel(1).iter().all(|f| task.init.contains(f)));
    let text = table.display(&task).to_string();
    assert!(text.lines().count() == 8 && text.contains("[stack b c]"), "{text}");
}

#[test]
fn the_monitor_reruns_what_an_error_undid() {
    let (task, plan) = sussman();
    let table = TriangleTable::new(&task, &plan);
    let state = RefCell::new(task.initial_state());
    let mistaken = RefCell::new(false);
    let outcome = aml_plan::triangle::execute::<()>(
        &table,
        || Ok(state.borrow().clone()),
        |i| {
            let mut a = plan[i - 1];
            // The fifth step, PICKUP(A), picks up B (from C) the first time.
            if i == 5 && !*mistaken.borrow() {
                *mistaken.borrow_mut() = true;
                a = action(&task, "unstack b c");
            }
            let next = task.apply(&state.borrow(), a);
            *state.borrow_mut() = next;
            Ok(())
        },
        20,
    );
    assert_eq!(outcome, Ok(Execution::Done(vec![1, 2, 3, 4, 5, 4, 5, 6])));
}

#[test]
fn luck_skips_steps_and_a_lost_plan_asks_for_a_replan() {
    let (task, plan) = sussman();
    let table = TriangleTable::new(&task, &plan);
    // Someone else already took C off A and put it down: the monitor starts at PICKUP(B).
    let lucky = [action(&task, "unstack c a"), action(&task, "put-down c")]
        .iter()
        .fold(task.initial_state(), |s, &a| task.apply(&s, a));
    assert_eq!(table.highest_kernel(&lucky), Some(3));
    // B stacked on A instead of C: no kernel holds.
    let lost = [
        action(&task, "unstack c a"),
        action(&task, "put-down c"),
        action(&task, "pick-up b"),
        action(&task, "stack b a"),
    ]
    .iter()
    .fold(task.initial_state(), |s, &a| task.apply(&s, a));
    let state = RefCell::new(lost);
    let outcome = aml_plan::triangle::execute::<()>(&table, || Ok(state.borrow().clone()), |_| Ok(()), 20);
    assert_eq!(outcome, Ok(Execution::Replan(vec![])));
}
