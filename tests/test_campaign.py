"""Monte Carlo campaigns: pool and Dask agree, interrupted campaigns resume, summaries recount."""

import csv
import io
import json
import threading
from concurrent.futures import Executor, ThreadPoolExecutor

import pytest

import solvers.experiments._campaign as campaign
from solvers.experiments import (
    read_runs,
    run_campaign,
    summarize,
    summary_table,
)
from solvers.experiments._campaign import TIMING_KEYS
from solvers.experiments._presets import PRESETS
from solvers.experiments._progress import Progress
from solvers.experiments._runs_csv import RUN_HEADER

SCENARIO = PRESETS["paper"].with_steps(15)
RUNS, SEED = 3, 5


def without_timing(summary):
    return {**summary, "controllers": {
        name: {k: v for k, v in m.items() if k not in TIMING_KEYS}
        for name, m in summary["controllers"].items()}}


@pytest.fixture(scope="module")
def pool_campaign(tmp_path_factory):
    """The reference campaign: a local process pool of two workers."""
    out = tmp_path_factory.mktemp("pool")
    result = run_campaign(SCENARIO, RUNS, SEED, out, workers=2, progress=False)
    return result, out


class CountingSimulate:
    """Stands in for ``simulate`` in threads of this process and counts the calls."""

    def __init__(self, fail_seed=None):
        self.calls = []
        self.fail_seed = fail_seed
        self.lock = threading.Lock()
        self.simulate = campaign.simulate

    def __call__(self, scenario, controller, seed, settings):
        with self.lock:
            self.calls.append((seed, controller))
        if seed == self.fail_seed:
            raise FloatingPointError("planted failure")
        return self.simulate(scenario, controller, seed, settings)


def in_threads(out, runs, **kwargs):
    with ThreadPoolExecutor(max_workers=1) as ex:
        return run_campaign(SCENARIO, runs, SEED, out, executor=ex, progress=False, **kwargs)


#: The walking robot's default controllers (what a campaign without ``controllers`` runs).
DEFAULTS = ("sets-of-densities", "ekf", "ekf-margin")


