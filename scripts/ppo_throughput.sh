#!/usr/bin/env bash
# End-to-end walking PPO throughput of a real run (train/README.md, "Throughput figures"): a fine-tune of
# the shipped walking teacher (`train ppo --init fixtures/policy/walking.postcard`: the expert's clone, a
# policy that walks, falls and resets as a fine-tune would see it) for a few iterations, at each environment count, and prints the
# rollout, update and samples/s that log.csv records (medians over the iterations after the first).
# Usage: scripts/ppo_throughput.sh [TRAIN_BINARY] [ENVS...]   (default: target/release/train 256 1024)
# PPO_FLAGS adds flags to `train ppo` (e.g. PPO_FLAGS=--walking-only-model).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-target/release/train}"
shift || true
if [ $# -gt 0 ]; then envs_list=("$@"); else envs_list=(256 1024); fi
iterations="${ITERATIONS:-4}"
for envs in "${envs_list[@]}"; do
  out="$(mktemp -d)"
  "$bin" ppo --mode walking --init fixtures/policy/walking.postcard --envs "$envs" --seed 1 \
    --iterations "$iterations" --save-interval 100000 --out "$out" ${PPO_FLAGS:-} >/dev/null 2>&1
  tail -n +2 "$out/log.csv" | tail -n "$((iterations - 1))" | awk -F, -v envs="$envs" '
    { sps[NR]=$3; ro[NR]=$4; up[NR]=$5 }
    function med(a, n,   i, j, t) { for (i=1;i<=n;i++) for (j=i+1;j<=n;j++) if (a[j]<a[i]) { t=a[i]; a[i]=a[j]; a[j]=t }; return a[int((n+1)/2)] }
    END { printf "| %d | %.0f | %.2f | %.2f |\n", envs, med(sps, NR), med(ro, NR), med(up, NR) }'
  rm -rf "$out"
done
