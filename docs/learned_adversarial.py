"""Filter only on ``adversarial`` with the steering bias learned (issue 30).

The preset's steering bias is ``−d_max`` at every step, declared ``Constant`` (the
structured filter carries it at ``Box(0, d_max)``). Per seed ``s``: the start drawn
from the initial set, the truth-feedback steering law of
``formulations.scenarios.reference_path`` (nearest input to
``−clip(8 (y − 0.1) + φ, ±0.07)``), process and range noise (``default_rng(s)``),
ranges every seventh step; two filters on the same data, both with the preset's
combined gain and validity limit:

* ``carried``: ``Constant(Box(0, d_max))`` (the preset's filter);
* ``learned``: ``Constant(Box(0, d_max), learn=True)``, ``learning_confidence`` 0.999
  over the run.

Per run: y and heading half-widths of the mean set at steps 100 and 300, the learned
bias set's half-width over ``d_max``, whether the true bias stayed inside it at every
step, the position containment in mean set ⊕ 3σ, and the lost step.

Run: ``python docs/learned_adversarial.py [--seeds 20]``; writes
``docs/results/learned-adversarial.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import numpy as np

from formulations.scenarios import paper_scenario
from setnmpc import Box, Constant, StructuredSetFilter

OUT = Path(__file__).parent / "results" / "learned-adversarial.json"
STEPS = 300


def make_filter(sc, learn: bool) -> StructuredSetFilter:
    """The preset's structured filter with the bias ``Constant(..., learn=learn)``."""
    par = sc.parameters
    limit = par.heading_validity_deg
    return StructuredSetFilter(
        sc.model, sc.initial_set, sc.noise_cov,
        Constant(Box([0.0], [par.bias_bound]), learn=learn),
        {sc.sensor_name: sc.measurement_noise_cov},
        validity_limits=None if limit is None else {sc.heading_index: np.radians(limit)})


def run(seed: int) -> dict:
    """Both filters on one truth run; the record of the module notes."""
    sc = paper_scenario(bias_profile="toward-wall", bias_model="constant")
    par = sc.parameters
    rng = np.random.default_rng(seed)
    x = sc.initial_set.sample(1, rng)[0]
    bias = -par.bias_bound
    filters = {"carried": make_filter(sc, False), "learned": make_filter(sc, True)}
    inside = dict.fromkeys(filters, 0)
    out: dict = {"seed": seed, "filters": {k: {"widths": {}} for k in filters}}
    bias_inside = True
    for k in range(STEPS):
        wanted = -float(np.clip(8.0 * (x[1] - 0.1) + x[2], -0.07, 0.07))
        u = float(sc.inputs[np.argmin(np.abs(sc.inputs - wanted))])
        x = sc.model.step(x, [u], rng.multivariate_normal(np.zeros(sc.model.nw),
                                                          sc.noise_cov), [bias])
        z = sc.model.measure(x, "ranges") + rng.multivariate_normal(
            np.zeros(len(sc.landmarks)), sc.measurement_noise_cov)
        for name, filt in filters.items():
            filt.predict([u])
            if (k + 1) % par.measurement_period == 0:
                filt.update(z, "ranges")
            est = filt.state
            inside[name] += bool(est.confidence_set(3.0).project([0, 1]).contains(
                x[:2], tol=1e-9))
            if k + 1 in (100, STEPS):
                half = filt.half_widths()
                out["filters"][name]["widths"][str(k + 1)] = {
                    "y_cm": float(100 * half[1]), "heading_deg": float(np.degrees(half[2]))}
        bias_inside = bias_inside and bool(
            filters["learned"].constant_set(0).contains([bias], tol=1e-12))
    for name, filt in filters.items():
        out["filters"][name]["containment"] = inside[name] / STEPS
        out["filters"][name]["lost_step"] = -1 if filt.lost is None else filt.lost.step
    out["bias_set_over_bound"] = float(
        filters["learned"].constant_set(0).half_widths()[0] / par.bias_bound)
    out["bias_inside_every_step"] = bias_inside
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    runs = [run(seed) for seed in range(args.seeds)]
    summary: dict = {}
    for name in ("carried", "learned"):
        for step in ("100", str(STEPS)):
            for key in ("y_cm", "heading_deg"):
                vals = [r["filters"][name]["widths"][step][key] for r in runs]
                summary[f"{name}_{key}_{step}_median"] = float(np.median(vals))
        summary[f"{name}_min_containment"] = min(r["filters"][name]["containment"]
                                                 for r in runs)
        summary[f"{name}_lost"] = sum(r["filters"][name]["lost_step"] >= 0 for r in runs)
    summary["bias_set_over_bound_median"] = float(np.median(
        [r["bias_set_over_bound"] for r in runs]))
    summary["bias_inside_every_step"] = sum(r["bias_inside_every_step"] for r in runs)
    record = {"command": f"python docs/learned_adversarial.py --seeds {args.seeds}",
              "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"],
                                       capture_output=True, text=True).stdout.strip(),
              "summary": summary, "runs": runs}
    OUT.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
