"""The numbers of docs/filter_stability.md, recomputed from the committed result files."""

import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAGE = " ".join((ROOT / "docs" / "filter_stability.md").read_text(encoding="utf-8").split())


def results(name):
    return json.loads((ROOT / "docs" / "results" / name).read_text(encoding="utf-8"))


def test_growth_decomposition_numbers():
    growth = results("filter-growth.json")
    before, after = growth["before"], growth["after"]
    errors = [w["update error"]["wall normal"] for w in before["windows"][2:5]]
    assert "(+{:.1f} → +{:.1f} → +{:.1f} per window)".format(*errors) in PAGE
    contraction = [w["update"]["wall normal"] for w in before["windows"][2:5]]
    assert "fades ({:.1f}, {:.1f}, {:.1f})".format(*contraction).replace("-", "−") in PAGE
    for variant, text in ((before, "instead of {}"), (after, "at step {}")):
        heading = np.rad2deg(np.asarray(variant["half_widths"]["heading"]))
        assert text.format(int(np.flatnonzero(heading > 30.0)[0]) + 1) in PAGE
    normal = {v: np.asarray(growth[v]["half_widths"]["wall normal"]) for v in growth}
    assert f"is {100 * normal['after'][599]:.1f} cm at step 600 instead of " \
           f"{normal['before'][599]:.1f} m" in PAGE
    assert (f"{100 * normal['before'][99]:.1f}–{100 * normal['before'][299]:.1f} cm while the "
            f"landmarks were in view, against {100 * normal['after'][99]:.1f}–"
            f"{100 * normal['after'][299]:.1f} cm") in PAGE


def test_tightness_and_long_width_numbers():
    tight = results("filter-tightness.json")
    assert (f"{100 * tight['before']['median_half_width_m']:.2f} cm before, "
            f"{100 * tight['after']['median_half_width_m']:.2f} cm after") in PAGE
    s = results("long-widths.json")["summary"]
    assert (f"{100 * s['set_half_width']['300']:.2f} cm at step 300 and "
            f"{100 * s['set_half_width']['600']:.2f} cm at step 600") in PAGE
    assert (f"(σ along the normal {100 * s['set_sigma']['300']:.2f} and "
            f"{100 * s['set_sigma']['600']:.2f} cm)") in PAGE
    assert f"at median step {s['lost']['median_step']:g}" in PAGE
    assert s["lost"]["paths"] == s["lost"]["of"]          # "fires on every path"
    assert (f"σ = {100 * s['ekf_sigma']['600']:.1f} cm at step 600 and "
            f"{100 * s['ekf_sigma']['900']:.1f} cm at step 900 while its actual error is "
            f"{100 * s['ekf_abs_error']['600']:.1f} and {100 * s['ekf_abs_error']['900']:.0f} cm"
            ) in PAGE
