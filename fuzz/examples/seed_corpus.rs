//! Writes the seed corpus of every fuzz target into `fuzz/corpus/<target>/` from the golden traces
//! and the policy fixtures, plus a few hand-written inputs. libFuzzer's `-merge=1`
//! (`scripts/fuzz.sh minimise`) then keeps only the inputs that add coverage.
//!
//! `cargo run --release -p tqw-fuzz --example seed_corpus`

use std::path::{Path, PathBuf};

use controller::frame::{Command, MAX_COMMAND_WIRE_LEN, MAX_SENSOR_WIRE_LEN};
use controller::layout::LocomotionMode;
use hil_proto::{MAX_FRAME, ToFirmware};
use sim::golden::{GoldenTrace, STORIES, Story, golden_dir, load, trace_path};
use tqw_fuzz::step_input::{Tick, encode, record};

/// Ticks of each golden trace in its `controller_step` seed.
const GOLDEN_TICKS: usize = 30;

fn corpus_dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target)
}

fn write(target: &str, name: &str, bytes: &[u8]) {
    let dir = corpus_dir(target);
    std::fs::create_dir_all(&dir).expect("corpus folder");
    std::fs::write(dir.join(format!("seed-{name}")), bytes).expect("corpus file");
}

fn ticks(trace: &GoldenTrace, n: usize) -> Vec<Tick> {
    trace
        .ticks
        .iter()
        .take(n)
        .map(|t| Tick {
            now_us: t.now_us,
            frame: t.frame,
            command: t.command,
        })
        .collect()
}

fn main() {
    let traces: Vec<(Story, GoldenTrace)> = STORIES
        .iter()
        .map(|&s| {
            (
                s,
                load(&trace_path(&golden_dir(), s)).expect("golden trace"),
            )
        })
        .collect();

    // controller_step: the start of every golden trace, and hand-written stories.
    for (story, trace) in &traces {
        write(
            "controller_step",
            story.name(),
            &encode(&ticks(trace, GOLDEN_TICKS)),
        );
    }
    let repeat = |r: Vec<u8>, n: usize| r.repeat(n);
    let walking = Command::idle(LocomotionMode::Walking);
    let stories: [(&str, Vec<u8>); 6] = [
        ("rest", repeat(record::next(4), 100)),
        (
            "link-gap-and-reset",
            [
                repeat(record::next(4), 20),
                repeat(record::gap(4), 15),
                repeat(record::next(4), 5),
                record::reset(4),
                repeat(record::next(4), 20),
            ]
            .concat(),
        ),
        (
            "nan-gyro",
            [
                repeat(record::next(4), 10),
                record::edit(4, 0, f32::NAN),
                repeat(record::next(4), 20),
            ]
            .concat(),
        ),
        (
            "walking-request",
            [record::command(&walking), repeat(record::next(4), 250)].concat(),
        ),
        (
            "clock-jumps",
            [
                repeat(record::next(4), 10),
                record::clock(0),
                repeat(record::next(4), 10),
                record::clock(u64::MAX - 1),
                repeat(record::next(4), 10),
            ]
            .concat(),
        ),
        (
            "stale-frames",
            [repeat(record::next(4), 10), repeat(record::stale(4), 15)].concat(),
        ),
    ];
    for (name, bytes) in &stories {
        write("controller_step", name, bytes);
    }

    // wire: a few frames and commands of the traces, in their wire form.
    let (_, walk) = &traces[STORIES
        .iter()
        .position(|&s| s == Story::WalkFlat)
        .unwrap_or(0)];
    for (i, t) in walk.ticks.iter().step_by(97).take(3).enumerate() {
        if let Some(f) = t.frame {
            let mut buf = [0u8; MAX_SENSOR_WIRE_LEN];
            write(
                "wire",
                &format!("frame-{i}"),
                f.to_wire(&mut buf).expect("encodes"),
            );
        }
        let mut buf = [0u8; MAX_COMMAND_WIRE_LEN];
        write(
            "wire",
            &format!("command-{i}"),
            t.command.to_wire(&mut buf).expect("encodes"),
        );
    }

    // hil_link: three consecutive tick messages framed as on the link, and a report request.
    let mut stream = Vec::new();
    for (i, t) in walk.ticks.iter().take(3).enumerate() {
        let message = ToFirmware::Tick {
            seq: i as u32,
            now_us: t.now_us,
            frame: t.frame,
            command: t.command,
        };
        let mut out = [0u8; MAX_FRAME];
        let n = hil_proto::encode(&message, &mut out).expect("encodes");
        stream.extend_from_slice(&out[..n]);
    }
    let mut out = [0u8; MAX_FRAME];
    let n = hil_proto::encode(&ToFirmware::Report, &mut out).expect("encodes");
    stream.extend_from_slice(&out[..n]);
    write("hil_link", "ticks-and-report", &stream);

    // policy_file: the walking teacher whole (flag 1: mend the CRC), and its first 256 bytes.
    let walking_policy = std::fs::read(sim_core::policy_io::fixture_policy(
        "untrained_walking.postcard",
    ))
    .expect("policy fixture");
    write(
        "policy_file",
        "walking-teacher",
        &[&[1u8][..], &walking_policy].concat(),
    );
    write(
        "policy_file",
        "header",
        &[&[1u8][..], &walking_policy[..256]].concat(),
    );
    println!("seed corpus written under {}", corpus_dir("").display());
}
