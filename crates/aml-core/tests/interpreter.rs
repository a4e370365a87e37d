//! Behaviour of the interpreter as a host sees it: redefinition, the error hook, stopping a
//! runaway program, static checks, and the "no robot" contract of LANGUAGE.md section 1.

mod common;

use aml_core::diagnostics::{ErrorKind, RuntimeError};
use aml_core::eval::{CaptureOutput, ErrorHook, Interpreter, Resume};
use aml_core::robot::StopReason;
use aml_core::syntax;
use std::time::Duration;

fn run(interp: &mut Interpreter, text: &str) -> Result<Option<aml_core::Value>, RuntimeError> {
    let unit = interp.compile("<test>", text).unwrap_or_else(|e| panic!("compile failed: {e:?}"));
    interp.run(&unit)
}

#[test]
fn interpreter_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Interpreter>();
}

#[test]
fn redefinition_takes_effect_at_the_next_call() {
    let mut interp = Interpreter::new();
    run(&mut interp, "STEP: SUBR; RETURN(1); END; CALLER: SUBR; RETURN(STEP * 10); END;").ok();
    assert_eq!(run(&mut interp, "CALLER;").ok().flatten().map(|v| v.repr()), Some("10".into()));
    run(&mut interp, "STEP: SUBR; RETURN(2); END;").ok();
    assert_eq!(run(&mut interp, "CALLER;").ok().flatten().map(|v| v.repr()), Some("20".into()));
}

/// An error hook that redefines a subroutine the failed statement calls and retries it, as
/// the REPL's on-line modification will. Retrying runs the failed statement again in its own
/// frame, so the redefinition must be of something that statement calls.
struct FixAndRetry {
    calls: usize,
}

impl ErrorHook for FixAndRetry {
    fn on_error(&mut self, interp: &mut Interpreter, error: &RuntimeError) -> Resume {
        self.calls += 1;
        assert_eq!(error.kind, ErrorKind::Arith);
        let fixed = interp.eval_source("<fix>", "DENOM: SUBR(B); RETURN(IF B = 0 THEN 1 ELSE B); END;");
        assert!(fixed.is_ok());
        Resume::Retry
    }
}

#[test]
fn error_hook_can_redefine_and_retry_a_paused_program() {
    let mut interp = Interpreter::new();
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    interp.set_error_hook(Some(Box::new(FixAndRetry { calls: 0 })));
    let result = run(
        &mut interp,
        "DENOM: SUBR(B); RETURN(B); END;\nDIVIDE: SUBR(A, B); RETURN(A / DENOM(B)); END;\n\
         TOTAL = 0;\nFOR I = 0 TO 2 DO TOTAL = TOTAL + DIVIDE(6, I);\nDISPLAY(TOTAL);",
    );
    assert!(result.is_ok(), "{result:?}");
    // I = 0 failed inside DIVIDE; DENOM was redefined and the statement retried (6 / 1),
    // then 6 / 1 and 6 / 2 ran with the new definition.
    assert_eq!(output.take(), "15.0\n");
}

