//! Differential test of the two evaluators of subroutine bodies: generated programs (three
//! subroutines that call each other and themselves, with parameters, locals, conditions,
//! loops, `RETURN`, `BRANCH`, `TRY`, `FOR` and every kind of value, then a top level that
//! calls them) run once as register code (`lower.rs`, `vm.rs`) and once on the tree-walker
//! (`Interpreter::set_register_code(false)`). They must agree on the value, the output, and
//! an error's kind, message, location and call stack; a step budget bounds runaway
//! recursion and loops, so they must also agree on where it runs out.

use aml_core::diagnostics::RuntimeError;
use aml_core::eval::{CaptureOutput, ErrorHook, Interpreter, Limits, Resume};
use proptest::prelude::*;
use std::sync::{Arc, Mutex};

/// An error hook as a REPL user might drive it: retries, skips and aborts in turn (at most
/// 40 decisions, then aborts), and logs each error it is offered and the frames it sees.
struct Decider {
    log: Arc<Mutex<Vec<String>>>,
    turn: usize,
}

impl ErrorHook for Decider {
    fn on_error(&mut self, interp: &mut Interpreter, error: &RuntimeError) -> Resume {
        let frames: Vec<String> = interp
            .paused_frames(error.location)
            .iter()
            .map(|f| format!("{} {:?} {:?}", f.subr, f.location, f.variables))
            .collect();
        if let Ok(mut log) = self.log.lock() {
            log.push(format!("{error:?} in {frames:?}"));
        }
        self.turn += 1;
        match self.turn {
            t if t > 40 => Resume::Abort,
            t if t % 3 == 0 => Resume::Abort,
            t if t % 3 == 1 => Resume::Skip,
            _ => Resume::Retry,
        }
    }
}

fn outcome(program: &str, register_code: bool) -> String {
    outcome_with(program, register_code, false)
}

fn outcome_with(program: &str, register_code: bool, hooked: bool) -> String {
    let mut interp = Interpreter::new();
    interp.set_register_code(register_code);
    let log = Arc::new(Mutex::new(Vec::new()));
    if hooked {
        interp.set_error_hook(Some(Box::new(Decider { log: log.clone(), turn: 0 })));
    }
    // Small limits: a generated program that doubles an aggregate in a loop stays quick.
    interp.set_limits(Limits { max_steps: Some(3_000), max_call_depth: 200, max_agg_len: 1 << 12 });
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    let unit = match interp.compile("<test>", program) {
        Ok(unit) => unit,
        Err(errors) => return format!("compile error {errors:?}"),
    };
    let result = match interp.run(&unit) {
        Ok(value) => format!("{:?}", value.map(|v| v.repr())),
        Err(error) => format!("{error:?}"),
    };
    let log = log.lock().map(|log| log.join("\n")).unwrap_or_default();
    format!("{result}\noutput: {}\nhook: {log}", output.take())
}

/// An expression over the names in scope (`P1`, `P2`, `L1`, `L2` inside subroutines; `G`
/// everywhere), calls of `S1`..`S3` included.
fn expr(depth: u32) -> BoxedStrategy<String> {
    // Mostly small integers, so that comparisons are often equal and runs often get far;
    // reals, strings and aggregates now and then, for the general paths and type errors.
    let leaf = prop_oneof![
        8 => (-1i64..3).prop_map(|n| n.to_string()),
        1 => Just("0.5".to_string()),
        1 => prop::sample::select(vec!["'A'", "<1, 2>"]).prop_map(str::to_string),
        10 => prop::sample::select(vec!["P1", "P2", "L1", "L2", "G"]).prop_map(str::to_string),
    ];
    if depth == 0 {
        return leaf.boxed();
    }
    let sub = expr(depth - 1);
    prop_oneof![
        3 => leaf,
        6 => (sub.clone(), prop::sample::select(vec!["+", "-", "*", "/", "**", "|", "EQ", "NE", "LT", "LE", "GT", "GE", "+", "-", "LT", "EQ"]), sub.clone())
            .prop_map(|(a, op, b)| format!("({a} {op} {b})")),
        1 => call(sub.clone()),
        1 => (sub.clone(), sub.clone(), sub.clone()).prop_map(|(c, a, b)| format!("(IF {c} THEN {a} ELSE {b})")),
        1 => sub.clone().prop_map(|a| format!("SIZE(<{a}, 1>)")),
        1 => (sub.clone(), sub).prop_map(|(a, b)| format!("<{a}, {b}>")),
    ]
    .boxed()
}

