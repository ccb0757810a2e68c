"""The Python API against the CLI and the C++ runner (docs/python.md)."""
import json

import numpy as np
import pytest

import fmpc
from conftest import without_timing

SHORT = {"sim.duration": 3.0}


def first_controllers(n=2):
    return list(fmpc.controllers())[:n]


def test_run_metrics_equal_the_cli_summary_bit_for_bit(cli, tmp_path):
    for name in first_controllers():
        cli("run", "paper", "--controller", name, "--out", tmp_path / name, "--summary-only",
            "--quiet", "--set", "sim.duration=3")
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        cli_metrics = summary["runs"][0]["metrics"]
        result = fmpc.run(fmpc.load_scenario("paper", SHORT), name)
        assert without_timing(result.metrics) == without_timing(cli_metrics)
        assert set(result.metrics) == set(cli_metrics)


def test_python_closed_loop_reproduces_the_runner_log():
    for name in first_controllers():
        for extra in ({}, {"sim.noise.yaw_rate": 0.002}):  # continuous and held feedforward
            sc = fmpc.load_scenario("paper", {**SHORT, "sim.log_period": 0.001, **extra})
            loop = fmpc.closed_loop(sc, name)
            log = fmpc.run(sc, name).log
            assert loop["truth"].shape[0] == len(log["t"])
            for i, column in enumerate(fmpc.MEASUREMENT_FIELDS):
                np.testing.assert_array_equal(loop["truth"][:, i], log[column], err_msg=column)
            for i, column in enumerate(("fx_cmd", "fy_cmd", "mz_cmd")):
                np.testing.assert_array_equal(loop["force"][:, i], log[column], err_msg=column)


def test_python_open_loop_plant_reproduces_the_runner_log():
    sc = fmpc.load_scenario("step_steer", {"sim.duration": 2.0, "sim.log_period": 0.001})
    sim = fmpc.Simulation(sc)
    plant = fmpc.Plant(sim)
    truth = []
    for _ in range(sim.steps + 1):
        truth.append(plant.measure())
        plant.command([0.0, 0.0, 0.0], open_loop=True)  # the manoeuvre at plant.t
        plant.advance([0.0, 0.0, 0.0])
    log = fmpc.run(sc, "open_loop").log
    truth = np.array(truth)[: len(log["t"])]
    assert abs(log["psi"][-1]) > 1e-3  # the step steer turned the car
    for i, column in enumerate(fmpc.MEASUREMENT_FIELDS):
        np.testing.assert_array_equal(truth[:, i], log[column], err_msg=column)


def test_errors_are_input_errors_with_the_cli_message(cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nroad:\n  mu: 9\n")
    cases = [(["paper", "--set", "road.mu=7"], lambda: fmpc.load_scenario("paper", {"road.mu": 7})),
             ([bad], lambda: fmpc.load_scenario(bad)),
             (["paper", "--set", "sim.log_period=0.0015"],
              lambda: fmpc.run(fmpc.load_scenario("paper", ["sim.log_period=0.0015"]), "fmpc"))]
    for args, call in cases:
        proc = cli("run", *args, "--out", tmp_path / "x", "--quiet", check=False)
        assert proc.returncode == 2
        with pytest.raises(fmpc.InputError) as err:
            call()
        assert isinstance(err.value, ValueError)
        assert proc.stderr.strip() == "fmpc: " + str(err.value)


def test_log_arrays_own_their_columns_without_a_second_copy():
    result = fmpc.run(fmpc.load_scenario("paper", {"sim.duration": 0.5}), "fmpc")
    e = result.log["e"]
    assert e.dtype == np.float64 and result.log["mpc_step"].dtype == np.int32
    assert not e.flags.owndata and type(e.base).__name__ == "PyCapsule"  # the C++ vector
    assert len(e) == 51  # 0.5 s at the default 10 ms log
    frame = result.log_frame()
    assert list(frame.columns) == list(result.log)


def test_compare_writes_a_folder_the_figures_read(tmp_path):
    import importlib.util  # python/fmpc_results.py, without python/ on sys.path (its fmpc/
    # is the source of the package, without _core)
    from conftest import ROOT
    spec = importlib.util.spec_from_file_location("fmpc_results", ROOT / "python" / "fmpc_results.py")
    fmpc_results = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fmpc_results)
    names = first_controllers()
    runs = fmpc.compare(fmpc.load_scenario("paper", {"sim.duration": 1.0}), names,
                        out=tmp_path, log_format="npz")
    assert list(runs) == names
    results = fmpc_results.load(str(tmp_path))
    assert [r.controller for r in results.runs] == names
    np.testing.assert_array_equal(results.runs[0]["e"], runs[names[0]].log["e"])


