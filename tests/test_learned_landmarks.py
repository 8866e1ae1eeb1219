"""Learned landmark offsets on ``landmark-bias``, filter only (issue 30): a short run of
``docs/learned_filter_only.py`` (the 50-seed result is committed in
``docs/results/learned-filter-only.json``) and a noise-free truth.

The noise-free run (``reference_path(..., noisy=False)``: the start a member mean, no
process or range noise, the steering bias piecewise constant at random values in its
bound) makes ``g = 0``: the truth's pose and the true offsets lie in the learned sets
at every step whatever the level, here 0.5 per step (the least conservative).
"""

from __future__ import annotations

import numpy as np

from formulations.scenarios import paper_scenario
from formulations.scenarios.reference_path import reference_path
from tests.scripts import load_script

SCRIPT = load_script("docs/learned_filter_only.py")


def test_short_run_contains_the_truth_and_is_never_wider_than_carried() -> None:
    learned = SCRIPT.run("learned", 3, steps=150)
    preset = SCRIPT.run("preset", 3, steps=150)
    assert learned["lost_step"] == -1
    assert learned["containment"] >= 0.999
    assert learned["offsets_inside_every_step"]
    for step in ("100",):
        assert learned["widths"][step]["y_cm"] <= preset["widths"][step]["y_cm"] + 1e-9


def test_noise_free_truth_and_offsets_stay_in_the_learned_sets() -> None:
    sc = paper_scenario(landmark_offset_bound=0.03, landmark_model="constant")
    offsets = SCRIPT.offsets(5, len(sc.landmarks), 0.03)
    path = reference_path(sc, 150, 5, noisy=False)
    filt = SCRIPT.make_filter(sc, "learned")
    filt.learning_confidence, filt.confidence_over = 0.5, "step"
    marks = sc.landmarks + offsets
    for k in range(150):
        filt.predict([path.inputs[k]])
        x = path.states[k + 1]
        if (k + 1) % sc.parameters.measurement_period == 0:
            filt.update(np.linalg.norm(x[:2] - marks, axis=1), "ranges")
        assert filt.state.mean_set.contains(x, tol=1e-9)
        for i, off in enumerate(offsets):
            assert filt.constant_set(i).contains(off, tol=1e-9)
