#!/usr/bin/env bash
# Regression gates (ARCHITECTURE 8): the shipped policies must walk, roll and survive faults at
# least as well as they measured when they were shipped, minus a margin of one run. A re-shipped
# policy that walks worse fails here. Run by scripts/test.sh; about 2 min on 2 cores.
#
# Each floor is the shipped student's own figure on exactly these seeds, minus one (the source of
# each is named next to it). When a ship improves a figure, raise its floor here.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/gates

# The course over seeds 1-30 (not the README's 50, to keep CI under 30 min): 30 goals
# (train/logs/distill-reach/course-seeds1-200.md; the student before it had 27 here and 965 goals over
# seeds 1-1000 against this one's 998).
COURSE_SEEDS=1..30
COURSE_MIN_GOALS=29

# The fault table at 10 trials per fault and activity (the default seed): trials without a fall,
# at least, per row (train/logs/analyses/faults-10-gate/, measured 2026-12-24 with the dead-drive
# check at two ticks, the dead knee stood on its wheel and a dead drive early in a transformation
# from walking handed back: 10 of 10 in every row; with the student of 2026-12-25, `distill-climb`,
# 9 of 10 walking with torque loss and with an encoder offset; with `distill-climb-stairs`, 9 of 10
# walking with torque loss, 10 of 10 with an encoder offset). A row that measures less is named here with its
# own floor, `kind,activity=N` separated by `;`.
FAULT_TRIALS=10
FAULT_MIN_NO_FALL=9
FAULT_FLOORS=""

cargo run --release -q -p sim -- --scenario course --seeds "$COURSE_SEEDS" --out "$out/course" >"$out.course.log"
cargo run --release -q -p sim -- faults --trials "$FAULT_TRIALS" --out "$out/faults" >"$out.faults.log"

python3 - "$out" "$COURSE_MIN_GOALS" "$FAULT_MIN_NO_FALL" "$FAULT_FLOORS" <<'PY'
import csv
import sys

out, min_goals, min_no_fall = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
floors = dict(item.split("=") for item in sys.argv[4].split(";") if item)
failed = []
with open(f"{out}/course/batch.csv", newline="") as f:
    runs = list(csv.DictReader(f))
goals = sum(r["end"] == "goal" for r in runs)
print(f"gate: course, {goals} of {len(runs)} goals (floor {min_goals})")
if goals < min_goals:
    failed.append(f"course: {goals} goals < {min_goals}")
with open(f"{out}/faults/faults_summary.csv", newline="") as f:
    for row in csv.DictReader(f):
        trials, falls = int(row["trials"]), int(row["falls"])
        floor = int(floors.pop(f"{row['kind']},{row['activity']}", min_no_fall))
        if trials - falls < floor:
            failed.append(f"faults: {row['kind']}, {row['activity']}: no fall in {trials - falls} of {trials} < {floor}")
print(f"gate: faults, every row against its floor ({min_no_fall} of {trials} unless named)")
if floors:
    failed.append(f"faults: floors for rows the table does not have: {sorted(floors)}")
if failed:
    print("regression gates failed:", *failed, sep="\n  ")
    sys.exit(1)
PY
