//! Grounding: a domain and a problem into a [`Task`] of ground facts and actions.
//!
//! Parameters are bound in order, and a precondition on a static predicate (one no action
//! changes) or on equality is tested as soon as its variables are bound, so the bindings that
//! can never apply are cut early. Then a relaxed reachability pass from the initial state (add
//! effects only) keeps the actions that can ever apply and the facts that can ever hold;
//! static facts leave the task altogether.

use crate::pddl::{Action, Atom, Domain, Literal, Problem};
use std::collections::{HashMap, HashSet};

/// The most ground actions a task may have (more is an error, not an exhausted machine).
pub const MAX_GROUND_ACTIONS: usize = 5_000_000;

/// A ground action.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GroundAction {
    /// `pick-up b`: the schema and its arguments.
    pub name: String,
    /// Facts that must hold.
    pub pre: Vec<usize>,
    /// Facts that must not hold.
    pub pre_neg: Vec<usize>,
    /// Facts it makes true.
    pub add: Vec<usize>,
    /// Facts it makes false (none it also adds).
    pub del: Vec<usize>,
    /// Its cost (1: the STRIPS subset has no action costs).
    pub cost: u64,
}

/// A ground STRIPS task.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Task {
    /// Every fact that can hold, as `on a b`.
    pub facts: Vec<String>,
    /// The facts true at the start.
    pub init: Vec<usize>,
    /// Facts the goal needs true.
    pub goal: Vec<usize>,
    /// Facts the goal needs false.
    pub goal_neg: Vec<usize>,
    /// The actions that can ever apply.
    pub actions: Vec<GroundAction>,
    /// Whether grounding already showed that no plan exists (a goal fact that can never
    /// hold, a static goal that is false).
    pub unsolvable: bool,
}

/// Why a task could not be grounded.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GroundError {
    /// Too many ground actions.
    #[error("grounding makes more than {MAX_GROUND_ACTIONS} actions ({0} so far)")]
    TooBig(usize),
}

/// How a task names a ground fact or action: `on c a`.
pub fn fact_key(predicate: &str, args: &[impl AsRef<str>]) -> String {
    let mut key = predicate.to_string();
    for a in args {
        key.push(' ');
        key.push_str(a.as_ref());
    }
    key
}

/// A state: one bit per fact.
pub type State = Box<[u64]>;

