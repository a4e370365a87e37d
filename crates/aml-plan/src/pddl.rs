//! PDDL, the STRIPS subset: `:strips`, `:typing`, `:negative-preconditions`, `:equality`,
//! constants. Names are case-insensitive (kept lower case). A bad file is a [`PddlError`]
//! with the line and column of what was wrong and what was expected there.

use std::collections::HashMap;

/// What is wrong with a PDDL text, and where (1-based line and column).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("line {line}, column {column}: {message}")]
pub struct PddlError {
    /// The line.
    pub line: usize,
    /// The column (in characters).
    pub column: usize,
    /// What was wrong, and what was expected.
    pub message: String,
}

/// A place in the text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Pos {
    line: usize,
    column: usize,
}

/// An S-expression: a word, or a parenthesised list, with where it starts.
#[derive(Clone, Debug)]
enum Sexp {
    Word(String, Pos),
    List(Vec<Sexp>, Pos),
}

impl Sexp {
    fn pos(&self) -> Pos {
        match self {
            Sexp::Word(_, p) | Sexp::List(_, p) => *p,
        }
    }

    fn word(&self) -> Option<&str> {
        match self {
            Sexp::Word(w, _) => Some(w),
            Sexp::List(..) => None,
        }
    }

    fn describe(&self) -> String {
        match self {
            Sexp::Word(w, _) => format!("'{w}'"),
            Sexp::List(items, _) if items.is_empty() => "()".to_string(),
            Sexp::List(items, _) => match items[0].word() {
                Some(head) => format!("a list ({head} ...)"),
                None => "a list".to_string(),
            },
        }
    }
}

fn error(pos: Pos, message: impl Into<String>) -> PddlError {
    PddlError { line: pos.line, column: pos.column, message: message.into() }
}

/// The deepest nesting read (a file nested deeper is refused, not a stack overflow).
const MAX_DEPTH: usize = 200;

/// Reads the text's S-expressions (comments from `;` to the end of the line).
fn read(text: &str) -> Result<Vec<Sexp>, PddlError> {
    let mut stack: Vec<(Vec<Sexp>, Pos)> = vec![(Vec::new(), Pos::default())];
    let (mut line, mut column) = (1, 0);
    let mut chars = text.chars().peekable();
    let mut word = String::new();
    let mut word_pos = Pos::default();
    let flush = |word: &mut String, stack: &mut Vec<(Vec<Sexp>, Pos)>, pos: Pos| {
        if !word.is_empty() {
            let top = stack.len() - 1;
            stack[top].0.push(Sexp::Word(std::mem::take(word).to_lowercase(), pos));
        }
    };
    while let Some(c) = chars.next() {
        column += 1;
        let here = Pos { line, column };
        match c {
            ';' => {
                flush(&mut word, &mut stack, word_pos);
                while chars.peek().is_some_and(|&c| c != '\n') {
                    chars.next();
                }
            }
            '(' => {
                flush(&mut word, &mut stack, word_pos);
                if stack.len() > MAX_DEPTH {
                    return Err(error(here, format!("nested more than {MAX_DEPTH} deep")));
                }
                stack.push((Vec::new(), here));
            }
            ')' => {
                flush(&mut word, &mut stack, word_pos);
                if stack.len() == 1 {
                    return Err(error(here, "a ')' that closes nothing"));
                }
                let (items, pos) = stack.pop().unwrap_or_default();
                let top = stack.len() - 1;
                stack[top].0.push(Sexp::List(items, pos));
            }
            c if c.is_whitespace() => {
                flush(&mut word, &mut stack, word_pos);
                if c == '\n' {
                    line += 1;
                    column = 0;
                }
            }
            c => {
                if word.is_empty() {
                    word_pos = here;
                }
                word.push(c);
            }
        }
    }
    flush(&mut word, &mut stack, word_pos);
    if stack.len() > 1 {
        let (_, pos) = &stack[stack.len() - 1];
        return Err(error(*pos, "this '(' is never closed"));
    }
    Ok(stack.pop().map(|(items, _)| items).unwrap_or_default())
}

