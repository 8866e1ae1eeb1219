#!/usr/bin/env bash
# Where the distance goes (issue 31.4): the set family (Kalman gain, set_kappa 2.5) and
# ekf-margin (margin_kappa 3.5) at their one configuration, each with one cause removed
# (docs/scenarios/removal-SCENARIO-CAUSE.toml), 50 runs on seeds 50000-50049: paired with
# the first 50 runs of docs/results/round3-SCENARIO-sets (lane: round3-lane-sets-kalman)
# and round3-SCENARIO-baselines, which keep every cause. One resumable folder per file:
# docs/results/removal-SCENARIO-CAUSE.
set -euo pipefail
cd "$(dirname "$0")/.."
for sc in paper switching landmark-bias lane; do
    for f in docs/scenarios/removal-"$sc"-*.toml; do
        name=$(basename "$f" .toml)
        setnmpc compare --scenario "$f" --runs 50 --seed 50000 --out "docs/results/$name" \
            --controller sets-of-densities --controller ekf-margin --workers "${WORKERS:-2}"
    done
done
