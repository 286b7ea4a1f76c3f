//! The study file parser and its checks on arbitrary TOML text.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = fuzzing::study_file(data);
});
