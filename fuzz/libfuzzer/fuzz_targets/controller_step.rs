//! libFuzzer driver of `tqw_fuzz::targets::controller_step`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tqw_fuzz::targets::controller_step(data));
