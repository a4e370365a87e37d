//! State-space search (textbook section 10.3) over a ground [`Task`]: breadth-first,
//! uniform-cost, A* and greedy best-first, with time and memory (state count) limits.
//!
//! States are bit sets kept once each in a table; a node is a state's index, its parent and
//! the action that reached it, and its cost. A* and uniform-cost are optimal (A* with an
//! admissible heuristic); breadth-first is optimal for unit costs; greedy best-first is not.

use crate::heuristic::{Evaluator, Heuristic};
use crate::task::{State, Task};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, VecDeque};
use std::time::{Duration, Instant};

/// Which search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Search {
    /// Breadth-first.
    Bfs,
    /// Uniform-cost (Dijkstra).
    Ucs,
    /// A*: by g + h.
    Astar,
    /// Greedy best-first: by h.
    Gbfs,
}

impl Search {
    /// By name: `bfs`, `ucs`, `astar`, `gbfs`.
    pub fn named(name: &str) -> Option<Search> {
        Some(match name {
            "bfs" => Search::Bfs,
            "ucs" => Search::Ucs,
            "astar" => Search::Astar,
            "gbfs" => Search::Gbfs,
            _ => return None,
        })
    }
}

/// When a search gives up.
#[derive(Clone, Copy, Debug)]
pub struct SearchLimits {
    /// Wall time.
    pub time: Option<Duration>,
    /// The most states kept.
    pub max_states: usize,
    /// Asked every 256 expansions, with the clock: whether the caller wants the search to
    /// stop (an interpreter's Ctrl-C or time limit).
    pub stop: Option<fn() -> bool>,
}

impl Default for SearchLimits {
    fn default() -> SearchLimits {
        SearchLimits { time: None, max_states: 20_000_000, stop: None }
    }
}

/// What a search did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// States expanded.
    pub expanded: u64,
    /// States generated (successors made).
    pub generated: u64,
    /// Distinct states kept.
    pub states: u64,
    /// Wall time (s).
    pub seconds: f64,
}

/// A plan: actions (indices into [`Task::actions`]) in order, and its cost.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// The actions.
    pub actions: Vec<usize>,
    /// Their total cost.
    pub cost: u64,
}

/// How a search ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// A plan.
    Plan(Plan),
    /// Every reachable state was searched: no plan exists.
    Unsolvable,
    /// The time limit passed.
    OutOfTime,
    /// The state limit was reached.
    OutOfMemory,
    /// An incomplete method (means-ends analysis) found no plan: that proves nothing.
    GaveUp,
    /// The caller's stop hook asked it to stop.
    Stopped,
}

struct Node {
    parent: u32,
    action: u32,
    g: u64,
}

struct Space {
    states: Vec<State>,
    index: HashMap<State, u32>,
    nodes: Vec<Node>,
}

impl Space {
    /// The node of `state`, new or known, and whether it is new.
    fn add(&mut self, state: State, parent: u32, action: u32, g: u64) -> (u32, bool) {
        if let Some(&id) = self.index.get(&state) {
            return (id, false);
        }
        let id = self.states.len() as u32;
        self.index.insert(state.clone(), id);
        self.states.push(state);
        self.nodes.push(Node { parent, action, g });
        (id, true)
    }

    fn plan(&self, mut id: u32) -> Plan {
        let cost = self.nodes[id as usize].g;
        let mut actions = Vec::new();
        while self.nodes[id as usize].parent != u32::MAX {
            actions.push(self.nodes[id as usize].action as usize);
            id = self.nodes[id as usize].parent;
        }
        actions.reverse();
        Plan { actions, cost }
    }
}

/// Searches `task` for a plan.
pub fn search(task: &Task, search: Search, heuristic: Heuristic, limits: &SearchLimits) -> (Outcome, Stats) {
    let start = Instant::now();
    let mut stats = Stats::default();
    let outcome =
        if task.unsolvable { Outcome::Unsolvable } else { run(task, search, heuristic, limits, &mut stats, start) };
    stats.seconds = start.elapsed().as_secs_f64();
    (outcome, stats)
}

