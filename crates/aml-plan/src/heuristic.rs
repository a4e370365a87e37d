//! Heuristics on the delete relaxation (add effects only, negative preconditions and goals
//! ignored): h_max (admissible), h_add, and h_FF (the relaxed plan extracted from h_add's best
//! supporters), computed by a generalised Dijkstra over facts.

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
}

impl Heuristic {
    /// By name: `blind`, `hmax`, `hadd`, `hff`.
    pub fn named(name: &str) -> Option<Heuristic> {
        Some(match name {
            "blind" => Heuristic::Blind,
            "hmax" => Heuristic::HMax,
            "hadd" => Heuristic::HAdd,
            "hff" => Heuristic::HFf,
            _ => return None,
        })
    }

    /// Whether it never overestimates.
    pub fn admissible(self) -> bool {
        matches!(self, Heuristic::Blind | Heuristic::HMax)
    }
}

const INFINITE: u64 = u64::MAX;

/// An evaluator of one heuristic on one task, with its scratch space.
#[derive(Debug)]
pub struct Evaluator<'t> {
    task: &'t Task,
    kind: Heuristic,
    /// For each fact, the actions that need it.
    needed_by: Vec<Vec<usize>>,
    fact_cost: Vec<u64>,
    supporter: Vec<usize>,
    unmet: Vec<usize>,
    action_cost: Vec<u64>,
    heap: BinaryHeap<Reverse<(u64, usize)>>,
    marked: Vec<bool>,
}

impl<'t> Evaluator<'t> {
    /// Prepares `kind` for `task`.
    pub fn new(task: &'t Task, kind: Heuristic) -> Evaluator<'t> {
        let mut needed_by = vec![Vec::new(); task.facts.len()];
        for (a, action) in task.actions.iter().enumerate() {
            for &f in &action.pre {
                needed_by[f].push(a);
            }
        }
        Evaluator {
            task,
            kind,
            needed_by,
            fact_cost: vec![INFINITE; task.facts.len()],
            supporter: vec![usize::MAX; task.facts.len()],
            unmet: vec![0; task.actions.len()],
            action_cost: vec![0; task.actions.len()],
            heap: BinaryHeap::new(),
            marked: vec![false; task.actions.len()],
        }
    }

    /// The estimate for `state`; `None` when the relaxation cannot reach the goal (a dead end).
    pub fn evaluate(&mut self, state: &[u64]) -> Option<u64> {
        if self.kind == Heuristic::Blind {
            return Some(0);
        }
        let max = self.kind == Heuristic::HMax;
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
                    self.fire(a);
                }
            }
        }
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
        let cost = self.action_cost[a].saturating_add(action.cost);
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
