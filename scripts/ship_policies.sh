#!/usr/bin/env bash
# Makes the three shipped policies with the current recipe, evaluates them (train eval, seeds 1000 and
# 2024) and ships them to fixtures/policy/{walking,wheeled,student}.postcard with a provenance JSON each
# and their run folders' small files in train/logs/. About 5.9 h on 2 cores:
#   - the walking teacher: the walking expert cloned, 4 DAgger rounds (about 13 min);
#   - the wheeled teacher: the analytic driver cloned with forward commands up to 1.5 m/s (the long
#     course's accelerated wheeled runs), 4 DAgger rounds (about 20 min);
#   - the student, in nine steps, each continuing the last (`--init`) on new data:
#     1. walking rows labelled by the walking expert (boxes in 3 of 8 walking environments), wheeled
#        rows by the wheeled teacher, 4 DAgger rounds with the student driving (about 40 min);
#     2. 3 more DAgger rounds of 100 epochs at a tenth of the learning rate (about 35 min);
#     3. the same with the walking rows over the training's and the long course's terrain sets in one
#        curriculum (`--walking-terrain-set both`: stairs to 0.15 m), inverted stairs and boxes
#        weighted (about 25 min);
#     4. the same with pyramid stairs weighted too and the wheeled rows up to 1.5 m/s (about 25 min);
#     5. the same with as many walking rows again at levels 6-9 on the stairs and boxes
#        (`--walking-hard-levels`: where the clone departed from the expert, going down the course's
#        tallest stairs; about 45 min);
#     6. the same at levels 7-9 only, descents weighted (pyramid stairs twice; about 55 min);
#     7-9. the wheeled rows labelled by the student before (its rolling anchored to its own
#        actions): 7. levels 7-9 on the course's stairs and boxes (`distill-climb`); 8. levels 5-9
#        with the building staircases weighted (`distill-climb-stairs`); 9. the same again, seed 15
#        (`distill-reach`, with the expert's reach over the planned foothold; about 35 min each).
#   The shipped student's steps 1-3 ran with the walking expert before its heading-frame attitude fix
#   and terrain pitch, and step 3 with the previous wheeled teacher (fixtures/policy/student.json has
#   the commands as run); this script runs every step with the current code, so its student differs.
#   The walking rows of the teacher's clone and of every distillation step include the building
#   staircases (`staircase,sunken-staircase`: risers 0.10-0.23 m, commands along the flight), and
#   steps 5-6 weight them among the hard terrains.
#   scripts/ship_policies.sh [suffix]     (run folders runs/{walking-ws,wheeled-ws,distill}-<suffix>*)
#   Resumable: a step that finished left `step-done` in its run folder and is not run again (delete
#   the folder to redo it); a step cut off (a session's end) runs again from its start.
set -euo pipefail
cd "$(dirname "$0")/.."
suffix=${1:-ship}
train=target/release/train
cargo build --release -q -p train

