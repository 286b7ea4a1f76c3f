//! The session-log reader, and the replay check on what it accepts (what `coach replay` runs on
//! files that may be cut off or edited).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(log) = sessionlog::read(text) {
            let _ = sessionlog::verify(&log);
        }
    }
});
