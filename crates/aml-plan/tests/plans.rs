//! Plans for the blocks world and gripper tasks of `test_data/` by every search, each checked
//! by a validator of this file's own that works on the PDDL as read (the schemas, not the
//! grounded task): the actions applied from the initial state, preconditions tested, the goal
//! reached. Optimal searches agree on the length; the textbook's blocks world (Figs. 10.1,
//! 10.13) gets the textbook's plan.

use aml_plan::pddl::Literal;
use aml_plan::{Domain, Heuristic, Outcome, Problem, Search, SearchLimits, Task};
use std::collections::HashSet;
use std::path::Path;

fn load(domain: &str, problem: &str) -> (Domain, Problem) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data");
    let read = |p: &str| std::fs::read_to_string(root.join(p)).unwrap_or_else(|e| panic!("{p}: {e}"));
    let domain = Domain::parse(&read(domain)).unwrap_or_else(|e| panic!("{domain}: {e}"));
    let problem = Problem::parse(&read(problem), &domain).unwrap_or_else(|e| panic!("{problem}: {e}"));
    (domain, problem)
}

/// Applies the plan (`schema arg ...` per step) to the problem's initial state by the
/// domain's schemas; the error says which step failed and why.
fn validate(domain: &Domain, problem: &Problem, plan: &[String]) -> Result<(), String> {
    let mut state: HashSet<String> = problem
        .init
        .iter()
        .map(|a| std::iter::once(a.predicate.clone()).chain(a.args.clone()).collect::<Vec<_>>().join(" "))
        .collect();
    let ground = |l: &Literal, bind: &dyn Fn(&str) -> String| {
        std::iter::once(l.atom.predicate.clone())
            .chain(l.atom.args.iter().map(|a| bind(a)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let holds = |state: &HashSet<String>, l: &Literal, bind: &dyn Fn(&str) -> String| {
        let truth = if l.atom.predicate == "=" {
            bind(&l.atom.args[0]) == bind(&l.atom.args[1])
        } else {
            state.contains(&ground(l, bind))
        };
        truth != l.negated
    };
    for (n, step) in plan.iter().enumerate() {
        let words: Vec<&str> = step.split(' ').collect();
        let schema =
            domain.actions.iter().find(|a| a.name == words[0]).ok_or(format!("step {n}: no action {}", words[0]))?;
        if schema.parameters.len() != words.len() - 1 {
            return Err(format!("step {n}: {step} has the wrong number of arguments"));
        }
        let bind = |v: &str| {
            schema.parameters.iter().position(|p| p.name == v).map_or(v.to_string(), |i| words[i + 1].to_string())
        };
        if let Some(failed) = schema.precondition.iter().find(|l| !holds(&state, l, &bind)) {
            return Err(format!("step {n}: {step} needs {failed:?}"));
        }
        for l in schema.effect.iter().filter(|l| l.negated) {
            state.remove(&ground(l, &bind));
        }
        for l in schema.effect.iter().filter(|l| !l.negated) {
            state.insert(ground(l, &bind));
        }
    }
    let no_binding = |v: &str| v.to_string();
    match problem.goal.iter().find(|l| !holds(&state, l, &no_binding)) {
        Some(l) => Err(format!("the goal {l:?} does not hold at the end")),
        None => Ok(()),
    }
}

fn plan(domain: &Domain, problem: &Problem, search: Search, heuristic: Heuristic) -> Option<Vec<String>> {
    let task = Task::ground(domain, problem).unwrap_or_else(|e| panic!("{e}"));
    match aml_plan::search(&task, search, heuristic, &SearchLimits::default()).0 {
        Outcome::Plan(plan) => Some(plan.actions.iter().map(|&a| task.actions[a].name.clone()).collect()),
        Outcome::Unsolvable => None,
        other => panic!("{other:?}"),
    }
}

const CONFIGURATIONS: [(Search, Heuristic); 7] = [
    (Search::Bfs, Heuristic::Blind),
    (Search::Ucs, Heuristic::Blind),
    (Search::Astar, Heuristic::Blind),
    (Search::Astar, Heuristic::HMax),
    (Search::Astar, Heuristic::LmCut),
    (Search::Gbfs, Heuristic::HFf),
    (Search::Gbfs, Heuristic::HAdd),
];

#[test]
fn every_search_finds_valid_plans_and_the_optimal_ones_agree() {
    let tasks = [
        ("blocks/domain.pddl", "blocks/task01.pddl", 6),
        ("blocks/domain.pddl", "blocks/task02.pddl", 10),
        ("blocks/domain.pddl", "blocks/task03.pddl", 6),
        ("blocks/domain.pddl", "blocks/task04.pddl", 12),
        ("blocks/domain.pddl", "blocks/task05.pddl", 10),
        ("blocks/domain.pddl", "blocks/task06.pddl", 16),
        ("gripper/domain.pddl", "gripper/task01.pddl", 11),
        ("gripper/domain.pddl", "gripper/task02.pddl", 17),
    ];
    for (domain_file, problem_file, optimum) in tasks {
        let (domain, problem) = load(domain_file, problem_file);
        for (search, heuristic) in CONFIGURATIONS {
            let found = plan(&domain, &problem, search, heuristic).unwrap_or_else(|| panic!("{problem_file}: no plan"));
            validate(&domain, &problem, &found)
                .unwrap_or_else(|e| panic!("{problem_file} {search:?} {heuristic:?}: {e}"));
            let optimal = search != Search::Gbfs;
            if optimal {
                // The admissible estimates of the start: h_max <= LM-cut <= the optimum.
                let task = Task::ground(&domain, &problem).unwrap_or_else(|e| panic!("{e}"));
                let init = task.initial_state();
                let estimate = |h| aml_plan::heuristic::Evaluator::new(&task, h).evaluate(&init).unwrap_or(u64::MAX);
                let (hmax, lmcut) = (estimate(Heuristic::HMax), estimate(Heuristic::LmCut));
                assert!(hmax <= lmcut && lmcut <= optimum as u64, "{problem_file}: h_max {hmax}, LM-cut {lmcut}");
            }
            if optimal {
                assert_eq!(found.len(), optimum, "{problem_file} {search:?} {heuristic:?}: {found:?}");
            } else {
                assert!(found.len() >= optimum);
            }
        }
    }
}

#[test]
fn the_textbook_blocks_world_gets_the_textbook_plan() {
    let (domain, problem) = load("blocks/domain.pddl", "blocks/sussman.pddl");
    let found = plan(&domain, &problem, Search::Astar, Heuristic::HMax).unwrap_or_else(|| panic!("no plan"));
    assert_eq!(found, ["unstack c a", "put-down c", "pick-up b", "stack b c", "pick-up a", "stack a b"]);
    validate(&domain, &problem, &found).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn an_impossible_goal_is_proven_unsolvable() {
    let (domain, problem) = load("blocks/domain.pddl", "blocks/impossible.pddl");
    for (search, heuristic) in CONFIGURATIONS {
        assert_eq!(plan(&domain, &problem, search, heuristic), None, "{search:?} {heuristic:?}");
    }
}

#[test]
fn the_validator_refuses_a_wrong_plan() {
    let (domain, problem) = load("blocks/domain.pddl", "blocks/sussman.pddl");
    let wrong = ["pick-up b", "stack b c"].map(String::from);
    assert!(validate(&domain, &problem, &wrong).is_err());
    let short = ["unstack c a", "put-down c"].map(String::from);
    assert!(validate(&domain, &problem, &short).is_err_and(|e| e.contains("goal")));
}

#[test]
fn means_ends_analysis_finds_valid_plans_not_always_short_ones() {
    use aml_plan::gps::{GpsLimits, means_ends};
    for (domain_file, problem_file) in [
        ("blocks/domain.pddl", "blocks/sussman.pddl"),
        ("blocks/domain.pddl", "blocks/task01.pddl"),
        ("blocks/domain.pddl", "blocks/task04.pddl"),
        ("gripper/domain.pddl", "gripper/task01.pddl"),
    ] {
        let (domain, problem) = load(domain_file, problem_file);
        let task = Task::ground(&domain, &problem).unwrap_or_else(|e| panic!("{e}"));
        let Outcome::Plan(plan) = means_ends(&task, &GpsLimits::default()) else { panic!("{problem_file}: no plan") };
        let steps: Vec<String> = plan.actions.iter().map(|&a| task.actions[a].name.clone()).collect();
        validate(&domain, &problem, &steps).unwrap_or_else(|e| panic!("{problem_file}: {e}: {steps:?}"));
        if problem_file.ends_with("sussman.pddl") {
            // The anomaly: one goal at a time undoes the other on the way; 6 steps suffice.
            assert!(steps.len() > 6, "{steps:?}");
        }
    }
    // On a goal no plan reaches it gives up, which proves nothing (it is incomplete).
    let (domain, problem) = load("blocks/domain.pddl", "blocks/impossible.pddl");
    let task = Task::ground(&domain, &problem).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(means_ends(&task, &GpsLimits::default()), Outcome::GaveUp);
}
