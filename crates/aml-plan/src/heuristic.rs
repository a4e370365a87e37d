//! Heuristics on the delete relaxation (add effects only, negative preconditions and goals
//! ignored): h_max (admissible), h_add, h_FF (the relaxed plan extracted from h_add's best
//! supporters), computed by a generalised Dijkstra over facts, and LM-cut (admissible, and
//! at least h_max: Helmert and Domshlak's landmark cuts, each found on h_max's justification
//! graph).

use crate::task::Task;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Which estimate of the cost to the goal a search uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Heuristic {
    /// 0 everywhere (blind search).
    Blind,
    /// The most expensive goal fact in the relaxation: admissible.
    HMax,
    /// The sum of the goal facts' relaxed costs.
    HAdd,
    /// The cost of a relaxed plan.
    HFf,
    /// The sum of the costs of disjunctive action landmarks cut one by one: admissible.
    LmCut,
}

impl Heuristic {
    /// By name: `blind`, `hmax`, `hadd`, `hff`.
    pub fn named(name: &str) -> Option<Heuristic> {
        Some(match name {
            "blind" => Heuristic::Blind,
            "hmax" => Heuristic::HMax,
            "hadd" => Heuristic::HAdd,
            "hff" => Heuristic::HFf,
            "lmcut" => Heuristic::LmCut,
            _ => return None,
        })
    }

    /// Whether it never overestimates.
    pub fn admissible(self) -> bool {
        matches!(self, Heuristic::Blind | Heuristic::HMax | Heuristic::LmCut)
    }
}

const INFINITE: u64 = u64::MAX;

/// An evaluator of one heuristic on one task, with its scratch space.
#[derive(Debug)]
pub struct Evaluator<'t> {
    task: &'t Task,
    kind: Heuristic,
    /// For each fact, the actions that need it ...
    needed_by: Vec<Vec<usize>>,
    /// ... and those that add it.
    added_by: Vec<Vec<usize>>,
    fact_cost: Vec<u64>,
    supporter: Vec<usize>,
    unmet: Vec<usize>,
    action_cost: Vec<u64>,
    heap: BinaryHeap<Reverse<(u64, usize)>>,
    marked: Vec<bool>,
    /// LM-cut's action costs, lowered cut by cut.
    cut_cost: Vec<u64>,
}

impl<'t> Evaluator<'t> {
    /// Prepares `kind` for `task`.
    pub fn new(task: &'t Task, kind: Heuristic) -> Evaluator<'t> {
        let mut needed_by = vec![Vec::new(); task.facts.len()];
        let mut added_by = vec![Vec::new(); task.facts.len()];
        for (a, action) in task.actions.iter().enumerate() {
            for &f in &action.pre {
                needed_by[f].push(a);
            }
            for &f in &action.add {
                added_by[f].push(a);
            }
        }
        Evaluator {
            task,
            kind,
            needed_by,
            added_by,
            fact_cost: vec![INFINITE; task.facts.len()],
            supporter: vec![usize::MAX; task.facts.len()],
            unmet: vec![0; task.actions.len()],
            action_cost: vec![0; task.actions.len()],
            heap: BinaryHeap::new(),
            marked: vec![false; task.actions.len()],
            cut_cost: vec![0; task.actions.len()],
        }
    }

    /// The estimate for `state`; `None` when the relaxation cannot reach the goal (a dead end).
    pub fn evaluate(&mut self, state: &[u64]) -> Option<u64> {
        match self.kind {
            Heuristic::Blind => return Some(0),
            Heuristic::LmCut => return self.lm_cut(state),
            _ => {}
        }
        let max = self.kind == Heuristic::HMax;
        let task = self.task;
        self.explore(state, max, None);
        let mut h = 0u64;
        for &g in &task.goal {
            let c = self.fact_cost[g];
            if c == INFINITE {
                return None;
            }
            h = if max { h.max(c) } else { h.saturating_add(c) };
        }
        if self.kind == Heuristic::HFf {
            h = self.relaxed_plan_cost();
        }
        Some(h)
    }

    /// Action `a`'s preconditions are all reached: its add effects are reached at its cost.
    fn fire(&mut self, a: usize) {
        let action = &self.task.actions[a];
        let own = if self.kind == Heuristic::LmCut { self.cut_cost[a] } else { action.cost };
        let cost = self.action_cost[a].saturating_add(own);
        for &q in &action.add {
            if cost < self.fact_cost[q] {
                self.fact_cost[q] = cost;
                self.supporter[q] = a;
                self.heap.push(Reverse((cost, q)));
            }
        }
    }

    /// The cost of the relaxed plan made of the goal facts' best supporters, and theirs.
    fn relaxed_plan_cost(&mut self) -> u64 {
        self.marked.fill(false);
        let mut stack: Vec<usize> = self.task.goal.clone();
        let mut seen = vec![false; self.task.facts.len()];
        let mut cost = 0u64;
        while let Some(f) = stack.pop() {
            if seen[f] {
                continue;
            }
            seen[f] = true;
            let a = self.supporter[f];
            if a == usize::MAX || self.fact_cost[f] == 0 {
                continue;
            }
            if !self.marked[a] {
                self.marked[a] = true;
                cost += self.task.actions[a].cost;
                stack.extend(self.task.actions[a].pre.iter().copied());
            }
        }
        cost
    }
}

impl Evaluator<'_> {
    /// The relaxed costs of every fact from `state` (`fact_cost`, with h_add's best
    /// supporters), an action's cost being the max (h_max) or sum (h_add) of its
    /// preconditions' plus its own (LM-cut's current cost for LM-cut); with `pcf`, also every
    /// action's costliest precondition (`None` for none, or when one is unreachable).
    fn explore(&mut self, state: &[u64], max: bool, mut pcf: Option<&mut [Option<usize>]>) {
        let task = self.task;
        self.fact_cost.fill(INFINITE);
        self.heap.clear();
        for f in 0..task.facts.len() {
            if Task::holds(state, f) {
                self.fact_cost[f] = 0;
                self.supporter[f] = usize::MAX;
                self.heap.push(Reverse((0, f)));
            }
        }
        for (a, action) in task.actions.iter().enumerate() {
            self.unmet[a] = action.pre.len();
            self.action_cost[a] = 0;
            if let Some(pcf) = pcf.as_deref_mut() {
                pcf[a] = None;
            }
            if action.pre.is_empty() {
                self.fire(a);
            }
        }
        while let Some(Reverse((cost, f))) = self.heap.pop() {
            if cost > self.fact_cost[f] {
                continue;
            }
            for i in 0..self.needed_by[f].len() {
                let a = self.needed_by[f][i];
                self.action_cost[a] =
                    if max { self.action_cost[a].max(cost) } else { self.action_cost[a].saturating_add(cost) };
                self.unmet[a] -= 1;
                if self.unmet[a] == 0 {
                    // Facts come out in order of cost: the last precondition met is the costliest.
                    if let Some(pcf) = pcf.as_deref_mut() {
                        pcf[a] = Some(f);
                    }
                    self.fire(a);
                }
            }
        }
    }

