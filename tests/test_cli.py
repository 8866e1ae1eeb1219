"""The command line runs end to end."""

import csv
import json

import pytest

from solvers.experiments.cli import main


def test_demo_writes_a_figure(tmp_path, capsys):
    out = tmp_path / "demo.png"
    assert main(["demo", "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert "step 6" in capsys.readouterr().out


def test_run_prints_a_table_and_writes_figures(tmp_path, capsys):
    out = tmp_path / "figures"
    assert main(["run", "--steps", "10", "--seed", "3", "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    table = [line for line in stdout.splitlines() if line.startswith("| ")]
    assert [line.split("|")[1].strip() for line in table[2:]] == [
        "sets-of-densities", "ekf", "ekf-margin"]
    assert "min distance" in table[0] and "ms per plan" in table[0]
    figures = sorted(out.glob("*.png"))
    assert figures and all(f.stat().st_size > 10_000 for f in figures)
    assert all(str(f) in stdout for f in figures)


def test_compare_writes_runs_and_summary(tmp_path, capsys):
    out = tmp_path / "campaign"
    assert main(["compare", "--runs", "2", "--seed", "4", "--steps", "10", "--workers", "2",
                 "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"scenario", "runs", "seed", "controllers"}
    assert (summary["scenario"], summary["runs"], summary["seed"]) == ("paper", 2, 4)
    assert list(summary["controllers"]) == ["sets-of-densities", "ekf", "ekf-margin"]
    with (out / "runs.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert sorted((r["seed"], r["controller"]) for r in rows) == sorted(
        (s, c) for s in ("4", "5") for c in summary["controllers"])
    captured = capsys.readouterr()
    assert "| sets-of-densities |" in captured.out
    assert "6/6" in captured.err  # the progress line
    assert (out / "min_distance.png").stat().st_size > 0
    assert "min_distance.png" in captured.out
    # The same command again resumes: nothing left to simulate.
    assert main(["compare", "--runs", "2", "--seed", "4", "--steps", "10",
                 "--out", str(out)]) == 0
    assert "resumed 6 finished simulations" in capsys.readouterr().out
    assert json.loads((out / "summary.json").read_text()) == summary


@pytest.mark.parametrize(("argv", "named"), [
    (["compare", "--runs", "0"], "argument --runs: must be >= 1, got 0"),
    (["compare", "--seed", "1"], "the following arguments are required: --runs"),
    (["compare", "--runs", "2", "--workers", "2", "--scheduler", "tcp://localhost:8786"],
     "argument --scheduler: not allowed with argument --workers"),
    (["compare", "--runs", "2", "--workers", "two"],
     "argument --workers: expected an integer, got 'two'"),
    (["run", "--seed", "-1"], "argument --seed: must be >= 0, got -1"),
    (["run", "--steps", "0"], "argument --steps: must be >= 1, got 0"),
    (["run", "--scenario", "hardest"], "unknown scenario 'hardest'"),
    (["fly"], "argument command: invalid choice: 'fly'"),
])
def test_bad_arguments_exit_2_without_traceback(tmp_path, monkeypatch, capsys, argv, named):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out-dir"
    with_out = argv if argv == ["fly"] else [*argv, "--out", str(out)]
    assert main(with_out) == 2
    err = capsys.readouterr().err
    # the message names the argument and what is wrong with it, on the command's own line
    prefix = "setnmpc: error: " if argv == ["fly"] else f"setnmpc {argv[0]}: error: "
    assert prefix + named in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", [["run"], ["compare", "--runs", "2"]])
def test_invalid_scenario_file_names_the_key_and_writes_nothing(tmp_path, capsys, command):
    path = tmp_path / "bad.toml"
    path.write_text("[scenario]\nhorizon = 3\nsafety_distanse = 0.04\n")
    out = tmp_path / "out"
    assert main([*command, "--scenario", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "safety_distanse" in err and "unknown key" in err and "Traceback" not in err
    assert not out.exists()


def test_corridor_runs_and_compares_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "figures"
    assert main(["run", "--scenario", "corridor", "--steps", "6", "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    table = [line for line in stdout.splitlines() if line.startswith("| ")]
    assert [line.split("|")[1].strip() for line in table[2:]] == [
        "sets-of-densities", "ekf", "ekf-margin"]
    assert sorted(p.name for p in out.glob("*.png")) == ["distance_bias.png", "trajectories.png"]
    campaign = tmp_path / "campaign"
    assert main(["compare", "--scenario", "corridor", "--runs", "1", "--steps", "3",
                 "--controller", "ekf", "--workers", "1", "--out", str(campaign)]) == 0
    summary = json.loads((campaign / "summary.json").read_text())
    assert summary["scenario"] == "corridor" and list(summary["controllers"]) == ["ekf"]


USER_MODULE = '''
import numpy as np
from formulations.scenarios import corridor_scenario
from solvers.experiments import register_controller, register_scenario, CampaignScenario
from solvers.experiments import ClosedLoopSettings


class Straight:
    name = "straight"

    def reset(self, seed):
        pass

    def act(self, step, measurements):
        return np.array([0.02, 0.0])


def straight(scenario, settings):
    return Straight()


register_controller("straight", straight)
register_scenario(CampaignScenario("narrow", {"width": 0.8}, ClosedLoopSettings(steps=4),
                                   corridor_scenario))
'''


def test_user_names_reach_the_command_line(tmp_path, monkeypatch, capsys):
    (tmp_path / "user_experiments.py").write_text(USER_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))  # for the campaign's worker processes
    out = tmp_path / "campaign"
    assert main(["compare", "--import", "user_experiments", "--scenario", "narrow",
                 "--controller", "straight", "--controller", "ekf", "--runs", "2",
                 "--workers", "2", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["scenario"], list(summary["controllers"])) == ("narrow", ["straight", "ekf"])
    capsys.readouterr()
    # refused by name, before anything is written: not the figures' folder, not the cwd
    monkeypatch.chdir(tmp_path)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    figures = tmp_path / "figures"
    assert main(["run", "--scenario", "narrow", "--controller", "nope",
                 "--out", str(figures)]) == 2
    err = capsys.readouterr().err
    assert "setnmpc run: error: unknown controller 'nope'" in err and "Traceback" not in err
    assert not figures.exists()
    assert main(["compare", "--scenario", "narrow", "--controller", "nope", "--runs", "1",
                 "--out", str(tmp_path / "refused")]) == 2
    assert "setnmpc compare: error: unknown controller 'nope'" in capsys.readouterr().err
    assert not (tmp_path / "refused").exists()
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")
                  if "__pycache__" not in p.parts) == [
        p for p in before if "__pycache__" not in p.parts]
