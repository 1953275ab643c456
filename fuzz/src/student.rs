//! The shipped student, parsed once per process (a fuzzer runs millions of inputs).

use std::sync::OnceLock;

use controller::Controller;
use tqw_tests::LoadedPolicy;

/// The shipped student's file, compiled in so that a fuzz binary runs from any folder.
pub const STUDENT_BYTES: &[u8] = include_bytes!("../../fixtures/policy/student.postcard");

/// The shipped student, loaded on first use.
pub fn student() -> &'static LoadedPolicy {
    static STUDENT: OnceLock<LoadedPolicy> = OnceLock::new();
    STUDENT.get_or_init(|| {
        LoadedPolicy::from_bytes(STUDENT_BYTES.to_vec()).expect("the shipped student is valid")
    })
}

/// A fresh controller over the shipped student.
pub fn student_controller() -> Controller<'static> {
    student().controller()
}
