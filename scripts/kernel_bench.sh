#!/usr/bin/env bash
# Compares sgemm kernels on the learner's shapes (train/README.md, "Where the time goes"): nalgebra's
# product, matrixmultiply on one thread and with its own threading, the gemm crate on 1 and 2
# threads, and train's fixed blocks on rayon. The crate is not a workspace member, so gemm never
# enters the project's dependency graph.
set -euo pipefail
cd "$(dirname "$0")/kernel_bench"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-../../target}/kernel-bench"
cargo build --release -q
for threads in 1 2; do
  echo "matrixmultiply's own threads: $threads"
  ROW_CHUNK=512 K_CHUNK=2048 MATMUL_NUM_THREADS=$threads "$CARGO_TARGET_DIR/release/kernel-bench"
done
