#!/usr/bin/env bash
# Makes the three shipped policies with the current recipe, evaluates them (train eval, seeds 1000 and
# 2024) and ships them to fixtures/policy/{walking,wheeled,student}.postcard with a provenance JSON each
# and their run folders' small files in train/logs/. About 105 min on 2 cores:
#   - the walking teacher: the walking expert cloned, 4 DAgger rounds (about 12 min);
#   - the wheeled teacher: the analytic driver cloned, 4 DAgger rounds (about 14 min);
#   - the student: walking rows labelled by the walking expert (boxes in 3 of 8 walking environments),
#     wheeled rows by the wheeled teacher, 4 DAgger rounds with the student driving (about 40 min), then
#     continued from that student at a tenth of the learning rate for 3 more rounds of 100 epochs on
#     new data (about 35 min).
#   scripts/ship_policies.sh [suffix]     (run folders runs/{walking-ws,wheeled-ws,distill}-<suffix>)
set -euo pipefail
cd "$(dirname "$0")/.."
suffix=${1:-ship}
train=target/release/train
cargo build --release -q -p train

walking=runs/walking-ws-$suffix
wheeled=runs/wheeled-ws-$suffix
distill=runs/distill-$suffix
distill_first=runs/distill-$suffix-first
walking_cmd="warm-start --mode walking --seed 41 --dagger-rounds 4 --expert-share 0.0 --terrains pyramid-stairs,inverted-pyramid-stairs,boxes,boxes,boxes,random-rough,pyramid-slope,inverted-pyramid-slope --out $walking --config train/configs/walking.toml --set distill.learning_rate=0.001 --set ppo.entropy_coef=0.0"
wheeled_cmd="warm-start --seed 31 --dagger-rounds 4 --out $wheeled --config train/configs/wheeled.toml --set distill.learning_rate=0.001 --set ppo.entropy_coef=0.0"
walking_terrains="pyramid-stairs,inverted-pyramid-stairs,boxes,boxes,boxes,random-rough,pyramid-slope,inverted-pyramid-slope"
distill_first_cmd="distill --walking-expert --walking-terrains $walking_terrains --wheeled $wheeled/policy.postcard --envs 128 --steps 500 --epochs 200 --seed 5 --dagger-rounds 4 --dagger-epochs 60 --config train/configs/distill.toml --out $distill_first"
distill_cmd="distill --walking-expert --walking-terrains $walking_terrains --wheeled $wheeled/policy.postcard --init $distill_first/student.postcard --envs 128 --steps 500 --epochs 100 --seed 6 --dagger-rounds 3 --dagger-epochs 100 --config train/configs/distill.toml --set distill.learning_rate=1e-4 --out $distill"

# shellcheck disable=SC2086 # the commands are word lists
"$train" $walking_cmd
# shellcheck disable=SC2086
"$train" $wheeled_cmd
# shellcheck disable=SC2086
"$train" $distill_first_cmd
# shellcheck disable=SC2086
"$train" $distill_cmd

evaluate() { # evaluate <policy> <out-prefix> [--mode M]
    "$train" eval --policy "$1" --episodes 100 --seed 1000 "${@:3}" > "$2.json"
    "$train" eval --policy "$1" --episodes 200 --seed 2024 "${@:3}" > "$2_seed2024.json"
}
evaluate "$walking/policy.postcard" "$walking/eval"
evaluate "$wheeled/policy.postcard" "$wheeled/eval"
evaluate "$distill/student.postcard" "$distill/eval_walking" --mode walking
evaluate "$distill/student.postcard" "$distill/eval_wheeled" --mode wheeled

dest=fixtures/policy
cp "$walking/policy.postcard" "$dest/walking.postcard"
cp "$wheeled/policy.postcard" "$dest/wheeled.postcard"
cp "$distill/student.postcard" "$dest/student.postcard"
"$train" provenance --policy "$dest/walking.postcard" --run "$walking" --out "$dest/walking.json" \
    --eval "$walking/eval.json" --eval "$walking/eval_seed2024.json" \
    --command "cargo run --release -p train -- $walking_cmd"
"$train" provenance --policy "$dest/wheeled.postcard" --run "$wheeled" --out "$dest/wheeled.json" \
    --eval "$wheeled/eval.json" --eval "$wheeled/eval_seed2024.json" \
    --command "cargo run --release -p train -- $wheeled_cmd"
"$train" provenance --policy "$dest/student.postcard" --run "$distill" --out "$dest/student.json" \
    --eval "$distill/eval_walking.json" --eval "$distill/eval_walking_seed2024.json" \
    --eval "$distill/eval_wheeled.json" --eval "$distill/eval_wheeled_seed2024.json" \
    --command "cargo run --release -p train -- ${distill_first_cmd//$wheeled\/policy.postcard/$dest/wheeled.postcard} && cargo run --release -p train -- ${distill_cmd//$wheeled\/policy.postcard/$dest/wheeled.postcard}"

for run in "$walking" "$wheeled" "$distill_first" "$distill"; do
    mkdir -p "train/logs/$(basename "$run")"
    cp "$run"/*.csv "$run"/*.svg "$run"/*.json "$run"/config.toml "train/logs/$(basename "$run")/" 2>/dev/null || true
done
# The golden traces are recorded with the shipped student: record them anew (review and commit them).
cargo run --release -q -p sim -- golden --bless
echo "shipped: $dest/{walking,wheeled,student}.postcard with provenance; fixtures/golden re-recorded"