/// Redefines the subroutine that failed (the source is given) and retries.
struct RedefineAndRetry(&'static str);

impl ErrorHook for RedefineAndRetry {
    fn on_error(&mut self, interp: &mut Interpreter, _error: &RuntimeError) -> Resume {
        assert!(interp.eval_source("<fix>", self.0).is_ok());
        Resume::Retry
    }
}

#[test]
fn retrying_after_redefining_the_failed_subroutine_calls_the_new_one() {
    // The error is inside STEP, two calls deep; STEP is redefined while paused. Retrying
    // its own statement would run the old body again, so the statement that called it (in
    // OUTER, still current) runs again and calls the new STEP.
    let mut interp = Interpreter::new();
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    interp.set_error_hook(Some(Box::new(RedefineAndRetry("STEP: SUBR(N); RETURN(N * 10); END;"))));
    let result = run(
        &mut interp,
        "STEP: SUBR(N); RETURN(N / 0); END;
OUTER: SUBR(N); X: NEW 1 + STEP(N); RETURN(X); END;
         DISPLAY(OUTER(4));",
    );
    assert!(result.is_ok(), "{result:?}");
    assert_eq!(output.take(), "41\n");
}

/// Looks around a paused program as the REPL's paused prompt does: the frames with their
/// variables, entries compiled in a chosen frame (reading and changing its locals), then
/// skips the failed statement.
struct LookAround(std::sync::Arc<std::sync::Mutex<Vec<String>>>);

impl ErrorHook for LookAround {
    fn on_error(&mut self, interp: &mut Interpreter, error: &RuntimeError) -> Resume {
        let mut seen = Vec::new();
        for frame in interp.paused_frames(error.location) {
            let line = frame.location.map(|l| interp.sources().line_col(l.file, l.span.start).line);
            let vars: Vec<String> = frame
                .variables
                .iter()
                .map(|(n, v)| format!("{n}={}", v.as_ref().map_or("unset".to_string(), |v| v.repr())))
                .collect();
            seen.push(format!("{} line {line:?}: {}", frame.subr, vars.join(" ")));
        }
        let entry = |interp: &mut Interpreter, text: &str| -> String {
            match interp.compile("<entry>", text) {
                Ok(unit) => match interp.run(&unit) {
                    Ok(value) => value.map_or("-".to_string(), |v| v.repr()),
                    Err(e) => format!("error {}", e.message),
                },
                Err(e) => format!("syntax {e:?}"),
            }
        };
        assert_eq!(interp.inspected_frame(), 2, "the top level until a frame is chosen");
        seen.push(entry(interp, "N;"));
        assert!(interp.inspect_frame(Some(0)));
        // The innermost frame's parameter and local, a global beside them, and an assignment
        // to the local that the program then sees.
        seen.push(entry(interp, "<N, TWICE, G>;"));
        seen.push(entry(interp, "TWICE = 100;"));
        assert!(interp.inspect_frame(Some(1)));
        seen.push(entry(interp, "<M, COUNT>;"));
        assert!(!interp.inspect_frame(Some(3)), "no frame 3");
        assert_eq!(interp.inspected_frame(), 1);
        self.0.lock().unwrap_or_else(|p| p.into_inner()).extend(seen);
        Resume::Skip
    }
}

#[test]
fn a_paused_program_shows_its_frames_and_entries_see_their_names() {
    let mut interp = Interpreter::new();
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    interp.set_error_hook(Some(Box::new(LookAround(seen.clone()))));
    let result = run(
        &mut interp,
        "G = 7;\nINNER: SUBR(N);\n  TWICE: NEW 2 * N;\n  X: NEW N / 0;\n  RETURN(TWICE);\nEND;\n\
         OUTER: SUBR(M);\n  COUNT: STATIC 5;\n  RETURN(INNER(M + 1));\nEND;\nDISPLAY(OUTER(2));",
    );
    assert!(result.is_ok(), "{result:?}");
    let seen = seen.lock().unwrap_or_else(|p| p.into_inner()).clone();
    assert_eq!(
        seen,
        [
            "INNER line Some(4): N=3 TWICE=6 X=unset",
            "OUTER line Some(9): M=2 COUNT=5",
            "<top level> line Some(11): ",
            "error unknown name N: it has not been assigned or defined",
            "<3, 6, 7>",
            "-",
            "<2, 5>",
        ]
    );
    // The failed statement was skipped; INNER returned the local set at the prompt.
    assert_eq!(output.take(), "100\n");
    // Once the program has ended, entries compile at the top level again.
    interp.set_error_hook(None);
    assert_eq!(interp.inspected_frame(), 0);
    assert!(run(&mut interp, "N;").is_err());
}

/// A stop asked for while one long operation runs (here by a host function the operation's
/// arguments call, as Ctrl-C or the time limit would from another thread) acts inside it:
/// the element-wise sum, the text of `DISPLAY` and `STRING`, `SUM`, negation, `ABS`,
/// `ASSERT_NEAR` and a matrix product end with the stop's error, before their result exists
/// (X is never assigned, nothing is printed). Before, each ran to its end first.
#[test]
fn a_stop_acts_inside_a_long_operation_on_an_aggregate() {
    let cases = [
        "X = S + STOP_THEN(1);",
        "DISPLAY(STOP_THEN(1), S);",
        "X = STRING(STOP_THEN(S));",
        "X = SUM(STOP_THEN(S));",
        "X = -STOP_THEN(S);",
        "X = ABS(STOP_THEN(S));",
        "ASSERT_NEAR(S, STOP_THEN(S), 0); X = 1;",
        "X = DOT(M, STOP_THEN(M));",
    ];
    for case in cases {
        let mut interp = Interpreter::new();
        let output = CaptureOutput::default();
        interp.set_output(Box::new(output.clone()));
        let stop = interp.stop_flag();
        let body: std::sync::Arc<aml_core::value::HostBody> = std::sync::Arc::new(move |mut args| {
            stop.request(StopReason::Interrupt);
            Ok(args.pop())
        });
        interp.define_host("STOP_THEN", 1, Some(1), body).unwrap_or_else(|e| panic!("{e:?}"));
        // S stands for 12.6 million values in 48 bytes of storage; M is 400 x 400.
        let setup = "S = <1>; FOR I = 1 TO 22 DO S = <S, S>; R = IOTA(400); M = <>; FOR I = 1 TO 400 DO M = M | <R>;";
        assert!(run(&mut interp, setup).is_ok(), "{case}");
        let error = run(&mut interp, case).err();
        assert_eq!(error.map(|e| e.kind), Some(ErrorKind::Interrupt), "{case}");
        assert!(interp.global("X").is_none(), "{case}: the operation finished");
        assert_eq!(output.take(), "", "{case}");
    }
}

/// The step budget (fuzzing, sandboxes) covers one long operation too: a walk spends a step
/// every 16384 values, so `S + 1` over 3 million values is a `'STEPS'` error under a budget of
/// 100 steps, and its result never exists. Before, it counted as no step at all.
#[test]
fn the_step_budget_covers_a_long_operation() {
    let mut interp = Interpreter::new();
    interp.set_limits(aml_core::eval::Limits { max_steps: Some(100), ..aml_core::eval::Limits::default() });
    let error = run(&mut interp, "S = <1>; FOR I = 1 TO 20 DO S = <S, S>; X = S + 1;").err();
    assert_eq!(error.as_ref().map(|e| e.kind), Some(ErrorKind::StepLimit), "{error:?}");
    assert!(interp.global("X").is_none(), "the operation finished");
    // The same program well within the budget's statements, and a small walk, run.
    interp.set_limits(aml_core::eval::Limits { max_steps: Some(1000), ..aml_core::eval::Limits::default() });
    assert!(run(&mut interp, "S = <1>; FOR I = 1 TO 5 DO S = <S, S>; X = S + 1;").is_ok());
}

#[test]
fn a_runaway_loop_stops_when_the_flag_is_raised() {
    let mut interp = Interpreter::new();
    let stop = interp.stop_flag();
    let timer = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(50));
        stop.request(StopReason::Timeout);
    });
    let error = run(&mut interp, "X = 0; WHILE 1 DO X = X + 1;").err();
    let _ = timer.join();
    assert_eq!(error.map(|e| e.kind), Some(ErrorKind::Timeout));
    // An interrupt cannot be caught by TRY either.
    interp.stop_flag().clear();
    interp.stop_flag().request(StopReason::Interrupt);
    let error = run(&mut interp, "TRY WHILE 1 DO X = 1; CATCH(E) DISPLAY(E); END;").err();
    assert_eq!(error.map(|e| e.kind), Some(ErrorKind::Interrupt));
}

