//! The lexer, parser and checker (feasibility included) on arbitrary bytes.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    missionc_compiler::fuzzing::check_bytes(data);
});
