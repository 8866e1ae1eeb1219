"""``docs/blind.md``: the configurations follow from the stated rule applied to the
committed frontier files, the scenario files carry them, and every table row is
rendered from the committed campaign folders (``docs/blind.py``)."""

import json
from pathlib import Path

import pytest
import tomllib

from .scripts import load_script

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
PAGE = (ROOT / "docs" / "blind.md").read_text(encoding="utf-8")
TUNING = ("paper", "switching")
KNOB = {"sets-of-densities": "set_kappa", "ekf-margin": "margin_kappa",
        "multi-stage": "multistage_kappa"}


SCENARIOS = ("paper", "switching", "adversarial", "landmark-bias", "drift")
TUNING_ALL = ("frontier-paper", "frontier-switching", "tune-adversarial", "tune-landmark-bias",
              "tune-drift")
TUNING3 = ("frontier-paper", "frontier-switching", "tune3-adversarial", "tune3-drift",
           "tune3-landmark-bias")


def _chosen(folders=tuple(f"frontier-{sc}" for sc in TUNING)):
    """The rule: per family, the least conservative point (smallest worse-scenario mean
    distance) whose worst tuning frontier is <= 5 % below s (and <= 5 % halted)."""
    points = {}
    for sc in folders:
        record = json.loads((RESULTS / sc / "frontier.json").read_text("utf-8"))
        for p in record["points"]:
            key = (p["controller"], json.dumps(p["knobs"], sort_keys=True))
            points.setdefault(key, {})[sc] = p
    best = {}
    for (controller, knobs), per in points.items():
        if set(per) != set(folders):
            continue
        if any(p["estimates_lost"] > 0.05 * p["runs"] for p in per.values()):
            continue
        worst_below = max(p["below_s"]["value"] for p in per.values())
        worst_distance = max(p["mean_distance"]["value"] for p in per.values())
        if worst_below <= 0.05 and (controller not in best
                                    or worst_distance < best[controller][1]):
            best[controller] = (json.loads(knobs), worst_distance, per)
    return best


def test_the_configurations_follow_from_the_rule_and_are_in_the_scenario_files():
    best = _chosen()
    assert best["sets-of-densities"][0] == {"set_kappa": 3.0, "filter_gain": "combined"}
    assert best["ekf-margin"][0] == {"margin_kappa": 3.5}
    assert best["multi-stage"][0] == {"multistage_kappa": 3.5}
    for sc in ("paper", "switching", "adversarial", "landmark-bias", "drift"):
        sim = tomllib.loads((ROOT / "docs" / "scenarios" / f"blind-{sc}.toml")
                            .read_text("utf-8"))["simulation"]
        for family, (knobs, _, _) in best.items():
            for name, value in knobs.items():
                assert sim[name] == value, (sc, family, name)
    for family, (_, _, per) in best.items():
        per = {name[len("frontier-"):]: p for name, p in per.items()}
        below = {sc: 100 * p["below_s"]["value"] for sc, p in per.items()}
        worse = max(below, key=below.get)
        dist = " / ".join(f"{100 * per[sc]['mean_distance']['value']:.2f}" for sc in TUNING)
        assert f"| {below[worse]:.1f} % ({worse}) | {dist} |" in PAGE, family


@pytest.fixture(scope="module")
def blind():
    return load_script(ROOT / "docs" / "blind.py", "blind")


def test_tables_are_rendered_from_the_campaign_folders(blind):
    full, worst = blind.blind_table()
    for table in (full, worst):
        for line in table.splitlines():
            assert line in PAGE, f"docs/blind.md lacks the row {line!r}"
    readme = " ".join((ROOT / "docs" / "verdicts.md").read_text(encoding="utf-8").split())
    second = any((RESULTS / f"blind2-{sc}" / "runs.csv").exists() for sc in SCENARIOS)
    assert " ".join(blind.readme_sentence("blind2" if second else "blind").split()) in readme
    sentence = blind.verdict_sentence()
    assert " ".join(sentence.split()) in " ".join(PAGE.split())
    record = blind.timescale_record()
    if record["periods"]:
        saved = json.loads((RESULTS / "timescale.json").read_text("utf-8"))
        assert saved == json.loads(json.dumps(record))
        for line in blind.timescale_table(record).splitlines():
            assert line in PAGE
        assert " ".join(blind.timescale_sentence(record).split()) in " ".join(PAGE.split())
        assert (ROOT / "docs" / "figures" / "timescale.png").exists()
        line = blind.timescale_readme(record)
        assert f"<!-- table timescale-readme -->\n{line}\n<!-- end timescale-readme -->" in \
            (ROOT / "docs" / "verdicts.md").read_text(encoding="utf-8")
        runs = {p["runs"] for pts in record["families"].values() for p in pts}
        assert f"{runs.pop()} runs per period on seeds 40000–" in line


