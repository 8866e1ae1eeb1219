"""to_pandas of closed-loop logs and campaign results, checked against the raw data."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import pandas  # noqa: F401  (the test extra installs it: a missing pandas fails, never skips)
import pytest

from setnmpc import MissingDependencyError
from solvers.experiments import CampaignResult, ClosedLoopSettings, simulate

CAMPAIGN = Path(__file__).resolve().parent.parent / "docs" / "results" / "campaign-corridor"


def test_campaign_frame_matches_runs_csv():
    frame = CampaignResult.load(CAMPAIGN).to_pandas()
    with (CAMPAIGN / "runs.csv").open(newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert len(frame) == len(rows) and frame.index.names == ["seed", "controller"]
    for row in rows[:12]:
        got = frame.loc[(int(row["seed"]), row["controller"])]
        assert got["min_distance"] == pytest.approx(float(row["min_distance [m]"]), rel=1e-12)
        assert got["violation_steps"] == int(row["violation_steps"])
        assert bool(got["crash"]) == (row["crash"] == "True")
    assert frame.attrs["scenario"] == "corridor"


@pytest.fixture(scope="module")
def log():
    return simulate("lane", "ekf", seed=3, settings=ClosedLoopSettings(steps=6))


def test_log_frame_matches_the_log(log):
    frame = log.to_pandas()
    steps = len(log.inputs)
    assert len(frame) == steps + 1 and frame.index.name == "k"
    np.testing.assert_array_equal(frame[["state_0", "state_1", "state_2"]].to_numpy(),
                                  np.asarray(log.true_states))
    np.testing.assert_allclose(frame["sigma_1"].to_numpy(),
                               [np.sqrt(c[1, 1]) for c in log.covs])
    np.testing.assert_array_equal(frame["input_0"].to_numpy()[:steps],
                                  np.ravel(log.inputs))
    assert np.isnan(frame["input_0"].iloc[-1])                # no input at the last time
    np.testing.assert_array_equal(frame["true_distance"].to_numpy(), log.true_distances)
    assert frame["measured"].to_numpy()[1:].all()              # the lane sensor: every step
    assert frame.attrs["controller"] == "ekf" and frame.attrs["seed"] == 3


def test_missing_pandas_names_the_extra(log, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    for call in (log.to_pandas, CampaignResult.load(CAMPAIGN).to_pandas):
        with pytest.raises(MissingDependencyError, match=r"setnmpc\[pandas\]") as info:
            call()
        assert info.value.package == "pandas"