#[test]
fn deep_recursion_is_an_error_not_a_stack_overflow() {
    // The default limit of 10,000 nested calls fits on a test thread's small stack because
    // calls grow the stack on demand.
    let mut interp = Interpreter::new();
    let value = run(&mut interp, "D: SUBR(N); IF N EQ 0 THEN RETURN(0); RETURN(1 + D(N - 1)); END; D(9000);");
    assert_eq!(value.ok().flatten().map(|v| v.repr()), Some("9000".into()));
    let error = run(&mut interp, "D(20000);").err();
    assert_eq!(error.map(|e| e.kind), Some(ErrorKind::Recursion));
    // Recursion that alternates calls register code makes in its own loop (A's of B) with
    // calls that nest on the native stack (B's of A, from a TRY, which the tree-walker
    // runs): every other level, the odd ones, takes native stack, and it still grows on
    // demand (it once checked at every 16th level, which none of these calls is).
    let value = run(
        &mut interp,
        "B: SUBR(N); IF N LE 0 THEN RETURN(0); TRY RETURN(A(N - 1) + 1); CATCH(E) RETURN(-1); END; END; \
         A: SUBR(N); RETURN(B(N - 1) + 1); END; A(9000);",
    );
    assert_eq!(value.ok().flatten().map(|v| v.repr()), Some("9001".into()));
}