impl Task {
    /// Grounds `problem` of `domain` (the problem was checked against the domain).
    pub fn ground(domain: &Domain, problem: &Problem) -> Result<Task, GroundError> {
        let objects: Vec<(&str, &str)> =
            domain.constants.iter().chain(&problem.objects).map(|t| (t.name.as_str(), t.kind.as_str())).collect();
        let fluent: HashSet<&str> =
            domain.actions.iter().flat_map(|a| a.effect.iter().map(|l| l.atom.predicate.as_str())).collect();
        let key = |predicate: &str, args: &[&str]| fact_key(predicate, args);
        let init_keys: HashSet<String> = problem
            .init
            .iter()
            .map(|a| key(&a.predicate, &a.args.iter().map(String::as_str).collect::<Vec<_>>()))
            .collect();
        let mut ids: HashMap<String, usize> = HashMap::new();
        let mut names: Vec<String> = Vec::new();
        let mut intern = |fact: String| -> usize {
            if let Some(&id) = ids.get(&fact) {
                return id;
            }
            names.push(fact.clone());
            ids.insert(fact, names.len() - 1);
            names.len() - 1
        };
        let mut actions: Vec<GroundAction> = Vec::new();
        for schema in &domain.actions {
            let candidates: Vec<Vec<&str>> = schema
                .parameters
                .iter()
                .map(|p| objects.iter().filter(|(_, kind)| domain.is_a(kind, &p.kind)).map(|(n, _)| *n).collect())
                .collect();
            let mut binding: Vec<&str> = Vec::with_capacity(schema.parameters.len());
            let mut found = Vec::new();
            bind(schema, &candidates, &mut binding, &fluent, &init_keys, &key, &mut found, actions.len())?;
            for args in found {
                let ground = |atom: &Atom| -> String {
                    let values: Vec<&str> = atom.args.iter().map(|a| resolve(schema, &args, a)).collect();
                    key(&atom.predicate, &values)
                };
                let fluents = |literals: &[Literal], negated: bool| -> Vec<String> {
                    literals
                        .iter()
                        .filter(|l| {
                            l.negated == negated
                                && l.atom.predicate != "="
                                && fluent.contains(l.atom.predicate.as_str())
                        })
                        .map(|l| ground(&l.atom))
                        .collect()
                };
                let mut action = GroundAction {
                    name: std::iter::once(schema.name.as_str())
                        .chain(args.iter().copied())
                        .collect::<Vec<_>>()
                        .join(" "),
                    pre: fluents(&schema.precondition, false).into_iter().map(&mut intern).collect(),
                    pre_neg: fluents(&schema.precondition, true).into_iter().map(&mut intern).collect(),
                    add: fluents(&schema.effect, false).into_iter().map(&mut intern).collect(),
                    del: fluents(&schema.effect, true).into_iter().map(&mut intern).collect(),
                    cost: 1,
                };
                for list in [&mut action.pre, &mut action.pre_neg, &mut action.add, &mut action.del] {
                    list.sort_unstable();
                    list.dedup();
                }
                let add = action.add.clone();
                action.del.retain(|f| !add.contains(f));
                // An action that needs a fact both true and false never applies.
                if action.pre.iter().any(|f| action.pre_neg.contains(f)) {
                    continue;
                }
                actions.push(action);
                if actions.len() > MAX_GROUND_ACTIONS {
                    return Err(GroundError::TooBig(actions.len()));
                }
            }
        }
        let init: Vec<usize> = problem
            .init
            .iter()
            .filter(|a| fluent.contains(a.predicate.as_str()))
            .map(|a| intern(key(&a.predicate, &a.args.iter().map(String::as_str).collect::<Vec<_>>())))
            .collect();
        let mut unsolvable = false;
        let mut goal = Vec::new();
        let mut goal_neg = Vec::new();
        for l in &problem.goal {
            let args: Vec<&str> = l.atom.args.iter().map(String::as_str).collect();
            if l.atom.predicate == "=" {
                unsolvable |= (args[0] == args[1]) == l.negated;
            } else if fluent.contains(l.atom.predicate.as_str()) {
                let id = intern(key(&l.atom.predicate, &args));
                if l.negated { goal_neg.push(id) } else { goal.push(id) }
            } else {
                unsolvable |= init_keys.contains(&key(&l.atom.predicate, &args)) == l.negated;
            }
        }
        Ok(reachable(names, init, goal, goal_neg, actions, unsolvable))
    }

    /// The initial state.
    pub fn initial_state(&self) -> State {
        self.state_of(self.init.iter().copied())
    }

    /// The state in which exactly `facts` hold.
    pub fn state_of(&self, facts: impl IntoIterator<Item = usize>) -> State {
        let mut state = vec![0u64; self.facts.len().div_ceil(64)].into_boxed_slice();
        for f in facts {
            state[f / 64] |= 1 << (f % 64);
        }
        state
    }

    /// Whether fact `f` holds in `state`.
    pub fn holds(state: &[u64], f: usize) -> bool {
        state[f / 64] >> (f % 64) & 1 == 1
    }

    /// Whether action `a` applies in `state`.
    pub fn applicable(&self, state: &[u64], a: usize) -> bool {
        let action = &self.actions[a];
        action.pre.iter().all(|&f| Task::holds(state, f)) && !action.pre_neg.iter().any(|&f| Task::holds(state, f))
    }

    /// The state after applying action `a`.
    pub fn apply(&self, state: &[u64], a: usize) -> State {
        let mut next: State = state.into();
        let action = &self.actions[a];
        for &f in &action.del {
            next[f / 64] &= !(1 << (f % 64));
        }
        for &f in &action.add {
            next[f / 64] |= 1 << (f % 64);
        }
        next
    }