/// A call of `S1` (one parameter), `S2` (two) or `S3` (none), now and then with one
/// argument too many.
fn call(arg: BoxedStrategy<String>) -> impl Strategy<Value = String> {
    (0usize..3, prop::collection::vec(arg, 3), prop::bool::weighted(0.05)).prop_map(|(k, args, extra)| {
        let n = [1, 2, 0][k] + usize::from(extra);
        format!("S{}({})", k + 1, args[..n].join(", "))
    })
}

fn stmt(depth: u32) -> BoxedStrategy<String> {
    let e = expr(2);
    let simple = prop_oneof![
        3 => (prop::sample::select(vec!["L1", "L2", "P1"]), e.clone()).prop_map(|(v, x)| format!("{v} = {x};")),
        2 => e.clone().prop_map(|x| format!("RETURN({x});")),
        1 => Just("RETURN;".to_string()),
        1 => e.clone().prop_map(|x| format!("DISPLAY({x});")),
        1 => Just("DISPLAY(L1, L2, P1);".to_string()),
        1 => call(e.clone()).prop_map(|c| format!("{c};")),
        1 => prop::sample::select(vec!["L1 = L1 + 1;", "L1 = L1 * P1;", "L2 = L2 - 0.5;", "L1 = L1 / L2;"])
            .prop_map(str::to_string),
        // `X = X op Y` with a computed right side (lowered with its check of X first).
        1 => (prop::sample::select(vec!["L1", "L2", "P1"]), prop::sample::select(vec!["+", "-", "*"]), e.clone())
            .prop_map(|(v, op, x)| format!("{v} = {v} {op} ({x} * 2);")),
        1 => Just("G = G + 1;".to_string()),
        1 => Just("BRANCH TOP;".to_string()),
    ];
    if depth == 0 {
        return simple.boxed();
    }
    let sub = stmt(depth - 1);
    prop_oneof![
        4 => simple,
        2 => (e.clone(), sub.clone(), sub.clone()).prop_map(|(c, a, b)| format!("IF {c} THEN {a} ELSE {b}")),
        1 => (e.clone(), sub.clone()).prop_map(|(c, a)| format!("IF {c} THEN {a}")),
        1 => (e.clone(), sub.clone()).prop_map(|(c, a)| format!("WHILE {c} DO {a}")),
        1 => (sub.clone(), e.clone()).prop_map(|(a, c)| format!("REPEAT {a} UNTIL {c};")),
        1 => prop::collection::vec(sub.clone(), 1..4).prop_map(|s| format!("BEGIN {} END;", s.join(" "))),
        1 => (sub.clone(), sub.clone()).prop_map(|(a, b)| format!("TRY {a} CATCH(E) {b} END;")),
        1 => (e.clone(), sub.clone()).prop_map(|(n, a)| format!("FOR L2 = 1 TO {n} DO {a}")),
        1 => (e.clone(), e.clone(), e, sub).prop_map(|(f, l, b, a)| format!("FOR L1 = {f} TO {l} BY {b} DO {a}")),
    ]
    .boxed()
}

fn subr(k: usize) -> impl Strategy<Value = String> {
    let n_params = [1, 2, 0][k - 1];
    prop::collection::vec(stmt(2), 1..5).prop_map(move |body| {
        let params = ["P1", "P2"][..n_params].join(", ");
        // Every name the generator uses exists: missing parameters are locals.
        let locals: String = ["P1", "P2"][n_params..].iter().map(|p| format!("{p}: NEW 0; ")).collect();
        format!("S{k}: SUBR({params}); {locals}L1: NEW 1; L2: NEW 2; TOP: {} END;", body.join(" "))
    })
}

