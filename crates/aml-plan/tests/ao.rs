//! AO* on small AND/OR graphs whose best solution graphs are known: an optimistic OR branch
//! explored and abandoned for an AND arc, FUTILITY, an unsolvable start, and a cycle.

use aml_plan::ao::{AndOrProblem, Connector, ao_star};
use std::collections::HashMap;

/// A graph given as a table: each node's connectors (cost, subproblems), its h, terminals.
struct Table {
    connectors: HashMap<&'static str, Vec<(f64, Vec<&'static str>)>>,
    h: HashMap<&'static str, f64>,
    terminals: Vec<&'static str>,
}

impl AndOrProblem for Table {
    type Node = &'static str;
    fn is_terminal(&self, node: &&'static str) -> bool {
        self.terminals.contains(node)
    }
    fn connectors(&self, node: &&'static str) -> Vec<Connector<&'static str>> {
        self.connectors
            .get(node)
            .map_or(Vec::new(), |cs| cs.iter().map(|(cost, to)| Connector { cost: *cost, to: to.clone() }).collect())
    }
    fn h(&self, node: &&'static str) -> f64 {
        self.h.get(node).copied().unwrap_or(0.0)
    }
}

/// A: either B (cost 1), or C and D together (cost 2). B looks cheap (h 1) but its cheap way
/// (G) is a dead end and its other costs 5; C and D each cost 1 to their terminals.
fn example() -> Table {
    Table {
        connectors: HashMap::from([
            ("A", vec![(1.0, vec!["B"]), (2.0, vec!["C", "D"])]),
            ("B", vec![(1.0, vec!["G"]), (5.0, vec!["T1"])]),
            ("C", vec![(1.0, vec!["T2"])]),
            ("D", vec![(1.0, vec!["T3"])]),
        ]),
        h: HashMap::from([("B", 1.0), ("C", 1.0), ("D", 1.0), ("G", 1.0)]),
        terminals: vec!["T1", "T2", "T3"],
    }
}

#[test]
fn the_and_arc_wins_once_the_optimistic_branch_is_found_out() {
    let solution = ao_star(&example(), "A", 100.0).unwrap_or_else(|| panic!("no solution"));
    assert_eq!(solution.cost, 4.0);
    let steps: Vec<(&str, Vec<&str>)> = solution.steps.iter().map(|(n, c)| (*n, c.to.clone())).collect();
    assert_eq!(steps, [("A", vec!["C", "D"]), ("C", vec!["T2"]), ("D", vec!["T3"])]);
    // B and G were looked at first (h said B was cheaper), then C and D.
    assert_eq!(solution.expanded, 5);
}

#[test]
fn futility_and_unsolvable_starts_give_no_solution() {
    assert_eq!(ao_star(&example(), "A", 3.0), None);
    let mut dead = example();
    dead.connectors.insert("C", vec![]);
    dead.connectors.insert("B", vec![(1.0, vec!["G"])]);
    assert_eq!(ao_star(&dead, "A", 100.0), None);
}

#[test]
fn arcs_back_to_an_ancestor_are_left_out() {
    let table = Table {
        connectors: HashMap::from([("X", vec![(1.0, vec!["Y"])]), ("Y", vec![(1.0, vec!["X"]), (3.0, vec!["T"])])]),
        h: HashMap::new(),
        terminals: vec!["T"],
    };
    let solution = ao_star(&table, "X", 100.0).unwrap_or_else(|| panic!("no solution"));
    assert_eq!(solution.cost, 4.0);
    assert_eq!(solution.steps.len(), 2);
}
