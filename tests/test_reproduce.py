"""Results anyone can reproduce: the schema of campaign.json, legacy folders, reruns of rows."""

import csv
import json
import shutil
from pathlib import Path

import pytest

from setnmpc.errors import InvalidInputError
from solvers.experiments import CampaignScenario, ClosedLoopSettings, run_campaign
from solvers.experiments._reproduce import compare_rows, reproduce, sample_rows
from solvers.experiments._schema import LEGACY_DEFAULTS, SCHEMA_VERSION, upgrade_record
from solvers.experiments.cli import main

from .scripts import load_script

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
TINY = CampaignScenario("corridor", {"horizon": 2}, ClosedLoopSettings(steps=12))


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_a_new_campaign_records_its_schema(tmp_path):
    run_campaign(TINY, 1, 0, tmp_path / "c", controllers=["ekf"], workers=1, progress=False)
    record = json.loads((tmp_path / "c" / "campaign.json").read_text())
    assert record["schema"] == SCHEMA_VERSION == 1


def test_upgrade_fills_legacy_defaults_and_names_the_rest():
    old = {"name": "x", "parameters": {"a": 1}, "settings": {}}
    new, unknown = upgrade_record(old, {"parameters": ["a", "bias_profile", "zeta"],
                                        "settings": ["robust_horizon"]})
    assert new["parameters"] == {"a": 1, "bias_profile": "jumping"}
    assert new["settings"] == {"robust_horizon": 1} and new["schema"] == SCHEMA_VERSION
    assert unknown == ["parameters.zeta"]


def _legacy_copy(tmp_path):
    """docs/results/campaign-paper: written before five fields existed (no schema)."""
    folder = tmp_path / "campaign-paper"
    shutil.copytree(RESULTS / "campaign-paper", folder)
    record = json.loads((folder / "campaign.json").read_text())
    assert "schema" not in record and "bias_profile" not in record["parameters"]
    return folder


def test_a_legacy_folder_resumes_as_complete_when_its_defaults_reproduce_it(tmp_path):
    folder = _legacy_copy(tmp_path)
    before = (folder / "campaign.json").read_bytes(), (folder / "runs.csv").read_bytes()
    # the command that made it, with the controllers' knobs of its time (the defaults
    # moved in round three; docs/scenarios/paper-round2-defaults.toml pins the old ones)
    made_by = str(Path(__file__).resolve().parent.parent / "docs" / "scenarios"
                  / "paper-round2-defaults.toml")
    result = run_campaign(made_by, 100, 0, folder, workers=1, progress=False)
    assert (result.simulated, result.resumed) == (0, 300)
    assert ((folder / "campaign.json").read_bytes(), (folder / "runs.csv").read_bytes()) == before


def test_a_legacy_folder_is_refused_naming_the_field_whose_default_changed(tmp_path,
                                                                         monkeypatch):
    folder = _legacy_copy(tmp_path)
    before = _files(folder)
    monkeypatch.setitem(LEGACY_DEFAULTS, ("parameters", "bias_profile"), "constant")
    with pytest.raises(InvalidInputError,
                       match=r"parameters\.bias_profile: 'constant' -> 'jumping'") as info:
        run_campaign("paper", 100, 0, folder, workers=1, progress=False)
    assert info.value.argument == "out_dir"
    monkeypatch.delitem(LEGACY_DEFAULTS, ("parameters", "bias_profile"))
    with pytest.raises(InvalidInputError, match=r"parameters\.bias_profile: not recorded"):
        run_campaign("paper", 100, 0, folder, workers=1, progress=False)
    assert _files(folder) == before


def _tiny_campaign(tmp_path):
    folder = tmp_path / "tiny"
    run_campaign(TINY, 2, 3, folder, controllers=["ekf", "sets-of-densities"], workers=1,
                 progress=False)
    return folder


def test_reproduce_reruns_rows_and_reports_a_changed_one(tmp_path):
    folder = _tiny_campaign(tmp_path)
    report = reproduce(folder, rows=4, stream=None)
    assert report["reproduced"] and len(report["rows"]) == 4
    assert all(r["differences"] == {} for r in report["rows"])
    # change one committed cell: that row, and that metric only, differ
    path = folder / "runs.csv"
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    col = header.index("mean_distance [m]")
    cells = lines[2].split(",")
    committed = float(cells[col])
    cells[col] = repr(committed * (1 + 1e-6))
    lines[2] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    report = reproduce(folder, rows=4, stream=None)
    assert not report["reproduced"]
    changed = [r for r in report["rows"] if r["differences"]]
    assert len(changed) == 1
    assert (changed[0]["seed"], changed[0]["controller"]) == (int(cells[1]), cells[2])
    assert list(changed[0]["differences"]) == ["mean_distance"]
    assert changed[0]["differences"]["mean_distance"][1] == pytest.approx(committed,
                                                                           rel=1e-12)
    assert main(["reproduce", str(folder), "--rows", "4"]) == 1