def test_files_have_the_documented_shape(pool_campaign):
    result, out = pool_campaign
    summary = json.loads((out / "summary.json").read_text())
    assert summary == result.summary
    assert set(summary) == {"scenario", "runs", "seed", "controllers"}
    assert (summary["scenario"], summary["runs"], summary["seed"]) == ("paper", RUNS, SEED)
    assert list(summary["controllers"]) == list(DEFAULTS)
    required = {"runs", "crashes", "runs_with_violation", "deep_violation_runs",
                "violation_steps", "min_distance", "mean_distance", "containment_rate",
                "mean_plan_seconds"}
    for m in summary["controllers"].values():
        assert required <= set(m)
        assert m["runs"] == RUNS
    with (out / "runs.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == RUN_HEADER
    assert "min_distance [m]" in RUN_HEADER and "mean_plan_seconds [s]" in RUN_HEADER
    assert sorted((int(r["seed"]), r["controller"]) for r in rows) == sorted(
        (s, c) for s in range(SEED, SEED + RUNS) for c in DEFAULTS)
    assert all(r["steps"] == "15" for r in rows)
    rows = [{k.split(" [")[0]: v for k, v in r.items()} for r in rows]
    assert (result.simulated, result.resumed) == (RUNS * 3, 0)
    table = result.table()
    assert all(name in table for name in DEFAULTS)
    assert table.count("\n") == 1 + len(DEFAULTS)


def test_summary_equals_a_recount_of_runs_csv(pool_campaign):
    _, out = pool_campaign
    summary = json.loads((out / "summary.json").read_text())
    with (out / "runs.csv").open(newline="") as handle:
        rows = [{k.split(" [")[0]: v for k, v in r.items()} for r in csv.DictReader(handle)]
    for name, m in summary["controllers"].items():
        mine = [r for r in rows if r["controller"] == name]
        flags = {key: [r[key] == "True" for r in mine]
                 for key in ("crash", "violation", "deep_violation")}
        assert m["crashes"] == sum(flags["crash"])
        assert m["runs_with_violation"] == sum(flags["violation"])
        assert m["deep_violation_runs"] == sum(flags["deep_violation"])
        assert m["violation_steps"] == sum(int(r["violation_steps"]) for r in mine)
        assert m["deep_violation_steps"] == sum(int(r["deep_violation_steps"]) for r in mine)
        assert m["min_distance"] == min(float(r["min_distance"]) for r in mine)
        for key in ("mean_distance", "containment_rate", "input_variation",
                    "heading_variation", "mean_plan_seconds"):
            assert m[key] == pytest.approx(sum(float(r[key]) for r in mine) / len(mine),
                                           rel=1e-12)
        assert m["crash_seeds"] == sorted(int(r["seed"]) for r in mine if r["crash"] == "True")


def test_dask_local_cluster_gives_the_same_summary(pool_campaign, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        result = run_campaign(SCENARIO, RUNS, SEED, tmp_path, progress=False,
                              scheduler=cluster.scheduler_address)
    assert without_timing(result.summary) == without_timing(pool_campaign[0].summary)
    assert result.simulated == RUNS * 3


def test_interrupted_campaign_resumes_without_rerunning(pool_campaign, tmp_path, monkeypatch):
    counter = CountingSimulate()
    monkeypatch.setattr(campaign, "simulate", counter)
    first = in_threads(tmp_path, runs=2)
    assert len(counter.calls) == 2 * 3 and first.summary["runs"] == 2
    # A kill in the middle of writing leaves a cut-off last line: that run reruns.
    path = tmp_path / "runs.csv"
    lines = path.read_text().splitlines(keepends=True)
    cut = lines[-1]
    path.write_text("".join(lines[:-1]) + cut[:len(cut) // 2])
    counter.calls.clear()
    resumed = in_threads(tmp_path, runs=RUNS)
    rerun = (int(cut.split(",")[1]), cut.split(",")[2])
    assert sorted(counter.calls) == sorted(
        [rerun] + [(SEED + 2, c) for c in DEFAULTS])
    assert (resumed.simulated, resumed.resumed) == (4, 5)
    assert without_timing(resumed.summary) == without_timing(pool_campaign[0].summary)
    assert len(read_runs(path)) == RUNS * 3
    # Nothing left to do: no simulation at all, the same summary again.
    counter.calls.clear()
    again = in_threads(tmp_path, runs=RUNS)
    assert counter.calls == [] and again.summary == resumed.summary
    # Fewer runs than on disk: the summary covers only the requested seeds.
    fewer = in_threads(tmp_path, runs=1)
    assert counter.calls == [] and all(m["runs"] == 1
                                       for m in fewer.summary["controllers"].values())


def test_failed_simulation_keeps_finished_rows(tmp_path, monkeypatch):
    counter = CountingSimulate(fail_seed=SEED + 1)
    monkeypatch.setattr(campaign, "simulate", counter)
    with pytest.raises(RuntimeError, match=f"seed {SEED + 1}, controller 'sets-of-densities'"):
        in_threads(tmp_path, runs=2)
    rows = read_runs(tmp_path / "runs.csv")
    assert {(r["seed"], r["controller"]) for r in rows} == {(SEED, c) for c in DEFAULTS}
    assert not (tmp_path / "summary.json").exists()


def test_directory_of_another_scenario_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(campaign, "simulate", CountingSimulate())
    in_threads(tmp_path, runs=1)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with ThreadPoolExecutor(1) as ex, pytest.raises(ValueError, match=r"settings\.steps: 15 -> 16"):
        run_campaign(PRESETS["paper"].with_steps(16), 1, SEED, tmp_path, executor=ex,
                     progress=False)
    with ThreadPoolExecutor(1) as ex, pytest.raises(ValueError, match="another scenario"):
        run_campaign(PRESETS["harsh"].with_steps(15), 1, SEED, tmp_path, executor=ex,
                     progress=False)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"runs": 0}, "runs"),
    ({"runs": 2.0}, "runs"),
    ({"seed": -1}, "seed"),
    ({"controllers": ["lqr"]}, r"unknown controller 'lqr'.*ekf-margin"),
    ({"controllers": ["ekf", "ekf"]}, "controllers"),
    ({"workers": 2, "scheduler": "tcp://localhost:8786"}, "not both"),
    ({"workers": 0}, "workers"),
    ({"executor": Executor(), "workers": 2}, "not several"),
])
def test_bad_arguments_write_nothing(tmp_path, kwargs, match):
    args = {"runs": 1, "seed": 0, **kwargs}
    out = tmp_path / "campaign"
    with pytest.raises(ValueError, match=match):
        run_campaign(SCENARIO, out_dir=out, progress=False, **args)
    assert not out.exists()


