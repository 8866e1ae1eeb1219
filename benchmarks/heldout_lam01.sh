#!/usr/bin/env bash
# The next round's candidate (docs/long_runs.md): the set controller with the combined
# gain at filter_gain_weight 0.1 and set_kappa 3 on round three's held-out seeds
# 50000-50199 (200 runs per scenario), next to the one configuration's round3-* folders.
# One resumable folder per scenario: docs/results/heldout-lam01-SC.
set -euo pipefail
cd "$(dirname "$0")/.."
for sc in paper switching adversarial drift landmark-bias lane; do
    setnmpc frontier --scenario "docs/scenarios/$sc-round2-defaults.toml" \
        --sweep docs/scenarios/sweep-heldout-lam01.toml --runs 200 --seed 50000 \
        --out "docs/results/heldout-lam01-$sc" --workers "${WORKERS:-2}"
done