    /// Whether `state` satisfies the goal.
    pub fn is_goal(&self, state: &[u64]) -> bool {
        self.goal.iter().all(|&f| Task::holds(state, f)) && !self.goal_neg.iter().any(|&f| Task::holds(state, f))
    }
}

/// The value of an argument under a binding: a parameter's object, or a constant.
fn resolve<'a>(schema: &Action, args: &[&'a str], name: &'a str) -> &'a str {
    schema.parameters.iter().position(|p| p.name == name).map_or(name, |i| args[i])
}

/// Binds the schema's parameters in order, testing static and equality preconditions as soon
/// as their variables are bound.
#[allow(clippy::too_many_arguments)]
fn bind<'a>(
    schema: &Action,
    candidates: &[Vec<&'a str>],
    binding: &mut Vec<&'a str>,
    fluent: &HashSet<&str>,
    init: &HashSet<String>,
    key: &dyn Fn(&str, &[&str]) -> String,
    found: &mut Vec<Vec<&'a str>>,
    so_far: usize,
) -> Result<(), GroundError> {
    let bound = binding.len();
    // The static literals whose last variable is the one just bound.
    let ready = |l: &Literal| {
        let last = l.atom.args.iter().filter_map(|a| schema.parameters.iter().position(|p| &p.name == a)).max();
        match last {
            Some(i) => i + 1 == bound,
            None => bound == 0,
        }
    };
    for l in
        schema.precondition.iter().filter(|l| l.atom.predicate == "=" || !fluent.contains(l.atom.predicate.as_str()))
    {
        if !ready(l) {
            continue;
        }
        let values: Vec<&str> = l.atom.args.iter().map(|a| resolve(schema, binding, a)).collect();
        let holds = if l.atom.predicate == "=" {
            values[0] == values[1]
        } else {
            init.contains(&key(&l.atom.predicate, &values))
        };
        if holds == l.negated {
            return Ok(());
        }
    }
    if bound == schema.parameters.len() {
        found.push(binding.clone());
        if so_far + found.len() > MAX_GROUND_ACTIONS {
            return Err(GroundError::TooBig(so_far + found.len()));
        }
        return Ok(());
    }
    for &object in &candidates[bound] {
        binding.push(object);
        bind(schema, candidates, binding, fluent, init, key, found, so_far)?;
        binding.pop();
    }
    Ok(())
}

/// Keeps what relaxed reachability from the initial state allows, renumbering the facts.
fn reachable(
    names: Vec<String>,
    init: Vec<usize>,
    goal: Vec<usize>,
    goal_neg: Vec<usize>,
    actions: Vec<GroundAction>,
    mut unsolvable: bool,
) -> Task {
    let mut reached = vec![false; names.len()];
    for &f in &init {
        reached[f] = true;
    }
    let mut applies = vec![false; actions.len()];
    let mut changed = true;
    while changed {
        changed = false;
        for (a, action) in actions.iter().enumerate() {
            if !applies[a] && action.pre.iter().all(|&f| reached[f]) {
                applies[a] = true;
                for &f in &action.add {
                    if !reached[f] {
                        reached[f] = true;
                        changed = true;
                    }
                }
            }
        }
    }
    let mut renumber = vec![usize::MAX; names.len()];
    let mut facts = Vec::new();
    for (f, name) in names.into_iter().enumerate() {
        if reached[f] {
            renumber[f] = facts.len();
            facts.push(name);
        }
    }
    let keep = |list: &[usize]| -> Vec<usize> { list.iter().filter(|&&f| reached[f]).map(|&f| renumber[f]).collect() };
    unsolvable |= goal.iter().any(|&f| !reached[f]);
    let actions = actions
        .into_iter()
        .zip(applies)
        .filter(|(_, applies)| *applies)
        .map(|(a, _)| GroundAction {
            name: a.name,
            pre: keep(&a.pre),
            pre_neg: keep(&a.pre_neg),
            add: keep(&a.add),
            del: keep(&a.del),
            cost: a.cost,
        })
        .collect();
    Task { facts, init: keep(&init), goal: keep(&goal), goal_neg: keep(&goal_neg), actions, unsolvable }
}
