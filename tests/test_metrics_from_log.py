"""Run metrics recounted by hand from a saved and loaded log: violation steps, deep
violation steps (``d < s − κσ``) and the crash step, on a run that crashes.

The counts are made here from the logged true states and the logged covariances
(the paper's wall is ``y ≤ 0``, so a true position's distance is ``max(0, y)`` and the
estimate's σ along the normal is ``√C_yy``), not from the metric code.
"""

from __future__ import annotations

import numpy as np
import pytest

import setnmpc as sn
from formulations.scenarios import paper_scenario
from solvers.experiments import ClosedLoopLog, ClosedLoopSettings, run_metrics, simulate

SC = paper_scenario()


class IntoTheWall:
    """Steers at the smallest input every step, with a set-of-densities filter as its
    estimate (predicted with the applied input, updated with every measurement)."""

    name = "into-the-wall"

    def reset(self, seed: int) -> None:
        self.u = np.array([SC.inputs[0]])
        self.filter = sn.SetOfDensitiesFilter(SC.model, SC.initial_set, SC.noise_cov,
                                              SC.bias_set,
                                              {"ranges": SC.measurement_noise_cov})

    @property
    def estimate(self) -> sn.GaussianSet:
        return self.filter.state

    def act(self, step: int, measurements: dict) -> np.ndarray:
        return self.u.copy()

    def observe(self, step: int, measurements: dict) -> None:
        self.filter.predict(self.u)
        for name, z in measurements.items():
            self.filter.update(z, name)


@pytest.fixture(scope="module")
def crashed_log(tmp_path_factory):
    log = simulate(SC, lambda scenario, settings: IntoTheWall(), seed=2,
                   settings=ClosedLoopSettings(steps=60))
    path = log.save(tmp_path_factory.mktemp("log") / "run")
    return ClosedLoopLog.load(path)


def test_the_run_crashes_and_stops_there(crashed_log):
    log = crashed_log
    y = np.array(log.true_states)[:, 1]
    hits = np.flatnonzero(y[1:] <= 0.0) + 1
    assert log.crashed and hits.size == 1          # the run stopped at its first contact
    assert hits[0] == len(log.inputs) == len(log.true_states) - 1 < 60
    np.testing.assert_allclose(log.true_distances, np.maximum(y, 0.0), rtol=0, atol=1e-9)


@pytest.mark.parametrize("deep_kappa", [3.0, 1.5])
def test_metrics_recounted_from_the_loaded_log(crashed_log, deep_kappa):
    log = crashed_log
    s = log.safety_distance
    assert s == SC.safety_distance
    states, covs = np.array(log.true_states), np.array(log.covs)
    d = np.maximum(states[1:, 1], 0.0)             # after the start, k = 1..K
    sigma = np.sqrt(covs[1:, 1, 1])
    below = d < s
    deep = d < s - deep_kappa * sigma
    crash_step = int(np.flatnonzero(d <= 0.0)[0]) + 1
    # the default κ (3) is what log.metrics() and campaigns use
    m = log.metrics() if deep_kappa == 3.0 else run_metrics(log, deep_kappa=deep_kappa)
    # the run is one that tells the definitions apart: some violations are not deep,
    # some deep ones are not twice as deep, and the crash is not at the first violation
    assert 0 < deep.sum() < below.sum()
    assert np.sum(d < s - 2 * deep_kappa * sigma) < deep.sum()
    assert crash_step > np.flatnonzero(below)[0] + 1
    assert (m["violation"], m["violation_steps"]) == (True, int(below.sum()))
    assert (m["deep_violation"], m["deep_violation_steps"]) == (True, int(deep.sum()))
    assert (m["crash"], m["crash_step"]) == (True, crash_step)
    assert m["steps"] == crash_step
    assert m["min_distance"] == 0.0 and m["mean_distance"] == pytest.approx(d.mean(), abs=1e-12)
