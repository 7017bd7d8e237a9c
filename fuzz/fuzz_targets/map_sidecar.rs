//! Fuzz target `map_sidecar`: see `crrt_fuzz::map_sidecar` for what it feeds and checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| crrt_fuzz::map_sidecar(data));
