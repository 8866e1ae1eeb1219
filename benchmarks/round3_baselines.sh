#!/usr/bin/env bash
# Round three (issue 31): the baseline frontiers on seeds 50000-50199, 200 runs per point,
# one folder per scenario and baseline family, each resumable (rerun to continue).
# Folders: docs/results/round3-SCENARIO-baselines, -offsets, -walk001, -walk003.
set -euo pipefail
cd "$(dirname "$0")/.."
. benchmarks/_round3_run.sh
run landmark-bias docs/scenarios/sweep-round3-baselines.toml docs/results/round3-landmark-bias-baselines
run landmark-bias docs/scenarios/sweep-round3-offsets.toml docs/results/round3-landmark-bias-offsets
run adversarial docs/scenarios/sweep-round3-baselines.toml docs/results/round3-adversarial-baselines
run docs/scenarios/adversarial-walk001.toml docs/scenarios/sweep-near-constant-ekf.toml docs/results/round3-adversarial-walk001
run paper docs/scenarios/sweep-round3-baselines.toml docs/results/round3-paper-baselines
run switching docs/scenarios/sweep-round3-baselines.toml docs/results/round3-switching-baselines
run docs/scenarios/switching-walk003.toml docs/scenarios/sweep-fresh-tuned-walk.toml docs/results/round3-switching-walk003
run drift docs/scenarios/sweep-round3-baselines.toml docs/results/round3-drift-baselines
run docs/scenarios/drift-walk001.toml docs/scenarios/sweep-near-constant-ekf.toml docs/results/round3-drift-walk001
run lane docs/scenarios/sweep-round3-ekf-margin.toml docs/results/round3-lane-baselines
