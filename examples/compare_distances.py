"""Compare the cheap ellipsoid-to-wall distance approximations with the exact value.
=================================================================================

Run from anywhere::

    python examples/compare_distances.py --n 500 --out out/compare_distances.png

It prints a markdown table (error of each method against the exact distance,
fraction of optimistic answers, time per distance) and saves a figure with one
ellipsoid, the walls and the closest-point pair of each method.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import setnmpc as sn
from formulations import HalfPlane, Polygon, Segment
from solvers import approximate_distance, exact_distance
from solvers.distance import compare_distances, random_ellipsoids

METHODS = ("center", "ball", "sampled", "socp")
COLORS = {"auto": "k", "center": "tab:red", "ball": "tab:blue", "sampled": "tab:green"}


def walls() -> list:
    """A wall like the paper's corridor, a segment and an obstacle polygon."""
    return [HalfPlane([0.0, 1.0], -5.0), Segment([-3.0, 3.0], [3.0, 4.0]),
            Polygon([[5.0, -1.0], [7.0, -1.5], [7.5, 1.0], [5.5, 1.5]])]


def plot(path: Path, ellipsoid: sn.Ellipsoid, wall_list: list) -> None:
    """Ellipsoid, walls and each method's closest-point pair to the segment wall."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 5))
    b = ellipsoid.boundary(200)
    ax.fill(b[:, 0], b[:, 1], alpha=0.3, color="tab:orange", label="ellipsoid of means")
    for w in wall_list:
        if isinstance(w, Segment):
            ax.plot(*w.vertices.T, color="0.3", lw=3)
        elif isinstance(w, Polygon):
            v = np.vstack([w.vertices, w.vertices[:1]])
            ax.fill(v[:, 0], v[:, 1], color="0.6")
        else:
            ax.axhspan(-8, w.offset * np.sign(w.normal[1]), color="0.85")
    target = wall_list[1]
    for name in ("auto", "center", "ball", "sampled"):
        if name == "auto":
            res = exact_distance(ellipsoid, target, full_output=True)
            label = f"exact: {res.distances[0]:.3f}"
        else:
            res = approximate_distance(ellipsoid, target, name, full_output=True)
            label = f"{name}: {res.distances[0]:.3f}"
        x, y = res.ellipsoid_points[0], res.wall_points[0]
        ax.plot([x[0], y[0]], [x[1], y[1]], "o-", color=COLORS[name], label=label)
    ax.set_aspect("equal")
    ax.set_xlim(-5, 8)
    ax.set_ylim(-6, 6)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title("closest-point pairs to the segment wall")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--n", type=int, default=500, help="random ellipsoids per wall")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3, help="timing repeats (best of)")
    parser.add_argument("--out", type=Path, default=Path("out/compare_distances.png"))
    parser.add_argument("--table", type=Path, default=None,
                        help="also write the markdown table to this file")
    args = parser.parse_args(argv)

    wall_list = walls()
    batch = random_ellipsoids(args.n, np.random.default_rng(args.seed))
    table = compare_distances(batch, wall_list, METHODS, repeats=args.repeats)
    text = (f"{args.n} random ellipsoids × {len(wall_list)} walls (half-plane, segment, "
            f"polygon), seed {args.seed}; errors against `{table.exact_method}` "
            f"(exact).\n\n{table.to_markdown()}\n")
    print(text)
    if args.table is not None:
        args.table.parent.mkdir(parents=True, exist_ok=True)
        args.table.write_text(text, encoding="utf-8")
    plot(args.out, sn.Ellipsoid([0.5, 0.5], [[3.0, 1.2], [1.2, 1.0]]), wall_list)
    print(f"figure saved to {args.out}")
    return text


if __name__ == "__main__":
    main()