fn run(
    task: &Task,
    search: Search,
    heuristic: Heuristic,
    limits: &SearchLimits,
    stats: &mut Stats,
    start: Instant,
) -> Outcome {
    let mut space = Space { states: Vec::new(), index: HashMap::new(), nodes: Vec::new() };
    let mut evaluator =
        Evaluator::new(task, if search == Search::Bfs || search == Search::Ucs { Heuristic::Blind } else { heuristic });
    let init = task.initial_state();
    let Some(h0) = evaluator.evaluate(&init) else { return Outcome::Unsolvable };
    let (root, _) = space.add(init, u32::MAX, u32::MAX, 0);
    let out_of_time = |stats: &Stats| -> Option<Outcome> {
        if !stats.expanded.is_multiple_of(256) {
            return None;
        }
        if limits.stop.is_some_and(|stop| stop()) {
            return Some(Outcome::Stopped);
        }
        limits.time.is_some_and(|t| start.elapsed() >= t).then_some(Outcome::OutOfTime)
    };
    if search == Search::Bfs {
        if task.is_goal(&space.states[0]) {
            return Outcome::Plan(space.plan(root));
        }
        let mut queue = VecDeque::from([root]);
        while let Some(id) = queue.pop_front() {
            stats.expanded += 1;
            if let Some(end) = out_of_time(stats) {
                return end;
            }
            let g = space.nodes[id as usize].g;
            for a in 0..task.actions.len() {
                if !task.applicable(&space.states[id as usize], a) {
                    continue;
                }
                stats.generated += 1;
                let next = task.apply(&space.states[id as usize], a);
                let (child, new) = space.add(next, id, a as u32, g + task.actions[a].cost);
                if new {
                    stats.states = space.states.len() as u64;
                    if task.is_goal(&space.states[child as usize]) {
                        return Outcome::Plan(space.plan(child));
                    }
                    if space.states.len() >= limits.max_states {
                        return Outcome::OutOfMemory;
                    }
                    queue.push_back(child);
                }
            }
        }
        return Outcome::Unsolvable;
    }
    // Best-first: the key is (g + h, h) for A*, (g) for uniform-cost, (h, g) for greedy; ties
    // go to the older node, so runs are deterministic.
    let key = |g: u64, h: u64| match search {
        Search::Astar => (g.saturating_add(h), h),
        Search::Gbfs => (h, g),
        _ => (g, 0),
    };
    let mut open: BinaryHeap<Reverse<((u64, u64), u32)>> = BinaryHeap::new();
    let mut h_of: Vec<u64> = vec![h0];
    let mut closed: Vec<bool> = vec![false];
    open.push(Reverse((key(0, h0), root)));
    while let Some(Reverse(((_, _), id))) = open.pop() {
        let idx = id as usize;
        if closed[idx] {
            continue;
        }
        closed[idx] = true;
        if task.is_goal(&space.states[idx]) {
            return Outcome::Plan(space.plan(id));
        }
        stats.expanded += 1;
        if let Some(end) = out_of_time(stats) {
            return end;
        }
        let g = space.nodes[idx].g;
        for a in 0..task.actions.len() {
            if !task.applicable(&space.states[idx], a) {
                continue;
            }
            stats.generated += 1;
            let next = task.apply(&space.states[idx], a);
            let g_next = g + task.actions[a].cost;
            let (child, new) = space.add(next, id, a as u32, g_next);
            let c = child as usize;
            if new {
                h_of.push(0);
                closed.push(false);
                match evaluator.evaluate(&space.states[c]) {
                    Some(h) => h_of[c] = h,
                    None => {
                        // A dead end: never opened.
                        h_of[c] = u64::MAX;
                        closed[c] = true;
                        continue;
                    }
                }
                stats.states = space.states.len() as u64;
                if space.states.len() >= limits.max_states {
                    return Outcome::OutOfMemory;
                }
            } else if g_next < space.nodes[c].g && search != Search::Gbfs && h_of[c] != u64::MAX {
                // A cheaper way to a known state: reopen it.
                space.nodes[c] = Node { parent: id, action: a as u32, g: g_next };
                closed[c] = false;
            } else {
                continue;
            }
            open.push(Reverse((key(space.nodes[c].g, h_of[c]), child)));
        }
    }
    Outcome::Unsolvable
}
