//! `cargo run --release -p hil -- [--faults]`: the processor-in-the-loop check.
//!
//! Starts the controller firmware under QEMU (mps2-an386, Cortex-M4, `-icount shift=0`), runs a sim
//! scenario in lockstep with the firmware in place of the in-process controller, compares every
//! actuator frame with the host controller's for the same inputs, bit for bit, optionally injects
//! link faults, and prints a report. Exit status 0 only if every check held.

mod elf;
mod error;
mod qemu;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use controller::Controller;
use controller::failsafe::Action;
use controller::frame::{ActuatorFrame, Command, SensorFrame};
use controller::layout::LocomotionMode;
use controller::time::{CONTROL_PERIOD, Instant};
use hil_proto::{FromFirmware, LinkClock, LinkCounts, LinkError, MAX_FRAME, ToFirmware};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim_core::passenger::{PassengerConfig, PassengerDisturbance};
use sim_core::policy_io::PolicyData;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::sensors::{SensorNoise, read_sensors};
use sim_core::spawn::flat_world;

use error::HilError;
use qemu::Qemu;

#[derive(Parser, Debug)]
#[command(
    name = "hil",
    about = "The tqw controller firmware under QEMU, in the loop, bit for bit"
)]
struct Cli {
    /// Firmware ELF (built by scripts/build_firmware.sh).
    #[arg(
        long,
        default_value = "target/hil-firmware/thumbv7em-none-eabihf/release/hil-firmware"
    )]
    elf: PathBuf,
    /// The policy file embedded in the firmware (the host controller loads the same file).
    #[arg(long)]
    policy: Option<PathBuf>,
    /// Control ticks to run (20 ms each).
    #[arg(long, default_value_t = 300)]
    ticks: u32,
    /// Inject link faults (bit flip, truncation, duplicate, oversized, malformed, the bench-only
    /// fault request, a gap, a dead link).
    #[arg(long)]
    faults: bool,
    /// Seed of the passenger and the sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Only check the fault path of a `self-test` firmware: a deliberate HardFault must answer with
    /// the torque-off output.
    #[arg(long)]
    self_test_fault: bool,
    /// Replay this controller-only golden trace (`fixtures/golden/*.postcard`, one that starts
    /// wheeled, the firmware's initial mode) through the firmware instead of the sim scenario: every
    /// output must equal the trace's bit for bit.
    #[arg(long, conflicts_with_all = ["faults", "self_test_fault"])]
    golden: Option<PathBuf>,
    /// The QEMU machine: `mps2-an386` (4 MiB code memory; `scripts/build_firmware.sh`) or
    /// `netduinoplus2`, an STM32F405 with a real part's 1 MiB flash and 128 KiB SRAM
    /// (`scripts/build_firmware.sh --stm32f405`, then `--elf
    /// target/hil-firmware-stm32f405/thumbv7em-none-eabihf/release/hil-firmware`).
    #[arg(long, default_value = "mps2-an386", value_parser = ["mps2-an386", "netduinoplus2"])]
    machine: String,
    /// Leave the mode to the controller's mode selector (`ModeRequest::Auto`) instead of the
    /// script's pinned modes: with `--scan-noise-m 0`, the selector's cost on the processor.
    #[arg(long)]
    auto: bool,
    /// Half-width of the height scan's per-ray noise, m (default: the reference's 0.1).
    #[arg(long)]
    scan_noise_m: Option<f32>,
}

/// A bad frame the bench sends just before a tick's good one (`--faults`), which the firmware must
/// reject and count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BadFrame {
    /// The good frame with one bit of its middle byte flipped (its CRC no longer matches).
    BitFlip,
    /// The good frame's first half, delimited.
    Truncated,
    /// A frame longer than the firmware's buffer.
    Oversized,
    /// The bench-only fault request, which a normal build must refuse.
    SelfTest,
    /// A well-framed payload that is no message.
    Malformed,
}

