//! Fuzz target `map_yaml`: see `crrt_fuzz::map_yaml` for what it feeds and checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| crrt_fuzz::map_yaml(data));
