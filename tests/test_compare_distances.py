"""The comparison API and example: quick runs, table contents, figure written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import setnmpc as sn
from formulations import HalfPlane, Segment
from solvers.distance import compare_distances, random_ellipsoids

from .scripts import load_script

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "compare_distances.py"


def _dual_distance(centers, shapes, seg_start, seg_end, num=200_000):
    """Ellipsoid-to-segment distance from the separating-direction dual, by dense sampling
    of the direction: max over unit a of min_{y in segment} aᵀy − aᵀc − √(aᵀXa), at least 0.
    The two normals of the segment are added: the dual has a kink there."""
    theta = np.linspace(0.0, 2 * np.pi, num, endpoint=False)
    along = np.subtract(seg_end, seg_start) / np.linalg.norm(np.subtract(seg_end, seg_start))
    normal = np.array([-along[1], along[0]])
    a = np.vstack([np.stack([np.cos(theta), np.sin(theta)], axis=1), normal, -normal])
    seg_low = np.minimum(a @ np.asarray(seg_start, float), a @ np.asarray(seg_end, float))
    out = []
    for c, x in zip(centers, shapes, strict=True):
        spread = np.sqrt(np.clip(np.einsum("ai,ij,aj->a", a, x, a), 0.0, None))
        out.append(max(0.0, float(np.max(seg_low - a @ c - spread))))
    return np.array(out)


def test_compare_table_rows_and_signs():
    centers, shapes = random_ellipsoids(40, np.random.default_rng(1))
    seg = ([-3.0, 3.0], [3.0, 4.0])
    table = compare_distances((centers, shapes), [HalfPlane([0, 1], -5), Segment(*seg)],
                              ("center", "ball", "sampled"), repeats=1)
    rows = {r.method: r for r in table.rows}
    assert set(rows) == {"auto", "center", "ball", "sampled"}
    # the reference, computed here: the half-plane y <= -5 in closed form, the segment
    # from the dual over 200 000 directions
    exact = np.stack([np.maximum(centers[:, 1] + 5.0 - np.sqrt(shapes[:, 1, 1]), 0.0),
                      _dual_distance(centers, shapes, *seg)])
    assert np.allclose(table.exact, exact, rtol=0, atol=1e-8)
    assert rows["auto"].max_abs == 0
    # the centre's distance, computed here: to the half-plane and to the segment
    t = np.clip((centers - seg[0]) @ np.subtract(seg[1], seg[0])
                / np.sum(np.subtract(seg[1], seg[0]) ** 2), 0.0, 1.0)
    foot = np.asarray(seg[0]) + t[:, None] * np.subtract(seg[1], seg[0])
    center = np.stack([np.maximum(centers[:, 1] + 5.0, 0.0),
                       np.linalg.norm(centers - foot, axis=1)])
    assert np.allclose(table.values["center"], center, rtol=0, atol=1e-9)
    # every row's numbers re-derived from the values and the independent reference
    for method, row in rows.items():
        err = np.abs(table.values[method] - exact)
        pos = exact > 0
        assert row.mean_abs == pytest.approx(err.mean(), abs=1e-8)
        assert row.max_abs == pytest.approx(err.max(), abs=1e-8)
        assert row.mean_rel == pytest.approx((err[pos] / exact[pos]).mean(), abs=1e-6)
        assert row.max_rel == pytest.approx((err[pos] / exact[pos]).max(), abs=1e-6)
        # optimistic: above the reference (by the table's 1e-9; ours is good to ~1e-9)
        vals = table.values[method]
        assert np.mean(vals > exact + 1e-8) <= row.optimistic <= np.mean(vals > exact - 1e-8)
    assert rows["ball"].optimistic == 0          # a lower bound is never optimistic
    assert rows["center"].optimistic > 0.5       # the centre ignores the set's extent
    assert rows["center"].max_abs > 0.1
    assert np.all(table.values["ball"] <= exact + 1e-9)
    assert np.all(table.values["sampled"] >= exact - 1e-8)
    assert "| ball |" in table.to_markdown()


def test_compare_accepts_ellipsoid_list_and_rejects_junk():
    ells = [sn.Ellipsoid.ball([0, 0], 1.0), sn.Ellipsoid([0, 2], np.diag([1.0, 0.0]))]
    table = compare_distances(ells, [HalfPlane([0, 1], -3)], ("ball",), repeats=1)
    assert np.allclose(table.exact, [[2.0, 5.0]])
    with pytest.raises(TypeError, match="ellipsoids"):
        compare_distances([1, 2], [HalfPlane([0, 1], 0)])
    with pytest.raises(TypeError, match="walls"):
        compare_distances(ells, ["wall"])


def test_example_runs_quickly(tmp_path, capsys):
    module = load_script(EXAMPLE, "compare_distances_example")
    out, table = tmp_path / "fig.png", tmp_path / "table.md"
    text = module.main(["--n", "20", "--repeats", "1", "--out", str(out),
                        "--table", str(table)])
    assert out.stat().st_size > 0
    assert table.read_text(encoding="utf-8") == text
    assert "| sampled |" in capsys.readouterr().out