def test_the_words_under_the_table_match_it(blind):
    rows = {sc: blind.runs_of(f"blind-{sc}") for sc in ("paper", "landmark-bias")
            if (RESULTS / f"blind-{sc}" / "runs.csv").exists()}
    if "landmark-bias" in rows:
        m = {f: blind.metrics(rows["landmark-bias"][f]) for f in blind.FAMILIES}
        assert m["sets-of-densities"]["failed"] == 0
        assert m["ekf-margin"]["failed"] == m["multi-stage"]["failed"] == 1
        assert m["sets-of-densities"]["mean_distance"] == max(x["mean_distance"]
                                                              for x in m.values())
        for f in ("ekf", "ekf-margin", "multi-stage"):
            assert 0.6 < m[f]["containment"] < 0.72      # "about a third" outside
    if "paper" in rows:
        m = {f: blind.metrics(rows["paper"][f]) for f in blind.FAMILIES}
        lo, hi = m["ekf-margin"]["failed_ci"]
        assert lo <= m["sets-of-densities"]["failed"] / 200 <= hi   # as safe
    worst = blind.worst_scenarios()
    if "sets-of-densities" in worst:
        assert worst["sets-of-densities"][0] == "adversarial"


def test_the_timescale_words_match_the_sweep(blind):
    record = blind.timescale_record()
    if len(record["periods"]) < 2:
        return
    fam = record["families"]
    text = " ".join(PAGE.split())
    sets = fam["sets-of-densities"]
    assert all(p["below"] == 0 and p["runs"] == 200 for p in sets)      # none of its runs
    assert f"none of its {sum(p['runs'] for p in sets):,} runs" in text
    worst = max(p["below"] for f in ("ekf-margin", "multi-stage") for p in fam[f])
    assert f"at most {worst} of 200 at any period" in text
    assert all(p["below"] == p["runs"] for p in fam["ekf"])             # every run
    gaps = [s["mean_distance"] - b["mean_distance"] for f in ("ekf-margin", "multi-stage")
            for s, b in zip(sets, fam[f], strict=True)]
    assert f"keeps {min(gaps):.2f}–{max(gaps):.2f} cm more from the wall" in text
    for f in ("ekf-margin", "multi-stage"):                               # intervals overlap
        for s, b in zip(sets, fam[f], strict=True):
            assert s["below_ci"][1] >= b["below_ci"][0]
    assert f"0 of 200: 0–{100 * sets[0]['below_ci'][1]:.1f} %" in text


def test_the_rule_on_every_tuning_frontier(blind):
    best = _chosen(TUNING_ALL)
    chosen = blind.rule_on_every_scenario()
    assert {f: sel.knobs for f, sel in chosen.items() if sel is not None} == \
        {f: knobs for f, (knobs, _, _) in best.items()}
    assert f"<!-- table rule-all -->\n{blind.rule_table()}\n<!-- end rule-all -->" in PAGE
    for sc in SCENARIOS:
        path = ROOT / "docs" / "scenarios" / f"blind2-{sc}.toml"
        sim = tomllib.loads(path.read_text("utf-8"))["simulation"]
        for family, (knobs, _, _) in best.items():
            for name, value in knobs.items():
                assert sim[name] == value, (sc, family, name)
        # the families run again are those whose choice changed; the rest keep blind-SC
        first = blind.runs_of(f"blind-{sc}")
        if (RESULTS / f"blind2-{sc}" / "runs.csv").exists():
            for family in blind.runs_of(f"blind2-{sc}"):
                assert family in first
    full2, worst2 = blind.blind_table("blind2")
    for table in (full2, worst2):
        for line in table.splitlines():
            assert line in PAGE
    assert " ".join(blind.verdict_sentence("blind2").split()) in " ".join(PAGE.split())


def test_the_defaults_are_the_rule_s_configuration():
    """``run``/``compare`` default to each family's one configuration (issue 31.5): the
    knobs the rule picks on all five tuning frontiers (re-derived here by
    ``_chosen``), and the README says which point that is and what the old one cost."""
    from solvers.experiments import ClosedLoopSettings
    from solvers.experiments._settings import ROUND_TWO_DEFAULTS

    defaults = ClosedLoopSettings()
    chosen = _chosen(TUNING_ALL)
    # with learned constants adversarial's tuning frontier moved (docs/round3.md): the rule
    # on it and its survivor's drift and landmark-bias frontiers chooses the set family's
    chosen["sets-of-densities"] = _chosen(TUNING3)["sets-of-densities"]
    for family, (knobs, _, _) in chosen.items():
        for name, value in knobs.items():
            assert getattr(defaults, name) == value, (family, name)
    # the round-two defaults, which the *-round2-defaults.toml files pin
    for path in (ROOT / "docs" / "scenarios").glob("*-round2-defaults.toml"):
        sim = tomllib.loads(path.read_text("utf-8"))["simulation"]
        assert sim == ROUND_TWO_DEFAULTS, path.name
    old = json.loads((RESULTS / "fresh-paper" / "frontier.json").read_text("utf-8"))
    (point,) = [p for p in old["points"] if p["knobs"] == {
        "set_kappa": ROUND_TWO_DEFAULTS["set_kappa"],
        "filter_gain": ROUND_TWO_DEFAULTS["filter_gain"]}]
    readme = " ".join((ROOT / "README.md").read_text("utf-8").split())
    assert (f"went below `s` in {point['below_s']['count']} of {point['runs']} "
            "`paper` runs on seeds 40000–40199") in readme
    assert "Kalman gain and `set_kappa` 2.5, ekf-margin and multi-stage with a 3.5σ" in readme


