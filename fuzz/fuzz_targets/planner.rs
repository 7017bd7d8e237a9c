//! Fuzz target `planner`: see `crrt_fuzz::planner` for what it feeds and checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| crrt_fuzz::planner(data));
