"""Shared fixtures of the fmpc Python tests (run by ctest: python_tests)."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TIMING = ("wall_time_s", "solve_time_us", "step_time_us")  # measured, differ run to run


def fmpc_bin():
    return os.environ.get("FMPC_BIN") or str(ROOT / "build" / "bin" / "fmpc")


@pytest.fixture
def cli():
    """Runs the fmpc CLI; returns the CompletedProcess (text)."""
    def run(*args, check=True):
        proc = subprocess.run([fmpc_bin(), *map(str, args)], capture_output=True, text=True,
                              timeout=300)
        if check and proc.returncode != 0:
            raise AssertionError(f"fmpc {' '.join(map(str, args))}: {proc.returncode}\n{proc.stderr}")
        return proc
    return run


def without_timing(metrics):
    return {k: v for k, v in metrics.items() if k not in TIMING}