walking=runs/walking-ws-$suffix
wheeled=runs/wheeled-ws-$suffix
distill=runs/distill-$suffix
distill_1=runs/distill-$suffix-1
distill_2=runs/distill-$suffix-2
distill_3=runs/distill-$suffix-3
distill_4=runs/distill-$suffix-4
distill_5=runs/distill-$suffix-5
distill_6=runs/distill-$suffix-6
distill_7=runs/distill-$suffix-7
distill_8=runs/distill-$suffix-8
walking_cmd="warm-start --mode walking --seed 41 --dagger-rounds 4 --expert-share 0.0 --terrains pyramid-stairs,inverted-pyramid-stairs,boxes,boxes,boxes,random-rough,pyramid-slope,inverted-pyramid-slope,staircase,sunken-staircase --out $walking --config train/configs/walking.toml --set distill.learning_rate=0.001 --set ppo.entropy_coef=0.0"
wheeled_cmd="warm-start --seed 31 --dagger-rounds 4 --max-forward-speed 1.5 --out $wheeled --config train/configs/wheeled.toml --set distill.learning_rate=0.001 --set ppo.entropy_coef=0.0"
terrains_1="pyramid-stairs,inverted-pyramid-stairs,boxes,boxes,boxes,random-rough,pyramid-slope,inverted-pyramid-slope,staircase,sunken-staircase"
terrains_3="pyramid-stairs,inverted-pyramid-stairs,inverted-pyramid-stairs,boxes,boxes,random-rough,pyramid-slope,inverted-pyramid-slope,staircase,sunken-staircase"
terrains_4="pyramid-stairs,pyramid-stairs,inverted-pyramid-stairs,inverted-pyramid-stairs,boxes,boxes,random-rough,pyramid-slope,inverted-pyramid-slope,staircase,sunken-staircase"
common="--walking-expert --wheeled $wheeled/policy.postcard --wheeled-max-forward-speed 1.5 --envs 128 --steps 500 --config train/configs/distill.toml"
continued="--epochs 100 --dagger-rounds 3 --dagger-epochs 100 --set distill.learning_rate=1e-4"
distill_1_cmd="distill $common --walking-terrains $terrains_1 --epochs 200 --seed 5 --dagger-rounds 4 --dagger-epochs 60 --out $distill_1"
distill_2_cmd="distill $common --walking-terrains $terrains_1 --init $distill_1/student.postcard $continued --seed 6 --out $distill_2"
distill_3_cmd="distill $common --walking-terrains $terrains_3 --walking-terrain-set both --init $distill_2/student.postcard $continued --seed 8 --out $distill_3"
distill_4_cmd="distill $common --walking-terrains $terrains_4 --walking-terrain-set both --init $distill_3/student.postcard $continued --seed 9 --out $distill_4"
distill_5_cmd="distill $common --walking-terrains $terrains_4 --walking-terrain-set both --walking-hard-levels 6 9 --walking-hard-terrains pyramid-stairs,inverted-pyramid-stairs,boxes,staircase,sunken-staircase --init $distill_4/student.postcard $continued --seed 10 --out $distill_5"
distill_6_cmd="distill $common --walking-terrains $terrains_4 --walking-terrain-set both --walking-hard-levels 7 9 --walking-hard-terrains pyramid-stairs,pyramid-stairs,inverted-pyramid-stairs,boxes,staircase,sunken-staircase --init $distill_5/student.postcard $continued --seed 11 --out $distill_6"
# Steps 7-9 take the wheeled labels from the student they continue.
own() { echo "--walking-expert --wheeled $1/student.postcard --wheeled-max-forward-speed 1.5 --envs 128 --steps 500 --config train/configs/distill.toml"; }
hard_stairs="staircase,staircase,sunken-staircase,sunken-staircase,pyramid-stairs,inverted-pyramid-stairs,boxes"
distill_7_cmd="distill $(own "$distill_6") --walking-terrains $terrains_4 --walking-terrain-set both --walking-hard-levels 7 9 --walking-hard-terrains pyramid-stairs,pyramid-stairs,inverted-pyramid-stairs,boxes --init $distill_6/student.postcard $continued --seed 12 --out $distill_7"
distill_8_cmd="distill $(own "$distill_7") --walking-terrains $terrains_4 --walking-terrain-set both --walking-hard-levels 5 9 --walking-hard-terrains $hard_stairs --init $distill_7/student.postcard $continued --seed 14 --out $distill_8"
distill_cmd="distill $(own "$distill_8") --walking-terrains $terrains_4 --walking-terrain-set both --walking-hard-levels 5 9 --walking-hard-terrains $hard_stairs --init $distill_8/student.postcard $continued --seed 15 --out $distill"

step() { # step <run folder> <command>: runs the command unless the folder says it finished
    if [ -f "$1/step-done" ]; then
        echo "ship_policies: $1 finished before, step skipped"
    else
        # shellcheck disable=SC2086 # the commands are word lists
        "$train" $2
        date -u +%FT%TZ > "$1/step-done"
    fi
}
step "$walking" "$walking_cmd"
step "$wheeled" "$wheeled_cmd"
step "$distill_1" "$distill_1_cmd"
step "$distill_2" "$distill_2_cmd"
step "$distill_3" "$distill_3_cmd"
step "$distill_4" "$distill_4_cmd"
step "$distill_5" "$distill_5_cmd"
step "$distill_6" "$distill_6_cmd"
step "$distill_7" "$distill_7_cmd"
step "$distill_8" "$distill_8_cmd"
step "$distill" "$distill_cmd"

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
    --command "$(for cmd in "$distill_1_cmd" "$distill_2_cmd" "$distill_3_cmd" "$distill_4_cmd" "$distill_5_cmd" "$distill_6_cmd" "$distill_7_cmd" "$distill_8_cmd" "$distill_cmd"; do
        printf 'cargo run --release -p train -- %s && ' "${cmd//$wheeled\/policy.postcard/$dest/wheeled.postcard}"
    done | sed 's/ && $//')"

for run in "$walking" "$wheeled" "$distill_1" "$distill_2" "$distill_3" "$distill_4" "$distill_5" "$distill_6" "$distill_7" "$distill_8" "$distill"; do
    mkdir -p "train/logs/$(basename "$run")"
    cp "$run"/*.csv "$run"/*.svg "$run"/*.json "$run"/config.toml "train/logs/$(basename "$run")/" 2>/dev/null || true
done
# The golden traces are recorded with the shipped student: record them anew (review and commit them).
cargo run --release -q -p sim -- golden --bless
echo "shipped: $dest/{walking,wheeled,student}.postcard with provenance; fixtures/golden re-recorded"