def test_summary_of_no_rows_and_foreign_header(tmp_path):
    empty = summarize([], "paper", 2, 0, DEFAULTS)
    assert empty["controllers"]["ekf"]["runs"] == 0
    assert empty["controllers"]["ekf"]["mean_distance"] is None
    assert "–" in summary_table(empty)
    path = tmp_path / "runs.csv"
    path.write_text("seed,controller,crash\n0,ekf,False\n")
    with pytest.raises(ValueError, match="columns"):
        read_runs(path)


def test_progress_line_on_a_log_stream():
    stream = io.StringIO()
    bar = Progress(20, done=4, label="paper", stream=stream)
    for _ in range(16):
        bar.advance()
    bar.close()
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("paper  4/20 [") and "20%" in lines[0]
    assert lines[-1].startswith("paper  20/20 [") and "100%" in lines[-1]
    assert len(lines) == 9  # one line per tenth reached, not per item
    silent = io.StringIO()
    Progress(3, stream=silent, enabled=False).advance()
    assert silent.getvalue() == ""


def test_repeated_rows_count_once(pool_campaign):
    _, out = pool_campaign
    rows = read_runs(out / "runs.csv")
    once = summarize(rows, "paper", RUNS, SEED)
    assert summarize(rows + rows[:4], "paper", RUNS, SEED) == once
    assert once == pool_campaign[0].summary


def test_campaign_of_the_code_before_factories_resumes(tmp_path, monkeypatch):
    counter = CountingSimulate()
    monkeypatch.setattr(campaign, "simulate", counter)
    in_threads(tmp_path, runs=1)
    path = tmp_path / "campaign.json"
    record = json.loads(path.read_text())
    del record["factory"]  # how main's campaign.json looked: the walking robot implied
    path.write_text(json.dumps(record))
    counter.calls.clear()
    assert in_threads(tmp_path, runs=1).resumed == 3 and counter.calls == []


def copy_campaign(ref, out):
    """A copy of a finished campaign folder's campaign.json and runs.csv."""
    out.mkdir()
    for name in ("campaign.json", "runs.csv"):
        (out / name).write_text((ref / name).read_text())
    return out


def test_non_finite_metrics_are_empty_cells_and_counted(pool_campaign, tmp_path):
    """A NaN metric never reaches summary.json (which must stay valid JSON)."""
    out = copy_campaign(pool_campaign[1], tmp_path / "nan")
    lines = (out / "runs.csv").read_text().splitlines()
    header = lines[0].split(",")
    cells = lines[1].split(",")
    cells[[h.split(" [")[0] for h in header].index("min_distance")] = "nan"
    (out / "runs.csv").write_text("\n".join([lines[0], ",".join(cells), *lines[2:]]) + "\n")
    result = in_threads(out, RUNS)
    text = (out / "summary.json").read_text()
    json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in summary.json"))
    counted = sum(m["non_finite_values"] for m in result.summary["controllers"].values())
    assert counted == 1
    assert read_runs(out / "runs.csv")[0]["min_distance"] is None