/// A typed name: `?x - block`, `a b - block`, or untyped (`object`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Typed {
    /// The name (a variable keeps its `?`).
    pub name: String,
    /// Its type.
    pub kind: String,
}

/// An atom: a predicate over arguments (variables or objects), or equality (`=`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Atom {
    /// The predicate, or `=`.
    pub predicate: String,
    /// Its arguments.
    pub args: Vec<String>,
    pos: Pos,
}

impl Atom {
    /// An atom made by a program rather than read from text (it has no place in a file).
    pub fn new(predicate: impl Into<String>, args: Vec<String>) -> Atom {
        Atom { predicate: predicate.into(), args, pos: Pos::default() }
    }
}

/// An atom or its negation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Literal {
    /// Whether it is negated.
    pub negated: bool,
    /// The atom.
    pub atom: Atom,
}

/// An operator schema.
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    /// Its name.
    pub name: String,
    /// Its parameters.
    pub parameters: Vec<Typed>,
    /// The precondition: a conjunction of literals.
    pub precondition: Vec<Literal>,
    /// The effects: atoms added (not negated) and deleted (negated).
    pub effect: Vec<Literal>,
}

/// A domain.
#[derive(Clone, Debug, PartialEq)]
pub struct Domain {
    /// Its name.
    pub name: String,
    /// Each type and its parent (`object` is the root).
    pub types: HashMap<String, String>,
    /// Constants, usable in every problem.
    pub constants: Vec<Typed>,
    /// Each predicate and its parameters' types.
    pub predicates: HashMap<String, Vec<String>>,
    /// The operators.
    pub actions: Vec<Action>,
}

/// A problem of a domain.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Its name.
    pub name: String,
    /// The domain it names.
    pub domain: String,
    /// Its objects.
    pub objects: Vec<Typed>,
    /// The atoms true at the start (ground).
    pub init: Vec<Atom>,
    /// The goal: a conjunction of ground literals.
    pub goal: Vec<Literal>,
}

const SUPPORTED: [&str; 4] = [":strips", ":typing", ":negative-preconditions", ":equality"];

/// The one `(define ...)` of a file, its kind (`domain` or `problem`) and name, and the rest.
fn define<'a>(items: &'a [Sexp], kind: &str) -> Result<(String, &'a [Sexp], Pos), PddlError> {
    let Some(top) = items.first() else {
        return Err(error(Pos { line: 1, column: 1 }, format!("expected (define ({kind} NAME) ...), found nothing")));
    };
    if let Some(extra) = items.get(1) {
        return Err(error(
            extra.pos(),
            format!("expected the end of the file after the {kind}, found {}", extra.describe()),
        ));
    }
    let Sexp::List(parts, pos) = top else {
        return Err(error(top.pos(), format!("expected (define ({kind} NAME) ...), found {}", top.describe())));
    };
    if parts.first().and_then(Sexp::word) != Some("define") {
        return Err(error(*pos, format!("expected (define ({kind} NAME) ...), found {}", top.describe())));
    }
    let head = parts.get(1).ok_or_else(|| error(*pos, format!("expected ({kind} NAME) after define")))?;
    match head {
        Sexp::List(h, _) if h.len() == 2 && h[0].word() == Some(kind) && h[1].word().is_some() => {
            Ok((h[1].word().unwrap_or_default().to_string(), &parts[2..], *pos))
        }
        other => Err(error(other.pos(), format!("expected ({kind} NAME), found {}", other.describe()))),
    }
}

/// A section `(:key ...)`: its key and contents.
fn section(item: &Sexp) -> Result<(&str, &[Sexp], Pos), PddlError> {
    match item {
        Sexp::List(parts, pos) if parts.first().and_then(Sexp::word).is_some_and(|w| w.starts_with(':')) => {
            Ok((parts[0].word().unwrap_or_default(), &parts[1..], *pos))
        }
        other => {
            Err(error(other.pos(), format!("expected a section like (:predicates ...), found {}", other.describe())))
        }
    }
}

