//! A `map` item's files (YAML, image, label image, further map fields) from
//! arbitrary bytes, through `check` (feasibility included) and `plan`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = missionc_compiler::fuzzing::map_files(data);
});
