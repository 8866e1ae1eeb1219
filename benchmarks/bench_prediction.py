"""Time per set: one predict_batch over B = 625 sets versus a Python loop of predict().

Run: python benchmarks/bench_prediction.py — prints the timings and writes
benchmarks/results/prediction.json.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import setnmpc as sn
import setnmpc.model as model_mod
from formulations.scenarios import paper_scenario

BATCH = 625
REPEATS = 5


def best_time(fun) -> float:
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        fun()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    sc = paper_scenario()
    rng = np.random.default_rng(0)
    centers = sc.initial_set.center + rng.normal(size=(BATCH, 3)) * 0.01
    shapes = np.stack([sc.initial_set.mean_set.shape + np.diag([0, 0, 1e-4])] * BATCH)
    covs = np.stack([sc.initial_set.cov] * BATCH)
    inputs = rng.choice(sc.inputs, size=(BATCH, 1))
    sets = [sn.GaussianSet(sn.Ellipsoid(c, x), p) for c, x, p in zip(centers, shapes, covs,
                                                                      strict=True)]
    results = {}
    for m in (1, 3):
        def batch(m=m):
            return sn.predict_batch(centers, shapes, covs, inputs, sc.model, sc.noise_cov,
                                    sc.bias_set, points_per_axis=m, inflate=False)

        def loop(m=m):
            return [sn.predict(s, sc.model, u, sc.noise_cov, sc.bias_set, points_per_axis=m,
                               inflate=False)
                    for s, u in zip(sets, inputs, strict=True)]

        batch()
        t_batch, t_loop = best_time(batch), best_time(loop)
        results[f"points_per_axis={m}"] = {
            "batch_size": BATCH,
            "batch_us_per_set": 1e6 * t_batch / BATCH,
            "loop_us_per_set": 1e6 * t_loop / BATCH,
            "speedup": t_loop / t_batch,
        }
        print(f"m={m}: predict_batch {1e6 * t_batch / BATCH:8.1f} µs/set, "
              f"loop of predict {1e6 * t_loop / BATCH:8.1f} µs/set, ratio {t_loop / t_batch:.1f}x")
    # varying batch sizes (as a pruned tree search produces): padded sizes with a few
    # cached maps against one new map per exact size
    sizes = rng.integers(3000, 6000, size=20)
    default_exact = model_mod.EXACT_SIZES
    for label, exact in (("padded", default_exact), ("exact", 10**9)):
        model_mod.EXACT_SIZES = exact
        fresh = paper_scenario().model
        start = time.perf_counter()
        for size in sizes:
            fresh.evaluate_batch(np.tile(sc.start_state, (int(size), 1)), 0.0)
        elapsed = time.perf_counter() - start
        results[f"varying_sizes_{label}"] = {"calls": len(sizes), "points": int(sizes.sum()),
                                             "us_per_point": 1e6 * elapsed / sizes.sum()}
        print(f"20 calls of 3000-6000 points, {label} sizes: "
              f"{1e6 * elapsed / sizes.sum():.2f} µs/point")
    model_mod.EXACT_SIZES = default_exact
    out = Path(__file__).parent / "results" / "prediction.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
