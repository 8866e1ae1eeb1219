"""Every registered scenario runs as the main job, figures included.

The README's first command is ``setnmpc run``; a user then tries ``--scenario NAME``
for the presets it lists. Each must print its table and draw both figures (a
structured-set log once crashed the trajectory figure), and ``compare`` must run a
two-run campaign of it.
"""

import csv
import json

import numpy as np
import pytest

from setnmpc import Ellipsotope
from solvers.experiments import scenario_names
from solvers.experiments.cli import main

_PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("name", scenario_names())
def test_run_draws_both_figures(name, tmp_path, capsys):
    out = tmp_path / "figures"
    assert main(["run", "--scenario", name, "--steps", "25", "--seed", "1",
                 "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    table = [line for line in stdout.splitlines() if line.startswith("| ")]
    assert len(table) >= 3, stdout
    for figure in ("trajectories.png", "distance_bias.png"):
        path = out / figure
        assert path.read_bytes()[:8] == _PNG and path.stat().st_size > 10_000
        assert str(path) in stdout


@pytest.mark.parametrize("name", ["adversarial", "lane"])
def test_compare_runs_two(name, tmp_path, capsys):
    out = tmp_path / "campaign"
    assert main(["compare", "--scenario", name, "--runs", "2", "--steps", "8",
                 "--workers", "1", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    with (out / "runs.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 2 * len(summary["controllers"])
    assert (out / "min_distance.png").read_bytes()[:8] == _PNG
    capsys.readouterr()


def test_structured_log_keeps_its_exact_mean_sets(tmp_path):
    """The figures draw the structured filter's exact sets, also after save/load."""
    from solvers.experiments import ClosedLoopLog, ClosedLoopSettings, simulate

    log = simulate("adversarial", "sets-of-densities", 2, ClosedLoopSettings(steps=15))
    sets = log.updated_after_measurement
    assert len(sets) == len(log.predicted_before_update) == len(log.measured_steps) > 0
    assert all(isinstance(s.mean_set, Ellipsotope) for s in sets)
    back = ClosedLoopLog.load(log.save(tmp_path / "log.npz"))
    directions = np.random.default_rng(0).standard_normal((50, sets[0].dim))
    for before, after in zip(sets + log.predicted_before_update,
                             back.updated_after_measurement + back.predicted_before_update,
                             strict=True):
        assert isinstance(after.mean_set, Ellipsotope)
        # the same set: every support value agrees (an ellipsoid bound would be larger)
        np.testing.assert_allclose(after.mean_set.support(directions),
                                   before.mean_set.support(directions), rtol=1e-13, atol=0)
        np.testing.assert_array_equal(after.cov, before.cov)
