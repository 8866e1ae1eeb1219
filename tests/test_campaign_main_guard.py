"""A campaign started from a script without ``if __name__ == "__main__":`` is refused.

The local pool's workers are spawned and import the script again; an unguarded
campaign call would run once more in each of them. The parent refuses it before
anything runs (naming the script's line), and a main module whose file does not
exist (a script on standard input); a worker that gets there anyway refuses it
while it imports the script, and a pool that breaks anyway says why.
"""

import multiprocessing
import subprocess
import sys
import textwrap
import types
from concurrent.futures import Executor, Future
from concurrent.futures.process import BrokenProcessPool

import pytest

import solvers.experiments._campaign as campaign
from setnmpc.errors import CampaignError
from solvers.experiments import run_campaign
from solvers.experiments._main_guard import _guarded_lines
from solvers.experiments._presets import PRESETS

SCENARIO = PRESETS["paper"].with_steps(5)
CALL = ('run_campaign(PRESETS["paper"].with_steps(5), 2, 0, "out/campaign", '
        'controllers=["ekf"], workers=2, progress=False)')
HEADER = ("from solvers.experiments import run_campaign\n"
          "from solvers.experiments._presets import PRESETS\n\n")


def run_script(tmp_path, body):
    script = tmp_path / "my_campaign.py"
    script.write_text(HEADER + textwrap.dedent(body), encoding="utf-8")
    return script, subprocess.run([sys.executable, str(script)], cwd=tmp_path,
                                  capture_output=True, text=True, timeout=300)


def test_an_unguarded_script_is_refused_before_anything_runs(tmp_path):
    script, proc = run_script(tmp_path, CALL + "\nprint('finished')\n")
    assert proc.returncode == 1, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("setnmpc.errors.CampaignError: run_campaign is called from "
                           f"{script}, line 4, outside `if __name__ == \"__main__\":`"), last
    assert "put the campaign call under `if __name__ == \"__main__\":`" in last
    assert "BrokenProcessPool" not in proc.stderr and "in use" not in proc.stderr
    assert "finished" not in proc.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my_campaign.py"]


def test_a_guarded_script_runs_its_campaign_on_the_pool(tmp_path):
    _, proc = run_script(tmp_path, "if __name__ == '__main__':\n    " + CALL
                         + "\n    print('finished')\n")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "finished"
    rows = (tmp_path / "out" / "campaign" / "runs.csv").read_text().splitlines()
    assert len(rows) == 1 + 2


def run_as_main(monkeypatch, path, source, spec_name):
    """Run ``source`` as the main module (file ``path``, ``python -m spec_name`` or, for
    ``None``, a script), in this process: what the guard reads of ``sys.modules``."""
    main = types.ModuleType("__main__")
    main.__file__ = str(path)
    main.__spec__ = None if spec_name is None else types.SimpleNamespace(name=spec_name)
    monkeypatch.setitem(sys.modules, "__main__", main)
    exec(compile(source, str(path), "exec"), main.__dict__)


GUARD_ONLY = ("from solvers.experiments._main_guard import check_main_guard\n\n"
              "check_main_guard('run_campaign')\n")


@pytest.mark.parametrize("spec_name, refused", [
    (None, True),                 # python mine.py: the workers run the file again
    ("mine", True),               # python -m mine: the workers import mine again
    ("mine.__main__", False),     # python -m mine (a package): the workers skip it
])
def test_the_guard_is_checked_as_the_workers_import_the_main_module(
        tmp_path, monkeypatch, spec_name, refused):
    path = tmp_path / "mine.py"
    path.write_text(GUARD_ONLY)
    if refused:
        with pytest.raises(CampaignError, match="line 3, outside") as info:
            run_as_main(monkeypatch, path, GUARD_ONLY, spec_name)
        assert info.value.reason == "main-guard"
    else:
        run_as_main(monkeypatch, path, GUARD_ONLY, spec_name)
    guarded = "if __name__ == '__main__':\n    " + GUARD_ONLY.replace("\n\n", "\n    ")
    path.write_text(guarded)
    _guarded_lines.cache_clear()
    run_as_main(monkeypatch, path, guarded, spec_name)   # never refused under the guard


def test_a_script_on_standard_input_is_refused_before_anything_runs(tmp_path, monkeypatch):
    """``python - < script.py``: no worker could import a main module without a file."""
    with pytest.raises(CampaignError, match="'<stdin>' does not exist") as info:
        run_as_main(monkeypatch, "<stdin>", GUARD_ONLY, None)
    assert info.value.reason == "main-file"


def test_a_worker_importing_the_script_refuses_the_call(tmp_path, monkeypatch):
    """What a spawned worker sees while it imports the main script (multiprocessing's flag)."""
    monkeypatch.setattr(multiprocessing.current_process(), "_inheriting", True, raising=False)
    with pytest.raises(CampaignError, match="called in a worker process") as info:
        run_campaign(SCENARIO, 2, 0, tmp_path / "out", controllers=["ekf"], workers=2,
                     progress=False)
    assert info.value.reason == "main-guard"
    assert list(tmp_path.iterdir()) == []


class BrokenPool(Executor):
    """An executor whose every task ends as a dead worker's does."""

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        future.set_exception(BrokenProcessPool("a process was terminated abruptly"))
        return future


def test_a_broken_pool_says_what_to_check():
    task = campaign.CampaignTask(SCENARIO, 0, "ekf")
    with pytest.raises(CampaignError, match=r"outside `if __name__ == \"__main__\":`") as info:
        list(campaign._as_finished(BrokenPool(), [task]))
    assert info.value.reason == "worker-died"
    assert isinstance(info.value, RuntimeError)
    assert isinstance(info.value.__cause__, BrokenProcessPool)


def test_the_guard_is_read_from_the_source(tmp_path):
    path = tmp_path / "s.py"
    path.write_text("import x\nx.run()\nif __name__ == '__main__':\n    x.run(\n        1)\n"
                    "if '__main__' == __name__ and True:\n    x.run()\n")
    assert _guarded_lines(str(path)) == {4, 5, 7}
    other = tmp_path / "t.py"   # a guard this reading does not know: not checked
    other.write_text("import sys\nif __name__ != '__main__':\n    sys.exit()\nrun()\n")
    assert _guarded_lines(str(other)) is None
