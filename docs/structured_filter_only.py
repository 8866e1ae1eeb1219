"""Filter only on ``landmark-bias``: the structured set filter against the ellipsoidal one.

No planner: the true robot follows the truth-feedback reference path
(:func:`formulations.scenarios.reference_path.reference_path`, seed ``s``), the
landmarks sit off their surveyed positions by constant offsets drawn uniformly in the
disc of radius ``b = 3 cm`` (``numpy.random.default_rng([s, 1])``, as the closed
loop's ``SurveyErrorPlant``), and both filters see the same inputs and the same noisy
ranges to the true landmarks every seventh step:

* ``structured``: the preset's filter, the offsets as ``Constant`` parameters of the
  range measurement (``landmark_model="constant"``);
* ``ellipsoidal``: the offsets as a new bounded range error ``E(0, 3b² I)`` at every
  update (``landmark_model="per-update"``, the filter every earlier campaign used).

Per run: the step the estimate is lost (``-1``: never), the mean set's heading and
cross-track half-widths at steps 100, 200 and 300, and the fraction of steps with the
true position inside the filter's ``3σ`` confidence set (the closed loop's
containment metric). ``--long`` adds three 10,000-step runs of the structured filter
on the paper's map (100 m past its landmarks) and three 3,000-step runs on the
long-mapped map (landmarks every 3 m along the 30 m walked).

Run: ``python docs/structured_filter_only.py [--seeds 50] [--long]``; writes
``docs/results/structured-filter-only.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import numpy as np

from formulations.scenarios import paper_scenario
from formulations.scenarios.reference_path import reference_path

OUT = Path(__file__).parent / "results" / "structured-filter-only.json"
REPORT_STEPS = (100, 200, 300)
OFFSET_BOUND = 0.03


def _offsets(seed: int, count: int, bound: float) -> np.ndarray:
    """The constant landmark offsets of seed ``seed``: uniform in the disc of radius ``bound``."""
    rng = np.random.default_rng([seed, 1])
    radius = bound * np.sqrt(rng.uniform(0.0, 1.0, count))
    angle = rng.uniform(0.0, 2.0 * np.pi, count)
    return radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])


def heading_parts(filt) -> dict[str, float]:
    """Where the structured set's heading half-width comes from (the support along
    ``e_θ`` is the sum ``Σ_i |G_θi| + Σ_j ‖L_j[θ]‖`` of its parts, exactly).

    ``constant offsets``: the terms of the landmark offsets (never folded, the first
    ones); ``step terms``: every other term (the window of per-step terms and the
    folded one); ``box generators``: the generator columns (remainder boxes).
    """
    mean_set = filt.augmented_state.mean_set
    keep = len(filt.layout.constants)
    norms = [float(np.linalg.norm(t[2])) for t in mean_set._terms]
    return {"constant offsets": float(np.degrees(sum(norms[:keep]))),
            "step terms": float(np.degrees(sum(norms[keep:]))),
            "box generators": float(np.degrees(np.abs(mean_set._generators[2]).sum()))}


#: The long-mapped map: landmarks every 3 m along 30 m of wall (3,000 steps of path).
MAPPED = tuple((3.0 * i, 1.0) for i in range(11))


def run(model_name: str, seed: int, steps: int, landmarks: tuple | None = None) -> dict:
    """One filter on one reference path; the record described in the module notes."""
    extra = {} if landmarks is None else {"landmarks": landmarks}
    sc = paper_scenario(landmark_offset_bound=OFFSET_BOUND, landmark_model=model_name, **extra)
    path = reference_path(sc, steps, seed)
    marks = sc.landmarks + _offsets(seed, len(sc.landmarks), OFFSET_BOUND)
    noise = np.random.default_rng([seed, 2])
    filt = sc.set_filter()
    lost, inside, widths = -1, [], {}
    period = sc.parameters.measurement_period
    for k in range(steps):
        filt.predict([path.inputs[k]])
        x = path.states[k + 1]
        if (k + 1) % period == 0:
            z = np.linalg.norm(x[:2] - marks, axis=1)
            filt.update(z + noise.multivariate_normal(np.zeros(len(z)),
                                                      sc.measurement_noise_cov), "ranges")
        if filt.lost is not None:
            lost = k + 1
            break
        est = filt.state
        inside.append(bool(est.confidence_set(3.0).project([0, 1]).contains(x[:2], tol=1e-9)))
        if k + 1 in REPORT_STEPS or (k + 1) % 1000 == 0 or k + 1 == steps:
            half = est.mean_set.half_widths() if est.is_structured else \
                np.sqrt(np.diagonal(est.mean_set.shape))
            widths[str(k + 1)] = {"heading_deg": float(np.degrees(half[2])),
                                  "y_cm": float(100 * half[1])}
            if est.is_structured:
                widths[str(k + 1)]["heading_parts_deg"] = heading_parts(filt)
    return {"seed": seed, "steps": steps, "lost_step": lost, "widths": widths,
            "containment": float(np.mean(inside)) if inside else 0.0}


def summary(runs: list[dict]) -> dict:
    """Counts and medians over runs of one filter."""
    out: dict = {"runs": len(runs), "lost": sum(r["lost_step"] >= 0 for r in runs),
                 "min_containment": min(r["containment"] for r in runs),
                 "mean_containment": float(np.mean([r["containment"] for r in runs]))}
    lost = [r["lost_step"] for r in runs if r["lost_step"] >= 0]
    out["lost_steps"] = [min(lost), max(lost)] if lost else None
    for step in map(str, REPORT_STEPS):
        vals = [r["widths"][step]["heading_deg"] for r in runs if step in r["widths"]]
        out[f"heading_deg_{step}"] = ({"median": float(np.median(vals)), "max": max(vals),
                                       "runs": len(vals)} if vals else None)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--long", action="store_true", help="three 10,000-step runs")
    args = parser.parse_args()
    record: dict = {"command": "python docs/structured_filter_only.py --seeds "
                               f"{args.seeds}{' --long' if args.long else ''}",
                    "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"],
                                             capture_output=True, text=True).stdout.strip(),
                    "offset_bound": OFFSET_BOUND, "filters": {}}
    for name, model_name in (("structured", "constant"), ("ellipsoidal", "per-update")):
        runs = [run(model_name, seed, 300) for seed in range(args.seeds)]
        record["filters"][name] = {"summary": summary(runs), "runs": runs}
        print(name, json.dumps(record["filters"][name]["summary"]))
    if args.long:
        # 10,000 steps on the paper's map walk 100 m past its three landmarks (the
        # information fades, as on `long`); 3,000 steps on the long-mapped map stay
        # among landmarks (22 constant offset parameters)
        for key, steps, marks in (("long", 10_000, None), ("long-mapped", 3_000, MAPPED)):
            runs = [run("constant", seed, steps, marks) for seed in range(3)]
            record[key] = {"runs": runs, "lost": sum(r["lost_step"] >= 0 for r in runs),
                           "lost_steps": [r["lost_step"] for r in runs],
                           "min_containment": min(r["containment"] for r in runs)}
            print(key, json.dumps({k: v for k, v in record[key].items() if k != "runs"}))
    OUT.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
