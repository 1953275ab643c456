#!/usr/bin/env bash
# Builds hil/firmware for thumbv7em-none-eabihf into target/hil-firmware (ARCHITECTURE 9, docs/architecture.md).
# Route A: rustup's thumbv7em target, if installed. Route B (always available): Debian's rustc-web
# 1.96 with -Z build-std=core and ld.lld. TQW_POLICY=<absolute path> embeds another policy (the
# build runs in hil/firmware). `--self-test` builds the bench-only fault-path variant into
# target/hil-firmware-selftest, `--stm32f405` the STM32F405's memory map and USART (QEMU
# netduinoplus2) into target/hil-firmware-stm32f405; TQW_FIRMWARE_DIR=<dir> builds into another
# target directory.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${TQW_FIRMWARE_DIR:-$PWD/target/hil-firmware}"
features=()
if [ "${1:-}" = "--self-test" ]; then
    CARGO_TARGET_DIR="$PWD/target/hil-firmware-selftest"
    features=(--features self-test)
elif [ "${1:-}" = "--stm32f405" ]; then
    CARGO_TARGET_DIR="${TQW_FIRMWARE_DIR:-$PWD/target/hil-firmware-stm32f405}"
    features=(--features stm32f405)
fi
cd hil/firmware
if rustup target list --installed 2>/dev/null | grep -q '^thumbv7em-none-eabihf$'; then
    cargo build --release "${features[@]}" --config 'target.thumbv7em-none-eabihf.linker="rust-lld"'
else
    RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 /usr/bin/cargo build --release -Z build-std=core \
        "${features[@]}" --config 'target.thumbv7em-none-eabihf.linker="ld.lld"'
fi
echo "firmware: $CARGO_TARGET_DIR/thumbv7em-none-eabihf/release/hil-firmware"