def test_a_second_campaign_on_the_same_folder_is_refused(pool_campaign, tmp_path):
    import os
    import subprocess
    import sys

    out = copy_campaign(pool_campaign[1], tmp_path / "locked")
    (out / ".lock").write_text(str(os.getpid()))          # a live owner
    with pytest.raises(ValueError, match="in use by another campaign"):
        in_threads(out, RUNS)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (out / ".lock").write_text(dead)                       # a stale lock is taken over
    in_threads(out, RUNS)
    assert not (out / ".lock").exists()


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="prctl")
def test_pool_workers_die_with_a_killed_parent(tmp_path):
    """SIGKILL of the campaign process takes its pool workers with it."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = ("from solvers.experiments._campaign import campaign_executor\n"
              "import time\n"
              "with campaign_executor(workers=2) as pool:\n"
              "    list(pool.map(abs, range(4)))\n"
              "    print('ready', flush=True)\n"
              "    time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    children = open(f"/proc/{proc.pid}/task/{proc.pid}/children").read().split()
    assert len(children) >= 2
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.time() + 10
    alive = children
    while alive and time.time() < deadline:
        time.sleep(0.2)
        alive = [c for c in children if os.path.exists(f"/proc/{c}")
                 and "Z" not in open(f"/proc/{c}/stat").read().split()[2]]
    pool_workers = [c for c in alive if "spawn_main" in open(f"/proc/{c}/cmdline").read()
                    and "resource_tracker" not in open(f"/proc/{c}/cmdline").read()]
    assert not pool_workers, f"pool workers still running: {pool_workers}"


@pytest.mark.parametrize("table, match", [
    ("[scenario]\ninputs_deg = []", "inputs_deg must be a non-empty"),
    ("[scenario]\nlandmarks = [[0.0, nan]]", "landmarks must be finite"),
    ('[simulation]\ndistance = "edges"', "cannot run scenario.*'edges' does not accept"),
    ("[simulation]\nfilter_gain_weight = -1.0", "filter_gain_weight must be a finite"),
])
def test_values_that_fail_only_inside_a_run_fail_before_any_file(tmp_path, table, match):
    spec = tmp_path / "bad.toml"
    spec.write_text(f'base = "paper"\n{table}\n')
    out = tmp_path / "campaign"
    with pytest.raises(ValueError, match=match):
        run_campaign(spec, 1, 0, out, workers=1, progress=False)
    assert not out.exists()


def test_reading_runs_never_changes_the_file(tmp_path, pool_campaign):
    _, out = pool_campaign
    path = tmp_path / "runs.csv"
    text = (out / "runs.csv").read_text()
    cut = text[:-20]  # a row cut short, as a kill while writing leaves it
    path.write_text(cut)
    rows = read_runs(path)
    assert path.read_text() == cut
    assert len(rows) == text.count("\n") - 2  # the header and the cut row are not rows


def test_rows_carry_the_campaign_identity(pool_campaign, tmp_path):
    from solvers.experiments._runs_csv import campaign_identity

    _, ref = pool_campaign
    record = json.loads((ref / "campaign.json").read_text())
    rows = read_runs(ref / "runs.csv")
    assert {r["campaign"] for r in rows} == {campaign_identity(record)}
    # the record differs in one setting: another identity
    other = {**record, "settings": {**record["settings"], "margin_kappa": 2.5}}
    assert campaign_identity(other) != campaign_identity(record)


def test_rows_of_another_campaign_are_refused(pool_campaign, tmp_path):
    _, ref = pool_campaign
    out = copy_campaign(ref, tmp_path / "foreign")
    lines = (out / "runs.csv").read_text().splitlines()
    cells = lines[1].split(",")
    cells[-1] = "0123456789abcdef"                       # a row copied from elsewhere
    (out / "runs.csv").write_text("\n".join([lines[0], ",".join(cells), *lines[2:]]) + "\n")
    before = {p.name: p.read_text() for p in out.iterdir()}
    with pytest.raises(ValueError, match="line 2: the row belongs to another campaign"):
        in_threads(out, RUNS)
    assert {p.name: p.read_text() for p in out.iterdir()} == before   # nothing written
    # an older file without identities, but rows of another scenario's name
    legacy = copy_campaign(ref, tmp_path / "renamed")
    text = (legacy / "runs.csv").read_text().splitlines()
    stripped = [",".join(line.split(",")[:-1]) for line in text]
    stripped[1] = stripped[1].replace("paper,", "harsh,", 1)
    (legacy / "runs.csv").write_text("\n".join(stripped) + "\n")
    with pytest.raises(ValueError, match="a row of scenario 'harsh' in a campaign of 'paper'"):
        in_threads(legacy, RUNS)


def test_an_older_file_without_identities_resumes(pool_campaign, tmp_path, monkeypatch):
    _, ref = pool_campaign
    out = copy_campaign(ref, tmp_path / "old")
    text = (out / "runs.csv").read_text().splitlines()
    stripped = [",".join(line.split(",")[:-1]) for line in text[:-1]]  # one run missing
    (out / "runs.csv").write_text("\n".join(stripped) + "\n")
    monkeypatch.setattr(campaign, "simulate", CountingSimulate())
    result = in_threads(out, RUNS)
    assert result.simulated == 1
    rows = read_runs(out / "runs.csv")
    assert len(rows) == RUNS * 3 and all(r["campaign"] is None for r in rows)