/// The fault plan of `--faults`: which tick's frame is preceded by which bad frame.
const BAD_FRAMES: [(u32, BadFrame); 5] = [
    (40, BadFrame::BitFlip),
    (60, BadFrame::Truncated),
    (100, BadFrame::Oversized),
    (120, BadFrame::Malformed),
    (130, BadFrame::SelfTest),
];
/// The tick whose good frame is sent twice (the duplicate must be rejected).
const DUPLICATE_AT: u32 = 80;
/// Ticks `GAP_FROM..GAP_FROM + GAP_TICKS` are not sent (300 ms, beyond the hold delay).
const GAP_FROM: u32 = 150;
const GAP_TICKS: u32 = 15;
/// A reset after the gap's safe stop.
const RESET_AT: u32 = 180;

impl BadFrame {
    /// Its bytes, made from the tick's good frame `good`.
    fn bytes(self, good: &[u8]) -> Result<Vec<u8>, HilError> {
        let encoded = |message: &dyn Fn(&mut [u8; MAX_FRAME]) -> Result<usize, LinkError>| {
            let mut buf = [0u8; MAX_FRAME];
            let m = message(&mut buf).map_err(HilError::Encode)?;
            Ok::<_, HilError>(buf[..m].to_vec())
        };
        Ok(match self {
            BadFrame::BitFlip => {
                let mut bad = good.to_vec();
                let i = good.len() / 2;
                bad[i] ^= if bad[i] == 1 { 2 } else { 1 };
                bad
            }
            BadFrame::Truncated => {
                let mut bad = good[..good.len() / 2].to_vec();
                bad.push(0);
                bad
            }
            BadFrame::Oversized => {
                let mut bad = vec![0x55u8; MAX_FRAME + 100];
                bad.push(0);
                bad
            }
            BadFrame::SelfTest => {
                encoded(&|buf| hil_proto::encode(&ToFirmware::SelfTestFault, buf))?
            }
            BadFrame::Malformed => encoded(&|buf| hil_proto::encode(&[9u8, 9, 9], buf))?,
        })
    }
}

/// Longest wall-clock wait for the firmware's watchdog frame on a dead link (a hang guard).
const DEAD_LINK_WAIT: Duration = Duration::from_secs(600);

fn default_policy() -> PathBuf {
    sim_core::policy_io::default_policy_path().0
}

/// The operator's script: still, roll forward, still, ask for walking (with `auto`, the mode is
/// left to the selector throughout).
fn command_at(tick: u32, auto: bool) -> Command {
    let t = tick as f32 * 0.02;
    let mut c = if t < 3.0 {
        Command::idle(LocomotionMode::Wheeled)
    } else {
        Command::idle(LocomotionMode::Walking)
    };
    if auto {
        c.requested_mode = controller::frame::ModeRequest::Auto;
    }
    if (1.0..2.0).contains(&t) {
        c.vx_m_s = 0.5;
    }
    c.reset = tick == RESET_AT;
    c
}

#[derive(Default)]
struct Report {
    ticks: u32,
    compared: u32,
    mismatches: u32,
    first_mismatch: Option<u32>,
    injected: LinkCounts,
    rejected_replies: u32,
    gap_safe_stop: Option<bool>,
    watchdog_safe_stop: Option<bool>,
    instructions: Vec<u32>,
}

fn bytes_of(out: &ActuatorFrame) -> Vec<u8> {
    postcard::to_allocvec(out).unwrap_or_default()
}

/// Sends a deliberately bad frame and expects one `Rejected` reply.
fn inject(q: &mut Qemu, bytes: &[u8], report: &mut Report) -> Result<LinkError, HilError> {
    q.send_raw(bytes)?;
    match q.receive(Duration::from_secs(10)) {
        Ok(FromFirmware::Rejected { error, .. }) => {
            report.rejected_replies += 1;
            report.injected.count(error);
            Ok(error)
        }
        other => Err(HilError::Protocol(format!(
            "expected a rejection, got {other:?}"
        ))),
    }
}

