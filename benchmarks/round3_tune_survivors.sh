#!/usr/bin/env bash
# Round three (issue 31.2): the survivor of adversarial's learned tuning frontier on the
# tuning seeds of drift and landmark-bias (200 runs, seeds 20000-20199), for the rule:
# setnmpc select docs/results/frontier-paper docs/results/frontier-switching
#     docs/results/tune3-adversarial docs/results/tune3-drift docs/results/tune3-landmark-bias
# (tune3-drift and tune3-landmark-bias merge this point with the set_kappa 3 point of
# tune-drift and tune-landmark-bias: the same scenario, seeds and settings).
set -euo pipefail
cd "$(dirname "$0")/.."
for sc in drift landmark-bias; do
    setnmpc frontier --scenario "docs/scenarios/$sc-round2-defaults.toml" \
        --sweep docs/scenarios/sweep-tune3-survivors.toml --runs 200 --seed 20000 \
        --out "docs/results/tune3-$sc" --workers "${WORKERS:-2}"
done
