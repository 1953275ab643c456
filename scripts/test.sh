#!/usr/bin/env bash
# Runs every test of the project (the README's test command; .ci/run calls exactly this).
# Installs what it needs when missing: Debian's rustc-web/cargo-web/rust-web-src and lld (the
# Cortex-M4F route of ARCHITECTURE 9 in docs/architecture.md), qemu-system-arm (the processor-in-the-loop bench),
# python3-venv, chromium (the HTML reports' browser test), rustup's rustfmt and clippy, and in a venv
# under target/ maturin, pytest, numpy, gymnasium, onnxruntime, ray and rerun-sdk from PyPI.
set -euo pipefail
cd "$(dirname "$0")/.."

# Each step prints the seconds since the start, so that a CI log shows where the time goes.
step() { printf '\n==> [%4d s] %s\n' "$SECONDS" "$*"; }

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

missing=()
for pkg in rustc-web cargo-web rust-web-src lld qemu-system-arm python3-venv chromium; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  step "installing ${missing[*]}"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
for comp in rustfmt clippy; do
  rustup component list --installed 2>/dev/null | grep -q "^$comp" || rustup component add "$comp"
done

step "Python environment (target/pyvenv: maturin, pytest, numpy, gymnasium, ONNX Runtime, Ray, Rerun's reader)"
[ -x target/pyvenv/bin/python ] || python3 -m venv target/pyvenv
target/pyvenv/bin/pip install -q "maturin>=1.5,<2" pytest "numpy>=1.24" "gymnasium>=1.1" \
  "onnxruntime>=1.17" "ray>=2.9" "rerun-sdk==0.36.3"
# The Python extension (a workspace member) asks this interpreter in its build script; every cargo
# command below sees the same one, so none rebuilds another's PyO3.
export PYO3_PYTHON="$PWD/target/pyvenv/bin/python"

step "format"
cargo fmt --all -- --check

step "citations (every cited section of docs/ exists)"
scripts/check_citations.sh

step "clippy (host, all targets)"
cargo clippy --workspace --all-targets --release -- -D warnings

step "host tests (the examples are built by clippy above; the Python extension's tests are pytest's)"
cargo test --workspace --exclude tqw-python --release --lib --bins --tests

step "random-input campaign against Controller::step (10^6 steps; the README's figure is 10^7)"
cargo run --release -q -p tqw-tests --bin random_campaign -- --steps 1000000 --seed 1

step "regression gates: the shipped policies on the course and under faults, against their floors (scripts/gates.sh)"
./scripts/gates.sh

# The recorder (sim's feature record; rerun's SDK, about 500 crates, built unoptimised by the record
# profile in target/record) builds, and is linted, in the background while the fuzz smoke run and the
# firmware steps, mostly one core each, run; the Python tests that use it come after them.
step "the recorder's build and clippy (record profile), in the background until the Python step"
(cargo build --profile record -p sim --features record &&
  cargo clippy --profile record -p sim --features record --all-targets -- -D warnings) \
  >target/record-build.log 2>&1 &
record_build=$!

step "coverage-guided fuzzing: a smoke run of every target (scripts/fuzz.sh; the README gives the long runs)"
scripts/fuzz.sh smoke 8

step "no_std proof on the host (staticlib with its own panic handler)"
CARGO_TARGET_DIR=target/nostd-check cargo build --release --manifest-path controller/nostd-check/Cargo.toml

step "panic-freedom at link time: no panic path reachable from the controller's entry points (scripts/panic_check.sh)"
./scripts/panic_check.sh
./scripts/panic_check.sh --deliberate-panic

step "controller for thumbv7em-none-eabihf with Debian's toolchain (build-std=core)"
RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR=target/debian-thumbv7em \
  /usr/bin/cargo build --release -Z build-std=core -p controller --target thumbv7em-none-eabihf

if rustup target list --installed 2>/dev/null | grep -q '^thumbv7em-none-eabihf$'; then
  step "controller for thumbv7em-none-eabihf with the rustup target, clippy included"
  cargo clippy --release -p controller --target thumbv7em-none-eabihf -- -D warnings
fi

step "firmware (hil/firmware) for thumbv7em-none-eabihf"
./scripts/build_firmware.sh

step "processor in the loop: firmware under QEMU vs the host controller, bit for bit, with link faults"
cargo run --release -q -p hil -- --ticks 300 --faults

step "a golden trace (fixtures/golden/to_walking) through the firmware, bit for bit"
cargo run --release -q -p hil -- --golden fixtures/golden/to_walking.postcard

step "the int8 student on an STM32F405's memory map (QEMU netduinoplus2): bit for bit with the host's int8 controller"
# The f32 student (1.2 MB) does not fit the part's 1 MiB of flash; the int8 one does. Built in the
# mps2-an386 target folder, so only the firmware's own crate is built again.
TQW_FIRMWARE_DIR="$PWD/target/hil-firmware" TQW_POLICY="$PWD/fixtures/policy/student_int8.postcard" \
  ./scripts/build_firmware.sh --stm32f405
cargo run --release -q -p hil -- --machine netduinoplus2 --ticks 100 \
  --elf target/hil-firmware/thumbv7em-none-eabihf/release/hil-firmware \
  --policy fixtures/policy/student_int8.postcard

step "a firmware that embeds another policy is refused before its first tick"
# The mps2-an386 target folder: only the firmware's own crate is built again.
TQW_POLICY="$PWD/fixtures/policy/untrained_student.postcard" ./scripts/build_firmware.sh
if cargo run --release -q -p hil -- --ticks 1 2>target/hil-other.err; then
  echo "the bench ran a firmware with another policy"; exit 1
fi
grep "embeds another policy" target/hil-other.err

step "firmware fault path (self-test build: a deliberate HardFault answers torque-off)"
./scripts/build_firmware.sh --self-test
cargo run --release -q -p hil -- --self-test-fault --elf target/hil-firmware-selftest/thumbv7em-none-eabihf/release/hil-firmware

step "the recorder: its build and clippy, started above"
wait "$record_build" || { cat target/record-build.log; exit 1; }

step "Python package (python/): the controller's bits, gymnasium's checker, the Rust VecEnv's bits, ONNX Runtime on the exports, Ray rollouts, render(), a Rerun recording read back, a report in Chromium (pytest)"
VIRTUAL_ENV="$PWD/target/pyvenv" target/pyvenv/bin/maturin develop --release -q -m python/Cargo.toml
target/pyvenv/bin/python -m pytest -q python/tests

step "all tests passed"