def test_the_timescale_sweep_runs_the_rule_s_configuration(blind):
    """Every period's scenario file, and the campaign that ran it, carries the
    configuration the rule chose on all five tuning frontiers."""
    best = _chosen(TUNING_ALL)
    for period in blind.PERIODS:
        path = ROOT / "docs" / "scenarios" / f"timescale-T{period}.toml"
        sim = tomllib.loads(path.read_text("utf-8"))["simulation"]
        ran = json.loads((RESULTS / f"timescale-T{period}" / "campaign.json")
                         .read_text("utf-8"))["settings"]
        assert sim["bias_jump_min"] == sim["bias_jump_max"] == ran["bias_jump_min"] == period
        for family, (knobs, _, _) in best.items():
            for name, value in knobs.items():
                assert sim[name] == ran[name] == value, (period, family, name)
        runs = blind.runs_of(f"timescale-T{period}")
        assert set(runs) == set(blind.FAMILIES)
        for rows in runs.values():
            assert sorted(int(r["seed"]) for r in rows) == list(range(40000, 40200))
    command = ("setnmpc compare --scenario docs/scenarios/timescale-TT.toml --runs 200 --seed "
               "40000 " + " ".join(f"--controller {f}" for f in blind.FAMILIES)
               + " --out docs/results/timescale-TT --workers 2")
    assert command in PAGE


@pytest.mark.parametrize("folder, sweep", [
    ("tune-adversarial", "sweep-tune-candidates.toml"),
    ("tune-drift", "sweep-tune-survivors.toml"),
    ("tune-landmark-bias", "sweep-tune-survivors.toml")])
def test_each_tuning_frontier_is_what_its_runs_give(folder, sweep):
    from solvers.experiments._frontier import frontier_record
    from solvers.experiments._sweep import SweepPoint, load_sweep, sweep_points

    record = json.loads((RESULTS / folder / "frontier.json").read_text(encoding="utf-8"))
    assert (record["runs"], record["seed"]) == (200, 20000)
    points = [SweepPoint(p["controller"], tuple(p["knobs"].items())) for p in record["points"]]
    spec = load_sweep(ROOT / "docs" / "scenarios" / sweep)
    assert [p.slug for p in points] == [p.slug for p in sweep_points(spec)]
    again = frontier_record(record["scenario"], record["runs"], record["seed"],
                            [(p, RESULTS / folder / p.slug) for p in points],
                            record["safety_distance"])
    assert again == record
    assert f"--sweep docs/scenarios/{sweep} --runs 200 --seed 20000 --out docs/results/{folder}" \
        in PAGE


def test_the_words_under_the_second_table_match_it(blind):
    data = blind.family_runs("blind2")
    m = {sc: {f: blind.metrics(rows) for f, rows in d.items()} for sc, d in data.items()}
    sets = {sc: v["sets-of-densities"]["mean_distance"] for sc, v in m.items()}
    assert all(round(sets[sc], 1) == 10.3 for sc in ("paper", "switching", "drift"))
    assert round(sets["landmark-bias"], 1) == 16.4
    assert round(m["landmark-bias"]["ekf-margin"]["mean_distance"], 1) == 10.4
    margins = [m[sc][f]["mean_distance"] for sc in ("paper", "switching", "drift")
               for f in ("ekf-margin", "multi-stage")]
    assert f"{min(margins):.1f}–{max(margins):.1f} cm" == "8.4–9.3 cm"
    worst = blind.worst_scenarios("blind2")
    mine = worst["sets-of-densities"][1]
    assert all(mine["failed"] < w["failed"] for f, (_, w) in worst.items()
               if f != "sets-of-densities")
    tuning = json.loads((RESULTS / "tune-adversarial" / "frontier.json").read_text("utf-8"))
    combined = next(p for p in tuning["points"]
                    if p["knobs"] == {"set_kappa": 3.0, "filter_gain": "combined"})
    assert f"{100 * combined['below_s']['value']:.1f} %" == "7.5 %"
