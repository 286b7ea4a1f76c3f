//! The study file parser and its checks on arbitrary TOML text.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = study::Config::parse("fuzz.toml", text);
    }
});