/// A list of names with optional `- type` after groups of them.
fn typed_list(items: &[Sexp], variables: bool) -> Result<Vec<Typed>, PddlError> {
    let mut out = Vec::new();
    let mut pending: Vec<String> = Vec::new();
    let mut i = 0;
    while i < items.len() {
        let item = &items[i];
        let Some(word) = item.word() else {
            return Err(error(item.pos(), format!("expected a name, found {}", item.describe())));
        };
        if word == "-" {
            let kind =
                items.get(i + 1).and_then(Sexp::word).ok_or_else(|| error(item.pos(), "expected a type after '-'"))?;
            if kind.starts_with('?') || kind == "-" {
                return Err(error(items[i + 1].pos(), format!("expected a type after '-', found '{kind}'")));
            }
            if pending.is_empty() {
                return Err(error(item.pos(), "a '-' with no names before it"));
            }
            out.extend(pending.drain(..).map(|name| Typed { name, kind: kind.to_string() }));
            i += 2;
            continue;
        }
        if variables != word.starts_with('?') {
            let expected = if variables { "a variable like ?x" } else { "a name (not a variable)" };
            return Err(error(item.pos(), format!("expected {expected}, found '{word}'")));
        }
        pending.push(word.to_string());
        i += 1;
    }
    out.extend(pending.into_iter().map(|name| Typed { name, kind: "object".to_string() }));
    Ok(out)
}

fn atom(item: &Sexp) -> Result<Atom, PddlError> {
    match item {
        Sexp::List(parts, pos) if !parts.is_empty() => {
            let predicate = parts[0].word().ok_or_else(|| error(parts[0].pos(), "expected a predicate's name"))?;
            if predicate.starts_with('?') || predicate.starts_with(':') {
                return Err(error(parts[0].pos(), format!("expected a predicate's name, found '{predicate}'")));
            }
            let args = parts[1..]
                .iter()
                .map(|a| {
                    a.word()
                        .map(str::to_string)
                        .ok_or_else(|| error(a.pos(), format!("expected an argument, found {}", a.describe())))
                })
                .collect::<Result<_, _>>()?;
            Ok(Atom { predicate: predicate.to_string(), args, pos: *pos })
        }
        other => Err(error(other.pos(), format!("expected an atom like (on ?x ?y), found {}", other.describe()))),
    }
}

fn literal(item: &Sexp) -> Result<Literal, PddlError> {
    if let Sexp::List(parts, pos) = item
        && parts.first().and_then(Sexp::word) == Some("not")
    {
        if parts.len() != 2 {
            return Err(error(*pos, "expected (not ATOM), one atom"));
        }
        return Ok(Literal { negated: true, atom: atom(&parts[1])? });
    }
    Ok(Literal { negated: false, atom: atom(item)? })
}

/// A conjunction of literals: `(and L ...)`, one literal, or `()`.
fn conjunction(item: &Sexp, what: &str) -> Result<Vec<Literal>, PddlError> {
    match item {
        Sexp::List(parts, _) if parts.is_empty() => Ok(Vec::new()),
        Sexp::List(parts, _) if parts[0].word() == Some("and") => parts[1..].iter().map(literal).collect(),
        Sexp::List(parts, pos) if matches!(parts[0].word(), Some("or" | "imply" | "forall" | "exists" | "when")) => {
            Err(error(
                *pos,
                format!(
                    "{what} uses '{}', which the STRIPS subset read here does not have (and, not, = only)",
                    parts[0].word().unwrap_or_default()
                ),
            ))
        }
        other => Ok(vec![literal(other)?]),
    }
}