def test_npz_and_csv_logs_hold_the_same_numbers(cli, tmp_path):
    for fmt in ("csv", "npz"):
        cli("run", "paper", "--out", tmp_path / fmt, "--log-format", fmt, "--no-figures",
            "--quiet", "--set", "sim.duration=2")
    name = json.loads((tmp_path / "csv" / "summary.json").read_text())["runs"][0]["controller"]
    header = (tmp_path / "csv" / f"{name}.csv").read_text().splitlines()[0].split(",")
    archive = np.load(tmp_path / "npz" / f"{name}.npz")
    assert archive.files == header
    import zipfile  # a valid zip: every entry's CRC-32 checks, deflated (zlib) or stored
    with zipfile.ZipFile(tmp_path / "npz" / f"{name}.npz") as z:
        assert z.testzip() is None
        assert {i.compress_type for i in z.infolist()} <= {zipfile.ZIP_DEFLATED, zipfile.ZIP_STORED}
    text = np.loadtxt(tmp_path / "csv" / f"{name}.csv", delimiter=",", skiprows=1, dtype=str)
    for i, column in enumerate(header):
        if column in ("solve_time_us", "step_time_us"):
            continue
        if archive[column].dtype.kind == "U":
            assert list(archive[column]) == list(text[:, i])
        else:  # the CSV prints 9 significant digits
            np.testing.assert_allclose(archive[column], text[:, i].astype(float), rtol=1e-8,
                                       atol=0, err_msg=column)


def test_summary_only_writes_the_summary_alone(cli, tmp_path):
    cli("compare", "paper", "--out", tmp_path, "--summary-only", "--quiet", "--set",
        "sim.duration=1")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".fmpc-manifest", "summary.json"]
    runs = json.loads((tmp_path / "summary.json").read_text())["runs"]
    assert all("csv" not in r and "npz" not in r for r in runs)


def test_allocator_meets_a_small_force_request():
    sc = fmpc.load_scenario("paper")
    alloc = fmpc.Allocator(sc)
    fz = 9.81 * 1500 / 4
    feedback = np.zeros((4, 8))
    feedback[:, 2] = fz          # static loads
    feedback[:, 6] = 15.0        # wheel-centre speed
    feedback[:, 1] = 15.0 / 0.3  # rolling
    out = alloc.allocate([500.0, 300.0, 100.0], feedback, 1.0)
    assert out["ok"]
    # B F* = u* up to the regularised least squares: a request far inside the
    # limits is met to 1e-4 of its size (an unmet one leaves ~100 %)
    assert np.abs(out["residual"]).max() < 1e-4 * 500.0
    assert np.all(np.isfinite(out["steer"])) and np.all(np.isfinite(out["torque"]))


def test_named_controller_classes_step_like_the_factory_controller():
    sc = fmpc.load_scenario("paper", {"sim.duration": 1.0})
    for cls in (fmpc.FmpcController, fmpc.LtvController):
        if cls.default_name not in fmpc.controllers():
            continue
        ctrl = cls(sc)
        twin = fmpc.Controller(fmpc.Simulation(sc), cls.default_name)
        m = fmpc.Plant(ctrl.simulation).measure()
        for c in (ctrl, twin):
            c.reset(m, 0.0)
        a, b = ctrl.step(m, 0.0), twin.step(m, 0.0)
        assert a["status"] == b["status"] == "solved"
        np.testing.assert_array_equal(a["force"], b["force"])
        assert np.all(np.isfinite(ctrl.force(m, 0.0)))
    with pytest.raises(fmpc.InputError):
        fmpc.FmpcController(sc, "no_such_controller")
