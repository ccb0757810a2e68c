"""fmpc sweep (docs/sweeps.md): local pool, Dask, resuming, a killed run."""
import json
import os
import subprocess
import sys
import time

import pytest

import fmpc
from fmpc import study as sweep
from conftest import TIMING, fmpc_bin

TIMING_COLUMNS = {c for c in sweep.metric_columns() if c.split(".")[0] in TIMING}


def write_study(tmp_path, controllers, **extra):
    study = {"scenario": "paper", "controllers": controllers, "set": {"sim.duration": 1.5},
             "grid": {"road.mu": [0.6, 1.0]}, "runs": 1, "seed": 3, **extra}
    path = tmp_path / "study.yaml"
    path.write_text(json.dumps(study))  # JSON is YAML
    return path


def deterministic(rows):
    return sorted(({k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows),
                  key=lambda r: (r["run"], r["controller"]))


@pytest.fixture
def controllers():
    return list(fmpc.controllers())[:2]


def test_local_sweep_rows_equal_individual_runs_and_resume_skips(cli, tmp_path, controllers):
    study = write_study(tmp_path, controllers)
    out = tmp_path / "out"
    proc = subprocess.run([fmpc_bin(), "sweep", study, "--out", out, "--workers", "2",
                           "--no-figures"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "sweep: 4/4 rows" in proc.stderr  # progress lines off a terminal
    rows = sweep.read_results(out / "results.csv")
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["run", "controller", "road.mu", "status", "error"]
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    for r in rows:
        cli("run", "paper", "--controller", r["controller"], "--summary-only", "--quiet",
            "--out", tmp_path / "one", "--set", "sim.duration=1.5", "--set", f"road.mu={r['road.mu']}")
        metrics = json.loads((tmp_path / "one" / "summary.json").read_text())["runs"][0]["metrics"]
        for key, value in sweep._flatten(metrics).items():
            if key not in TIMING_COLUMNS:
                assert r[key] == value, (r["run"], r["controller"], key)
    assert {r["road.mu"] for r in rows} == {0.6, 1.0}
    # sqlite holds the same table
    import sqlite3
    db = sqlite3.connect(out / "results.sqlite")
    assert db.execute("SELECT COUNT(*) FROM results WHERE status = 'ok'").fetchone()[0] == 4
    # resuming runs nothing; a deleted row is run again, alone
    before = (out / "results.csv").read_text()
    again = sweep.run_study(str(study), out=str(out), workers=2, figures=False, progress=False)
    assert (out / "results.csv").read_text() == before and len(again) == 4
    lines = before.splitlines()
    (out / "results.csv").write_text("\n".join(lines[:-1]) + "\n")
    again = sweep.run_study(str(study), out=str(out), workers=2, figures=False, progress=False)
    assert deterministic(again) == deterministic(rows)


def test_dask_local_cluster_gives_the_local_table(tmp_path, controllers):
    distributed = pytest.importorskip("distributed")
    study = write_study(tmp_path, controllers)
    local = sweep.run_study(str(study), out=str(tmp_path / "local"), workers=2, figures=False,
                            progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = sweep.run_study(str(study), out=str(tmp_path / "dask"), dask=cluster.scheduler_address,
                                 figures=False, progress=False)
    assert deterministic(remote) == deterministic(local)


def test_a_killed_run_is_failed_and_the_sweep_completes(tmp_path, controllers, monkeypatch):
    study = write_study(tmp_path, controllers)
    monkeypatch.setenv(sweep.KILL_HOOK, f"1:{controllers[0]}")
    rows = sweep.run_study(str(study), out=str(tmp_path / "out"), workers=2, figures=True,
                           progress=False)
    failed = [r for r in rows if r["status"] == "failed"]
    assert [(r["run"], r["controller"]) for r in failed] == [(1, controllers[0])]
    assert "worker died (signal 9)" in failed[0]["error"]
    assert sum(r["status"] == "ok" for r in rows) == 3
    figures = sorted(os.listdir(tmp_path / "out" / "figures"))
    assert "road.mu.png" in figures and "distribution_rms_lateral_error_m.png" in figures


def test_a_run_past_the_timeout_is_failed(tmp_path, controllers):
    # a 10 s paper run takes well over 0.1 s of CPU (10 000 allocation steps)
    study = write_study(tmp_path, controllers[:1], set={"sim.duration": 10.0})
    rows = sweep.run_study(str(study), out=str(tmp_path / "out"), workers=2, timeout=0.02,
                           figures=False, progress=False)
    assert len(rows) == 2
    assert all(r["status"] == "failed" and r["error"] == "timed out after 0.02 s" for r in rows)


def test_random_draws_depend_on_seed_and_run_only(tmp_path):
    random = {"sim.noise.yaw_rate": {"uniform": [0.0, 0.01]}}
    study = sweep.load_study(write_study(tmp_path, ["fmpc"], runs=3, random=random))
    draws = [sweep.run_overrides(study, r) for r in range(6)]
    assert [d["road.mu"] for d in draws] == [0.6, 0.6, 0.6, 1.0, 1.0, 1.0]
    values = [d["sim.noise.yaw_rate"] for d in draws]
    assert len(set(values)) == 6 and all(0.0 <= v < 0.01 for v in values)
    assert sweep.run_overrides(study, 4) == draws[4]  # a pure function of (seed, run)


def test_bad_study_names_the_key(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("scenario: paper\ngrid: {road.mu: 0.5}\n")
    proc = subprocess.run([sys.executable, "-m", "fmpc.study", path, "--out", tmp_path / "o"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert f"{path}: grid.road.mu: expected a non-empty list of values, got 0.5" in proc.stderr


def test_shipped_studies_load_and_their_overrides_are_valid_keys():
    from conftest import ROOT
    paths = sorted((ROOT / "studies").glob("*.yaml"))
    assert len(paths) >= 3
    for path in paths:
        study = sweep.load_study(str(path))
        assert set(study["controllers"]) <= set(fmpc.controllers()) | {"open_loop"}, path
        for run in (0, sweep.run_count(study) - 1):
            overrides = {**study["set"], **sweep.run_overrides(study, run)}
            fmpc.load_scenario(study["scenario"], overrides)  # raises InputError on a bad key


def _toy_task(task):
    """run_pool's task for the test below: 3 crashes, 6 hangs, others echo."""
    if task == 3:
        os.kill(os.getpid(), 9)
    if task == 6:
        time.sleep(60)
    return {"task": task, "pid": os.getpid()}


def test_the_pool_pipelines_and_a_dead_or_hung_worker_fails_only_its_task():
    # 12 tasks on 2 workers: each worker holds two while more than 2 wait, so
    # a crash (3) and a hang (6) each have a task queued behind them, which
    # must still run, once, elsewhere.
    rows = []
    sweep.run_pool(range(12), _toy_task, lambda task, reason: {"task": task, "failed": reason},
                   2, 1.0, rows.append)
    by_task = {r["task"]: r for r in rows}
    assert len(rows) == 12 and sorted(by_task) == list(range(12))
    assert by_task[3]["failed"] == "worker died (signal 9)"
    assert by_task[6]["failed"] == "timed out after 1 s"
    assert all("pid" in r for t, r in by_task.items() if t not in (3, 6))
