//! The websocket protocol decoder on arbitrary text frames (what any client can send).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = fuzzing::protocol(data);
});
