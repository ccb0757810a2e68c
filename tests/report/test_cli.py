#!/usr/bin/python3
"""`fmpc plot DIR` end to end (apps/fmpc/cmd_plot.cpp + figures.cpp).

    test_cli.py FMPC_BINARY

Runs the real binary on a synthetic results folder (make_fixture.py) and checks
exit statuses and messages: success prints "report: <abs path>", a bad CSV
exits 2 naming file and line, a missing interpreter or matplotlib exits 3 with
the install command, a missing DIR argument exits 2.
"""

import os
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURE = os.path.join(HERE, "make_fixture.py")
FMPC = None


def fmpc(*args, env_update=None, cwd=None):
    env = dict(os.environ)
    env.update(env_update or {})
    return subprocess.run([FMPC, *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=300)


class PlotCommandTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="fmpc_plot_cli_")
        cls.dir = os.path.join(cls.tmp, "results")
        subprocess.run([sys.executable, FIXTURE, cls.dir, "--duration", "2"], check=True)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def test_plot_writes_figures_and_prints_report_path(self):
        # relative DIR, as a user types it; FMPC_DATA_DIR without the script:
        # the script is found from the binary's location instead
        proc = fmpc("plot", "results", "--verbose", cwd=self.tmp, env_update={"FMPC_DATA_DIR": self.tmp})
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(proc.stdout, f"report: {os.path.join(self.dir, 'report.html')}\n")
        self.assertTrue(os.path.isfile(os.path.join(self.dir, "figures", "solve_time.png")))
        self.assertFalse(os.path.exists(os.path.join(self.dir, "figures", "solve_time.svg")))  # on request
        self.assertIn(os.path.join("results", "figures", "path.png"), proc.stderr)  # --verbose

    def test_svg_on_request_and_the_paper_style(self):
        d = os.path.join(self.tmp, "styles")
        shutil.copytree(self.dir, d)
        proc = fmpc("plot", d, "--svg")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertTrue(os.path.isfile(os.path.join(d, "figures", "solve_time.svg")))
        proc = fmpc("plot", d, "--style", "paper")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        paper = os.path.join(d, "figures", "paper")
        self.assertEqual(proc.stdout, f"figures: {paper}\n")
        want = ["fig3_lateral_error", "fig4_yaw", "fig5_speed", "fig6_vy_yaw_rate", "fig7_steering",
                "fig8_torques"]
        self.assertEqual(sorted(os.listdir(paper)), [w + ".pdf" for w in want])
        for name in want:
            with open(os.path.join(paper, name + ".pdf"), "rb") as f:
                data = f.read()
            self.assertTrue(data.startswith(b"%PDF"), name)
            self.assertNotIn(b"/Subtype /Image", data, name)  # vector: no raster inside
        with open(os.path.join(d, ".fmpc-manifest"), encoding="utf-8") as f:
            self.assertIn("figures/paper/fig3_lateral_error.pdf", f.read().splitlines())
        proc = fmpc("plot", d, "--style", "poster")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("--style", proc.stderr)

    def test_bad_csv_exits_2_naming_the_file_and_line(self):
        d = os.path.join(self.tmp, "bad")
        shutil.copytree(self.dir, d)
        path = os.path.join(d, "fmpc.csv")
        with open(path) as f:
            lines = f.read().split("\n")
        lines[10] = lines[10].rsplit(",", 3)[0]
        with open(path, "w") as f:
            f.write("\n".join(lines))
        proc = fmpc("plot", d)
        self.assertEqual(proc.returncode, 2)
        self.assertIn(f"{path}:11: expected 50 fields as in the header, got 47", proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)
        self.assertEqual(proc.stdout, "")

    def test_missing_folder_exits_2(self):
        proc = fmpc("plot", os.path.join(self.tmp, "nope"))
        self.assertEqual(proc.returncode, 2)
        self.assertIn("no such directory", proc.stderr)

    def test_missing_interpreter_says_how_to_install(self):
        proc = fmpc("plot", self.dir, env_update={"FMPC_PYTHON": os.path.join(self.tmp, "no_python3")})
        self.assertEqual(proc.returncode, 3)
        self.assertIn("apt-get install python3 python3-matplotlib", proc.stderr)
        self.assertIn("make deps", proc.stderr)

    def test_missing_matplotlib_says_how_to_install(self):
        fake = os.path.join(self.tmp, "fake")
        os.makedirs(os.path.join(fake, "matplotlib"), exist_ok=True)
        with open(os.path.join(fake, "matplotlib", "__init__.py"), "w") as f:
            f.write("raise ImportError('No module named matplotlib', name='matplotlib')\n")
        proc = fmpc("plot", self.dir, env_update={"PYTHONPATH": fake})
        self.assertEqual(proc.returncode, 3)
        self.assertIn("apt-get install python3-matplotlib", proc.stderr)
        self.assertIn("The CSV files and summary.json are unaffected", proc.stderr)

    def test_dir_is_required(self):
        proc = fmpc("plot")
        self.assertEqual(proc.returncode, 2)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    FMPC = os.path.abspath(sys.argv.pop(1))
    unittest.main()
