//! Puts the machine's `memory.x` on the linker path and the policy to embed into OUT_DIR.
//!
//! The policy is `$TQW_POLICY` if set, else `fixtures/policy/student.postcard` if it exists (the
//! shipped, trained student), else the untrained fixture student.

use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let here = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("manifest dir"));
    // The STM32F405's memory map with the `stm32f405` feature, else mps2-an386's.
    let memory = if std::env::var_os("CARGO_FEATURE_STM32F405").is_some() {
        "memory-stm32f405.x"
    } else {
        "memory-mps2-an386.x"
    };
    std::fs::copy(here.join(memory), out.join("memory.x")).expect("memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    // Not `memory.x` in this folder: the linker would find it there first, whatever the machine.
    println!("cargo:rerun-if-changed=memory-mps2-an386.x");
    println!("cargo:rerun-if-changed=memory-stm32f405.x");

    let fixtures = here.join("../../fixtures/policy");
    let policy = match std::env::var_os("TQW_POLICY") {
        Some(p) => PathBuf::from(p),
        None if fixtures.join("student.postcard").exists() => fixtures.join("student.postcard"),
        None => fixtures.join("untrained_student.postcard"),
    };
    std::fs::copy(&policy, out.join("policy.postcard"))
        .unwrap_or_else(|e| panic!("policy {}: {e}", policy.display()));
    println!("cargo:rerun-if-env-changed=TQW_POLICY");
    println!("cargo:rerun-if-changed={}", policy.display());
    println!("cargo:rerun-if-changed={}", fixtures.display());
}
