#!/usr/bin/env bash
# Coverage-guided fuzzing of tqw with libFuzzer on stable Rust (docs/design.md, "Fuzzing").
#
#   scripts/fuzz.sh build                    build the four libFuzzer binaries
#   scripts/fuzz.sh run TARGET SECONDS [..]  fuzz TARGET from its corpus (new inputs go to
#                                            target/fuzz/work/TARGET); extra arguments go to libFuzzer
#   scripts/fuzz.sh smoke [SECONDS]          every target for SECONDS (default 8) from a copy of its
#                                            corpus; fails on a crash (what CI runs)
#   scripts/fuzz.sh minimise TARGET          merge fuzz/corpus/TARGET and target/fuzz/work/TARGET into
#                                            the smallest fuzz/corpus/TARGET with the same edge coverage
#
# Targets: policy_file, wire, hil_link, controller_step. A crash leaves its input in
# target/fuzz/artifacts/TARGET/; replay it with `scripts/fuzz.sh run TARGET 0 FILE`, and add it to
# fuzz/corpus/TARGET once fixed so that `cargo test -p tqw-fuzz` keeps it fixed.
#
# No cargo-fuzz and no nightly: the sanitizer-coverage instrumentation that cargo-fuzz asks rustc for
# is set here by hand (stable flags), without AddressSanitizer (there is no unsafe code under test),
# and libfuzzer-sys builds libFuzzer with the machine's C++ compiler.
set -euo pipefail
cd "$(dirname "$0")/.."

TARGETS=(policy_file wire hil_link controller_step)
HOST=$(rustc -vV | sed -n 's/^host: //p')
export CARGO_TARGET_DIR="$PWD/target/fuzz"
BIN="$CARGO_TARGET_DIR/$HOST/release"

build() {
  RUSTFLAGS="--cfg fuzzing -Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares -Cdebug-assertions -Coverflow-checks" \
    cargo build --release --manifest-path fuzz/libfuzzer/Cargo.toml --target "$HOST" --bins -q
}

# A policy file is 265 KB at least (the smallest network the controller compiles); the rest are small.
max_len() { if [ "$1" = policy_file ]; then echo 1500000; else echo 65536; fi; }

known() { [[ " ${TARGETS[*]} " == *" $1 "* ]] || { echo "unknown target $1 (${TARGETS[*]})"; exit 2; }; }

cmd=${1:-smoke}
case "$cmd" in
  build) build ;;
  run)
    target=${2:?target}; seconds=${3:?seconds}; shift 3; known "$target"; build
    mkdir -p "target/fuzz/work/$target" "target/fuzz/artifacts/$target"
    "$BIN/$target" -max_total_time="$seconds" -max_len="$(max_len "$target")" -rss_limit_mb=4096 \
      -artifact_prefix="target/fuzz/artifacts/$target/" "$@" "target/fuzz/work/$target" "fuzz/corpus/$target"
    ;;
  smoke)
    seconds=${2:-8}; build
    for target in "${TARGETS[@]}"; do
      work=$(mktemp -d); log=$(mktemp); mkdir -p "target/fuzz/artifacts/$target"
      echo "== $target, $seconds s"
      status=0
      "$BIN/$target" -max_total_time="$seconds" -max_len="$(max_len "$target")" -rss_limit_mb=4096 -print_final_stats=1 \
        -artifact_prefix="target/fuzz/artifacts/$target/" "$work" "fuzz/corpus/$target" >"$log" 2>&1 || status=$?
      grep -E "^(stat::number_of_executed_units|stat::new_units_added)|INITED|DONE|ERROR|panicked|SUMMARY" "$log" || true
      rm -rf "$work"
      if [ "$status" != 0 ]; then
        tail -40 "$log"; rm -f "$log"
        echo "$target: libFuzzer exited with $status; the input is in target/fuzz/artifacts/$target"; exit 1
      fi
      rm -f "$log"
    done
    ;;
  minimise)
    target=${2:?target}; known "$target"; build
    merged=$(mktemp -d)
    # Edge coverage only (no hit counts, no comparison operands): the smallest set that reaches every
    # edge the corpus and the work folder reach. Named inputs (seed-*, found-*) are kept as they are.
    "$BIN/$target" -set_cover_merge=1 -use_counters=0 -use_cmp=0 -max_len="$(max_len "$target")" \
      "$merged" "fuzz/corpus/$target" "target/fuzz/work/$target"
    find "$merged" -size +64k -delete   # the repository keeps no full-size policy files but the seed
    cp fuzz/corpus/"$target"/seed-* fuzz/corpus/"$target"/found-* "$merged"/ 2>/dev/null || true
    rm -rf "fuzz/corpus/$target"; mv "$merged" "fuzz/corpus/$target"
    echo "$(ls "fuzz/corpus/$target" | wc -l) inputs in fuzz/corpus/$target"
    ;;
  *) sed -n '2,18p' "$0"; exit 2 ;;
esac
