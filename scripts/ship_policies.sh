#!/usr/bin/env bash
# Distils a student from two teachers, evaluates all three (train eval, 100 seeded episodes),
# and ships them to fixtures/policy/{walking,wheeled,student}.postcard with a provenance JSON each.
#   scripts/ship_policies.sh WALKING WHEELED [distill-epochs] [dagger-rounds]
# Each teacher is a run folder (its final checkpoint is exported in this build's policy format) or a
# run folder's chosen policy file (`runs/<run>/snapshots/policy-<it>.postcard`, or the
# `policy.postcard` of a `train warm-start` folder). Resumed runs' and warm starts' provenance
# commands need editing afterwards (see train/logs/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
distill=runs/distill-seed5
train=target/release/train
cargo build --release -q -p train

# teacher <arg> <mode>: prints the run folder and leaves <folder>/teacher.postcard.
teacher() {
    if [ -f "$1" ]; then
        local run
        run=$(dirname "$1")
        [ "$(basename "$run")" = snapshots ] && run=$(dirname "$run")
        cp "$1" "$run/teacher.postcard"
        echo "$run"
    else
        "$train" export --checkpoint "$1/checkpoint.postcard" --mode "$2" --out "$1/teacher.postcard" >&2
        echo "$1"
    fi
}
walking=$(teacher "$1" walking)
wheeled=$(teacher "$2" wheeled)
epochs=${3:-200}
rounds=${4:-3}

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
