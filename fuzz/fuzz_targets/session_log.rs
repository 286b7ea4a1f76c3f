//! The session-log reader, and the replay check on what it accepts (what `coach replay` runs on
//! files that may be cut off or edited).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = fuzzing::session_log(data);
});
