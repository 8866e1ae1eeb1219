"""Scenario presets and TOML scenario files: valid files load, invalid ones name the key."""

import math
from dataclasses import fields

import pytest

from formulations.scenarios import WalkingRobotParameters
from solvers.experiments import CampaignScenario, ClosedLoopSettings, load_scenario
from solvers.experiments._presets import PRESETS

DEG = math.pi / 180


def test_paper_preset_is_the_documented_default():
    paper = load_scenario("paper")
    par = paper.build().parameters
    # The values the main-job issue lists for `paper`, written out independently.
    assert par.bias_bound == pytest.approx(0.2 * DEG)
    assert par.range_sigma == 0.01
    assert par.landmarks == ((0.0, 1.0), (1.5, 1.0), (3.0, 1.0))
    assert (par.horizon, par.alpha, par.penalty, par.heading_cap_deg) == (3, 2e-3, "graded", 20.0)
    assert paper.settings.steps == 300
    assert par == WalkingRobotParameters()
    assert paper.settings == ClosedLoopSettings()


def test_harsh_preset_differs_from_paper_in_bias_bound_and_range_noise_only():
    paper, harsh = (load_scenario(n).build().parameters for n in ("paper", "harsh"))
    changed = {f.name for f in fields(WalkingRobotParameters)
               if getattr(paper, f.name) != getattr(harsh, f.name)}
    assert changed == {"bias_bound", "range_sigma"}
    assert harsh.bias_bound == pytest.approx(0.3 * DEG)
    assert harsh.range_sigma == 0.02
    assert PRESETS["harsh"].settings == PRESETS["paper"].settings


def test_valid_file_overrides_its_base(tmp_path):
    path = tmp_path / "windy.toml"
    path.write_text("""
base = "harsh"

[scenario]
bias_bound_deg = 0.25
landmarks = [[0.0, 1.0], [2, 1.5]]
heading_cap_deg = false
horizon = 4

[simulation]
steps = 40
margin_kappa = 2
measurement_aware = true
""")
    sc = load_scenario(path)
    assert sc.name == "windy"  # the file name without suffix
    par = sc.build().parameters
    assert par.bias_bound == pytest.approx(0.25 * DEG)
    assert par.landmarks == ((0.0, 1.0), (2.0, 1.5))
    assert par.heading_cap_deg is None
    assert par.horizon == 4
    assert par.range_sigma == 0.02  # from the base
    assert sc.settings == ClosedLoopSettings(steps=40, margin_kappa=2.0, measurement_aware=True)
    assert isinstance(sc.settings.margin_kappa, float)


def test_file_name_and_radians(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('name = "mine"\n[scenario]\nbias_bound = 0.004\n')
    sc = load_scenario(str(path))
    assert sc.name == "mine"
    assert sc.build().parameters.bias_bound == 0.004
    assert sc.settings == PRESETS["paper"].settings


@pytest.mark.parametrize(("body", "names"), [
    ("horizn = 3", ["horizn", "top-level"]),
    ("[scenario]\nhorizn = 3", ["[scenario] horizn", "unknown key"]),
    ("[simulation]\nstep = 3", ["[simulation] step", "unknown key"]),
    ('[scenario]\nhorizon = "3"', ["[scenario] horizon", "an integer"]),
    ("[scenario]\nhorizon = 0", ["horizon", ">= 1"]),
    ("[scenario]\nrange_sigma = -0.01", ["range_sigma", "> 0"]),
    ("[scenario]\nrange_sigma = true", ["range_sigma", "a number"]),
    ("[scenario]\nlandmarks = [[0, 1], [2]]", ["landmarks[1]", "2 numbers"]),
    ('[scenario]\npenalty = "steep"', ["penalty", "graded"]),
    ("[scenario]\nheading_cap_deg = true", ["heading_cap_deg", "a number or false"]),
    ("[scenario]\nbias_bound = 0.1\nbias_bound_deg = 1", ["bias_bound_deg", "not both"]),
    ("[simulation]\nsteps = 1.5", ["[simulation] steps", "an integer"]),
    ("[simulation]\nbias_jump_min = 200", ["bias_jump_min"]),
    ('[simulation]\ndistance = "manhattan"', ["distance", "manhattan"]),
    ('base = "hard"', ["base", "paper"]),
    ("name = 3", ["name", "string"]),
    ("scenario = 3", ["scenario", "table"]),
    ("[scenario\nhorizon = 3", ["cannot read", "line 1"]),
])
def test_invalid_file_names_the_key(tmp_path, body, names):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    with pytest.raises(ValueError) as info:
        load_scenario(path)
    message = str(info.value)
    assert str(path) in message
    for name in names:
        assert name in message


def test_unknown_preset_or_missing_file(tmp_path):
    known = ("paper, harsh, landmark-bias, switching, adversarial, drift, long, long-mapped, "
             "corridor")
    with pytest.raises(ValueError, match=rf"neither registered.*known: {known}"):
        load_scenario("hardest")
    with pytest.raises(ValueError, match="neither registered"):
        load_scenario(tmp_path / "missing.toml")


def test_campaign_scenario_checks_its_fields():
    with pytest.raises(ValueError, match="horizn"):
        CampaignScenario("x", {"horizn": 3})
    with pytest.raises(ValueError, match="name"):
        CampaignScenario("", {})
    with pytest.raises(TypeError, match="settings"):
        CampaignScenario("x", {}, settings={"steps": 3})
    assert PRESETS["paper"].with_steps(7).settings.steps == 7


@pytest.mark.parametrize(("table", "key"), [
    *[("scenario", f.name) for f in fields(WalkingRobotParameters)],
    *[("simulation", f.name) for f in fields(ClosedLoopSettings)],
])
def test_every_field_is_type_checked(tmp_path, table, key):
    """A new field of either dataclass gets a loader check too (an inline table fits none)."""
    path = tmp_path / "bad.toml"
    path.write_text(f"[{table}]\n{key} = {{ value = 1 }}\n")
    with pytest.raises(ValueError, match=rf"\[{table}\] {key}: expected"):
        load_scenario(path)
