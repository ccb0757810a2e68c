#!/usr/bin/python3
"""Figures and report.html of an fmpc results folder (docs/figures.md).

    /usr/bin/python3 python/fmpc_report.py DIR [--formats png,svg] [--no-html] [--quiet] [--verbose]

Reads DIR/<controller>.csv, DIR/reference.csv and DIR/summary.json (contract:
docs/outputs.md), writes DIR/figures/<name>.png and .svg and DIR/report.html,
each under a temporary name renamed when complete, then prints
"report: <absolute path>" (unless --quiet).

Exit status: 0 done; 2 bad results folder (the message names the file, line
and column); 3 matplotlib or numpy missing (the message says how to install
them); 1 anything else.
"""

import sys

sys.dont_write_bytecode = True  # never leave __pycache__ in the source tree or share/fmpc

import argparse  # noqa: E402
import os  # noqa: E402
import time  # noqa: E402

EXIT_BAD_INPUT = 2
EXIT_MISSING_DEPENDENCY = 3
INSTALL_HINT = ("install them with `sudo apt-get install python3-matplotlib python3-numpy` "
                "(or `make deps` in the fmpc source tree)")


def main(argv):
    parser = argparse.ArgumentParser(
        prog="fmpc_report.py", description="Figures and report.html of an fmpc results folder.")
    parser.add_argument("dir", help="results folder written by fmpc run / fmpc compare")
    parser.add_argument("--formats", default="png,svg", help="comma-separated: png, svg (default both)")
    parser.add_argument("--no-html", action="store_true", help="figures only, no report.html")
    parser.add_argument("--quiet", action="store_true",
                        help="do not print the report line (fmpc prints it itself)")
    parser.add_argument("--verbose", action="store_true",
                        help="list the files written, with timings (on stderr)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # argparse exits 2 on bad usage, 0 on --help
        return int(stop.code or 0)
    formats = tuple(f.strip() for f in args.formats.split(",") if f.strip())
    unknown = [f for f in formats if f not in ("png", "svg")]
    if unknown or not formats:
        print(f"fmpc: --formats: expected png and/or svg, got '{args.formats}'", file=sys.stderr)
        return EXIT_BAD_INPUT

    if not os.path.isdir(args.dir):  # before the slow imports: fail fast
        print(f"fmpc: {args.dir}: not a results folder (no such directory)", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        import numpy  # noqa: F401
        import matplotlib  # noqa: F401
    except ImportError as err:
        print(f"fmpc: figures not written: {sys.executable} cannot import {err.name or 'matplotlib'} "
              f"({err}); {INSTALL_HINT}. The CSV files and summary.json are unaffected.",
              file=sys.stderr)
        return EXIT_MISSING_DEPENDENCY

    import fmpc_figures
    import fmpc_html
    import fmpc_results

    start = time.perf_counter()
    log = (lambda text: print(text, file=sys.stderr)) if args.verbose else None
    try:
        results = fmpc_results.load(args.dir)
    except fmpc_results.ResultsError as err:
        print(f"fmpc: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    loaded = time.perf_counter()
    try:
        figures = fmpc_figures.write_figures(results, formats, log)
        report = None
        if not args.no_html:
            report = fmpc_html.write_report(results, figures, fmpc_figures.colour_of(results))
    except OSError as err:
        print(f"fmpc: cannot write into {args.dir}: {err.filename}: {err.strerror}", file=sys.stderr)
        return 1
    done = time.perf_counter()
    if log:
        log(f"loaded {len(results.runs)} run(s) in {loaded - start:.2f} s, "
            f"wrote {len(figures)} figure(s) and the report in {done - loaded:.2f} s")
    if report and not args.quiet:
        print(f"report: {os.path.abspath(report)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
