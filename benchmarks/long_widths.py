"""Uncertainty along the wall normal as the information fades: set filter vs the EKF.

On 20 open-loop paths of the ``long`` layout (the paper's landmarks, 1,500 steps,
``formulations.scenarios.reference_path``: truth-feedback steering, so every filter
sees the same truth and inputs) this records, at steps 300/600/900/1,500,

* the set-of-densities filter's mean-set half-width along the wall normal and its
  σ along the normal, and the step at which it reported ``EstimateLost``;
* the bias-augmented EKF's σ along the normal and its actual error there.

``python benchmarks/long_widths.py`` writes ``docs/results/long-widths.json``.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np

from formulations.scenarios import paper_scenario
from formulations.scenarios.reference_path import reference_path
from setnmpc import EstimateLostWarning

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINTS = (300, 600, 900, 1500)
NORMAL = np.array([0.0, 1.0, 0.0])


def one_path(seed: int, steps: int = 1500) -> dict[str, object]:
    """Both filters on one path; values at the checkpoints (``None`` once lost)."""
    sc = paper_scenario()
    path = reference_path(sc, steps, seed)
    flt, ekf = sc.set_filter(), sc.bias_ekf()
    out: dict[str, dict[int, float | None]] = {key: {} for key in (
        "set_half_width", "set_sigma", "ekf_sigma", "ekf_abs_error")}
    for k, u in enumerate(path.inputs):
        if flt.lost is None:
            flt.predict([u])
        ekf.predict([u])
        if (k + 1) % sc.measurement_period == 0:
            if flt.lost is None:
                flt.update(path.ranges[k], "ranges")
            ekf.update(path.ranges[k], "ranges")
        if k + 1 in CHECKPOINTS:
            alive = flt.lost is None
            out["set_half_width"][k + 1] = (
                float(np.sqrt(NORMAL @ flt.state.mean_set.shape @ NORMAL)) if alive else None)
            out["set_sigma"][k + 1] = (float(np.sqrt(NORMAL @ flt.state.cov @ NORMAL))
                                       if alive else None)
            out["ekf_sigma"][k + 1] = float(np.sqrt(NORMAL @ ekf.state_cov @ NORMAL))
            out["ekf_abs_error"][k + 1] = float(abs(path.states[k + 1, 1]
                                                    - ekf.state_mean[1]))
    return {"seed": seed, "lost_step": None if flt.lost is None else flt.lost.step,
            **{key: {str(c): v for c, v in vals.items()} for key, vals in out.items()}}


def measure() -> dict[str, object]:
    """``{"summary", "runs"}``: medians over the 20 paths at each checkpoint, and the paths."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", EstimateLostWarning)
        runs = [one_path(seed) for seed in range(100, 120)]
    summary: dict[str, dict[str, float | int | None]] = {}
    for key in ("set_half_width", "set_sigma", "ekf_sigma", "ekf_abs_error"):
        summary[key] = {}
        for c in CHECKPOINTS:
            vals = [r[key][str(c)] for r in runs if r[key][str(c)] is not None]  # type: ignore[index]
            summary[key][str(c)] = float(np.median(vals)) if vals else None
    lost = [r["lost_step"] for r in runs if r["lost_step"] is not None]
    summary["lost"] = {"paths": len(lost), "of": len(runs),
                       "median_step": float(np.median(lost)) if lost else None}  # type: ignore[dict-item]
    return {"summary": summary, "runs": runs}


def main() -> None:
    result = measure()
    out = ROOT / "docs" / "results" / "long-widths.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result["summary"], indent=2))


if __name__ == "__main__":
    main()
