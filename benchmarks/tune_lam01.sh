#!/usr/bin/env bash
# A lead from the 10,000-step runs (docs/long_runs.md): the set controller with the
# combined gain at filter_gain_weight 0.1 and set_kappa 2.5 on the tuning seeds
# 20000-20199 of the five scenarios the rule reads, with the scenario files those
# folders were made with. One resumable folder per scenario: docs/results/tune-lam01-SC.
set -euo pipefail
cd "$(dirname "$0")/.."
for sc in paper switching adversarial drift landmark-bias; do
    setnmpc frontier --scenario "docs/scenarios/$sc-round2-defaults.toml" \
        --sweep docs/scenarios/sweep-tune-lam01.toml --runs 200 --seed 20000 \
        --out "docs/results/tune-lam01-$sc" --workers "${WORKERS:-2}"
done
