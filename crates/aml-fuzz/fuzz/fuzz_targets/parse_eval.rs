//! `aml_fuzz::parse_eval` under libFuzzer (see `crates/aml-fuzz/src/lib.rs`); run by `scripts/fuzz`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| aml_fuzz::parse_eval(data));
