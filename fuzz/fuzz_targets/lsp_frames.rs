//! The language server's message loop on arbitrary framed input, after the
//! handshake and before `shutdown` and `exit`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    missionc_lsp::fuzzing::session(data);
});
