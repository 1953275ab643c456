//! The fuzz corpus replayed through its targets in every `cargo test` (a regression suite of every
//! input the fuzzers kept), the input format's round trip on the golden traces, and the status
//! check failing on a status the fail-safe's table does not allow.

use std::path::Path;

use controller::failsafe::{Action, Condition};
use controller::frame::{Command, ModeRequest};
use controller::layout::LocomotionMode;
use controller::status::Status;
use controller::time::Instant;
use sim::golden::{STORIES, golden_dir, load, trace_path};
use tqw_fuzz::status_check::check_status;
use tqw_fuzz::step_input::{Tick, decode, encode};
use tqw_fuzz::student::student_controller;
use tqw_fuzz::targets;

fn replay(target: &str, run: fn(&[u8])) -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let outcome = std::panic::catch_unwind(|| run(&bytes));
        assert!(outcome.is_ok(), "{} fails its target", path.display());
        n += 1;
    }
    n
}

#[test]
fn every_corpus_input_passes_its_target() {
    for (target, run) in [
        ("policy_file", targets::policy_file as fn(&[u8])),
        ("wire", targets::wire),
        ("hil_link", targets::hil_link),
        ("controller_step", targets::controller_step),
    ] {
        assert!(replay(target, run) > 0, "{target}: an empty corpus");
    }
}

#[test]
fn a_golden_trace_encodes_to_its_own_ticks_and_outputs() {
    let trace = load(&trace_path(&golden_dir(), STORIES[3])).unwrap();
    let ticks: Vec<Tick> = trace
        .ticks
        .iter()
        .map(|t| Tick {
            now_us: t.now_us,
            frame: t.frame,
            command: t.command,
        })
        .collect();
    let mut back = Vec::new();
    decode(&encode(&ticks), |t| back.push(*t));
    assert_eq!(back.len(), ticks.len());
    // Bits, not floats: the frames carry NaN nowhere here, but compare as the wire does.
    for (a, b) in back.iter().zip(&ticks) {
        assert_eq!(
            postcard::to_allocvec(&a.frame).unwrap(),
            postcard::to_allocvec(&b.frame).unwrap()
        );
        assert_eq!(a.now_us, b.now_us);
        assert_eq!(a.command, b.command);
    }
    // Through the decoder, the shipped student gives the golden outputs.
    let mut c = student_controller().with_initial_mode(trace.initial_mode);
    for (t, golden) in back.iter().zip(&trace.ticks) {
        let out = c.step(Instant::from_micros(t.now_us), t.frame.as_ref(), &t.command);
        assert_eq!(out, golden.output);
    }
}

#[test]
fn gaps_clock_jumps_and_resets_decode_as_written() {
    use tqw_fuzz::step_input::record;
    let walking = Command::idle(LocomotionMode::Walking);
    let bytes = [
        record::next(4),
        record::gap(4),
        record::command(&walking),
        record::clock(7),
        record::reset(0),
        record::stale(4),
    ]
    .concat();
    let mut got = Vec::new();
    decode(&bytes, |t| got.push(*t));
    assert_eq!(got.len(), 4, "COMMAND and CLOCK do not tick");
    assert_eq!(got[0].now_us, tqw_fuzz::step_input::START_US + 20_000);
    assert_eq!(got[0].frame.unwrap().seq, 1);
    assert!(got[1].frame.is_none());
    assert_eq!(got[2].now_us, 7);
    assert!(got[2].command.reset && got[2].command.requested_mode == ModeRequest::Walking);
    assert_eq!(got[2].frame.unwrap().seq, 2);
    assert_eq!(got[3].frame, got[2].frame, "a stale frame repeats");
    assert!(!got[3].command.reset, "a reset lasts one tick");
}

#[test]
fn the_status_check_rejects_what_the_table_does_not_allow() {
    let c = student_controller();
    let ok = Status::running(LocomotionMode::Wheeled);
    check_status(&c, &ok);
    let bad = [
        Status {
            action: Action::Warn,
            reason: None,
            ..ok
        },
        Status {
            action: Action::None,
            reason: Some(Condition::TiltHigh),
            ..ok
        },
        // Tilt high is a warning, not a hold.
        Status {
            action: Action::Hold,
            reason: Some(Condition::TiltHigh),
            ..ok
        },
        // A stop nobody latched.
        Status {
            action: Action::SafeStop,
            reason: Some(Condition::FrameMissing),
            ..ok
        },
    ];
    for status in bad {
        let caught = std::panic::catch_unwind(|| check_status(&c, &status));
        assert!(caught.is_err(), "{status:?} passed");
    }
}