#[test]
fn check_reports_unknown_names_and_arity_without_running() {
    let mut interp = Interpreter::new();
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    let findings = interp.check(
        "<check>",
        "DISPLAY('ran');\nF: SUBR(A); RETURN(A); END;\nX = F(1, 2);\nY = SQRT(1, 2);\nZ = NOPE + 1;\nW = X;",
    );
    let messages: Vec<String> = findings.iter().map(|d| d.message.clone()).collect();
    assert_eq!(messages.len(), 3, "{messages:?}");
    assert!(messages[0].contains("F takes 1 argument, found 2"));
    assert!(messages[1].contains("SQRT takes 1 argument, found 2"));
    assert!(messages[2].contains("unknown name NOPE"));
    assert_eq!(output.take(), "");
}

#[test]
fn section1_robot_statements_fail_only_for_want_of_a_robot() {
    // The program of LANGUAGE.md section 1, as written (also a parse golden test).
    let program = include_str!("../test_data/parse/ok/section1_program.aml");
    let mut n_robot_statements = 0;
    let mut interp = Interpreter::new();
    for line in program.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with("--")) {
        let result = interp.eval_source("<section 1>", line);
        let robot_call = ["MOVE", "DMOVE", "MONITOR"].iter().any(|name| line.contains(name));
        match result {
            Ok(_) => assert!(!robot_call, "{line} ran without a robot"),
            Err(aml_core::EvalError::Runtime(error)) => {
                assert!(robot_call, "{line} failed: {error}");
                assert_eq!(error.kind, ErrorKind::NoRobot, "{line}");
                n_robot_statements += 1;
            }
            Err(aml_core::EvalError::Syntax(errors)) => panic!("{line} did not parse: {errors:?}"),
        }
    }
    assert_eq!(n_robot_statements, 6);
}

#[test]
fn incomplete_input_is_told_apart_from_errors() {
    for text in ["F: SUBR(A);\n RETURN(A);", "X = <1, 2", "BEGIN X = 1;", "DISPLAY('abc", "IF X THEN"] {
        assert!(syntax::parse(text).is_incomplete(), "{text:?} should be incomplete");
    }
    for text in ["X = 1;", "X = ;", "END;", "X = 1 Y"] {
        assert!(!syntax::parse(text).is_incomplete(), "{text:?} should not be incomplete");
    }
}

#[test]
fn monitors_report_their_trips_to_every_copy() {
    let mut interp = Interpreter::new();
    interp.attach_robot(Box::new(common::TestRobot::new()));
    let value = run(&mut interp, "M = MONITOR(SLP, 1, 0, 10);\nCOPY = <M>;\nMOVE(GRIPPER, 0, M);\nQMONITOR(COPY(1));");
    assert_eq!(value.ok().flatten().map(|v| v.repr()), Some("1".into()));
}

/// A host function for the tests: the sum of its numeric arguments, or a failure when asked.
fn host(name: &str) -> std::sync::Arc<aml_core::value::HostBody> {
    let name = name.to_string();
    std::sync::Arc::new(move |args: Vec<aml_core::value::Value>| {
        use aml_core::value::{HostError, Value};
        match args.first() {
            Some(Value::Str(s)) if &**s == "FAIL" => {
                Err(HostError { kind: ErrorKind::User, message: format!("{name} was told to fail") })
            }
            Some(Value::Str(s)) if &**s == "PANIC" => panic!("a bug in the host"),
            Some(Value::Str(_)) => Ok(None),
            _ => Ok(Some(Value::Real(args.iter().filter_map(|v| v.as_f64()).sum()))),
        }
    })
}

