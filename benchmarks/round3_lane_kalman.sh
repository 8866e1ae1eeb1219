#!/usr/bin/env bash
# Round three (issue 31): lane's set controller with the Kalman gain at set_kappa 2.5, the
# one configuration the rule chooses with learned constants (docs/round3.md), seeds
# 50000-50199, 200 runs (docs/results/round3-lane-sets-kalman; resumable).
set -euo pipefail
cd "$(dirname "$0")/.."
setnmpc frontier --scenario docs/scenarios/lane-round2-defaults.toml \
    --sweep docs/scenarios/sweep-round3-sets-lower.toml --runs 200 --seed 50000 \
    --out docs/results/round3-lane-sets-kalman --workers "${WORKERS:-2}"
