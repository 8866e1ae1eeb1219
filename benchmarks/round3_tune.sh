#!/usr/bin/env bash
# Round three (issue 31.2): adversarial's tuning frontier of the set family with learned
# constants (the preset since issue 30), seeds 20000-20199, 200 runs per point, for the
# rule: setnmpc select docs/results/frontier-paper docs/results/frontier-switching
# docs/results/tune3-adversarial docs/results/tune-landmark-bias docs/results/tune-drift
set -euo pipefail
cd "$(dirname "$0")/.."
setnmpc frontier --scenario docs/scenarios/adversarial-round2-defaults.toml --sweep docs/scenarios/sweep-tune3-learned.toml \
    --runs 200 --seed 20000 --out docs/results/tune3-adversarial --workers "${WORKERS:-2}"