/// Starts `cli`'s firmware under QEMU and waits for its Hello; with `policy`, the CRC of the policy
/// it must embed and that policy's file (named in the error).
fn start_firmware(cli: &Cli, policy: Option<(u32, &std::path::Path)>) -> Result<Qemu, HilError> {
    let mut q = Qemu::start(&cli.elf, &cli.machine)?;
    match q.receive(Duration::from_secs(30))? {
        FromFirmware::Hello { policy_crc, .. } => match policy {
            Some((ours, path)) if policy_crc != ours => Err(HilError::Check(format!(
                "the firmware embeds another policy (CRC {policy_crc:#010x}, {} is {ours:#010x}); rebuild it",
                path.display()
            ))),
            _ => Ok(q),
        },
        other => Err(HilError::Protocol(format!("expected Hello, got {other:?}"))),
    }
}

/// The firmware under QEMU, greeted, with the policy it must embed.
struct Bench {
    q: Qemu,
    policy: PolicyData,
    policy_path: PathBuf,
}

impl Bench {
    /// Starts the firmware of `cli` and checks that it embeds `cli`'s policy.
    fn start(cli: &Cli) -> Result<Self, HilError> {
        let policy_path = cli.policy.clone().unwrap_or_else(default_policy);
        let bytes = std::fs::read(&policy_path).map_err(|e| HilError::read(&policy_path, e))?;
        let policy = PolicyData::from_bytes(bytes)?;
        let ours = policy.checksum();
        let q = start_firmware(cli, Some((ours, &policy_path)))?;
        Ok(Self {
            q,
            policy,
            policy_path,
        })
    }
}

/// The host's side of the lockstep: the reference controller on the same inputs and the link's
/// clock that tells it where the firmware saw a gap.
struct Reference<'p> {
    controller: Controller<'p>,
    clock: LinkClock,
    last_command: Command,
}

impl Reference<'_> {
    /// The reference's output for the tick at `now` and whether it saw a gap before it (1 or 0).
    fn step(
        &mut self,
        now: Instant,
        frame: &SensorFrame,
        command: &Command,
    ) -> (ActuatorFrame, u32) {
        let mut gap = 0;
        if let Some(t) = self.clock.observe(now) {
            self.controller.step(t, None, &self.last_command);
            gap = 1;
        }
        let expected = self.controller.step(now, Some(frame), command);
        self.last_command = *command;
        (expected, gap)
    }
}

/// Sends tick `tick`'s message (after its bad frame, if the plan has one), receives the firmware's
/// answer and compares it with the reference's. Returns the firmware's output.
fn exchange_tick(
    q: &mut Qemu,
    cli: &Cli,
    tick: u32,
    message: &ToFirmware,
    reference: &mut Reference<'_>,
    report: &mut Report,
) -> Result<ActuatorFrame, HilError> {
    let ToFirmware::Tick {
        now_us,
        frame: Some(frame),
        command,
        ..
    } = message
    else {
        return Err(HilError::Check("a tick's message carries a frame".into()));
    };
    let mut good = [0u8; MAX_FRAME];
    let n = hil_proto::encode(message, &mut good).map_err(HilError::Encode)?;
    let good = &good[..n];
    if cli.faults
        && let Some((_, bad)) = BAD_FRAMES.iter().find(|(at, _)| *at == tick)
    {
        inject(q, &bad.bytes(good)?, report)?;
    }
    q.send_raw(good)?;
    let (out, gap_ticks, instructions) = match q.receive(Duration::from_secs(30))? {
        FromFirmware::Tick {
            seq,
            gap_ticks,
            out,
            instructions,
        } if seq == tick => (out, gap_ticks, instructions),
        other => {
            return Err(HilError::Protocol(format!(
                "tick {tick}: expected its answer, got {other:?}"
            )));
        }
    };
    // The host controller on the very same inputs, gaps included.
    let (expected, ref_gap) = reference.step(Instant::from_micros(*now_us), frame, command);
    report.compared += 1;
    if bytes_of(&out) != bytes_of(&expected) || gap_ticks != ref_gap {
        report.mismatches += 1;
        report.first_mismatch.get_or_insert(tick);
    }
    if cli.faults && tick == GAP_FROM + GAP_TICKS {
        report.gap_safe_stop = Some(gap_ticks == 1 && out.status.action == Action::SafeStop);
    }
    report.instructions.push(instructions);
    if cli.faults && tick == DUPLICATE_AT {
        inject(q, good, report)?;
    }
    Ok(out)
}

