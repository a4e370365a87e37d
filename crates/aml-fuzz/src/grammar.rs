//! A structure-aware generator of AML programs: the fuzzer's bytes choose, production by
//! production, from LANGUAGE.md's grammar (declarations, every statement form, every
//! operator at every precedence, aggregates, indexing, quotes, `IF` as an expression, calls
//! of every system subroutine with an argument count within its arity, and robot moves,
//! monitors and grasps on the RS-1's joints and sensors), so that most inputs parse and the
//! fuzzer's time goes into the checker, the compiler, the evaluator and the robot calls
//! rather than into the parser's first error. Programs are bounded in depth and length;
//! their loops are bounded by the step budget the targets set.

use aml_core::builtins::BuiltinId;
use arbitrary::Unstructured;

/// Deepest nesting of statements and of expressions.
const MAX_STATEMENT_DEPTH: u32 = 4;
const MAX_EXPR_DEPTH: u32 = 5;
/// Most statements in one body, and most subroutines in a program.
const MAX_BODY: usize = 8;
const MAX_SUBRS: usize = 3;

/// Variables the programs use (top-level globals, and in subroutines their parameters).
const VARIABLES: [&str; 6] = ["X", "Y", "Z", "A", "S", "I"];
/// The RS-1's joints, groups and sensors (`aml_sim`'s companion file), and the prelude's
/// test names.
const JOINTS: [&str; 10] = ["JX", "JY", "JZ", "JYAW", "JPITCH", "JROLL", "GRIPPER", "XYZ", "WRIST", "ARM"];
const SENSORS: [&str; 8] = ["FZ", "FX", "TY", "SLP", "SRP", "LED", "J1", "SLT"];
const TESTS: [&str; 3] = ["OUTSIDE", "INSIDE", "'GT'"];
const BINARY: [&str; 16] = ["+", "-", "*", "/", "**", "|", "=", "EQ", "NE", "LT", "LE", "GT", "GE", "AND", "OR", "<="];
const NUMBERS: [&str; 16] = [
    "0",
    "1",
    "-1",
    "2",
    "3",
    "0.5",
    "1.5E3",
    "1E308",
    "1E-300",
    "9223372036854775807",
    "4611686018427387904",
    "10",
    "20",
    "0.001",
    "180",
    "-90",
];
const STRINGS: [&str; 6] = ["''", "'A'", "'NO HOLE'", "'x''y'", "'PART'", "'EMPTY'"];

/// Makes one program from the fuzzer's bytes (an empty or exhausted input makes a short
/// program of defaults).
pub fn program(bytes: &[u8]) -> String {
    let mut g =
        Generator { u: Unstructured::new(bytes), out: String::new(), subrs: Vec::new(), labels: 0, locals: Vec::new() };
    // Every global the statements use, assigned first, so that subroutines may assign them.
    g.push("X = 1; Y = <1, 2>; Z = 'A'; A = <0, 0, 0>; S = 2; I = 0; G = 0;\n");
    let subrs = g.below(MAX_SUBRS + 1);
    g.subrs = (1..=subrs).map(|i| (format!("F{i}"), g.below(3))).collect();
    for index in 0..subrs {
        g.subroutine(index);
    }
    let statements = 1 + g.below(MAX_BODY);
    for _ in 0..statements {
        g.block_statement(0, false);
        g.out.push('\n');
    }
    g.out
}

struct Generator<'a> {
    u: Unstructured<'a>,
    out: String,
    /// Each subroutine's name and parameter count.
    subrs: Vec<(String, usize)>,
    labels: u32,
    /// The parameters and declarations of the subroutine being written.
    locals: Vec<&'static str>,
}

