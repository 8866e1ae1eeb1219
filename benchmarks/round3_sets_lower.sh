#!/usr/bin/env bash
# Round three (issue 31): the set family at set_kappa 2.5 (Kalman gain) on paper, switching
# and drift, seeds 50000-50199, 200 runs (docs/results/round3-SCENARIO-sets; resumable).
set -euo pipefail
cd "$(dirname "$0")/.."
for sc in paper switching drift; do
    setnmpc frontier --scenario "docs/scenarios/$sc-round2-defaults.toml" \
        --sweep docs/scenarios/sweep-round3-sets-lower.toml --runs 200 --seed 50000 \
        --out "docs/results/round3-$sc-sets" --workers "${WORKERS:-2}"
done
