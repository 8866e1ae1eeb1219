"""Single-call cost of the public functions, against the straightforward path in the same run.

What one call of a public function costs when a user calls it once (not batched):

* ``Ellipsoid(c, X)`` in 2-D and 3-D, and ``GaussianSet(E, C)`` — validation
  included; the straightforward check is an eigendecomposition
  (``setnmpc.validation.as_psd``'s general path), timed the same way;
* ``exact_distance(E, HalfPlane)`` and ``exact_distance(E, Segment)`` with
  ``method="auto"`` (closed form; edge method);
* ``sn.predict`` of the walking robot's set, ``inflate=False`` and the default
  ``inflate=True`` — the CasADi functions of ``setnmpc.prediction.symbolic`` and
  ``setnmpc.prediction.compiled``, against the numpy path that computes the same
  numbers (``setnmpc.prediction.reference.predict_reference``, behind the same
  argument checks).

Each number is the median over ``ROUNDS`` rounds of the mean over ``CALLS`` calls,
interleaved round by round. Run: ``python benchmarks/bench_calls.py``; writes
``benchmarks/results/calls.json``; ``--table`` prints the table of ``docs/speed.md`` from it.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "calls.json"
ROOT = Path(__file__).resolve().parents[1]
CALLS = 2000
ROUNDS = 9


def _cases() -> dict[str, tuple[Callable[[], object], Callable[[], object] | None]]:
    """Each case: the public call and the straightforward computation of the same result."""
    import setnmpc as sn
    from formulations import HalfPlane, Segment
    from formulations.scenarios import paper_scenario
    from setnmpc.prediction.reference import predict_reference
    from setnmpc.validation import as_psd, as_vector
    from solvers import exact_distance

    sc = paper_scenario()
    state, model, bias = sc.initial_set, sc.model, sc.bias_set
    noise = np.asarray(sc.noise_cov)
    u = np.array([0.02])
    c2, x2 = np.array([0.3, 0.2]), np.array([[4e-4, 1e-4], [1e-4, 2e-4]])
    c3 = np.array([0.3, 0.2, 0.1])
    x3 = np.array([[4e-4, 1e-4, 0.0], [1e-4, 2e-4, 1e-5], [0.0, 1e-5, 1e-3]])
    ell = sn.Ellipsoid(c2, x2)
    plane, seg = HalfPlane([0.0, 1.0], 0.0), Segment([-1.0, 0.0], [1.0, 0.05])

    def eigh_ellipsoid(c: np.ndarray, x: np.ndarray) -> object:
        return as_vector(c, "center"), as_psd(x, "shape", dim=None)   # the general path

    def numpy_predict(inflate: bool) -> Callable[[], object]:
        def run() -> object:
            c_w = as_psd(noise, "noise_cov", dim=None)
            out = predict_reference(state.center[None], state.mean_set.shape[None],
                                    state.cov[None], u[None], model, c_w, bias, 1, 1.0,
                                    inflate)
            return sn.GaussianSet(sn.Ellipsoid(out.centers[0], out.shapes[0]), out.covs[0])
        return run

    return {
        "Ellipsoid 2-D": (lambda: sn.Ellipsoid(c2, x2), lambda: eigh_ellipsoid(c2, x2)),
        "Ellipsoid 3-D": (lambda: sn.Ellipsoid(c3, x3), lambda: eigh_ellipsoid(c3, x3)),
        "GaussianSet 3-D": (lambda: sn.GaussianSet(sn.Ellipsoid(c3, x3), x3),
                            lambda: (eigh_ellipsoid(c3, x3), as_psd(x3, "cov", dim=None))),
        "exact_distance(E, HalfPlane)": (lambda: exact_distance(ell, plane), None),
        "exact_distance(E, Segment)": (lambda: exact_distance(ell, seg), None),
        "predict, inflate=False": (
            lambda: sn.predict(state, model, u, noise, bias, inflate=False),
            numpy_predict(False)),
        "predict, inflate=True (default)": (lambda: sn.predict(state, model, u, noise, bias),
                                            numpy_predict(True)),
    }


def _per_call_us(fun: Callable[[], object], calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fun()
    return 1e6 * (time.perf_counter() - t0) / calls


def measure(calls: int = CALLS, rounds: int = ROUNDS) -> dict:
    """Median microseconds per call of every case and of its straightforward path."""
    cases = _cases()
    times: dict[str, dict[str, list[float]]] = {
        name: {"setnmpc": [], "straightforward": []} for name in cases}
    for fun, ref in cases.values():     # warm-up: CasADi functions and maps are built
        fun()
        if ref is not None:
            ref()
    for _ in range(rounds):
        for name, (fun, ref) in cases.items():
            times[name]["setnmpc"].append(_per_call_us(fun, calls))
            if ref is not None:
                times[name]["straightforward"].append(_per_call_us(ref, max(calls // 10, 50)))
    out = {}
    for name, t in times.items():
        med = float(np.median(t["setnmpc"]))
        ref = float(np.median(t["straightforward"])) if t["straightforward"] else None
        out[name] = {"us": med, "straightforward_us": ref}
    return out


def readme_table(results: dict) -> str:
    """The markdown table of docs/speed.md, rendered from ``calls.json``."""
    lines = ["| one call | µs | straightforward path, same run | ratio |",
             "|---|---:|---:|---:|"]
    for name, row in results["calls"].items():
        ref = row["straightforward_us"]
        lines.append(f"| `{name}` | {row['us']:.1f} | "
                     + ("– | –" if ref is None else f"{ref:.1f} | {ref / row['us']:.1f}×")
                     + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", action="store_true", help="print the docs/speed.md table only")
    parser.add_argument("--quick", action="store_true", help="fewer calls and rounds")
    args = parser.parse_args()
    if args.table:
        print(readme_table(json.loads(RESULTS.read_text())))
        return
    calls, rounds = (200, 3) if args.quick else (CALLS, ROUNDS)
    from _machine import machine_record  # benchmarks/ is on the path of its scripts

    results = {**machine_record(),
               "calls": measure(calls, rounds)}
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(readme_table(results))
    from setnmpc.cache import cache_stats

    # every timed call after the first should hit the caches of compiled functions
    for info in cache_stats():
        print(f"cache {info.name}: {info.hits} hits, {info.misses} misses, "
              f"{info.size} held")
    print(f"written {RESULTS}")


if __name__ == "__main__":
    main()