fn program() -> impl Strategy<Value = String> {
    (subr(1), subr(2), subr(3), prop::collection::vec(expr(2), 1..3)).prop_map(|(s1, s2, s3, calls)| {
        let runs: String = calls
            .iter()
            .map(|c| {
                format!(
                    "TRY DISPLAY({}); CATCH(E) DISPLAY(E(1), E(2), E(3)); END;\n",
                    c.replace("P1", "G").replace("P2", "G").replace("L1", "G").replace("L2", "G")
                )
            })
            .collect();
        format!("{s1}\n{s2}\n{s3}\nG = 1;\n{runs}S1(G);\n")
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn register_code_agrees_with_the_tree_walker(program in program()) {
        let compiled = outcome(&program, true);
        let walked = outcome(&program, false);
        prop_assert_eq!(compiled, walked, "program:\n{}", program);
    }

    /// The same with an error hook that retries, skips and aborts (the REPL's pause): both
    /// offer it the same errors at the same statements with the same frames, and go on alike.
    #[test]
    fn register_code_agrees_with_the_tree_walker_under_an_error_hook(program in program()) {
        let compiled = outcome_with(&program, true, true);
        let walked = outcome_with(&program, false, true);
        prop_assert_eq!(compiled, walked, "program:\n{}", program);
    }
}

/// The cases the generator found, and the ones it is unlikely to: kept as examples.
#[test]
fn register_code_agrees_on_known_cases() {
    let cases = [
        // A local read before a call that prints, in both operand positions.
        "F: SUBR; X: NEW 0; Y: NEW 0; RETURN(Y + G(1)); END; G: SUBR(A); DISPLAY('g'); RETURN(A); END; \
         TRY F; CATCH(E) DISPLAY(E(2)); END;",
        // A branch out of a TRY to a label of the body, and labels after the branch.
        "F: SUBR(N); K: NEW 0; TOP: K = K + 1; TRY IF K LT N THEN BRANCH TOP; CATCH(E) RETURN(-1); END; RETURN(K); END; F(5);",
        // Recursion to the call depth limit, and arity errors of a redefined callee.
        "F: SUBR(N); RETURN(F(N + 1)); END; TRY F(0); CATCH(E) DISPLAY(E(1)); END;",
        "F: SUBR(A, B); RETURN(A + B); END; F(1, 'A');",
        "FIB: SUBR(N); IF N LT 2 THEN RETURN(N); RETURN(FIB(N - 1) + FIB(N - 2)); END; FIB(15);",
        // A system subroutine, a host-less index of a global, and a call that gives nothing.
        "V = <1, <2, 3>>; F: SUBR; RETURN(V(2)(1) + SIZE(V)); END; F;",
        "F: SUBR; RETURN; END; G: SUBR; RETURN(F + 1); END; G;",
        // Calls register code makes in its own loop: defaults, a default that fails (a
        // parameter with no value yet), a callee that gives no value or ends without
        // RETURN, an error three frames down, the last argument computed by the call.
        "F: SUBR(A, B OPT A + 1); RETURN(A * B); END; G: SUBR(N); RETURN(F(N) + F(N, 2)); END; G(3);",
        "F: SUBR(A OPT B, B OPT 1); RETURN(A); END; G: SUBR; RETURN(F() + 1); END; \
         TRY G; CATCH(E) DISPLAY(E(1), E(2), E(3)); END; G;",
        "F: SUBR(A); IF A GT 0 THEN RETURN(A); END; G: SUBR(N); RETURN(F(N) + F(N - 1)); END; G(1);",
        "F: SUBR(A); IF A GT 0 THEN RETURN(A); END; G: SUBR; X: NEW F(0); RETURN(X); END; G;",
        "H: SUBR(A); RETURN(A + 'X'); END; F: SUBR(A); RETURN(H(A - 1) * 2); END; \
         G: SUBR; RETURN(F(2) + 1); END; G;",
        "F: SUBR(A, B); RETURN(A - B); END; G: SUBR(N); RETURN(F(N, N * 2) + F(1, <1, 2> + N)); END; G(4);",
        // FOR loops as register code: integers, reals (computed from the start), a step
        // down, no pass, the largest integer, a BRANCH out, a RETURN, nesting, bad bounds.
        "F: SUBR(N); S: NEW 0; FOR I = 1 TO N DO S = S + I; FOR X = 0 TO 1 BY 0.1 DO S = S + X; RETURN(S); END; F(10);",
        "F: SUBR; S: NEW <>; FOR I = 5 TO 1 BY -2 DO S = S | <I>; FOR I = 1 TO 0 DO S = S | <0>; RETURN(S); END; F;",
        "F: SUBR; S: NEW 0; FOR I = 9223372036854775806 TO 9223372036854775807 DO S = S + 1; RETURN(S); END; F;",
        "F: SUBR(N); FOR I = 1 TO N DO BEGIN IF I EQ 3 THEN BRANCH OUT; END; RETURN(0); OUT: RETURN(I); END; F(5);",
        "F: SUBR(N); FOR I = 1 TO N DO FOR J = 1 TO N DO IF I * J EQ 6 THEN RETURN(<I, J>); END; F(4);",
        "F: SUBR(N); I: NEW 0; FOR I = 1 TO N BY 0 DO DISPLAY(I); END; TRY F(2); CATCH(E) DISPLAY(E(1)); END; \
         G: SUBR(N); FOR I = 'A' TO N DO DISPLAY(I); END; G(2);",
        "G = 0; F: SUBR(N); FOR G = 1 TO N DO DISPLAY(G); RETURN(G); END; F(3); DISPLAY(G);",
        // A real loop's first value is computed as every other (a first of -0.0 is 0.0).
        "F: SUBR; FOR X = 0 * (-1 / 1) TO 1 DO RETURN(X + 'A'); END; F;",
        // The specialised forms (a register and a constant, two registers) on what they do
        // not take: reals, strings, aggregates, no value yet, and integers that overflow.
        "F: SUBR(N); IF N LT 2 THEN RETURN(N); RETURN(F(N - 1) + F(N - 2)); END; \
         DISPLAY(F(6.5), F(<3, 4>)); F('A');",
        "F: SUBR(N); IF N GE 1 THEN RETURN(F(N - 1) * 2); RETURN(N); END; F(2.5);",
        "F: SUBR(N); RETURN(N); END; G: SUBR(N); RETURN(F(N + 1)); END; G(9223372036854775807);",
        "F: SUBR(A, B); RETURN(A + B); END; G: SUBR(N); X: NEW N * 3; RETURN(F(X, X) + F(N, N)); END; \
         DISPLAY(G(2), G(0.5)); G(3074457345618258602);",
        "F: SUBR(A, B); IF A LT B THEN RETURN(1); IF A EQ B THEN RETURN(0); RETURN(-1); END; \
         DISPLAY(F(1, 2), F(2, 2), F(3, 2), F(1.5, 2), F(2, 1.5), F(1, 'A'));",
        "F: SUBR(N); X: NEW 0; IF N GT 0 THEN RETURN(X); RETURN(Y); Y: NEW 0; END; DISPLAY(F(1)); F(0);",
        "F: SUBR(N); X: NEW N * 4611686018427387904; RETURN(X); END; DISPLAY(F(1)); F(2);",
        // An unset local named in a frame register code entered in its own loop, and a
        // value missing there, two calls down.
        "F: SUBR(N); Y: NEW N; RETURN(Z + Y); Z: NEW 0; END; G: SUBR(N); RETURN(F(N) * 2); END; H: SUBR; RETURN(G(1)); END; H;",
        "F: SUBR(N); IF N GT 0 THEN RETURN(N); END; G: SUBR(N); RETURN(F(N) - 1); END; H: SUBR; RETURN(G(1) + G(0)); END; H;",
        "F: SUBR(N); IF N NE 0 THEN RETURN(N - 9223372036854775807 - 2); RETURN('Z'); END; DISPLAY(F(0)); F(1);",
        // `RETURN(N + 1)` from the loop's first frame (called from the top level) and from
        // a frame it entered, on what it does not take.
        "F: SUBR(N); RETURN(N + 1); END; DISPLAY(F(1), F(1.5), F(<1, 2>)); F(9223372036854775807);",
        "F: SUBR(N); RETURN(N - 1); END; G: SUBR(N); RETURN(F(N) + F(N - 1)); END; \
         DISPLAY(G(5), G(0.5), F(F(F(3)))); G(-9223372036854775807);",
        "F: SUBR(N); RETURN(N * 3); END; G: SUBR(N); RETURN(F(N) + 1); END; DISPLAY(G(2)); G(3074457345618258603);",
        // `IF N LT 2 THEN RETURN(V)`: V an integer, a real, a string, unset; N not an
        // integer; the return reached by a jump back to it.
        "F: SUBR(N, V); IF N LT 2 THEN RETURN(V); RETURN(F(N - 1, V) + 1); END; \
         DISPLAY(F(3, 1), F(3, 1.5), F(1, 'A'), F(0.5, 2), F(1, <1>)); F(3, 'A');",
        "F: SUBR(N); IF N LT 2 THEN RETURN(X); X: NEW 1; RETURN(X); END; DISPLAY(F(2)); F(0);",
        "F: SUBR(N); K: NEW 0; TOP: IF N LT K THEN RETURN(N); N = N - 2; K = K - 1; BRANCH TOP; END; \
         DISPLAY(F(5), F(4.5)); F('A');",
        "F: SUBR(N); IF N GT 0 THEN RETURN(N); RETURN(0); END; G: SUBR; RETURN(F(1) + F(-1) + F(1.5)); END; G;",
        // Comparisons with a constant (decided as an arc of the integers) at the integers'
        // ends, where `N - lo` wraps, with every operator, taken and not.
        "F: SUBR(N); S: NEW <>; IF N LT -9223372036854775807 - 1 THEN S = S | <1>;          IF N LE -9223372036854775807 THEN S = S | <2>; IF N GT 9223372036854775807 THEN S = S | <3>;          IF N GE 9223372036854775807 THEN S = S | <4>; IF N EQ -1 THEN S = S | <5>;          IF N NE 9223372036854775807 THEN S = S | <6>; IF N NE -9223372036854775807 THEN S = S | <7>;          RETURN(S); END;          DISPLAY(F(-9223372036854775807 - 1), F(-9223372036854775807), F(-1), F(0), F(9223372036854775806),          F(9223372036854775807), F(0.5));",
        // A constant subtracted (an addition of its negation), and the least integer, whose
        // negation overflows.
        "F: SUBR(N); RETURN(N - (-9223372036854775807 - 1)); END; G: SUBR(N); RETURN(F(N - 3) + 1); END;          DISPLAY(F(-1), G(2), G(2.5)); F(0);",
        "F: SUBR(N); RETURN(G(N - 9223372036854775807)); END; G: SUBR(N); RETURN(N - -5); END;          DISPLAY(F(0), F(-1)); F(-9);",
        // `S = S + X`, `I = I + 1`, `I = I - 1`, `S = S * X` in place, on integers, reals,
        // strings, unset variables, one variable on both sides, and overflow.
        "F: SUBR(N, X); S: NEW N; I: NEW 0; WHILE I LT 3 DO BEGIN S = S + X; S = S * X; I = I + 1; END;          I = I - 1; S = S - S; RETURN(<S, I>); END; DISPLAY(F(1, 2), F(1.5, 2), F(1, 0.5), F(<1, 2>, 1)); F('A', 1);",
        "F: SUBR(X); S: NEW 0; FOR I = 1 TO 3 DO BEGIN S = S + X; T = T + 1; END; RETURN(S); T: NEW 0; END; F(1);",
        "F: SUBR(X); S: NEW X; S = S + 1; S = S * X; RETURN(S); END; DISPLAY(F(3));          TRY F(9223372036854775807); CATCH(E) DISPLAY(E(1)); END; F(3074457345618258603);",
    ];
    for case in cases {
        assert_eq!(outcome(case, true), outcome(case, false), "{case}");
        assert_eq!(outcome_with(case, true, true), outcome_with(case, false, true), "{case} (hooked)");
    }
}

/// A callee redefined with another arity after its caller was compiled: the call checked
/// when compiled is checked again when it runs (the arity error, not a missing argument).
#[test]
fn a_callee_redefined_with_another_arity_is_checked_again() {
    let run = |register_code: bool| {
        let mut interp = Interpreter::new();
        interp.set_register_code(register_code);
        let mut outcomes = Vec::new();
        for source in [
            "F: SUBR(A); RETURN(A); END; G: SUBR; RETURN(F(1) + 1); END; G;",
            "F: SUBR(A, B); RETURN(A + B); END;",
            "G;",
            "F: SUBR; RETURN(5); END;",
            "G;",
        ] {
            let unit = interp.compile("<test>", source).unwrap_or_else(|e| panic!("{e:?}"));
            outcomes.push(format!("{:?}", interp.run(&unit).map(|v| v.map(|v| v.repr()))));
        }
        outcomes
    };
    let compiled = run(true);
    assert_eq!(compiled, run(false));
    assert!(compiled[2].contains("F takes 2 arguments, found 1"), "{compiled:?}");
}

/// Redefines `F` when it is offered an error (as a user at the paused prompt might), and
/// skips the statement.
struct Redefiner;

impl ErrorHook for Redefiner {
    fn on_error(&mut self, interp: &mut Interpreter, _error: &RuntimeError) -> Resume {
        if let Ok(unit) = interp.compile("<prompt>", "F: SUBR(A); RETURN(A * 10); END;") {
            let _ = interp.run(&unit);
        }
        Resume::Skip
    }
}

/// `G(4)` calls `F` in a loop; its second pass fails (`S + 'X'`), which offers the error to
/// the hook while the loop's calls have found `F` (the two tests below act there).
const CALLS_IN_A_LOOP: &str = "F: SUBR(A); RETURN(A); END; \
                               G: SUBR(N); S: NEW 0; FOR I = 1 TO N DO BEGIN S = S + F(I); IF I EQ 2 THEN S = S + 'X'; END; \
                               RETURN(S); END; G(4);";

/// What calls found is kept for the bindings it was found under (`CallCache`): a callee
/// redefined with the same arity while its caller's loop runs (at the REPL's pause), after
/// the loop's calls found the old one, is the one called next, as on the tree-walker.
#[test]
fn a_callee_redefined_while_its_calls_run_is_the_one_called_next() {
    let run = |register_code: bool| {
        let mut interp = Interpreter::new();
        interp.set_register_code(register_code);
        interp.set_error_hook(Some(Box::new(Redefiner)));
        let unit = interp.compile("<test>", CALLS_IN_A_LOOP).unwrap_or_else(|e| panic!("{e:?}"));
        interp.run(&unit).map(|v| v.map(|v| v.repr()))
    };
    let compiled = run(true);
    assert_eq!(compiled, run(false));
    assert_eq!(compiled, Ok(Some("73".to_string())));
}

/// Counts the calls an observer sees, by the subroutine called.
struct Calls(Arc<Mutex<Vec<String>>>);

impl aml_core::eval::Observer for Calls {
    fn program_event(&mut self, event: &aml_core::eval::ProgramEvent<'_>) {
        if event.kind == aml_core::eval::ProgramEventKind::Call
            && let Ok(mut calls) = self.0.lock()
        {
            calls.push(event.subr.to_string());
        }
    }
}

/// Installs an observer when it is offered an error (as a user at the paused prompt might
/// start a trace), and skips the statement.
struct Watcher(Arc<Mutex<Vec<String>>>);

impl ErrorHook for Watcher {
    fn on_error(&mut self, interp: &mut Interpreter, _error: &RuntimeError) -> Resume {
        interp.set_observer(Some(Box::new(Calls(self.0.clone()))));
        Resume::Skip
    }
}

/// An observer installed while register code runs, after its calls ran in its own loop
/// (and kept what they found), sees every call after it, as the tree-walker makes them.
#[test]
fn an_observer_installed_while_calls_run_sees_the_next() {
    let run = |register_code: bool| {
        let mut interp = Interpreter::new();
        interp.set_register_code(register_code);
        let calls = Arc::new(Mutex::new(Vec::new()));
        interp.set_error_hook(Some(Box::new(Watcher(calls.clone()))));
        let unit = interp.compile("<test>", CALLS_IN_A_LOOP).unwrap_or_else(|e| panic!("{e:?}"));
        let value = interp.run(&unit).map(|v| v.map(|v| v.repr()));
        let calls = calls.lock().unwrap_or_else(|p| p.into_inner()).clone();
        (value, calls)
    };
    let compiled = run(true);
    assert_eq!(compiled, run(false));
    assert_eq!(compiled, (Ok(Some("10".to_string())), vec!["F".to_string(), "F".to_string()]));
}
