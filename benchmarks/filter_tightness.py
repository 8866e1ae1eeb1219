"""How tight is the set-of-densities filter? Median mean-set half-width along the wall normal.

For each seed, one closed-loop run of the ``paper`` preset with the sets-of-densities
controller; the half-width ``√(nᵀ X_k n)`` of the mean set along the wall normal
``n`` is taken over steps 100–300 and its median reported per seed, then over seeds.
Also reported: the fraction of steps whose true position lies in the mean set ⊕ 3σ.

Run ``python benchmarks/filter_tightness.py --label after --out
docs/results/filter-tightness.json --filter-gain combined --set-kappa 2`` (the committed
``after`` entry was measured at those, round two's defaults; the configuration is stored
with each entry); ``--filter-gain`` and ``--set-kappa`` select the configuration. The
script uses only the public API, so the same command on an older checkout measures "before".
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from formulations.scenarios import paper_scenario
from solvers.experiments import ClosedLoopSettings, simulate


def measure(seeds: range, settings: ClosedLoopSettings) -> dict[str, object]:
    """Per-seed medians of the normal half-width over steps 100–300, and containment."""
    scenario = paper_scenario()
    normal = np.array([0.0, 1.0, 0.0])
    medians, containment = [], []
    for seed in seeds:
        log = simulate(scenario, "sets-of-densities", seed, settings)
        shapes = np.array(log.shapes[100:301])
        medians.append(float(np.median(np.sqrt(np.einsum("i,kij,j->k", normal, shapes,
                                                             normal)))))
        containment.append(float(np.mean(log.contained)))
    return {"seeds": [seeds.start, seeds.stop - 1],
            "median_half_width_m": float(np.median(medians)),
            "seed_medians_m": medians,
            "min_containment": float(np.min(containment))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--label", required=True, help="key of this measurement in --out")
    parser.add_argument("--out", required=True, help="JSON file the result is merged into")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=1000)
    parser.add_argument("--filter-gain", default=None)
    parser.add_argument("--set-kappa", type=float, default=None)
    args = parser.parse_args()
    options: dict[str, object] = {"steps": 300}
    if args.filter_gain is not None:
        options["filter_gain"] = args.filter_gain
    if args.set_kappa is not None:
        options["set_kappa"] = args.set_kappa
    settings = ClosedLoopSettings(**options)  # type: ignore[arg-type]
    result = measure(range(args.first_seed, args.first_seed + args.seeds), settings)
    result["settings"] = {k: getattr(settings, k) for k in ("filter_gain", "set_kappa",
                                                            "filter_inflate")}
    out = Path(args.out)
    data = json.loads(out.read_text()) if out.exists() else {}
    data[args.label] = result
    out.write_text(json.dumps(data, indent=2) + "\n")
    print(args.label, f"median half-width {100 * result['median_half_width_m']:.2f} cm, "
          f"min containment {result['min_containment']:.4f}")


if __name__ == "__main__":
    main()