fn run(cli: &Cli) -> Result<Report, HilError> {
    let Bench {
        mut q,
        policy,
        policy_path,
    } = Bench::start(cli)?;
    let model = RobotModel::from_urdf_file(&default_urdf_path())?;
    let mut reference = Reference {
        controller: Controller::new(policy.policy()).with_scan_noise_m(hil_proto::SCAN_NOISE_M),
        clock: LinkClock::default(),
        last_command: Command::idle(LocomotionMode::Wheeled),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(cli.seed);
    let noise = SensorNoise {
        height_m: cli.scan_noise_m.unwrap_or(SensorNoise::REFERENCE.height_m),
        ..SensorNoise::REFERENCE
    };
    let masses = PassengerConfig::REFERENCE.draw_masses(&mut rng);
    let mut world = flat_world(&model, LocomotionMode::Wheeled, masses);
    let mut passenger = PassengerDisturbance::new(PassengerConfig::REFERENCE);
    let mut report = Report::default();
    for tick in 0..cli.ticks {
        let now = Instant::from_micros(u64::from(tick) * CONTROL_PERIOD.total_micros());
        let frame = read_sensors(&world, tick, &noise, &mut rng);
        let message = ToFirmware::Tick {
            seq: tick,
            now_us: now.total_micros(),
            frame: Some(frame),
            command: command_at(tick, cli.auto),
        };
        let in_gap = cli.faults && (GAP_FROM..GAP_FROM + GAP_TICKS).contains(&tick);
        if !in_gap {
            let out = exchange_tick(&mut q, cli, tick, &message, &mut reference, &mut report)?;
            world.set_command(out);
        }
        let rotation = world.base_pose().rotation;
        world.disturbance = passenger.update(world.time_s(), rotation, &mut rng);
        world.step_tick();
        report.ticks += 1;
    }
    if cli.faults {
        await_watchdog(&mut q, &mut report)?;
    }
    finish(&mut q, cli, &report, &policy_path)?;
    Ok(report)
}

/// A dead link: the bench sends nothing, and the firmware's watchdog must command a safe stop on
/// its own. It acts after two SysTick periods of virtual time, about 336 M instructions of its
/// polling loop: seconds of wall time on an idle host, a minute or more on a loaded one, so the
/// deadline only guards against a hang.
fn await_watchdog(q: &mut Qemu, report: &mut Report) -> Result<(), HilError> {
    match q.receive(DEAD_LINK_WAIT) {
        Ok(FromFirmware::Watchdog { out }) => {
            report.watchdog_safe_stop = Some(out.status.action >= Action::SafeStop);
            report.injected.watchdog += 1;
            Ok(())
        }
        other => Err(HilError::Protocol(format!(
            "expected the watchdog, got {other:?}"
        ))),
    }
}

/// Asks the firmware for its counts, prints the report, and checks that the firmware counted what
/// the bench injected.
fn finish(
    q: &mut Qemu,
    cli: &Cli,
    report: &Report,
    policy_path: &std::path::Path,
) -> Result<(), HilError> {
    q.send(&ToFirmware::Report)?;
    match q.receive(Duration::from_secs(30))? {
        FromFirmware::Report {
            counts,
            ticks,
            stack_peak_bytes,
        } => {
            let elf = std::fs::read(&cli.elf).map_err(|e| HilError::read(&cli.elf, e))?;
            print_report(
                report,
                &counts,
                ticks,
                stack_peak_bytes,
                &elf,
                policy_path,
                &cli.machine,
            );
            if counts != report.injected {
                return Err(HilError::Check(format!(
                    "the firmware counted {counts:?}, the host injected {:?}",
                    report.injected
                )));
            }
            Ok(())
        }
        other => Err(HilError::Protocol(format!(
            "expected the report, got {other:?}"
        ))),
    }
}

/// The student's multiply-accumulates per inference (260-512-256-128-20).
fn student_macs() -> u64 {
    let d =
        controller::policy::NetworkShape::for_kind(controller::layout::ActionKind::Student).dims();
    d.windows(2).map(|w| (w[0] * w[1]) as u64).sum()
}

fn print_report(
    r: &Report,
    counts: &LinkCounts,
    fw_ticks: u32,
    stack: u32,
    elf: &[u8],
    policy: &std::path::Path,
    machine: &str,
) {
    let mut ins = r.instructions.clone();
    ins.sort_unstable();
    let (min, med, max) = (
        ins.first().copied().unwrap_or(0),
        ins.get(ins.len() / 2).copied().unwrap_or(0),
        ins.last().copied().unwrap_or(0),
    );
    let macs = student_macs();
    let size = elf::image_size(elf).unwrap_or_default();
    println!(
        "processor in the loop: controller firmware under QEMU {machine} (Cortex-M4F, -icount shift=0)"
    );
    println!(
        "policy              {}",
        sim_core::policy_io::shown_path(policy)
    );
    println!(
        "ticks               {} simulated, {} served by the firmware, {} compared",
        r.ticks, fw_ticks, r.compared
    );
    println!(
        "mismatches          {}{}",
        r.mismatches,
        r.first_mismatch
            .map_or(String::new(), |t| format!(" (first at tick {t})"))
    );
    println!(
        "rejected frames     {} (oversized {}, truncated {}, bad CRC {}, malformed {}, out of order {}); watchdog {}",
        r.rejected_replies,
        counts.oversized,
        counts.truncated,
        counts.bad_crc,
        counts.malformed,
        counts.out_of_order,
        counts.watchdog
    );
    if let Some(ok) = r.gap_safe_stop {
        println!(
            "gap of {} ticks     {}",
            GAP_TICKS,
            if ok {
                "safe stop (gap tick run on both sides)"
            } else {
                "NO SAFE STOP"
            }
        );
    }
    if let Some(ok) = r.watchdog_safe_stop {
        println!(
            "dead link           {}",
            if ok {
                "watchdog safe stop"
            } else {
                "NO SAFE STOP"
            }
        );
    }
    println!("instructions/tick   min {min} / median {med} / max {max}");
    println!(
        "per MAC             {:.2} (median tick / {macs} student multiply-accumulates, everything in the tick included)",
        med as f64 / macs as f64
    );
    println!(
        "at 168 MHz          {:.2} ms of the 20 ms tick at one instruction per cycle ({:.1} % )",
        med as f64 / 168e3,
        med as f64 / 168e3 / 20.0 * 100.0
    );
    // The STM32F405's flash is the part's 1 MiB; mps2-an386's code memory (4 MiB) is no part's.
    let flash_of = if machine == "netduinoplus2" {
        " of 1024"
    } else {
        ""
    };
    println!(
        "image               flash {:.1}{flash_of} KiB, RAM data {} B + bss {} B + peak stack {} B = {:.1} KiB (budget 64 KiB)",
        size.flash as f64 / 1024.0,
        size.data,
        size.bss,
        stack,
        (size.data + size.bss + u64::from(stack)) as f64 / 1024.0
    );
}

/// Replays the golden trace at `path` through the firmware; returns the ticks compared and the
/// first mismatching tick.
fn replay_golden(cli: &Cli, path: &std::path::Path) -> Result<(usize, Option<usize>), HilError> {
    let trace = sim_core::golden_trace::load(path)?;
    if trace.initial_mode != LocomotionMode::Wheeled {
        return Err(HilError::Check(format!(
            "{}: starts {:?}; the firmware's controller starts wheeled",
            path.display(),
            trace.initial_mode
        )));
    }
    let policy_path = cli.policy.clone().unwrap_or_else(default_policy);
    let bytes = std::fs::read(&policy_path).map_err(|e| HilError::read(&policy_path, e))?;
    if trace.policy_crc != sim_core::golden_trace::crc32(&bytes) {
        return Err(HilError::Check(format!(
            "{} was recorded with another policy than {}; `cargo run -p sim -- golden --bless`",
            path.display(),
            policy_path.display()
        )));
    }
    let ours = PolicyData::from_bytes(bytes)?.checksum();
    let mut q = start_firmware(cli, Some((ours, &policy_path)))?;
    let mut first_mismatch = None;
    for (k, t) in trace.ticks.iter().enumerate() {
        let seq = k as u32;
        q.send(&ToFirmware::Tick {
            seq,
            now_us: t.now_us,
            frame: t.frame,
            command: t.command,
        })?;
        match q.receive(Duration::from_secs(30))? {
            FromFirmware::Tick { seq: s, out, .. } if s == seq => {
                if bytes_of(&out) != bytes_of(&t.output) {
                    first_mismatch.get_or_insert(k);
                }
            }
            other => {
                return Err(HilError::Protocol(format!(
                    "tick {k}: expected its answer, got {other:?}"
                )));
            }
        }
    }
    Ok((trace.ticks.len(), first_mismatch))
}

/// Triggers the `self-test` firmware's HardFault and checks its answer.
fn self_test_fault(cli: &Cli) -> Result<(), HilError> {
    let mut q = start_firmware(cli, None)?;
    q.send(&ToFirmware::SelfTestFault)?;
    match q.receive(Duration::from_secs(30))? {
        FromFirmware::Fault { out } => {
            let torque_off = out.kp_nm_rad.iter().all(|&k| k == 0.0)
                && out.wheel_velocity_target_rad_s.iter().all(|&w| w == 0.0)
                && out.status.action == Action::Damp;
            println!(
                "fault path          HardFault answered with the torque-off output ({})",
                if torque_off {
                    "kp 0, leg damping, wheels braked"
                } else {
                    "NOT SAFE"
                }
            );
            if torque_off {
                Ok(())
            } else {
                Err(HilError::Check("unsafe fault output".into()))
            }
        }
        other => Err(HilError::Protocol(format!(
            "expected Fault, got {other:?} (is this a --self-test build?)"
        ))),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.self_test_fault {
        return match self_test_fault(&cli) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    if let Some(path) = &cli.golden {
        return match replay_golden(&cli, path) {
            Ok((n, None)) => {
                println!(
                    "golden trace        {}: {n} ticks through the firmware, bit for bit",
                    path.display()
                );
                ExitCode::SUCCESS
            }
            Ok((n, Some(k))) => {
                eprintln!(
                    "golden trace {}: MISMATCH at tick {k} of {n}; `cargo run -p sim -- golden` names the field",
                    path.display()
                );
                ExitCode::FAILURE
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    match run(&cli) {
        Ok(r) => {
            let faults_ok = !cli.faults
                || (r.gap_safe_stop == Some(true)
                    && r.watchdog_safe_stop == Some(true)
                    && r.rejected_replies == 6);
            if r.mismatches == 0 && faults_ok && r.compared > 0 {
                println!("HIL check passed");
                ExitCode::SUCCESS
            } else {
                eprintln!("HIL check FAILED");
                ExitCode::FAILURE
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_firmware_is_configured_for_the_reference_scan_noise() {
        assert_eq!(hil_proto::SCAN_NOISE_M, SensorNoise::REFERENCE.height_m);
    }
}
