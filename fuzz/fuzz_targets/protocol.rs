//! The websocket protocol decoder on arbitrary text frames (what any client can send).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = server::protocol::parse_client(text, 4096);
    }
});
