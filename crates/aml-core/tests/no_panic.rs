//! Property tests: whatever a user types, the lexer, parser, compiler and evaluator return
//! a result and never panic, overflow the stack or run without bound.

mod common;

use aml_core::eval::{Interpreter, Limits};
use aml_core::syntax;
use proptest::prelude::*;

/// Words and symbols of AML, so random programs get past the lexer and exercise the parser
/// and evaluator.
const VOCABULARY: &[&str] = &[
    "X",
    "Y",
    "F",
    "A",
    "N",
    "ERR",
    "L",
    "1",
    "0",
    "2.5",
    "-",
    "+",
    "*",
    "/",
    "**",
    "|",
    "=",
    "<",
    ">",
    "<=",
    ">=",
    "(",
    ")",
    ",",
    ";",
    ":",
    "$",
    "'s'",
    "EQ",
    "NE",
    "LT",
    "LE",
    "GT",
    "GE",
    "AND",
    "OR",
    "NOT",
    "IF",
    "THEN",
    "ELSE",
    "WHILE",
    "DO",
    "REPEAT",
    "UNTIL",
    "BEGIN",
    "END",
    "FOR",
    "TO",
    "BY",
    "RETURN",
    "BRANCH",
    "TRY",
    "CATCH",
    "SUBR",
    "NEW",
    "STATIC",
    "OPT",
    "DISPLAY",
    "IOTA",
    "SUM",
    "EACH",
    "APPLY",
    "DOT",
    "EULERROT",
    "INVERSE",
    "SIZE",
    "MOVE",
    "DMOVE",
    "MONITOR",
    "QMONITOR",
    "QPOSITION",
    "GRIPPER",
    "SLP",
    "SENSOR",
    "RAISE",
    "ABORT",
    "MOD",
    "SQRT",
    "X = X | X;",
    "F: SUBR(N); RETURN(F(N)); END;",
    "WHILE 1 DO",
    "<1, 2, 3>",
    "<<1, 0, 0>, EULERROT(<0, 0, 90>)>",
    "COBEGIN",
    "COEND",
    "COBEGIN MOVE(JX, 5); WAIT('E', 0.01); COEND;",
    "EVENT('E');",
    "SIGNAL('E');",
    "WAIT('E')",
    "WAIT('E', 0.01)",
    "DELAY(0.01)",
    "QFRAME(2)",
    "QFRAME",
    "JOINTS(QFRAME(), 1)",
    "ARMJOINTS",
    "ARMJOINTS(0)",
];

/// AL's words and signs, for programs that come near parsing.
const AL_VOCABULARY: &[&str] = &[
    "BEGIN",
    "END",
    "IF",
    "THEN",
    "ELSE",
    "DO",
    "UNTIL",
    "WHILE",
    "FOR",
    "STEP",
    "TO",
    "VIA",
    "WITH",
    "ON",
    "MOVE barm",
    "OPEN bhand",
    "CLOSE bhand",
    "DIRECTLY",
    "WRT",
    "ABORT(\"x\")",
    "AFFIX",
    "UNFIX",
    "RIGIDLY",
    "COBEGIN",
    "COEND",
    "SIGNAL",
    "WAIT",
    "PROCEDURE",
    "RETURN",
    "AND",
    "OR",
    "NOT",
    "x",
    "←",
    ":=",
    "=",
    "⊗",
    "$\\otimes$",
    "(",
    ")",
    ",",
    ";",
    ".",
    "+",
    "-",
    "*",
    "/",
    "<",
    "≤",
    "≠",
    "1",
    "2.5",
    "inches",
    "Z",
    "FORCE(Z)",
    "APPROACH",
    "DURATION",
    "VECTOR(1, 2, 3)",
    "{ c }",
    "{",
    "}",
    "\"s",
    "x ←",
    "y ←",
    "x",
    "y;",
    "FRAME(nilrot, VECTOR(1, 2, 3)*inches)",
    "ROT(Z, 90*deg)",
    "ROT(X + Y, 30*deg)",
    "TRANS(nilrot, nilvect)",
    "nilrot",
    "nilvect",
    "deg",
    "ounces",
    "seconds",
    "MOVE barm TO ⊗ - 1*Z*inches",
    "WITH FORCE(Z) = -10*ounces",
    "ON FORCE(Z) > 10*ounces DO",
    "PROCEDURE p(SCALAR s);",
    "p(1)",
    "AFFIX x TO barm",
    "UNFIX x",
    "SIGNAL e",
    "WAIT e",
];

fn al_program() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(AL_VOCABULARY), 0..60).prop_map(|words| words.join(" "))
}

fn program() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(VOCABULARY), 0..60).prop_map(|words| words.join(" "))
}

fn run_bounded(text: &str) {
    let mut interp = Interpreter::new();
    interp.set_limits(Limits { max_call_depth: 200, max_agg_len: 10_000, max_steps: Some(20_000) });
    interp.attach_robot(Box::new(common::TestRobot::new()));
    if let Ok(unit) = interp.compile("<prop>", text)
        && let Err(error) = interp.run(&unit)
    {
        // Rendering must not panic either.
        let _ = interp.render_error(&error, false);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn parsing_any_text_never_panics(text in "\\PC{0,200}") {
        let parsed = syntax::parse(&text);
        let mut interp = Interpreter::new();
        let _ = interp.check("<prop>", &text);
        let _ = parsed.is_incomplete();
    }

    #[test]
    fn parsing_any_text_as_al_never_panics(text in "\\PC{0,200}") {
        let parsed = aml_core::al::parse_al(&text);
        let _ = aml_core::al::print::program(&parsed.stmts);
    }

    #[test]
    fn parsing_al_made_of_its_words_never_panics(text in al_program()) {
        let parsed = aml_core::al::parse_al(&text);
        let _ = aml_core::al::print::program(&parsed.stmts);
        // Every error is located inside the text.
        for error in &parsed.errors {
            prop_assert!(error.span.end as usize <= text.len() && error.span.start <= error.span.end);
        }
    }

    #[test]
    fn checking_and_running_random_al_never_panics(text in al_program()) {
        // With a robot or without: the checker, the lowering, AML's compiler on the tree it
        // lowers to, and the AL runtime.
        for robot in [false, true] {
            let mut interp = Interpreter::new();
            interp.set_limits(Limits { max_call_depth: 200, max_agg_len: 10_000, max_steps: Some(20_000) });
            if robot {
                interp.attach_robot(Box::new(common::TestRobot::new()));
            }
            match interp.compile_in(aml_core::eval::Lang::Al, "<prop>", &text, false) {
                Ok(unit) => {
                    if let Err(error) = interp.run(&unit) {
                        let _ = interp.render_error(&error, false);
                    }
                }
                Err(errors) => {
                    for error in &errors {
                        let _ = interp.render(error, false);
                    }
                }
            }
        }
    }

    #[test]
    fn running_random_programs_never_panics(text in program()) {
        run_bounded(&text);
    }
}

#[test]
fn pathological_inputs_are_errors() {
    for text in [
        "X = ".to_string() + &"<".repeat(10_000),
        "X = ".to_string() + &"(".repeat(10_000) + &")".repeat(10_000) + ";",
        "X = ".to_string() + &"-".repeat(10_000) + "1;",
        "IF 1 THEN ".repeat(5_000) + "X = 1;",
        "X = <>; FOR I = 1 TO 300 DO X = <X>;".to_string(),
        "X = <1>; WHILE 1 DO X = X | X;".to_string(),
        "'".to_string(),
        "\u{0}\u{feff}é€𝄞".to_string(),
    ] {
        run_bounded(&text);
    }
}