def test_compare_rows_tolerance_is_relative_and_flags_are_exact():
    row = {"steps": 10, "crash": False, "min_distance": 0.1, "mean_distance": 1.0}
    row.update({k: 0 for k in ("crash_step", "violation_steps", "deep_violation_steps",
                               "estimate_lost_step")})
    row.update({k: False for k in ("violation", "deep_violation")})
    row.update({k: 1.0 for k in ("input_variation", "heading_variation", "containment_rate",
                                 "mean_plan_seconds")})
    assert compare_rows(row, {**row, "mean_distance": 1.0 + 5e-10}) == {}
    assert list(compare_rows(row, {**row, "mean_distance": 1.0 + 2e-9})) == ["mean_distance"]
    assert list(compare_rows(row, {**row, "crash": True})) == ["crash"]
    assert list(compare_rows(row, {**row, "steps": 11})) == ["steps"]
    assert compare_rows(row, {**row, "mean_plan_seconds": 9.0}) == {}   # timing: ignored


def test_sampling_is_without_replacement_and_fixed_by_the_seed(tmp_path):
    folder = _tiny_campaign(tmp_path)
    picks = sample_rows(folder, 3, seed=5)
    keys = [(r["seed"], r["controller"]) for _, r in picks]
    assert len(set(keys)) == 3 and keys == [(r["seed"], r["controller"])
                                            for _, r in sample_rows(folder, 3, seed=5)]
    assert len(sample_rows(folder, 10)) == 4


def test_reproduce_refuses_a_folder_that_is_no_results_folder(tmp_path):
    with pytest.raises(InvalidInputError, match=r"neither campaign\.json nor frontier\.json") as i:
        reproduce(tmp_path, stream=None)
    assert i.value.argument == "folder"
    assert main(["reproduce", str(tmp_path / "missing")]) == 2


def test_one_committed_row_reproduces():
    """A row of the committed paper campaign, simulated again (the CI runs every folder)."""
    report = reproduce(RESULTS / "campaign-paper", rows=1, seed=1, stream=None)
    assert report["reproduced"], report


def _compare_reruns():
    return load_script(ROOT / "docs" / "compare_reruns.py", "compare_reruns")


def test_compare_reruns_reports_a_changed_row_as_changed(tmp_path):
    rerun = tmp_path / "campaign-harsh"
    rerun.mkdir()
    with (RESULTS / "campaign-harsh" / "runs.csv").open() as handle:
        rows = list(csv.reader(handle))
    col = rows[0].index("min_distance [m]")
    rows[5][col] = repr(float(rows[5][col]) + 1e-15) if rows[5][col] else "0.5"
    with (rerun / "runs.csv").open("w", newline="") as handle:
        csv.writer(handle).writerows(rows)
    result = _compare_reruns().compare(tmp_path)["campaign-harsh"]
    assert result == {"rows": len(rows) - 1, "compared": len(rows) - 1,
                      "identical": len(rows) - 2}


def test_check_derived_names_a_moved_number():
    module = load_script(ROOT / "benchmarks" / "check_derived.py", "check_derived")
    committed = {"a": [1.0, 2.0, None], "b": {"c": 0.5, "d": True}}
    assert module.differences(committed, json.loads(json.dumps(committed)), 1e-6) == []
    assert module.differences(committed, {"a": [1.0, 2.0 + 1e-9, None],
                                          "b": {"c": 0.5, "d": True}}, 1e-6) == []
    moved = {"a": [1.0, 2.001, None], "b": {"c": 0.5, "d": False}}
    assert module.differences(committed, moved, 1e-6) == [".a[1]: 2.0 -> 2.001",
                                                          ".b.d: True -> False"]
    assert module.differences(committed, {"a": [1.0], "b": {}}, 1e-6) == [
        ".a: 3 entries -> 1", ".b.c: only in one", ".b.d: only in one"]


def test_a_record_without_factory_reproduces_with_the_default_one(tmp_path):
    """campaign.json written before factories were recorded: the walking robot implied."""
    folder = _legacy_copy(tmp_path)
    path = folder / "campaign.json"
    record = json.loads(path.read_text())
    del record["factory"]
    path.write_text(json.dumps(record))
    assert reproduce(folder, rows=1, seed=2, stream=None)["reproduced"]
