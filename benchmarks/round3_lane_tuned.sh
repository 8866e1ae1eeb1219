#!/usr/bin/env bash
# Round three (issue 31), lane: the near-constant-offset EKF (ekf-margin with
# sigma_b = 0.01 d_max, docs/scenarios/lane-walk001.toml) along its margin on seeds
# 50000-50199, 200 runs per point (docs/results/round3-lane-walk001; resumable).
set -euo pipefail
cd "$(dirname "$0")/.."
setnmpc frontier --scenario docs/scenarios/lane-walk001.toml \
    --sweep docs/scenarios/sweep-round3-ekf-margin.toml --runs 200 --seed 50000 \
    --out docs/results/round3-lane-walk001 --workers "${WORKERS:-2}"
