//! Fuzzes the whole language pipeline: any bytes are lexed, parsed, checked, compiled and
//! run under a step budget, and any error rendered. A panic, a stack overflow or a hang is a
//! finding. Run with `scripts/fuzz` (or `cargo fuzz run parse_eval` in crates/aml-core).
#![no_main]

use aml_core::eval::{Interpreter, Limits};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let mut interp = Interpreter::new();
    interp.set_limits(Limits { max_call_depth: 200, max_agg_len: 10_000, max_steps: Some(10_000) });
    let _ = interp.check("<fuzz>", text);
    if let Ok(unit) = interp.compile("<fuzz>", text)
        && let Err(error) = interp.run(&unit)
    {
        let _ = interp.render_error(&error, false);
    }
});
