#!/usr/bin/env bash
# Round three (issue 31): the set family with learned constants (the presets since issue
# 30) along set_kappa, and at the round-two one configuration without learning (the
# *-carried scenario files) and on the scenarios without constants; seeds 50000-50199,
# 200 runs per point, one folder per scenario and variant, each resumable.
# Folders: docs/results/round3-SCENARIO-sets, round3-SCENARIO-sets-carried.
set -euo pipefail
cd "$(dirname "$0")/.."
run() { setnmpc frontier --scenario "$1" --sweep "$2" --runs 200 --seed 50000 --out "$3" \
            --workers "${WORKERS:-2}" "${@:4}"; }
one=docs/scenarios/sweep-round3-set-one.toml
run adversarial docs/scenarios/sweep-round3-sets.toml docs/results/round3-adversarial-sets
run landmark-bias docs/scenarios/sweep-round3-sets.toml docs/results/round3-landmark-bias-sets
run lane docs/scenarios/sweep-round3-lane-sets.toml docs/results/round3-lane-sets
run docs/scenarios/adversarial-carried.toml "$one" docs/results/round3-adversarial-sets-carried
run docs/scenarios/landmark-bias-carried.toml "$one" docs/results/round3-landmark-bias-sets-carried
run paper "$one" docs/results/round3-paper-sets
run switching "$one" docs/results/round3-switching-sets
run drift "$one" docs/results/round3-drift-sets
