//! `aml_fuzz::al_parse` under libFuzzer (see `crates/aml-fuzz/src/lib.rs`); run by `scripts/fuzz`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| aml_fuzz::al_parse(data));
