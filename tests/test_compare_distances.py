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


def test_compare_table_rows_and_signs():
    batch = random_ellipsoids(40, np.random.default_rng(1))
    table = compare_distances(batch, [HalfPlane([0, 1], -5), Segment([-3, 3], [3, 4])],
                              ("center", "ball", "sampled"), repeats=1)
    rows = {r.method: r for r in table.rows}
    assert set(rows) == {"auto", "center", "ball", "sampled"}
    assert rows["auto"].max_abs == 0
    assert rows["ball"].optimistic == 0          # a lower bound is never optimistic
    assert rows["center"].optimistic > 0.5       # the centre ignores the set's extent
    assert np.all(table.values["sampled"] >= table.exact - 1e-9)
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