    /// LM-cut: while the goal costs something under h_max, cut the justification graph
    /// between the state and the goal's zone, add the cheapest action of the cut, and lower
    /// the cut's actions by it.
    fn lm_cut(&mut self, state: &[u64]) -> Option<u64> {
        let task = self.task;
        for (a, action) in task.actions.iter().enumerate() {
            self.cut_cost[a] = action.cost;
        }
        let mut pcf: Vec<Option<usize>> = vec![None; task.actions.len()];
        let mut zone = vec![false; task.facts.len()];
        let mut reached = vec![false; task.facts.len()];
        let mut by_pcf: Vec<Vec<usize>> = vec![Vec::new(); task.facts.len()];
        let mut from_nothing: Vec<usize> = Vec::new();
        let mut total = 0u64;
        loop {
            self.explore(state, true, Some(&mut pcf));
            let goal_cost = task.goal.iter().map(|&g| self.fact_cost[g]).max().unwrap_or(0);
            if goal_cost == INFINITE {
                return None;
            }
            if goal_cost == 0 {
                return Some(total);
            }
            // The goal's zone: the goal facts h_max leans on (the costliest), and whatever
            // reaches the zone by actions of cost 0.
            zone.fill(false);
            let mut stack: Vec<usize> =
                task.goal.iter().copied().filter(|&g| self.fact_cost[g] == goal_cost).take(1).collect();
            for &g in &stack {
                zone[g] = true;
            }
            for list in by_pcf.iter_mut() {
                list.clear();
            }
            from_nothing.clear();
            for (a, choice) in pcf.iter().enumerate() {
                // Only what the relaxation reaches is in the graph.
                if self.unmet[a] != 0 {
                    continue;
                }
                match choice {
                    Some(p) => by_pcf[*p].push(a),
                    None => from_nothing.push(a),
                }
            }
            while let Some(q) = stack.pop() {
                // Actions of cost 0 adding q bring their costliest precondition into the zone.
                for i in 0..self.added_by[q].len() {
                    let a = self.added_by[q][i];
                    if self.unmet[a] == 0
                        && self.cut_cost[a] == 0
                        && let Some(p) = pcf[a]
                        && !zone[p]
                    {
                        zone[p] = true;
                        stack.push(p);
                    }
                }
            }
            // From the state forward, not into the zone: the actions that cross into it are
            // the cut.
            reached.fill(false);
            let mut frontier: Vec<usize> = Vec::new();
            for f in 0..task.facts.len() {
                if Task::holds(state, f) && !zone[f] {
                    reached[f] = true;
                    frontier.push(f);
                }
            }
            let mut cut: Vec<usize> = Vec::new();
            let visit = |a: usize, frontier: &mut Vec<usize>, reached: &mut Vec<bool>, cut: &mut Vec<usize>| {
                let mut crosses = false;
                for &q in &task.actions[a].add {
                    if zone[q] {
                        crosses = true;
                    } else if !reached[q] {
                        reached[q] = true;
                        frontier.push(q);
                    }
                }
                if crosses {
                    cut.push(a);
                }
            };
            for &a in &from_nothing {
                visit(a, &mut frontier, &mut reached, &mut cut);
            }
            while let Some(f) = frontier.pop() {
                for &a in &by_pcf[f] {
                    visit(a, &mut frontier, &mut reached, &mut cut);
                }
            }
            cut.sort_unstable();
            cut.dedup();
            let Some(least) = cut.iter().map(|&a| self.cut_cost[a]).min() else {
                // Cannot happen for a goal of positive cost; stop rather than loop.
                return Some(total);
            };
            total += least;
            for &a in &cut {
                self.cut_cost[a] -= least;
            }
        }
    }
}
