//! Property tests of the evaluator's fast paths against its general ones: an in-place update
//! `X = X op Y` against the same operator assigned elsewhere, a folded constant against the
//! same operator on variables, and a condition decided where its operands stand against one
//! evaluated to a value. Each pair must agree on the value, the error and what the variables
//! hold afterwards.

use aml_core::eval::Interpreter;
use proptest::prelude::*;

/// The result of a program, or its uncaught error, as text.
fn outcome(program: &str) -> String {
    let mut interp = Interpreter::new();
    let unit = match interp.compile("<test>", program) {
        Ok(unit) => unit,
        Err(errors) => return format!("compile error {errors:?}"),
    };
    match interp.run(&unit) {
        Ok(Some(value)) => value.repr(),
        Ok(None) => "no value".to_string(),
        Err(error) => format!("{}: {}", error.kind.code(), error.message),
    }
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec!["0", "1", "-1", "2", "9223372036854775807", "-9223372036854775807"])
            .prop_map(str::to_string),
        prop::sample::select(vec!["0.5", "-2.25", "1.0E300", "-1.0E300", "1.0E-300", "3.0", "0.0"])
            .prop_map(str::to_string),
        (-1000i64..1000).prop_map(|n| n.to_string()),
        (-1.0e3f64..1.0e3).prop_map(|x| format!("{x:?}")),
    ]
}

/// A number, a string, or an aggregate (mostly flat, of numbers; sometimes nested or mixed).
fn operand() -> impl Strategy<Value = String> {
    let element = prop_oneof![8 => number(), 1 => Just("'A'".to_string())];
    let flat = prop::collection::vec(element, 1..6).prop_map(|items| format!("<{}>", items.join(", ")));
    let nested = prop::collection::vec(prop_oneof![number(), flat.clone()], 1..4)
        .prop_map(|items| format!("<{}>", items.join(", ")));
    prop_oneof![4 => number(), 1 => Just("'A'".to_string()), 6 => flat, 1 => nested]
}

/// Two operands: any two, or vectors of reals of the same length (the fastest path).
fn operands() -> impl Strategy<Value = (String, String)> {
    let real = prop_oneof![
        (-1.0e3f64..1.0e3).prop_map(|x| format!("{x:?}")),
        prop::sample::select(vec!["1.0E300", "-1.0E300", "0.0", "1.0E-300"]).prop_map(str::to_string),
    ];
    let vectors = (1usize..10).prop_flat_map(move |n| {
        let vector = prop::collection::vec(real.clone(), n).prop_map(|items| format!("<{}>", items.join(", ")));
        (vector.clone(), vector)
    });
    prop_oneof![2 => (operand(), operand()), 1 => vectors]
}

fn operator() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec!["+", "-", "*", "/", "**"])
}

fn comparison() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec!["EQ", "NE", "LT", "LE", "GT", "GE", "+", "-"])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// `X = X op B` (in place) and `Y = X op B; X = Y` (in general) agree, also on what
    /// a failure leaves in X and on a value another variable shares with X.
    #[test]
    fn update_in_place_agrees_with_assignment((a, b) in operands(), op in operator(), local in any::<bool>(), shared in any::<bool>()) {
        // In a subroutine with locals (the right side a local), or on globals (the right side
        // a constant, since a global could name a subroutine and is not updated in place).
        let program = |statement: &str| {
            // Between the two updates W takes X's value (so X's storage is shared and must
            // not change), or keeps its own.
            let statement = statement
                .replace("RHS", if local { "B" } else { &b })
                .replace('|', if shared { " W = X; " } else { " " });
            let body = format!(
                "X = {a}; W = {a}; B = {b};\n\
                 TRY {statement} CATCH(E) RETURN(<'ERR', E(1), E(2), E(3), X, W>); END;\n\
                 RETURN(<X, W>);"
            );
            if local {
                format!("F: SUBR; X: NEW 0; W: NEW 0; B: NEW 0; Y: NEW 0; {body} END;\nF;")
            } else {
                format!("F: SUBR; {body} END;\nX = 0; W = 0; B = 0; Y = 0; F;")
            }
        };
        // Twice: X's first value is the program's constant (shared with the compiled code), the
        // first update's result is X's alone, so the second one works in place.
        let in_place = outcome(&program(&format!("X = X {op} RHS;|X = X {op} RHS;")));
        let general = outcome(&program(&format!("Y = X {op} RHS; X = Y;|Y = X {op} RHS; X = Y;")));
        prop_assert_eq!(in_place, general);
    }

    /// An operator on two constants, folded when the program is compiled, gives what the same
    /// operator on two variables gives when it runs (a failure included).
    #[test]
    fn folded_constants_agree_with_variables((a, b) in operands(), op in operator()) {
        let folded = outcome(&format!("TRY X = {a} {op} {b}; CATCH(E) X = <E(1), E(2), E(3)>; END; X;"));
        let run = outcome(&format!("A = {a}; B = {b}; TRY X = A {op} B; CATCH(E) X = <E(1), E(2), E(3)>; END; X;"));
        prop_assert_eq!(folded, run);
    }

    /// A condition of numbers in variables and constants, decided without building a value,
    /// agrees with the same condition computed into a variable first.
    #[test]
    fn conditions_agree_with_their_values(a in number(), b in number(), op in comparison()) {
        let direct = outcome(&format!("A = {a}; TRY IF A {op} {b} THEN X = 'yes'; ELSE X = 'no'; CATCH(E) X = E(1); END; X;"));
        let valued = outcome(&format!("A = {a}; TRY C = A {op} {b}; IF C THEN X = 'yes'; ELSE X = 'no'; CATCH(E) X = E(1); END; X;"));
        prop_assert_eq!(direct, valued);
    }
}