impl Generator<'_> {
    /// A number in `0..n` (0 when the input is used up).
    fn below(&mut self, n: usize) -> usize {
        if n <= 1 {
            return 0;
        }
        self.u.choose_index(n).unwrap_or(0)
    }

    fn pick<'s>(&mut self, items: &[&'s str]) -> &'s str {
        items[self.below(items.len())]
    }

    fn push(&mut self, text: &str) {
        self.out.push_str(text);
    }

    fn subroutine(&mut self, index: usize) {
        let (name, params) = self.subrs[index].clone();
        self.locals = ["P", "Q"][..params].to_vec();
        self.push(&name);
        self.push(": SUBR");
        if params > 0 {
            self.push("(");
            for p in 0..params {
                if p > 0 {
                    self.push(", ");
                }
                self.push(["P", "Q"][p % 2]);
                if p == 1 && self.below(2) == 0 {
                    self.push(" OPT ");
                    self.expr(MAX_EXPR_DEPTH - 1);
                }
            }
            self.push(")");
        }
        self.push(";\n");
        let declarations = self.below(3);
        for d in 0..declarations {
            self.locals.push(["L", "M"][d % 2]);
            self.push(["  L", "  M"][d % 2]);
            let word = self.pick(&[": NEW ", ": STATIC "]);
            self.push(word);
            self.expr(2);
            self.push(";\n");
        }
        let statements = 1 + self.below(MAX_BODY);
        for _ in 0..statements {
            self.push("  ");
            self.block_statement(1, true);
            self.push("\n");
        }
        self.push("END;\n");
    }

    /// A variable to read: a global, or in a subroutine also its locals and parameters.
    fn variable(&mut self, in_subr: bool) -> &'static str {
        if in_subr && !self.locals.is_empty() && self.below(3) == 0 {
            let at = self.below(self.locals.len());
            return self.locals[at];
        }
        VARIABLES[self.below(VARIABLES.len())]
    }

    fn statement(&mut self, depth: u32, in_subr: bool) {
        let nested = depth < MAX_STATEMENT_DEPTH;
        let choice = self.below(if nested { 20 } else { 8 });
        match choice {
            0 | 1 => {
                let name = self.variable(in_subr);
                self.push(name);
                self.push(" = ");
                self.expr(0);
                self.push(";");
            }
            2 => {
                let name = self.variable(in_subr);
                self.push(name);
                self.push("(");
                self.expr(MAX_EXPR_DEPTH - 2);
                self.push(") = ");
                self.expr(1);
                self.push(";");
            }
            3 => {
                self.push("DISPLAY(");
                self.args(2);
                self.push(");");
            }
            4 => {
                self.call(0);
                self.push(";");
            }
            5 | 6 => self.robot_statement(),
            7 => {
                let returns = in_subr && self.below(2) == 0;
                self.push(if returns { "RETURN(" } else { "X = (" });
                self.expr(1);
                self.push(");");
            }
            8 | 9 => {
                self.push("IF ");
                self.expr(1);
                self.push(" THEN ");
                self.statement(depth + 1, in_subr);
                if self.below(2) == 0 {
                    // The inner statement's `;` ends the IF; an ELSE follows it.
                    self.out.pop();
                    self.push(" ELSE ");
                    self.statement(depth + 1, in_subr);
                }
            }
            10 => {
                self.push("WHILE ");
                self.expr(1);
                self.push(" DO ");
                self.statement(depth + 1, in_subr);
            }
            11 => {
                self.push("REPEAT ");
                self.statement(depth + 1, in_subr);
                self.push(" UNTIL ");
                self.expr(1);
                self.push(";");
            }
            12 | 13 => {
                self.push("FOR I = ");
                self.expr(3);
                self.push(" TO ");
                self.expr(3);
                if self.below(3) == 0 {
                    self.push(" BY ");
                    self.expr(3);
                }
                self.push(" DO ");
                self.statement(depth + 1, in_subr);
            }
            14 | 15 => {
                self.push("BEGIN ");
                self.body(depth, in_subr);
                self.push("END;");
            }
            16 => {
                self.push("TRY ");
                self.body(depth, in_subr);
                self.push("CATCH(E) ");
                if self.below(2) == 0 {
                    self.push("DISPLAY(E(1), E(2)); ");
                }
                self.body(depth, in_subr);
                self.push("END;");
            }
            17 => {
                self.push("Y = ");
                self.expr(1);
                self.push(";");
            }
            18 => {
                self.push("ASSERT_NEAR(");
                self.args(3);
                self.push(");");
            }
            19 if self.below(2) == 0 => {
                // Branches at once, synchronised on events now and then.
                // (No RETURN out of a branch, and its labels in a block of its own.)
                self.push("COBEGIN ");
                for _ in 0..=self.below(3) {
                    if self.below(2) == 0 {
                        self.statement(depth + 1, false);
                    } else {
                        self.push("BEGIN ");
                        self.body(depth + 1, false);
                        self.push("END;");
                    }
                    self.push(" ");
                }
                self.push("COEND;");
            }
            _ => {
                if let Some((name, params)) = self.subr() {
                    self.push(&name);
                    if params > 0 || self.below(2) == 0 {
                        self.push("(");
                        self.args(params);
                        self.push(")");
                    }
                    self.push(";");
                } else {
                    self.push("DELAY(0.01);");
                }
            }
        }
    }

    fn body(&mut self, depth: u32, in_subr: bool) {
        let statements = self.below(4);
        for _ in 0..statements {
            self.block_statement(depth + 1, in_subr);
            self.push(" ");
        }
    }

    /// A statement of a block (a body, a file), which may carry a label and be branched to.
    fn block_statement(&mut self, depth: u32, in_subr: bool) {
        if self.below(10) != 0 {
            self.statement(depth, in_subr);
            return;
        }
        self.labels += 1;
        let label = format!("L{}_AT", self.labels);
        self.push(&label);
        self.push(": ");
        self.statement(depth + 1, in_subr);
        self.push(" IF ");
        self.expr(2);
        self.push(" THEN BRANCH(");
        self.push(&label);
        self.push(");");
    }

    fn subr(&mut self) -> Option<(String, usize)> {
        if self.subrs.is_empty() {
            return None;
        }
        let index = self.below(self.subrs.len());
        Some(self.subrs[index].clone())
    }

    /// A move, a monitored move, a grasp or a query: mostly well formed, so that the robot
    /// really moves, and sometimes not.
    fn robot_statement(&mut self) {
        let joint = self.pick(&JOINTS);
        match self.below(10) {
            8 => {
                let call = self.pick(&["EVENT", "SIGNAL", "SIGNAL", "WAIT"]);
                let event = self.pick(&["'A'", "'B'", "'A'", "3"]);
                self.push(call);
                self.push("(");
                self.push(event);
                if call == "WAIT" && self.below(2) == 0 {
                    let timeout = self.pick(&["0", "0.003", "-1"]);
                    self.push(", ");
                    self.push(timeout);
                }
                self.push(");");
            }
            9 => {
                self.push("EVENT('A'); EVENT('B');");
            }
            0 => {
                self.push("MOVE(");
                self.push(joint);
                self.push(", ");
                self.goal(joint);
                self.options();
                self.push(");");
            }
            1 => {
                self.push("DMOVE(");
                self.push(joint);
                self.push(", ");
                self.goal(joint);
                self.options();
                self.push(");");
            }
            2 => {
                let sensor = self.pick(&SENSORS);
                let test = self.pick(&TESTS);
                self.push("G = MONITOR(<");
                self.push(sensor);
                self.push(">, ");
                self.push(test);
                self.push(", ");
                self.expr(3);
                self.push(", ");
                self.expr(3);
                self.push("); MOVE(JZ, ");
                self.expr(3);
                self.push(", <1, 1, 1>, G); X = QMONITOR(G);");
            }
            3 => {
                self.push("X = GRASP(");
                self.args(2);
                self.push(");");
            }
            4 if self.below(3) == 0 => {
                // An arm's frame and joints: the robot has one arm, so arm 2 is an error.
                let arm = self.pick(&["", "1", "2", "0"]);
                self.push("X = JOINTS(QFRAME(");
                self.push(arm);
                self.push("), ");
                self.push(if arm.is_empty() { "1" } else { arm });
                self.push("); X = ARMJOINTS(");
                self.push(arm);
                self.push(");");
            }
            4 => {
                self.push("X = QPOSITION(");
                self.push(joint);
                self.push(");");
            }
            5 => {
                self.push("X = SENSOR(");
                let sensor = self.pick(&SENSORS);
                self.push(sensor);
                self.push(");");
            }
            6 => {
                self.push("MOVEF(<<");
                self.args(3);
                self.push(">, EULERROT(<180, 0, ");
                self.expr(4);
                self.push(">)>);");
            }
            _ => {
                self.push("DELAY(");
                let word = self.pick(&["0", "0.002", "0.05", "-1"]);
                self.push(word);
                self.push(");");
            }
        }
    }

    /// A goal for a joint or group: a number, or an aggregate of numbers for a group.
    fn goal(&mut self, joint: &str) {
        let count = match joint {
            "XYZ" | "WRIST" => 3,
            "ARM" => 6,
            _ => 1,
        };
        if count == 1 && self.below(4) != 0 {
            let number = self.pick(&NUMBERS);
            self.push(number);
            return;
        }
        self.push("<");
        for i in 0..count {
            if i > 0 {
                self.push(", ");
            }
            let number = self.pick(&NUMBERS);
            self.push(number);
        }
        self.push(">");
    }

    /// Up to three move options: a profile, a duration, a monitor.
    fn options(&mut self) {
        let count = self.below(4);
        for _ in 0..count {
            self.push(", ");
            match self.below(4) {
                0 => self.push("<0.5, 10, 10>"),
                1 => {
                    let seconds = self.pick(&["0.5", "3", "0.001"]);
                    self.push(seconds);
                }
                2 => self.push("MONITOR(<FZ>, OUTSIDE, -100, 5)"),
                _ => self.expr(3),
            }
        }
    }

    fn args(&mut self, count: usize) {
        self.exprs(count, 2);
    }

    /// `count` expressions at `depth`, separated by commas.
    fn exprs(&mut self, count: usize, depth: u32) {
        for i in 0..count {
            if i > 0 {
                self.push(", ");
            }
            self.expr(depth);
        }
    }

    /// A system subroutine called with an argument count within its arity (or one more).
    fn call(&mut self, depth: u32) {
        let all: Vec<BuiltinId> = BuiltinId::all().collect();
        let builtin = all[self.below(all.len())];
        let (least, most) = builtin.arity();
        let most = most.unwrap_or(least + 2).min(least + 2).min(5).max(least);
        // Within the arity, and once in 64 one argument too many (an ARITY error).
        let count = if self.below(64) == 0 { most + 1 } else { least + self.below(most - least + 1) };
        self.push(builtin.name());
        self.push("(");
        self.exprs(count, depth + 1);
        self.push(")");
    }

    fn expr(&mut self, depth: u32) {
        if depth >= MAX_EXPR_DEPTH {
            self.atom(false);
            return;
        }
        match self.below(16) {
            0..=3 => self.atom(true),
            4 | 5 => {
                self.push("<");
                let count = self.below(5);
                self.exprs(count, depth + 1);
                self.push(">");
            }
            6 => {
                let word = self.pick(&["- ", "NOT "]);
                self.push(word);
                self.expr(depth + 1);
            }
            7..=9 => {
                self.push("(");
                self.expr(depth + 1);
                let op = self.pick(&BINARY);
                self.push(" ");
                self.push(op);
                self.push(" ");
                self.expr(depth + 1);
                self.push(")");
            }
            10 => {
                let name = self.variable(false);
                self.push(name);
                self.push("(");
                self.expr(depth + 1);
                if self.below(3) == 0 {
                    self.push(", ");
                    self.expr(depth + 1);
                }
                self.push(")");
            }
            11 | 12 => self.call(depth),
            13 => {
                self.push("(IF ");
                self.expr(depth + 1);
                self.push(" THEN ");
                self.expr(depth + 1);
                self.push(" ELSE ");
                self.expr(depth + 1);
                self.push(")");
            }
            14 => match self.subr() {
                Some((name, params)) => {
                    self.push(&name);
                    self.push("(");
                    self.exprs(params, depth + 1);
                    self.push(")");
                }
                None => self.atom(true),
            },
            _ => {
                self.push("$");
                match self.subr() {
                    Some((name, _)) if self.below(2) == 0 => self.push(&name),
                    _ => {
                        let name = self.pick(&["SIN", "MONITOR", "DOT", "GRASP"]);
                        self.push(name);
                    }
                }
            }
        }
    }

    /// A literal or a name (`names`: also robot names and the predefined constants).
    fn atom(&mut self, names: bool) {
        match self.below(if names { 6 } else { 3 }) {
            0 | 1 => {
                let number = self.pick(&NUMBERS);
                self.push(number);
            }
            2 => {
                let string = self.pick(&STRINGS);
                self.push(string);
            }
            3 => {
                let name = self.variable(false);
                self.push(name);
            }
            4 => {
                let name = self.pick(&JOINTS);
                self.push(name);
            }
            _ => {
                let name = self.pick(&["TRUE", "FALSE", "FZ", "SLP", "OUTSIDE"]);
                self.push(name);
            }
        }
    }
}
