//! Writes the seeded, *untrained* policy files shipped in `fixtures/policy/`:
//!
//! ```text
//! cargo run -p controller --example make_untrained_policy -- fixtures/policy
//! ```
//!
//! They exist so that the loader, the parity tests, the benchmarks and the simulator have real input
//! before `train` ships trained weights. Seed 1 for all three; same command, same bytes.

#[path = "../support/untrained.rs"]
mod untrained;

use controller::layout::ActionKind;

fn main() -> std::io::Result<()> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "fixtures/policy".into());
    std::fs::create_dir_all(&dir)?;
    for (name, kind) in [
        ("untrained_student", ActionKind::Student),
        ("untrained_walking", ActionKind::Walking),
        ("untrained_wheeled", ActionKind::Wheeled),
    ] {
        let bytes = untrained::untrained_policy_bytes(kind, false, 1);
        let path = format!("{dir}/{name}.postcard");
        std::fs::write(&path, &bytes)?;
        println!("{path}: {} bytes", bytes.len());
    }
    Ok(())
}
