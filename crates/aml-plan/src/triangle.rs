//! Triangle tables (Fikes, Hart and Nilsson's, the textbook's Fig. 10.14) and the execution
//! monitoring they allow (PLANEX).
//!
//! For a plan A1 ... An the table has rows 1 ... n+1 and columns 0 ... n. Row i (i <= n) holds
//! A_i's preconditions, each in the column of the step that supplied it last (column 0: the
//! initial state), provided it still holds when A_i runs; row n+1 holds the goal the same way.
//! Cell (j, i) for j > i therefore holds what A_i adds that later steps (or the goal) use.
//! Kernel i is every fact in rows i ... n+1 and columns 0 ... i-1: when it holds, A_i ... An
//! reach the goal from there. A monitor senses the state after each action, finds the
//! highest-numbered kernel that holds and runs that kernel's action: an action an error
//! undid is run again, one that luck made unnecessary is skipped, and when no kernel holds
//! the plan no longer applies (replan). Negative preconditions and goals are not entries of
//! the table (the textbook's STRIPS has none); a kernel is its positive facts.

use crate::task::Task;
use std::fmt;

/// A plan's triangle table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TriangleTable {
    /// The plan's actions (indices into the task's).
    pub actions: Vec<usize>,
    /// `cells[i - 1][j]`: the facts of row i (1 ... n+1), column j (0 ... i-1).
    pub cells: Vec<Vec<Vec<usize>>>,
}

impl TriangleTable {
    /// The table of `plan` for `task` (the plan applies from the initial state).
    pub fn new(task: &Task, plan: &[usize]) -> TriangleTable {
        let n = plan.len();
        // Who supplied each fact last, as the plan runs: 0 for the initial state, i for A_i,
        // None once deleted.
        let mut supplier: Vec<Option<usize>> = vec![None; task.facts.len()];
        for &f in &task.init {
            supplier[f] = Some(0);
        }
        let mut cells = Vec::with_capacity(n + 1);
        for i in 1..=n + 1 {
            let needs: &[usize] = if i <= n { &task.actions[plan[i - 1]].pre } else { &task.goal };
            let mut row = vec![Vec::new(); i];
            for &f in needs {
                if let Some(j) = supplier[f] {
                    row[j].push(f);
                }
            }
            cells.push(row);
            if i <= n {
                let action = &task.actions[plan[i - 1]];
                for &f in &action.del {
                    supplier[f] = None;
                }
                for &f in &action.add {
                    supplier[f] = Some(i);
                }
            }
        }
        TriangleTable { actions: plan.to_vec(), cells }
    }

    /// The plan's length.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether the plan is empty (the goal held at the start).
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Kernel `i` (1 ... n+1): the facts of rows i ... n+1 in columns 0 ... i-1.
    pub fn kernel(&self, i: usize) -> Vec<usize> {
        let mut facts: Vec<usize> =
            self.cells[i - 1..].iter().flat_map(|row| row[..i].iter().flatten().copied()).collect();
        facts.sort_unstable();
        facts.dedup();
        facts
    }

    /// The highest-numbered kernel that holds in `state`: n+1 means the goal is reached, i
    /// means run A_i next; `None` means the plan no longer applies.
    pub fn highest_kernel(&self, state: &[u64]) -> Option<usize> {
        (1..=self.len() + 1).rev().find(|&i| self.kernel(i).iter().all(|&f| Task::holds(state, f)))
    }

    /// The table as text, one line per row: `i | column 0 | ... | A_i`, facts and actions
    /// as PDDL writes them (`(on c a)`).
    pub fn display<'a>(&'a self, task: &'a Task) -> TableText<'a> {
        TableText { table: self, task, notation: Notation::Pddl }
    }

    /// The table as [`TriangleTable::display`] gives it, in `notation`.
    pub fn display_in<'a>(&'a self, task: &'a Task, notation: Notation) -> TableText<'a> {
        TableText { table: self, task, notation }
    }
}

/// How facts and actions are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Notation {
    /// `(on c a)`, `[unstack c a]`.
    Pddl,
    /// `ON(C,A)`, `[UNSTACK(C,A)]`, as the textbook's Fig. 10.14.
    Textbook,
}

impl Notation {
    /// A fact or action named as the task names it (`on c a`), in this notation.
    pub fn write(self, name: &str) -> String {
        match self {
            Notation::Pddl => format!("({name})"),
            Notation::Textbook => {
                let mut words = name.split(' ');
                let head = words.next().unwrap_or_default();
                crate::strips::fact_text(head, &words.map(str::to_string).collect::<Vec<_>>())
            }
        }
    }
}

/// A triangle table ready to print.
#[derive(Debug)]
pub struct TableText<'a> {
    table: &'a TriangleTable,
    task: &'a Task,
    notation: Notation,
}

impl fmt::Display for TableText<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (table, task) = (self.table, self.task);
        let n = table.len();
        let text =
            |facts: &[usize]| facts.iter().map(|&x| self.notation.write(&task.facts[x])).collect::<Vec<_>>().join(" ");
        let mut grid: Vec<Vec<String>> = Vec::new();
        for (r, row) in table.cells.iter().enumerate() {
            let mut line: Vec<String> = row.iter().map(|c| text(c)).collect();
            if r < n {
                let action = self.notation.write(&task.actions[table.actions[r]].name);
                line.push(match self.notation {
                    Notation::Pddl => format!("[{}]", &action[1..action.len() - 1]),
                    Notation::Textbook => format!("[{action}]"),
                });
            }
            line.resize(n + 1, String::new());
            grid.push(line);
        }
        let widths: Vec<usize> =
            (0..=n).map(|c| grid.iter().map(|line| line[c].chars().count()).max().unwrap_or(0)).collect();
        for (r, line) in grid.iter().enumerate() {
            // A row ends at its step's cell.
            let used = (r + 2).min(n + 1);
            let cells: Vec<String> = line[..used].iter().zip(&widths).map(|(cell, w)| format!("{cell:<w$}")).collect();
            writeln!(f, "{:>3} | {}", r + 1, cells.join(" | ").trim_end())?;
        }
        write!(
            f,
            "    | {}",
            (0..=n).map(|c| format!("{c:<w$}", w = widths[c])).collect::<Vec<_>>().join(" | ").trim_end()
        )
    }
}

/// What a monitored execution did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Execution {
    /// The goal's kernel holds; the steps run (1-based step numbers, in order).
    Done(Vec<usize>),
    /// No kernel holds after the steps run: the plan must be replanned from there.
    Replan(Vec<usize>),
    /// The step limit was reached.
    TooManySteps(Vec<usize>),
}

/// PLANEX: senses, finds the highest kernel that holds, runs its action, until the goal's
/// kernel holds, no kernel does, or `max_steps` actions ran. `sense` gives the state now;
/// `act` carries out action i of the plan (1-based) in the world.
pub fn execute<E>(
    table: &TriangleTable,
    mut sense: impl FnMut() -> Result<Box<[u64]>, E>,
    mut act: impl FnMut(usize) -> Result<(), E>,
    max_steps: usize,
) -> Result<Execution, E> {
    let mut run = Vec::new();
    loop {
        let state = sense()?;
        match table.highest_kernel(&state) {
            Some(i) if i == table.len() + 1 => return Ok(Execution::Done(run)),
            Some(i) => {
                if run.len() >= max_steps {
                    return Ok(Execution::TooManySteps(run));
                }
                act(i)?;
                run.push(i);
            }
            None => return Ok(Execution::Replan(run)),
        }
    }
}
