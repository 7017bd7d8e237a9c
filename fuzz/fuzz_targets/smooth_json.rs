//! Fuzz target `smooth_json`: see `crrt_fuzz::smooth_json` for what it feeds and checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| crrt_fuzz::smooth_json(data));
