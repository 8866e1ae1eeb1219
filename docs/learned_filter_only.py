"""Filter only on ``landmark-bias`` with the landmark offsets learned (issue 30).

The set-up of ``docs/structured_filter_only.py`` (truth-feedback reference path of
seed ``s``, constant landmark offsets uniform in the disc of radius ``b = 3 cm``,
ranges every seventh step), with four filters on the same data:

* ``learned``: the preset's structured filter (combined gain) with the offsets
  declared ``Constant(disc, learn=True)`` (the two-stage estimator needs
  white innovations for the Kalman gain; with the preset's combined gain
  ``setnmpc.learning`` tracks their correlation), ``learning_confidence`` 0.999 over
  the run;
* ``learned-kalman``: the same with the Kalman gain;
* ``carried``: the same filter with ``learn=False`` (the offsets carried at their bound);
* ``preset``: the preset's filter as committed (combined gain, carried);
* ``known``: the offsets known (bound 1 mm), the floor.

Per run: the step the estimate is lost (``-1``: never), y and heading half-widths of
the mean set at steps 100, 200, 300, the fraction of steps with the true position
inside mean set ⊕ 3σ (containment) and, for ``learned``, the learned offsets' set
against the batch least-squares oracle (``oracle_ratio``: the learned set's support
over the oracle's ``χ √(uᵀ M_oracle⁻¹ u)`` along the oracle's observable
eigenvectors, worst direction; the oracle is the information of the stacked
linearized range equations about the offsets, see :func:`oracle_ratio`) and
whether the true offsets lie in the learned set at every step, the eigenvalues of
``M`` at step 300 and ``ideal_y_cm``: the y half-width if all directions of ``M`` but
the ``k`` weakest (``k = 0, 1, 2``) were known exactly — the floor of any sound set
that keeps the prior along the directions the ranges cannot see. (Only ``learned``
and ``preset`` were run for the committed file: ``--kinds learned,preset``.)

Run: ``python docs/learned_filter_only.py [--seeds 50]``; writes
``docs/results/learned-filter-only.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import numpy as np

from formulations.scenarios import paper_scenario
from formulations.scenarios.reference_path import reference_path
from formulations.scenarios.walking_robot import walking_robot_model
from setnmpc import Constant, Ellipsoid, Ellipsotope, StructuredSetFilter
from setnmpc.learning import _substitute, confidence_radius, theta_columns

OUT = Path(__file__).parent / "results" / "learned-filter-only.json"
REPORT_STEPS = (100, 200, 300)
OFFSET_BOUND = 0.03
CONFIDENCE = 0.999


def offsets(seed: int, count: int, bound: float) -> np.ndarray:
    """The constant landmark offsets of seed ``seed`` (as ``docs/structured_filter_only.py``)."""
    rng = np.random.default_rng([seed, 1])
    radius = bound * np.sqrt(rng.uniform(0.0, 1.0, count))
    angle = rng.uniform(0.0, 2.0 * np.pi, count)
    return radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])


def make_filter(sc, kind: str) -> StructuredSetFilter:
    """One of the module's filters on scenario ``sc``."""
    if kind == "preset":
        return sc.set_filter()
    par = sc.parameters
    model = walking_robot_model(par.step_size, sc.landmarks, par.symbolic,
                                landmark_parameters=True)
    b = 0.001 if kind == "known" else par.landmark_offset_bound
    disc = Ellipsoid(np.zeros(2), b * b * np.eye(2))
    learn = kind.startswith("learned")
    limit = par.heading_validity_deg
    return StructuredSetFilter(
        model, sc.initial_set, sc.noise_cov, sc.error_models(),
        {sc.sensor_name: sc.measurement_noise_cov},
        parameters=[Constant(disc, learn=learn) for _ in range(len(sc.landmarks))],
        gain="kalman" if kind.endswith("kalman") else "combined",
        learning_confidence=CONFIDENCE,
        validity_limits=None if limit is None else {sc.heading_index: np.radians(limit)})


