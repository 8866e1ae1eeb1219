#!/usr/bin/env bash
# Round three (issue 31): the set family on seeds 50000-50199, 200 runs per point, one
# resumable folder per scenario and variant. First the round-two one configuration
# (Kalman gain, set_kappa 3) on every scenario with learned constants (the presets since
# issue 30) and, on adversarial and landmark-bias, without (the *-carried scenario
# files); then the grids around it.
# Folders: docs/results/round3-SCENARIO-set-one, -set-one-carried, round3-SCENARIO-sets.
set -euo pipefail
cd "$(dirname "$0")/.."
. benchmarks/_round3_run.sh
one=docs/scenarios/sweep-round3-set-one.toml
for sc in adversarial landmark-bias paper switching drift lane; do
    run "$sc" "$one" "docs/results/round3-$sc-set-one"
done
run docs/scenarios/adversarial-carried.toml "$one" docs/results/round3-adversarial-set-one-carried
run docs/scenarios/landmark-bias-carried.toml "$one" docs/results/round3-landmark-bias-set-one-carried
run adversarial docs/scenarios/sweep-round3-sets.toml docs/results/round3-adversarial-sets
run landmark-bias docs/scenarios/sweep-round3-sets.toml docs/results/round3-landmark-bias-sets
run lane docs/scenarios/sweep-round3-lane-sets.toml docs/results/round3-lane-sets
