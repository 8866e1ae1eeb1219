"""The closed-loop figures: both files written, one panel per controller, ellipses, crashes."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from formulations.scenarios import paper_scenario
from solvers.experiments import ClosedLoopSettings, plot_closed_loop, simulate
from solvers.experiments._plots import is_set_valued

STEPS = 15


@pytest.fixture(scope="module")
def logs():
    sc = paper_scenario()
    cfg = ClosedLoopSettings(steps=STEPS)
    runs = {name: simulate(sc, name, seed=2, settings=cfg) for name in ("sets-of-densities", "ekf")}
    # 1 cm from the wall, heading 57° into it: no steering can turn away in time.
    near = paper_scenario(start=(0.0, 0.01, -1.0), initial_sigma_position=0.001,
                          initial_bound_position=0.001)
    runs["ekf-margin"] = simulate(near, "ekf-margin", seed=2, settings=cfg)
    return runs


def _plot(logs, out):
    """``plot_closed_loop``'s paths and the Figures it saved, in order."""
    saved = []
    original = Figure.savefig

    def record(self, *args, **kwargs):
        saved.append(self)
        return original(self, *args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Figure, "savefig", record)
        paths = plot_closed_loop(logs, paper_scenario(), out)
    return paths, saved


@pytest.fixture(scope="module")
def plotted(logs, tmp_path_factory):
    return _plot(logs, tmp_path_factory.mktemp("plots") / "new")


def _lines(ax, style):
    return [ln for ln in ax.get_lines() if ln.get_linestyle() == style]


def test_writes_both_figures(logs, plotted):
    assert logs["ekf-margin"].crashed and not logs["ekf"].crashed
    paths, figures = plotted
    assert [p.name for p in paths] == ["trajectories.png", "distance_bias.png"]
    for p in paths:
        assert p.exists() and p.stat().st_size > 20_000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(figures) == 2


def test_trajectory_panels_show_truth_ellipses_and_crash(logs, plotted):
    axes = plotted[1][0].axes
    assert len(axes) == len(logs)
    for ax, (name, log) in zip(axes, logs.items(), strict=True):
        assert ax.get_title(loc="left").startswith(name)
        truth = np.asarray(log.true_states)
        # The first line is the true trajectory, y drawn in centimetres.
        x, y = ax.get_lines()[0].get_data()
        assert np.allclose(x, truth[:, 0]) and np.allclose(y, 100 * truth[:, 1])
        # One predicted (dashed) and one updated (solid) ellipse per measurement.
        measured = [k for k in log.measured_steps if k < len(log.centers)]
        assert len(_lines(ax, "--")) == len(measured)
        assert len(_lines(ax, "-")) == 1 + len(measured)
        crash = [ln for ln in ax.get_lines() if ln.get_marker() == "X"]
        assert len(crash) == int(log.crashed)
        assert ax.get_ylim()[0] < 0 < ax.get_ylim()[1]
    assert "mean sets" in axes[0].get_title(loc="left")
    assert "covariance" in axes[1].get_title(loc="left")
    assert is_set_valued(logs["sets-of-densities"]) and not is_set_valued(logs["ekf"])


def test_updated_ellipse_is_the_logged_estimate(logs, plotted):
    log = logs["sets-of-densities"]
    k = log.measured_steps[0]
    ax = plotted[1][0].axes[0]
    x, y = _lines(ax, "-")[1].get_data()
    # The drawn curve lies on the boundary of the logged mean set at step k (y in cm).
    pts = np.column_stack([x, y / 100.0])
    shape = log.shapes[k][:2, :2]
    gap = pts - log.centers[k][:2]
    quad = np.einsum("ki,ij,kj->k", gap, np.linalg.pinv(shape), gap)
    assert np.allclose(quad, 1.0, atol=1e-6)


def test_distance_and_bias_panels(logs, plotted):
    dist_ax, bias_ax = plotted[1][1].axes
    for name, log in logs.items():
        (line,) = [ln for ln in dist_ax.get_lines() if ln.get_label() == name]
        assert np.allclose(line.get_ydata(), 100 * np.asarray(log.true_distances))
    safety = [ln for ln in dist_ax.get_lines() if ln.get_label().startswith("safety")]
    assert np.allclose(safety[0].get_ydata(), 5.0)
    labels = [ln.get_label() for ln in bias_ax.get_lines()]
    assert "true systematic error" in labels
    assert "sets-of-densities: bias bound" in labels
    assert "ekf: EKF d̂ ± 3σ" in labels
    (bound,) = [ln for ln in bias_ax.get_lines() if ln.get_label().endswith("bias bound")]
    assert np.allclose(bound.get_ydata(), 0.2)


def test_single_controller_gets_one_panel(logs, tmp_path):
    _, figures = _plot({"ekf": logs["ekf"]}, tmp_path)
    assert len(figures[0].axes) == 1 and len(figures[1].axes) == 2


def test_bad_input(logs, tmp_path):
    with pytest.raises(ValueError, match="non-empty"):
        plot_closed_loop({}, paper_scenario(), tmp_path)
    with pytest.raises(TypeError, match="ClosedLoopLog"):
        plot_closed_loop({"ekf": object()}, paper_scenario(), tmp_path)