def run(kind: str, seed: int, steps: int = 300) -> dict:
    """One filter on one reference path; the record of the module notes."""
    sc = paper_scenario(landmark_offset_bound=OFFSET_BOUND, landmark_model="constant")
    path = reference_path(sc, steps, seed)
    true_off = offsets(seed, len(sc.landmarks), OFFSET_BOUND)
    marks = sc.landmarks + true_off
    noise = np.random.default_rng([seed, 2])
    filt = make_filter(sc, kind)
    learn = kind.startswith("learned")
    lost, inside, widths, p_in = -1, [], {}, []
    period = sc.parameters.measurement_period
    jac_rows = []
    for k in range(steps):
        filt.predict([path.inputs[k]])
        x = path.states[k + 1]
        if (k + 1) % period == 0:
            diff = x[:2] - marks
            z = np.linalg.norm(diff, axis=1)
            jac_rows.append(-diff / z[:, None])
            filt.update(z + noise.multivariate_normal(np.zeros(len(z)),
                                                      sc.measurement_noise_cov), "ranges")
        if filt.lost is not None:
            lost = k + 1
            break
        est = filt.state
        inside.append(bool(est.confidence_set(3.0).project([0, 1]).contains(x[:2], tol=1e-9)))
        if learn:
            p_in.append(all(bool(filt.constant_set(i).contains(true_off[i], tol=1e-9))
                            for i in range(len(sc.landmarks))))
        if k + 1 in REPORT_STEPS:
            half = est.mean_set.half_widths()
            widths[str(k + 1)] = {"heading_deg": float(np.degrees(half[2])),
                                  "y_cm": float(100 * half[1])}
    out = {"seed": seed, "lost_step": lost, "widths": widths,
           "containment": float(np.mean(inside)) if inside else 0.0}
    if learn:
        out["offsets_inside_every_step"] = bool(all(p_in))
        out["oracle_ratio"] = oracle_ratio(filt, jac_rows, sc.measurement_noise_cov)
        out["information_eigenvalues"] = np.linalg.eigvalsh(filt.information()).tolist()
        out["ideal_y_cm"] = {str(k): ideal_y_cm(filt, k) for k in (0, 1, 2)}
    return out


def oracle_ratio(filt: StructuredSetFilter, jac_rows: list[np.ndarray],
                 r_cov: np.ndarray) -> float:
    """Worst ratio of the learned offsets' support to the oracle's (module notes).

    The oracle: the offsets' information from the stacked range equations at the
    true positions, ``F_k = ∂z_k/∂o`` (block row per landmark), whitened by the
    range noise and the filter's position covariance projected on each range, solved
    by ``numpy.linalg.lstsq``: ``M_oracle = Fᵀ F`` of the whitened stack, its
    eigenvectors ``u`` with ``χ / √λ`` below the prior's support.
    """
    n_l = jac_rows[0].shape[0]
    cov_xy = filt.state.cov[:2, :2]
    blocks = []
    for rows in jac_rows:
        f = np.zeros((n_l, 2 * n_l))
        for i in range(n_l):
            f[i, 2 * i:2 * i + 2] = rows[i]
        sig = r_cov + rows @ cov_xy @ rows.T
        w = np.linalg.cholesky(np.linalg.inv(sig))
        blocks.append(w.T @ f)
    stack = np.vstack(blocks)
    # M_oracle from the least-squares solution's covariance: (Fᵀ F)⁻¹ = pinv via lstsq
    ident = np.eye(stack.shape[0])
    sol = np.linalg.lstsq(stack, ident, rcond=None)[0]    # F⁺, shape (2 n_l, rows)
    cov = sol @ sol.T
    lam, vec = np.linalg.eigh(cov)
    chi = confidence_radius(CONFIDENCE, "run", len(jac_rows), 2 * n_l)
    sets = filt.augmented_state.mean_set
    rows_p = np.concatenate([b.rows for b in filt.layout.constants])
    p_set = sets._project(rows_p)
    ratios = []
    for lv, u in zip(lam, vec.T, strict=True):
        oracle = chi * np.sqrt(lv)
        prior = OFFSET_BOUND * sum(np.linalg.norm(u[2 * i:2 * i + 2]) for i in range(n_l))
        if oracle < prior:
            ratios.append(float((p_set.support(u) - u @ p_set.center) / oracle))
    return max(ratios) if ratios else float("nan")


