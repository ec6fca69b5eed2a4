//! `missionc launch` under arguments and a SIGINT/SIGTERM drawn from the
//! input (`fuzz/launch_session.rs`): it ends in time with a documented exit
//! code, leaves no scratch directory, no agent process and its mission as
//! it was. Runs the binary `MISSIONC_BIN` (fuzz/run.sh sets it) on the
//! case study.
#![no_main]

#[path = "../launch_session.rs"]
mod launch_session;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let bin = std::env::var_os("MISSIONC_BIN").unwrap_or_else(|| "../target/debug/missionc".into());
    let mission =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/case_study.mission");
    launch_session::session(data, std::path::Path::new(&bin), &mission);
});
