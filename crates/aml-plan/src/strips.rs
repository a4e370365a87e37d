//! The textbook's own form of a STRIPS task (section 10.6): operators with a precondition
//! list, a delete list and an add list, and states and goals as lists of facts, with no
//! declarations. They are made into the [`Domain`] and [`Problem`] that PDDL gives, so
//! grounding, search and triangle tables are the same for both.
//!
//! Names are case-insensitive (kept in lower case, as PDDL's are). An operator's parameters
//! are its variables; any other argument in its lists is a constant. A problem's objects
//! are the arguments its facts name. A predicate has one arity everywhere.

use crate::pddl::{Atom, Domain, Literal, Problem, Typed};
use std::collections::HashMap;

/// A fact: `ON(C, A)` is the predicate `on` over `c` and `a`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fact {
    /// The predicate.
    pub predicate: String,
    /// Its arguments (objects, or an operator's parameters).
    pub args: Vec<String>,
}

/// An operator as the textbook writes it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Operator {
    /// Its name.
    pub name: String,
    /// Its parameters (variables).
    pub parameters: Vec<String>,
    /// What must hold for it to apply.
    pub precondition: Vec<Fact>,
    /// What it makes false.
    pub delete: Vec<Fact>,
    /// What it makes true.
    pub add: Vec<Fact>,
}

/// Why operators, a state or a goal do not make a task.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct StripsError(pub String);

fn fail<T>(message: String) -> Result<T, StripsError> {
    Err(StripsError(message))
}

