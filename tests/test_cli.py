"""The command line runs end to end."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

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


FAILING_MODULE = '''
import os
import time
from pathlib import Path

import numpy as np
from formulations.scenarios import corridor_scenario
from solvers.experiments import register_controller, register_scenario, CampaignScenario
from solvers.experiments import ClosedLoopSettings


class Boom:
    """Fails at the second step of seed 1 (the campaign's dry run uses the first seed)."""
    name = "boom"

    def reset(self, seed):
        self.seed = seed

    def act(self, step, measurements):
        if self.seed == 1 and step >= 1:
            raise RuntimeError("boom at step 1")
        return np.array([0.02, 0.0])


class Slow:
    """Says it started (a marker file), then takes its time."""
    name = "slow"

    def reset(self, seed):
        pass

    def act(self, step, measurements):
        Path(os.environ["SETNMPC_TEST_MARKER"]).touch()
        time.sleep(0.3)
        return np.array([0.02, 0.0])


def boom(scenario, settings):
    return Boom()


def slow(scenario, settings):
    return Slow()


register_controller("boom", boom)
register_controller("slow", slow)
register_scenario(CampaignScenario("short-corridor", {"width": 0.8},
                                   ClosedLoopSettings(steps=3), corridor_scenario))
'''


@pytest.fixture
def failing_module(tmp_path, monkeypatch):
    """The controllers above importable here and in the campaign's worker processes."""
    (tmp_path / "failing_experiments.py").write_text(FAILING_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    return tmp_path


def test_a_failed_simulation_exits_1_and_keeps_the_finished_runs(failing_module, capsys):
    from solvers.experiments.cli import EXIT_FAILED

    out = failing_module / "campaign"
    code = main(["compare", "--import", "failing_experiments", "--scenario", "short-corridor",
                 "--controller", "boom", "--runs", "2", "--workers", "1", "--out", str(out)])
    assert code == EXIT_FAILED == 1
    err = capsys.readouterr().err
    assert "setnmpc compare: simulation of seed 1, controller 'boom' failed" in err
    assert "boom at step 1" in err and "Traceback" not in err
    assert f"finished runs are kept in {out / 'runs.csv'}" in err
    with (out / "runs.csv").open(newline="") as handle:
        assert [(r["seed"], r["controller"]) for r in csv.DictReader(handle)] == [("0", "boom")]
    assert not (out / "summary.json").exists()


def test_a_failed_frontier_point_exits_1(failing_module, capsys):
    spec = failing_module / "sweep.toml"
    spec.write_text('[boom]\nmargin_kappa = [1.0]\n')
    out = failing_module / "frontier"
    code = main(["frontier", "--import", "failing_experiments", "--scenario", "short-corridor",
                 "--sweep", str(spec), "--runs", "2", "--workers", "1", "--out", str(out)])
    assert code == 1
    err = capsys.readouterr().err
    assert "setnmpc frontier: " in err and "boom at step 1" in err and "Traceback" not in err
    assert f"finished runs are kept under {out}" in err
    assert not (out / "frontier.json").exists()


def _interrupted(command, failing_module, extra):
    """Run ``setnmpc COMMAND`` in a subprocess and Ctrl-C it once a simulation has started
    (the slow controller's marker file exists); the exit code, stderr and out folder."""
    marker = failing_module / "started"
    env = {**os.environ, "PYTHONPATH": str(failing_module), "SETNMPC_TEST_MARKER": str(marker)}
    out = failing_module / command
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from solvers.experiments.cli import main; "
                               "sys.exit(main(sys.argv[1:]))",
         command, "--import", "failing_experiments", "--scenario", "short-corridor",
         "--runs", "3", "--workers", "1", "--out", str(out), *extra],
        cwd=failing_module, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        text=True)
    try:
        for _ in range(1200):  # up to two minutes for the worker to start
            if marker.exists() or proc.poll() is not None:
                break
            time.sleep(0.1)
        assert marker.exists(), proc.communicate(timeout=60)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, stderr, out


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a process: POSIX")
def test_ctrl_c_of_a_campaign_exits_130_and_says_how_to_resume(failing_module):
    code, err, out = _interrupted("compare", failing_module, ["--controller", "slow"])
    assert code == 130, err
    assert f"interrupted: finished runs are kept in {out / 'runs.csv'}; run the same " \
           "command again to resume" in err
    assert "Traceback" not in err
    assert not (out / "summary.json").exists()


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a process: POSIX")
def test_ctrl_c_of_a_frontier_exits_130(failing_module):
    spec = failing_module / "sweep.toml"
    spec.write_text('[slow]\nmargin_kappa = [1.0]\n')
    code, err, out = _interrupted("frontier", failing_module, ["--sweep", str(spec)])
    assert code == 130, err
    assert f"interrupted: finished runs are kept under {out}" in err
    assert "Traceback" not in err
    assert not (out / "frontier.json").exists()