/// Checks an atom against the predicates: known, right arity, arguments known.
fn check_atom(
    atom: &Atom,
    predicates: &HashMap<String, Vec<String>>,
    known: &dyn Fn(&str) -> bool,
) -> Result<(), PddlError> {
    let arity = if atom.predicate == "=" {
        2
    } else {
        match predicates.get(&atom.predicate) {
            Some(params) => params.len(),
            None => return Err(error(atom.pos, format!("unknown predicate '{}'", atom.predicate))),
        }
    };
    if atom.args.len() != arity {
        return Err(error(
            atom.pos,
            format!(
                "'{}' takes {arity} argument{}, found {}",
                atom.predicate,
                if arity == 1 { "" } else { "s" },
                atom.args.len()
            ),
        ));
    }
    if let Some(unknown) = atom.args.iter().find(|a| !known(a)) {
        let what = if unknown.starts_with('?') { "variable" } else { "object or constant" };
        return Err(error(atom.pos, format!("unknown {what} '{unknown}' in ({} ...)", atom.predicate)));
    }
    Ok(())
}

impl Domain {
    /// Reads a domain file's text.
    pub fn parse(text: &str) -> Result<Domain, PddlError> {
        let items = read(text)?;
        let (name, sections, _) = define(&items, "domain")?;
        let mut domain = Domain {
            name,
            types: HashMap::new(),
            constants: Vec::new(),
            predicates: HashMap::new(),
            actions: Vec::new(),
        };
        let mut typing = false;
        let mut actions = Vec::new();
        for item in sections {
            let (key, body, pos) = section(item)?;
            match key {
                ":requirements" => {
                    for r in body {
                        let word = r.word().unwrap_or_default();
                        if !SUPPORTED.contains(&word) {
                            return Err(error(
                                r.pos(),
                                format!("requirement {} is not supported (only {})", r.describe(), SUPPORTED.join(" ")),
                            ));
                        }
                        typing |= word == ":typing";
                    }
                }
                ":types" => {
                    for t in typed_list(body, false)? {
                        domain.types.insert(t.name, t.kind);
                    }
                }
                ":constants" => domain.constants = typed_list(body, false)?,
                ":predicates" => {
                    for p in body {
                        let Sexp::List(parts, ppos) = p else {
                            return Err(error(
                                p.pos(),
                                format!("expected a predicate like (on ?x ?y), found {}", p.describe()),
                            ));
                        };
                        let name = parts
                            .first()
                            .and_then(Sexp::word)
                            .ok_or_else(|| error(*ppos, "expected a predicate's name"))?;
                        let params = typed_list(&parts[1..], true)?;
                        domain.predicates.insert(name.to_string(), params.into_iter().map(|t| t.kind).collect());
                    }
                }
                ":action" => actions.push((body, pos)),
                other => {
                    return Err(error(
                        pos,
                        format!(
                            "unknown section {other} (the STRIPS subset has :requirements :types :constants :predicates :action)"
                        ),
                    ));
                }
            }
        }
        let _ = typing;
        // Every type used must be declared (or be `object`).
        let declared = |kind: &str, types: &HashMap<String, String>| kind == "object" || types.contains_key(kind);
        for (t, parent) in &domain.types {
            if !declared(parent, &domain.types) {
                return Err(error(
                    Pos { line: 1, column: 1 },
                    format!("type '{t}' is a kind of '{parent}', which is not declared"),
                ));
            }
        }
        for (body, pos) in actions {
            let action = domain.action(body, pos)?;
            if domain.actions.iter().any(|a| a.name == action.name) {
                return Err(error(pos, format!("two actions are named '{}'", action.name)));
            }
            domain.actions.push(action);
        }
        Ok(domain)
    }

