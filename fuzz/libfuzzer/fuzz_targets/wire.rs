//! libFuzzer driver of `tqw_fuzz::targets::wire`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tqw_fuzz::targets::wire(data));
