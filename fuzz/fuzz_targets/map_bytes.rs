//! Fuzz target `map_bytes`: see `crrt_fuzz::map_bytes` for what it feeds and checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| crrt_fuzz::map_bytes(data));
