//! libFuzzer driver of `tqw_fuzz::targets::policy_file`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| tqw_fuzz::targets::policy_file(data));