/// Whether `name` can be a PDDL name: a letter, then letters, digits, `-` and `_`.
fn is_name(name: &str) -> bool {
    name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

fn checked_name(name: &str, what: &dyn Fn() -> String) -> Result<String, StripsError> {
    if !is_name(name) {
        return fail(format!("{} '{name}' is not a name (a letter, then letters, digits, - and _)", what()));
    }
    Ok(name.to_ascii_lowercase())
}

/// The fact as text, for messages: `ON(C,A)`.
pub fn fact_text(predicate: &str, args: &[String]) -> String {
    if args.is_empty() {
        predicate.to_ascii_uppercase()
    } else {
        format!("{}({})", predicate.to_ascii_uppercase(), args.join(",").to_ascii_uppercase())
    }
}

/// Records `predicate`'s arity, or refuses a second, different one.
fn note_arity(
    arities: &mut HashMap<String, (usize, String)>,
    predicate: &str,
    arity: usize,
    place: &dyn Fn() -> String,
) -> Result<(), StripsError> {
    match arities.get(predicate) {
        Some((known, first)) if *known != arity => fail(format!(
            "{} takes {known} argument{} in {first} but {arity} in {}",
            predicate.to_ascii_uppercase(),
            if *known == 1 { "" } else { "s" },
            place()
        )),
        Some(_) => Ok(()),
        None => {
            arities.insert(predicate.to_string(), (arity, place()));
            Ok(())
        }
    }
}

/// A fact's predicate and arguments in lower case, each checked to be a name.
fn lower(fact: &Fact, place: &dyn Fn() -> String) -> Result<(String, Vec<String>), StripsError> {
    if fact.predicate == "=" {
        return fail(format!("{}: equality is not a fact (write it in PDDL)", place()));
    }
    let predicate = checked_name(&fact.predicate, &|| format!("the predicate in {}", place()))?;
    let args = fact
        .args
        .iter()
        .map(|a| checked_name(a, &|| format!("an argument of {} in {}", fact.predicate, place())))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((predicate, args))
}

/// The domain of `operators`.
pub fn domain(operators: &[Operator]) -> Result<Domain, StripsError> {
    let mut domain = Domain {
        name: "strips".into(),
        types: HashMap::new(),
        constants: Vec::new(),
        predicates: HashMap::new(),
        actions: Vec::new(),
    };
    if operators.is_empty() {
        return fail("there are no operators".into());
    }
    let mut arities: HashMap<String, (usize, String)> = HashMap::new();
    for (i, op) in operators.iter().enumerate() {
        let name = checked_name(&op.name, &|| format!("operator {}'s name", i + 1))?;
        if domain.actions.iter().any(|a: &crate::pddl::Action| a.name == name) {
            return fail(format!("there are two operators named {}", name.to_ascii_uppercase()));
        }
        let upper = name.to_ascii_uppercase();
        let mut parameters: Vec<String> = Vec::new();
        for p in &op.parameters {
            let p = checked_name(p, &|| format!("a parameter of {upper}"))?;
            if parameters.contains(&p) {
                return fail(format!("{upper} has two parameters named {}", p.to_ascii_uppercase()));
            }
            parameters.push(p);
        }
        let mut literal = |fact: &Fact, negated: bool, list: &str| -> Result<Literal, StripsError> {
            let place = || format!("{upper}'s {list} list");
            let (predicate, args) = lower(fact, &place)?;
            note_arity(&mut arities, &predicate, args.len(), &place)?;
            let args = args
                .into_iter()
                .map(|a| {
                    if parameters.contains(&a) {
                        format!("?{a}")
                    } else {
                        if !domain.constants.iter().any(|c| c.name == a) {
                            domain.constants.push(Typed { name: a.clone(), kind: "object".into() });
                        }
                        a
                    }
                })
                .collect();
            Ok(Literal { negated, atom: Atom::new(predicate, args) })
        };
        let precondition =
            op.precondition.iter().map(|f| literal(f, false, "precondition")).collect::<Result<Vec<_>, _>>()?;
        let mut effect = op.delete.iter().map(|f| literal(f, true, "delete")).collect::<Result<Vec<_>, _>>()?;
        effect.extend(op.add.iter().map(|f| literal(f, false, "add")).collect::<Result<Vec<_>, _>>()?);
        domain.actions.push(crate::pddl::Action {
            name,
            parameters: parameters
                .into_iter()
                .map(|p| Typed { name: format!("?{p}"), kind: "object".into() })
                .collect(),
            precondition,
            effect,
        });
    }
    domain.predicates = arities.into_iter().map(|(p, (arity, _))| (p, vec!["object".to_string(); arity])).collect();
    Ok(domain)
}

/// Checks facts against the domain's predicates and makes them atoms; `object` says
/// whether an argument may be an object (else it is refused as unknown).
fn atoms(
    domain: &Domain,
    facts: &[Fact],
    what: &str,
    mut object: impl FnMut(&str) -> bool,
) -> Result<Vec<Atom>, StripsError> {
    facts
        .iter()
        .map(|fact| {
            let place = || format!("the {what}");
            let (predicate, args) = lower(fact, &place)?;
            let shown = fact_text(&predicate, &args);
            match domain.predicates.get(&predicate) {
                None => {
                    return fail(format!(
                        "{shown} in the {what}: the domain has no predicate {}",
                        predicate.to_ascii_uppercase()
                    ));
                }
                Some(params) if params.len() != args.len() => {
                    return fail(format!(
                        "{shown} in the {what}: {} takes {} argument{}",
                        predicate.to_ascii_uppercase(),
                        params.len(),
                        if params.len() == 1 { "" } else { "s" }
                    ));
                }
                Some(_) => {}
            }
            if let Some(a) = args.iter().find(|a| !domain.constants.iter().any(|c| &c.name == *a) && !object(a)) {
                return fail(format!("{shown} in the {what}: there is no object {}", a.to_ascii_uppercase()));
            }
            Ok(Atom::new(predicate, args))
        })
        .collect()
}

/// The problem of reaching `goal` from `state` in an untyped domain (objects: what the facts
/// name).
pub fn problem(domain: &Domain, state: &[Fact], goal: &[Fact]) -> Result<Problem, StripsError> {
    if !domain.types.is_empty() {
        return fail("the domain has types, so its objects need them: give the problem as PDDL".into());
    }
    let mut objects: Vec<Typed> = Vec::new();
    let mut add = |a: &str| {
        if !objects.iter().any(|o| o.name == a) {
            objects.push(Typed { name: a.to_string(), kind: "object".into() });
        }
        true
    };
    let init = atoms(domain, state, "state", &mut add)?;
    let goal = atoms(domain, goal, "goal", &mut add)?;
    Ok(Problem {
        name: "task".into(),
        domain: domain.name.clone(),
        objects,
        init,
        goal: goal.into_iter().map(|atom| Literal { negated: false, atom }).collect(),
    })
}

/// `base` from a new state: its objects and goal, `state` as the initial state (a sensed
/// state, to replan from). Objects `base` does not have are refused.
pub fn from_state(domain: &Domain, base: &Problem, state: &[Fact]) -> Result<Problem, StripsError> {
    let init = atoms(domain, state, "state", |a| base.objects.iter().any(|o| o.name == a))?;
    Ok(Problem { init, ..base.clone() })
}
