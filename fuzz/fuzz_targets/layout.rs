//! The layout parser on arbitrary `.layout` text (layout files are hand-edited and uploaded).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = fuzzing::layout(data);
});
