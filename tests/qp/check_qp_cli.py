#!/usr/bin/python3
"""Checks `fmpc qp` (DESIGN.md section 11): text and --json output on a
Maros-Meszaros file against its reference objective, and exit status 2 with a
file:line message for a malformed file.  Usage: check_qp_cli.py FMPC DATA_DIR"""
import json
import os
import subprocess
import sys
import tempfile

fmpc, data = sys.argv[1], sys.argv[2]
hs21 = os.path.join(data, "maros_meszaros", "txt", "HS21.txt")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


for solver in ("active_set", "interior_point", "dual_active_set"):
    run = subprocess.run([fmpc, "qp", hs21, "--solver", solver, "--json"],
                         capture_output=True, text=True)
    check(run.returncode == 0, f"{solver} --json exit {run.returncode}: {run.stderr}")
    doc = json.loads(run.stdout)
    check(set(doc) == {"status", "objective", "iterations", "solve_time_us", "x"},
          f"keys {sorted(doc)}")
    check(doc["status"] == "solved", f"status {doc['status']}")
    check(abs(doc["objective"] - (-99.96)) <= 1e-6, f"objective {doc['objective']}")
    check(isinstance(doc["iterations"], int), "iterations is an integer")
    check(doc["solve_time_us"] >= 0, "solve time")
    check(len(doc["x"]) == 2 and abs(doc["x"][0] - 2) < 1e-6 and abs(doc["x"][1]) < 1e-6,
          f"x {doc['x']}")

text = subprocess.run([fmpc, "qp", hs21], capture_output=True, text=True)
check(text.returncode == 0, "text exit status")
lines = dict(line.split(None, 1) for line in text.stdout.splitlines() if line.strip())
check(lines.get("status", "").strip() == "solved", f"text status: {text.stdout}")
check(abs(float(lines.get("objective", "nan")) + 99.96) <= 1e-6, f"text objective: {text.stdout}")

with tempfile.TemporaryDirectory() as tmp:
    bad = os.path.join(tmp, "bad.txt")
    with open(hs21) as src, open(bad, "w") as dst:
        dst.write(src.read().replace("0 0 0.02", "0 0 zero", 1))
    with open(bad) as f:
        line = next(i for i, l in enumerate(f, 1) if "zero" in l)
    run = subprocess.run([fmpc, "qp", bad], capture_output=True, text=True)
    check(run.returncode == 2, f"bad file exit {run.returncode}")
    check(f"{bad}:{line}:" in run.stderr and "'zero'" in run.stderr, f"message: {run.stderr}")
    run = subprocess.run([fmpc, "qp", os.path.join(tmp, "missing.txt")], capture_output=True, text=True)
    check(run.returncode == 2 and "missing.txt" in run.stderr, f"missing file: {run.stderr}")
    run = subprocess.run([fmpc, "qp", hs21, "--solver", "simplex"], capture_output=True, text=True)
    check(run.returncode == 2 and "--solver" in run.stderr, f"bad solver: {run.stderr}")

for f in failures:
    print("FAIL:", f)
sys.exit(1 if failures else 0)
