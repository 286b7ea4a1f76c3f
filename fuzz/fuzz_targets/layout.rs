//! The layout parser on arbitrary `.layout` text (layout files are hand-edited and uploaded).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = kitchen::Layout::parse("fuzz.layout", "fuzz", text);
    }
});
