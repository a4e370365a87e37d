//! AO*: heuristic search of an AND/OR graph (textbook section 10.3), as the textbook gives it.
//!
//! A problem is reduced by *connectors*: each leads to one successor (an OR choice among the
//! node's connectors) or to several that must all be solved (an AND arc), at the connector's
//! cost. Terminal nodes are solved; a node is solved when every node at the end of its marked
//! connector is. The graph is grown by expanding an unexpanded node on the marked solution
//! graph from the start, and each expansion's news is propagated to the ancestors (a node's h
//! becomes its cheapest connector's cost plus the h of its nodes, and that connector is
//! marked), until the start is solved or its h passes FUTILITY.

use std::collections::HashMap;
use std::hash::Hash;

/// A problem reduction: the cost of the arc, and the subproblems it leaves (one: an OR
/// choice; several: an AND arc).
#[derive(Clone, Debug, PartialEq)]
pub struct Connector<N> {
    /// The arc's own cost.
    pub cost: f64,
    /// The subproblems, all to be solved.
    pub to: Vec<N>,
}

/// An AND/OR search problem.
pub trait AndOrProblem {
    /// A problem description.
    type Node: Clone + Eq + Hash;
    /// Whether the problem is primitive (solved as it is).
    fn is_terminal(&self, node: &Self::Node) -> bool;
    /// The ways to reduce a problem (none: it cannot be solved).
    fn connectors(&self, node: &Self::Node) -> Vec<Connector<Self::Node>>;
    /// An estimate of the cost of solving it.
    fn h(&self, node: &Self::Node) -> f64;
}

struct Entry<N> {
    node: N,
    h: f64,
    solved: bool,
    expanded: bool,
    /// Connectors as indices of entries.
    connectors: Vec<(f64, Vec<usize>)>,
    marked: Option<usize>,
    parents: Vec<usize>,
}

/// A solution graph: for every node in it that is not terminal, the connector chosen.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution<N> {
    /// Its cost (the start's h when solved).
    pub cost: f64,
    /// The chosen reductions, from the start down (each node once).
    pub steps: Vec<(N, Connector<N>)>,
    /// How many nodes were expanded.
    pub expanded: usize,
}

/// Runs AO* from `start`; `None` when the start's h passes `futility` (or nothing solves it).
pub fn ao_star<P: AndOrProblem>(problem: &P, start: P::Node, futility: f64) -> Option<Solution<P::Node>> {
    let mut graph: Vec<Entry<P::Node>> = Vec::new();
    let mut index: HashMap<P::Node, usize> = HashMap::new();
    let mut add = |graph: &mut Vec<Entry<P::Node>>, node: P::Node, problem: &P| -> usize {
        if let Some(&i) = index.get(&node) {
            return i;
        }
        let terminal = problem.is_terminal(&node);
        let h = if terminal { 0.0 } else { problem.h(&node) };
        graph.push(Entry {
            node: node.clone(),
            h,
            solved: terminal,
            expanded: terminal,
            connectors: Vec::new(),
            marked: None,
            parents: Vec::new(),
        });
        index.insert(node, graph.len() - 1);
        graph.len() - 1
    };
    let init = add(&mut graph, start, problem);
    let mut expanded = 0;
    while !graph[init].solved && graph[init].h <= futility {
        // a. Follow the marked connectors from the start to an unexpanded node.
        let node = unexpanded_on_marked(&graph, init)?;
        expanded += 1;
        // b. Expand it; successors that are its ancestors are left out (no cycles).
        let ancestors = ancestors_of(&graph, node);
        let connectors = problem.connectors(&graph[node].node);
        graph[node].expanded = true;
        for connector in connectors {
            let mut to = Vec::with_capacity(connector.to.len());
            let mut cyclic = false;
            for successor in connector.to {
                let s = add(&mut graph, successor, problem);
                cyclic |= s == node || ancestors.contains(&s);
                to.push(s);
            }
            if cyclic {
                continue;
            }
            for &s in &to {
                if !graph[s].parents.contains(&node) {
                    graph[s].parents.push(node);
                }
            }
            graph[node].connectors.push((connector.cost, to));
        }
        if graph[node].connectors.is_empty() {
            graph[node].h = f64::INFINITY;
        }
        // c. Propagate to the ancestors, descendants first.
        let mut pending = vec![node];
        while let Some(current) = pick_without_pending_descendant(&graph, &mut pending) {
            let before = (graph[current].h, graph[current].solved);
            let best = graph[current]
                .connectors
                .iter()
                .enumerate()
                .map(|(i, (cost, to))| (i, cost + to.iter().map(|&s| graph[s].h).sum::<f64>()))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match best {
                Some((i, cost)) => {
                    graph[current].h = cost;
                    graph[current].marked = Some(i);
                    graph[current].solved = graph[current].connectors[i].1.iter().all(|&s| graph[s].solved);
                }
                None if graph[current].expanded && !graph[current].solved => graph[current].h = f64::INFINITY,
                None => {}
            }
            if (graph[current].h, graph[current].solved) != before || current == node {
                for &p in &graph[current].parents {
                    if !pending.contains(&p) {
                        pending.push(p);
                    }
                }
            }
        }
    }
    if !graph[init].solved {
        return None;
    }
    // The solution graph: the marked connectors from the start.
    let mut steps = Vec::new();
    let mut seen = vec![false; graph.len()];
    let mut stack = vec![init];
    while let Some(n) = stack.pop() {
        if std::mem::replace(&mut seen[n], true) {
            continue;
        }
        if let Some(i) = graph[n].marked {
            let (cost, to) = &graph[n].connectors[i];
            steps.push((
                graph[n].node.clone(),
                Connector { cost: *cost, to: to.iter().map(|&s| graph[s].node.clone()).collect() },
            ));
            stack.extend(to.iter().rev().copied());
        }
    }
    Some(Solution { cost: graph[init].h, steps, expanded })
}

/// An unexpanded node reached from `from` by marked connectors (the start itself first).
fn unexpanded_on_marked<N>(graph: &[Entry<N>], from: usize) -> Option<usize> {
    let mut stack = vec![from];
    let mut seen = vec![false; graph.len()];
    while let Some(n) = stack.pop() {
        if std::mem::replace(&mut seen[n], true) || graph[n].solved {
            continue;
        }
        if !graph[n].expanded {
            return Some(n);
        }
        if let Some(i) = graph[n].marked {
            stack.extend(graph[n].connectors[i].1.iter().rev().copied());
        }
    }
    None
}

fn ancestors_of<N>(graph: &[Entry<N>], node: usize) -> Vec<usize> {
    let mut found = Vec::new();
    let mut stack = graph[node].parents.clone();
    while let Some(p) = stack.pop() {
        if !found.contains(&p) {
            found.push(p);
            stack.extend(graph[p].parents.iter().copied());
        }
    }
    found
}

/// Takes from `pending` a node none of whose descendants is pending.
fn pick_without_pending_descendant<N>(graph: &[Entry<N>], pending: &mut Vec<usize>) -> Option<usize> {
    let position = pending
        .iter()
        .position(|&n| !pending.iter().any(|&other| other != n && ancestors_of(graph, other).contains(&n)));
    position.map(|i| pending.swap_remove(i))
}
