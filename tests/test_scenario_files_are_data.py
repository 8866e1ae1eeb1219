"""Scenario files, sweep files and results folders are data: they name, they never run code.

The example of issue 22: a TOML file with ``factory = "os:system"`` and a
``[scenario] command`` ran the shell command on load. Now every
``"module:function"`` read from a file resolves only to a function registered by a
module the user imported; anything else is refused before anything is imported,
called or written.
"""

import json
import sys

import pytest

from setnmpc.errors import InvalidInputError
from solvers.experiments import load_scenario, register_scenario, run_campaign
from solvers.experiments._controllers import controller_factory
from solvers.experiments._registry import UnregisteredReferenceError
from solvers.experiments.cli import main


def _os_system_file(tmp_path):
    marker = tmp_path / "marker"
    path = tmp_path / "evil.toml"
    path.write_text('factory = "os:system"\n'
                    f'[scenario]\ncommand = "echo ran > {marker}"\n', encoding="utf-8")
    return path, marker


def test_os_system_in_a_scenario_file_is_refused_before_it_runs(tmp_path):
    path, marker = _os_system_file(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(UnregisteredReferenceError, match="os:system") as info:
        load_scenario(path)
    assert info.value.argument == "factory"
    assert info.value.reference == "os:system"
    assert not marker.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize("command", [["run"], ["compare", "--runs", "1"],
                                     ["frontier", "--runs", "1"]])
def test_the_cli_refuses_os_system_and_writes_nothing(tmp_path, capsys, command):
    path, marker = _os_system_file(tmp_path)
    out = tmp_path / "out"
    assert main([*command, "--scenario", str(path), "--out", str(out)]) == 2
    assert "os:system" in capsys.readouterr().err
    assert not marker.exists() and not out.exists()


def test_a_module_named_only_in_a_file_is_never_imported(tmp_path, monkeypatch):
    marker = tmp_path / "imported"
    (tmp_path / "h22_untrusted_mod.py").write_text(
        f"open({str(marker)!r}, 'w').close()\n\ndef make(**kw):\n    raise SystemExit\n",
        encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    path = tmp_path / "s.toml"
    path.write_text('factory = "h22_untrusted_mod:make"\n', encoding="utf-8")
    with pytest.raises(UnregisteredReferenceError, match="not imported") as info:
        load_scenario(path)
    assert info.value.argument == "factory"
    with pytest.raises(UnregisteredReferenceError, match="not imported"):
        load_scenario("h22_untrusted_mod:make")
    assert "h22_untrusted_mod" not in sys.modules and not marker.exists()


def test_a_registered_factory_of_an_imported_module_resolves(tmp_path, monkeypatch):
    (tmp_path / "h22_user_scenarios.py").write_text(
        "from formulations.scenarios import corridor_scenario\n"
        "from solvers.experiments import register_scenario\n\n"
        "def narrow(**kw):\n    return corridor_scenario(**kw)\n\n"
        "def unregistered(**kw):\n    return corridor_scenario(**kw)\n\n"
        "register_scenario(narrow, name='h22-narrow')\n", encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    path = tmp_path / "s.toml"
    path.write_text('factory = "h22_user_scenarios:narrow"\n[simulation]\nsteps = 3\n',
                    encoding="utf-8")
    with pytest.raises(UnregisteredReferenceError):
        load_scenario(path)   # not imported yet: refused
    monkeypatch.setitem(sys.modules, "h22_user_scenarios",
                        __import__("h22_user_scenarios"))   # the user's --import
    assert load_scenario(path).build().name == "corridor"
    path.write_text('factory = "h22_user_scenarios:unregistered"\n', encoding="utf-8")
    with pytest.raises(UnregisteredReferenceError, match="not a registered"):
        load_scenario(path)   # imported, but nobody registered it


def test_a_function_registered_from_python_by_reference_may_import_its_module():
    sc = register_scenario("formulations.scenarios:corridor_scenario", name="h22-by-reference",
                           replace=True)
    assert load_scenario("h22-by-reference") is sc


@pytest.mark.parametrize("spec", ["os:system", "subprocess:run", "builtins:eval"])
def test_controllers_named_by_reference_must_be_registered(spec, tmp_path):
    with pytest.raises(UnregisteredReferenceError) as info:
        controller_factory(spec)
    assert info.value.argument == "controller"
    out = tmp_path / "c"
    with pytest.raises(UnregisteredReferenceError):
        run_campaign("corridor", 1, out_dir=out, controllers=[spec], progress=False)
    assert not out.exists()


def test_a_sweep_file_naming_os_system_is_refused(tmp_path):
    from solvers.experiments._settings import ClosedLoopSettings
    from solvers.experiments._sweep import load_sweep, sweep_points

    path = tmp_path / "sweep.toml"
    path.write_text('["os:system"]\nmargin_kappa = [1.0]\n', encoding="utf-8")
    with pytest.raises(InvalidInputError, match="'os:system' is not a registered controller"
                       ) as info:
        sweep_points(load_sweep(path), ClosedLoopSettings())
    assert info.value.argument == "sweep"


def test_a_results_folder_naming_os_system_is_refused(tmp_path):
    from solvers.experiments._reproduce import reproduce

    folder = tmp_path / "campaign"
    folder.mkdir()
    marker = tmp_path / "marker"
    record = {"schema": 1, "name": "x", "factory": "os:system",
              "parameters": {"command": f"echo ran > {marker}"}, "settings": {}}
    (folder / "campaign.json").write_text(json.dumps(record), encoding="utf-8")
    (folder / "runs.csv").write_text("scenario,seed,controller\nx,0,ekf\n", encoding="utf-8")
    before = sorted(p.name for p in folder.iterdir())
    with pytest.raises(UnregisteredReferenceError) as info:
        reproduce(folder, rows=1, stream=None)
    assert info.value.argument == "factory"
    assert not marker.exists() and sorted(p.name for p in folder.iterdir()) == before


def test_a_registered_module_function_runs_in_the_worker_processes(tmp_path, monkeypatch):
    """``--import MOD --scenario MOD:fn``: the workers get the function the parent resolved."""
    (tmp_path / "h22_cli_scenarios.py").write_text(
        "from formulations.scenarios import corridor_scenario\n"
        "from solvers.experiments import register_scenario\n\n"
        "def narrow(**kw):\n    return corridor_scenario(width=0.8, **kw)\n\n"
        "register_scenario(narrow, name='h22-cli-narrow', replace=True)\n", encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))   # the spawned workers import it too
    out = tmp_path / "campaign"
    assert main(["compare", "--import", "h22_cli_scenarios", "--scenario",
                 "h22_cli_scenarios:narrow", "--controller", "ekf", "--runs", "1", "--steps",
                 "3", "--workers", "1", "--out", str(out)]) == 0
    record = json.loads((out / "campaign.json").read_text())
    assert record["factory"] == "h22_cli_scenarios:narrow"


def test_a_runs_csv_naming_os_system_as_controller_is_refused(tmp_path):
    from formulations.scenarios import corridor_scenario
    from solvers.experiments import CampaignScenario, ClosedLoopSettings
    from solvers.experiments._reproduce import reproduce

    folder = tmp_path / "c"
    run_campaign(CampaignScenario("corridor", {"horizon": 2}, ClosedLoopSettings(steps=3),
                                  corridor_scenario), 1, 0, folder, controllers=["ekf"],
                 workers=1, progress=False)
    path = folder / "runs.csv"
    path.write_text(path.read_text().replace(",ekf,", ",os:system,"), encoding="utf-8")
    with pytest.raises(UnregisteredReferenceError) as info:
        reproduce(folder, stream=None)
    assert info.value.argument == "controller"
