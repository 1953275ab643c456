//! libFuzzer driver of `tqw_fuzz::targets::hil_link`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tqw_fuzz::targets::hil_link(data));