def ideal_y_cm(filt: StructuredSetFilter, unlearned: int) -> float:
    """y half-width [cm] if every direction of ``M`` but the ``unlearned`` weakest were
    known exactly (no noise, no image of the bounded errors): the floor of any sound
    learned set that keeps the prior on those directions (``setnmpc.learning``'s
    substitution with ``Q = 0`` and the accumulator rows of the other terms zeroed)."""
    s = filt._state
    ms, lay = s.mean_set, s.learned
    size, r = lay.start, lay.dim
    theta = theta_columns(ms, lay)
    lam, vec = np.linalg.eigh(0.5 * (theta[size:] + theta[size:].T))
    keep = set(lay.terms)
    clean = Ellipsotope._new(ms.center, np.vstack([ms.generators[:size],
                                                   np.zeros((r, ms.generators.shape[1]))]),
                             [t if j in keep else np.vstack([t[:size], np.zeros((r, t.shape[1]))])
                              for j, t in enumerate(ms.terms)])
    chosen = np.zeros(r, dtype=bool)
    chosen[unlearned:] = True
    if not np.any(chosen):
        return float(100 * clean._project(np.arange(size)).half_widths()[1])
    gens = np.ones(ms.generators.shape[1], dtype=bool)
    gens[lay.generators] = False
    view = _substitute(clean, lay, theta_columns(clean, lay), vec, lam, chosen,
                       np.zeros((r, r)), gens, 0.0)
    return float(100 * view.half_widths()[1])


def summary(runs: list[dict]) -> dict:
    """Counts and medians over runs of one filter."""
    out: dict = {"runs": len(runs), "lost": sum(r["lost_step"] >= 0 for r in runs),
                 "min_containment": min(r["containment"] for r in runs),
                 "mean_containment": float(np.mean([r["containment"] for r in runs]))}
    for step in map(str, REPORT_STEPS):
        for key in ("y_cm", "heading_deg"):
            vals = [r["widths"][step][key] for r in runs if step in r["widths"]]
            out[f"{key}_{step}"] = ({"median": float(np.median(vals)), "max": max(vals),
                                     "runs": len(vals)} if vals else None)
    if "oracle_ratio" in runs[0]:
        ratios = [r["oracle_ratio"] for r in runs]
        out["oracle_ratio"] = {"median": float(np.nanmedian(ratios)),
                               "max": float(np.nanmax(ratios))}
        out["offsets_inside_every_step"] = sum(r["offsets_inside_every_step"] for r in runs)
        out["ideal_y_cm_median"] = {k: float(np.median([r["ideal_y_cm"][k] for r in runs]))
                                    for k in ("0", "1", "2")}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--kinds", default="learned,preset")
    args = parser.parse_args()
    record: dict = {"command": f"python docs/learned_filter_only.py --seeds {args.seeds} "
                               f"--kinds {args.kinds}",
                    "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"],
                                             capture_output=True, text=True).stdout.strip(),
                    "offset_bound": OFFSET_BOUND, "confidence": CONFIDENCE, "filters": {}}
    for kind in args.kinds.split(","):
        runs = [run(kind, seed) for seed in range(args.seeds)]
        record["filters"][kind] = {"summary": summary(runs), "runs": runs}
        print(kind, json.dumps(record["filters"][kind]["summary"]), flush=True)
        OUT.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
