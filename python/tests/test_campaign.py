"""scripts/campaign.py (docs/reliability.md): the randomized closed-loop campaign
on the sweep tool's pool, in process and one fmpc process per draw."""
import csv
import os
import pathlib
import stat
import subprocess
import sys

import fmpc
from conftest import ROOT, fmpc_bin

CAMPAIGN = ROOT / "scripts" / "campaign.py"
PACKAGE = pathlib.Path(fmpc.__file__).resolve().parents[1]


def campaign(tmp_path, *args, env=None):
    proc = subprocess.run([sys.executable, CAMPAIGN, "--runs", "8", "--seed", "1",
                           "--max-duration", "0.1", "--jobs", "2", "--package", PACKAGE,
                           "--out", tmp_path / "out", *map(str, args)],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, **(env or {})})
    with open(tmp_path / "out" / "runs.csv", newline="", encoding="utf-8") as f:
        return proc, {int(r["run"]): r for r in csv.DictReader(f)}


def test_in_process_and_one_process_per_draw_end_alike(tmp_path):
    proc, inside = campaign(tmp_path / "a")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    proc, outside = campaign(tmp_path / "b", "--fmpc", fmpc_bin())
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert sorted(inside) == list(range(8))
    for i, row in inside.items():
        assert row["termination"] in ("finished", "duration_before_laps"), row
        assert (row["controller"], row["termination"], row["completed"]) == \
            (outside[i]["controller"], outside[i]["termination"], outside[i]["completed"])
        # the unsolved QPs and fallbacks are counted alike (a number for every run)
        assert (row["qp_failures"], row["fallbacks"]) == \
            (outside[i]["qp_failures"], outside[i]["fallbacks"]), row
        assert row["qp_failures"].isdigit() and row["fallbacks"].isdigit(), row
    # every drawn controller is one of the factory's (no "bad input" by a stale name)
    assert {r["controller"] for r in inside.values()} <= set(fmpc.controllers()) | {"open-loop"}


def test_a_crashed_and_a_hung_worker_are_failures_and_the_campaign_completes(tmp_path):
    # 5 s: a 0.1 s run takes ~20 ms; 2 s failed once under the full ctest -j2
    # (IPOPT tests beside it), where a worker's first draw also pays its start-up
    proc, rows = campaign(tmp_path, "--timeout", "5",
                          env={"FMPC_CAMPAIGN_TEST_FAULT": "2:crash,5:hang"})
    assert proc.returncode == 1
    assert sorted(rows) == list(range(8))
    assert rows[2]["status"] == "crash" and rows[2]["problem"] == "worker died (signal 11)"
    assert rows[5]["status"] == "timeout" and rows[5]["problem"] == "hang: no end within 5 s"
    assert [r for i, r in rows.items() if i not in (2, 5) and r["problem"]] == []
    # the report repeats each failed run by its fmpc command line
    assert f"FAILED run 2: worker died (signal 11)\n  {rows[2]['command']}" in proc.stdout
    assert rows[2]["command"].split()[1:3] == ["run", rows[2]["scenario"]]
    assert "FAILED run 5: hang" in proc.stdout


def test_a_crashing_fmpc_process_is_a_failure_with_its_command_line(tmp_path):
    fake = tmp_path / "fmpc"
    fake.write_text(f"#!/bin/sh\ncase \"$*\" in *runs/00003*) kill -SEGV $$;; esac\n"
                    f"exec {fmpc_bin()} \"$@\"\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    proc, rows = campaign(tmp_path, "--fmpc", fake)
    assert proc.returncode == 1
    assert rows[3]["problem"].startswith("exit -11") and rows[3]["command"].startswith(str(fake))
    assert "FAILED run 3: exit -11" in proc.stdout
    assert sum(bool(r["problem"]) for r in rows.values()) == 1