    fn action(&self, body: &[Sexp], pos: Pos) -> Result<Action, PddlError> {
        let name =
            body.first().and_then(Sexp::word).ok_or_else(|| error(pos, "expected the action's name after :action"))?;
        let mut action =
            Action { name: name.to_string(), parameters: Vec::new(), precondition: Vec::new(), effect: Vec::new() };
        let mut i = 1;
        while i < body.len() {
            let key = body[i].word().ok_or_else(|| {
                error(
                    body[i].pos(),
                    format!("expected :parameters, :precondition or :effect, found {}", body[i].describe()),
                )
            })?;
            let value = body.get(i + 1).ok_or_else(|| error(body[i].pos(), format!("{key} has no value")))?;
            match key {
                ":parameters" => {
                    let Sexp::List(items, _) = value else {
                        return Err(error(value.pos(), "expected the parameters in parentheses, like (?x - block)"));
                    };
                    action.parameters = typed_list(items, true)?;
                }
                ":precondition" => action.precondition = conjunction(value, "a precondition")?,
                ":effect" => {
                    action.effect = conjunction(value, "an effect")?;
                    if let Some(eq) = action.effect.iter().find(|l| l.atom.predicate == "=") {
                        return Err(error(eq.atom.pos, "an effect cannot set equality"));
                    }
                }
                other => {
                    return Err(error(
                        body[i].pos(),
                        format!("expected :parameters, :precondition or :effect, found {other}"),
                    ));
                }
            }
            i += 2;
        }
        for p in &action.parameters {
            if p.kind != "object" && !self.types.contains_key(&p.kind) {
                return Err(error(
                    pos,
                    format!("parameter {} of {} has the undeclared type '{}'", p.name, action.name, p.kind),
                ));
            }
        }
        let known = |a: &str| {
            action.parameters.iter().any(|p| p.name == a)
                || (!a.starts_with('?') && self.constants.iter().any(|c| c.name == a))
        };
        for l in action.precondition.iter().chain(&action.effect) {
            check_atom(&l.atom, &self.predicates, &known)?;
        }
        Ok(action)
    }

    /// Whether `kind` is `ancestor` or a subtype of it.
    pub fn is_a(&self, kind: &str, ancestor: &str) -> bool {
        let mut now = kind;
        for _ in 0..=self.types.len() {
            if now == ancestor {
                return true;
            }
            match self.types.get(now) {
                Some(parent) => now = parent,
                None => return ancestor == "object",
            }
        }
        false
    }
}

impl Problem {
    /// Reads a problem file's text, checked against its domain.
    pub fn parse(text: &str, domain: &Domain) -> Result<Problem, PddlError> {
        let items = read(text)?;
        let (name, sections, define_pos) = define(&items, "problem")?;
        let mut problem =
            Problem { name, domain: String::new(), objects: Vec::new(), init: Vec::new(), goal: Vec::new() };
        let mut goal_pos = None;
        for item in sections {
            let (key, body, pos) = section(item)?;
            match key {
                ":domain" => {
                    let name =
                        body.first().and_then(Sexp::word).ok_or_else(|| error(pos, "expected the domain's name"))?;
                    if name != domain.name {
                        return Err(error(
                            pos,
                            format!("the problem is of domain '{name}', the domain given is '{}'", domain.name),
                        ));
                    }
                    problem.domain = name.to_string();
                }
                ":objects" => problem.objects = typed_list(body, false)?,
                ":init" => problem.init = body.iter().map(atom).collect::<Result<_, _>>()?,
                ":goal" => {
                    let [goal] = body else { return Err(error(pos, "expected one goal formula in (:goal ...)")) };
                    problem.goal = conjunction(goal, "the goal")?;
                    goal_pos = Some(pos);
                }
                ":requirements" => {}
                other => {
                    return Err(error(
                        pos,
                        format!("unknown section {other} (a problem has :domain :objects :init :goal)"),
                    ));
                }
            }
        }
        if problem.domain.is_empty() {
            return Err(error(define_pos, "the problem names no (:domain ...)"));
        }
        if goal_pos.is_none() {
            return Err(error(define_pos, "the problem has no (:goal ...)"));
        }
        for o in &problem.objects {
            if o.kind != "object" && !domain.types.contains_key(&o.kind) {
                return Err(error(define_pos, format!("object '{}' has the undeclared type '{}'", o.name, o.kind)));
            }
        }
        let known = |a: &str| {
            !a.starts_with('?')
                && (problem.objects.iter().any(|o| o.name == a) || domain.constants.iter().any(|c| c.name == a))
        };
        for a in &problem.init {
            if a.predicate == "=" {
                return Err(error(a.pos, "the initial state cannot state equality"));
            }
            check_atom(a, &domain.predicates, &known)?;
        }
        for l in &problem.goal {
            check_atom(&l.atom, &domain.predicates, &known)?;
        }
        Ok(problem)
    }
}
