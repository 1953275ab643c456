#!/usr/bin/env bash
# Distils a student from two teacher runs, evaluates all three (train eval, 100 seeded episodes),
# and ships them to fixtures/policy/{walking,wheeled,student}.postcard with a provenance JSON each.
#   scripts/ship_policies.sh runs/walking-seed3 runs/wheeled-seed4 [distill-epochs] [dagger-rounds]
# (exports the runs' final checkpoints; to ship a chosen snapshot, and for resumed runs' provenance
# commands, see train/logs/README.md)
set -euo pipefail
cd "$(dirname "$0")/.."
walking=$1
wheeled=$2
epochs=${3:-200}
rounds=${4:-3}
distill=runs/distill-seed5
train=target/release/train
cargo build --release -q -p train

# The teachers from their final checkpoints, in this build's policy format.
"$train" export --checkpoint "$walking/checkpoint.postcard" --mode walking --out "$walking/teacher.postcard"
"$train" export --checkpoint "$wheeled/checkpoint.postcard" --mode wheeled --out "$wheeled/teacher.postcard"

"$train" distill --walking "$walking/teacher.postcard" --wheeled "$wheeled/teacher.postcard" \
    --envs 128 --steps 500 --epochs "$epochs" --seed 5 --dagger-rounds "$rounds" --dagger-epochs 60 \
    --config train/configs/distill.toml --out "$distill"

"$train" eval --policy "$walking/teacher.postcard" --episodes 100 > "$walking/eval.json"
"$train" eval --policy "$wheeled/teacher.postcard" --episodes 100 > "$wheeled/eval.json"
"$train" eval --policy "$distill/student.postcard" --episodes 100 --mode walking > "$distill/eval_walking.json"
"$train" eval --policy "$distill/student.postcard" --episodes 100 --mode wheeled > "$distill/eval_wheeled.json"

dest=fixtures/policy
cp "$walking/teacher.postcard" "$dest/walking.postcard"
cp "$wheeled/teacher.postcard" "$dest/wheeled.postcard"
cp "$distill/student.postcard" "$dest/student.postcard"
iters() { tail -1 "$1/log.csv" | cut -d, -f1; }
"$train" provenance --policy "$dest/walking.postcard" --run "$walking" --eval "$walking/eval.json" --out "$dest/walking.json" \
    --command "cargo run --release -p train -- ppo --mode walking --envs 256 --iterations $(iters "$walking") --seed ${walking##*seed} --config train/configs/walking.toml --out $walking"
"$train" provenance --policy "$dest/wheeled.postcard" --run "$wheeled" --eval "$wheeled/eval.json" --out "$dest/wheeled.json" \
    --command "cargo run --release -p train -- ppo --mode wheeled --envs 256 --iterations $(iters "$wheeled") --seed ${wheeled##*seed} --config train/configs/wheeled.toml --out $wheeled"
"$train" provenance --policy "$dest/student.postcard" --run "$distill" --eval "$distill/eval_walking.json" --eval "$distill/eval_wheeled.json" --out "$dest/student.json" \
    --command "cargo run --release -p train -- distill --walking $dest/walking.postcard --wheeled $dest/wheeled.postcard --envs 128 --steps 500 --epochs $epochs --seed 5 --dagger-rounds $rounds --dagger-epochs 60 --config train/configs/distill.toml --out $distill"

for run in "$walking" "$wheeled" "$distill"; do
    mkdir -p "train/logs/$(basename "$run")"
    cp "$run"/*.csv "$run"/*.svg "$run"/*.json "train/logs/$(basename "$run")/" 2>/dev/null || true
    cp "$run"/config.toml "train/logs/$(basename "$run")/" 2>/dev/null || true
done
echo "shipped: $dest/{walking,wheeled,student}.postcard with provenance"
