#!/usr/bin/env bash
# The link-time panic check (ARCHITECTURE 5, "Panic-freedom"): links controller/panic-check
# for thumbv7em-none-eabihf, whose panic handler calls a symbol defined nowhere, so the link fails
# if any panic path is reachable from the policy loader, the frame decoders or Controller::step.
# `--locate` links it with a panic handler that exists instead and lists, from the disassembly,
# every call into core's panic functions with the source lines it was inlined from.
# `--deliberate-panic` adds a reachable panic and succeeds only if the link then fails on the
# undefined symbol (the check's own test).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="$PWD/target/panic-check"
features=()
[ "${1:-}" = "--locate" ] && features=(--features locate)
[ "${1:-}" = "--deliberate-panic" ] && features=(--features deliberate-panic)
cd controller/panic-check
build() {
    if rustup target list --installed 2>/dev/null | grep -q '^thumbv7em-none-eabihf$'; then
        cargo build --release "${features[@]}" --config 'target.thumbv7em-none-eabihf.linker="rust-lld"'
    else
        RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 /usr/bin/cargo build --release -Z build-std=core \
            "${features[@]}" --config 'target.thumbv7em-none-eabihf.linker="ld.lld"'
    fi
}
if [ "${1:-}" = "--deliberate-panic" ]; then
    if build 2>"$CARGO_TARGET_DIR/deliberate.err"; then
        echo "panic check: a deliberate panic linked; the check does not work"; exit 1
    fi
    grep -q "undefined symbol: a_panic_path_is_reachable_from_the_controller" "$CARGO_TARGET_DIR/deliberate.err"
    echo "panic check: a deliberate panic fails the link, as it must"
    exit 0
fi
build
elf="$CARGO_TARGET_DIR/thumbv7em-none-eabihf/release/controller-panic-check"
if [ "${1:-}" = "--locate" ]; then
    llvm-objdump -d --demangle "$elf" \
        | grep -E 'bl?(\.w)?[[:space:]].*<core::(panicking|slice::index|option|result)::' \
        | awk '{print "0x" substr($1, 1, length($1) - 1)}' \
        | xargs -r llvm-addr2line -e "$elf" -f -C -i -a
else
    echo "panic check: no panic path is reachable from the controller's entry points"
fi