#[test]
fn host_functions_are_called_like_subroutines_and_fail_like_them() {
    let mut interp = Interpreter::new();
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    interp.define_host("total", 1, Some(3), host("TOTAL")).unwrap_or_else(|e| panic!("{e:?}"));
    let result = run(
        &mut interp,
        "DISPLAY(TOTAL(1, 2, 3.5), APPLY($TOTAL, <4, 5>), EACH($TOTAL, <1, 2>));\n\
         TRY X = TOTAL('FAIL'); CATCH(E) DISPLAY('caught', E(1)); END;\n\
         TRY Y = TOTAL('PANIC'); CATCH(E) DISPLAY('caught a panic'); END;",
    );
    assert!(result.is_ok(), "{result:?}");
    assert_eq!(output.take(), "6.5 9.0 <1.0, 2.0>\ncaught USER\ncaught a panic\n");
    // Arity is checked at the call and by `check`.
    let error = run(&mut interp, "TOTAL(1, 2, 3, 4);").err();
    assert_eq!(error.map(|e| e.kind), Some(ErrorKind::Arity));
    let findings = interp.check("<check>", "X = TOTAL();");
    assert!(findings.iter().any(|d| d.message.contains("TOTAL takes 1 to 3 arguments")), "{findings:?}");
    // No value where one is needed.
    let error = run(&mut interp, "Z = TOTAL('QUIET');").err();
    assert_eq!(error.map(|e| e.kind), Some(ErrorKind::NoValue));
    // A SUBR of the same name replaces it; constants and builtins cannot be replaced.
    assert!(run(&mut interp, "TOTAL: SUBR(A); RETURN(-A); END; DISPLAY(TOTAL(2));").is_ok());
    assert_eq!(output.take(), "-2\n");
    assert!(interp.define_host("DOT", 0, None, host("DOT")).is_err());
    assert!(interp.define_host("2FAST", 0, None, host("X")).is_err());
    assert!(interp.define_host("WHILE", 0, None, host("X")).is_err());
}

#[test]
fn a_program_compiled_as_a_library_defines_without_running() {
    let mut interp = Interpreter::new();
    let output = CaptureOutput::default();
    interp.set_output(Box::new(output.clone()));
    let program = "\
        HOME = <1, 2>;\n\
        GO: SUBR(N); DISPLAY('go', N); RETURN(N + 1); END;\n\
        DISPLAY('main runs');\n\
        IF 1 THEN DISPLAY('so does this');\n\
        WHILE 0 DO X = 1;\n\
        GO(1);\n";
    let unit = interp.compile_library("prog.aml", program).expect("compiles");
    interp.run(&unit).expect("runs");
    assert_eq!(output.take(), "", "no top-level call, loop or conditional ran");
    assert_eq!(interp.global("HOME").map(|v| v.repr()), Some("<1, 2>".into()));
    assert_eq!(run(&mut interp, "GO(4);").ok().flatten().map(|v| v.repr()), Some("5".into()));
    assert_eq!(output.take(), "go 4\n");
    // Syntax errors anywhere in it are still reported.
    assert!(interp.compile_library("bad.aml", "GO: SUBR; END;\nDISPLAY(;\n").is_err());
}

/// `RESULT` keeps each name's latest value, in the order the names were first reported.
#[test]
fn results_keep_the_latest_value_in_first_order() {
    let mut interp = Interpreter::new();
    run(&mut interp, "RESULT('b', 1); RESULT('a', <2, 3>); RESULT('b', 'late');").unwrap_or_else(|e| panic!("{e:?}"));
    let names: Vec<&str> = interp.results().iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["b", "a"]);
    assert!(matches!(&interp.results()[0].1, aml_core::Value::Str(s) if s.as_str() == "late"));
}
