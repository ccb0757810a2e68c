#!/usr/bin/python3
"""Figures and report.html of an fmpc results folder (docs/figures.md).

    /usr/bin/python3 python/fmpc_report.py DIR [--formats png[,svg]] [--style screen|paper]
                                           [--no-html] [--quiet] [--verbose]

Reads DIR/<controller>.csv, DIR/reference.csv and DIR/summary.json (contract:
docs/outputs.md), writes DIR/figures/<name>.png (and .svg with --formats
png,svg) and DIR/report.html, each under a temporary name renamed when
complete, then prints "report: <absolute path>" (unless --quiet).
--style paper writes the paper's Figs. 3-8 of two controllers as vector PDF
(and SVG with svg in --formats) into DIR/figures/paper/ instead, and leaves
the report and the screen figures alone.

Records the files it wrote in DIR/.fmpc-manifest (docs/outputs.md), so that
a later `fmpc run` into DIR removes exactly those and nothing of the user's.

Exit status: 0 done; 2 bad results folder (the message names the file, line
and column); 3 matplotlib or numpy missing (the message says how to install
them); 4 the folder could not be written (the message names the cause and
the file); 130 interrupted (SIGINT or SIGTERM; no temporary left); 1 anything else.
"""

import sys

sys.dont_write_bytecode = True  # never leave __pycache__ in the source tree or share/fmpc

import argparse  # noqa: E402
import os  # noqa: E402
import signal  # noqa: E402
import time  # noqa: E402

EXIT_BAD_INPUT = 2
EXIT_MISSING_DEPENDENCY = 3
EXIT_WRITE_FAILED = 4  # could not write into the folder; the one-line message names the cause
INSTALL_HINT = ("install them with `sudo apt-get install python3-matplotlib python3-numpy` "
                "(or `make deps` in the fmpc source tree)")


MANIFEST = ".fmpc-manifest"


def describe_os_error(err):
    """One line naming the cause and, when known, the file: 'No space left on
    device (writing out/paper/figures/path.png)'."""
    cause = err.strerror or str(err) or type(err).__name__
    return f"{cause} (writing {err.filename})" if err.filename else cause


def update_manifest(directory, written, removed):
    """Adds `written` to and drops `removed` from DIR/.fmpc-manifest (the files
    fmpc wrote in the folder, docs/outputs.md), atomically."""
    path = os.path.join(directory, MANIFEST)
    header, entries = [], []
    if os.path.isfile(path) and not os.path.islink(path):
        with open(path, encoding="utf-8", errors="replace") as f:
            for line in f.read().splitlines():
                (header if line.startswith("#") else entries).append(line)
    if not header:
        header = ["# fmpc results manifest (docs/outputs.md): the files fmpc wrote in this folder.",
                  "# A later run into this folder removes only these; anything else is never touched."]
    entries = [e for e in entries if e and e not in removed]
    entries += [w for w in written if w not in entries]
    tmp = os.path.join(directory, f"{MANIFEST}.tmp-{os.getpid()}")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write("\n".join(header + entries) + "\n")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _interrupted(signum, frame):
    """SIGINT/SIGTERM: raise KeyboardInterrupt once, so that the temporaries are
    removed; further signals are ignored so they cannot cut that cleanup short."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise KeyboardInterrupt


def _paper(args, results, formats, log):
    """--style paper: vector figures into DIR/figures/paper/, recorded in the manifest."""
    import fmpc_figures

    vector = fmpc_figures.PAPER_FORMATS + (("svg",) if "svg" in formats else ())
    try:
        written = fmpc_figures.write_paper_figures(results, vector, log)
        update_manifest(args.dir, sorted(written), [])
    except OSError as err:
        print(f"fmpc: figures not written: {describe_os_error(err)}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    if not args.quiet:
        print(f"figures: {os.path.abspath(os.path.join(args.dir, fmpc_figures.PAPER_DIR))}")
    return 0


def main(argv):
    signal.signal(signal.SIGINT, _interrupted)
    signal.signal(signal.SIGTERM, _interrupted)
    parser = argparse.ArgumentParser(
        prog="fmpc_report.py", description="Figures and report.html of an fmpc results folder.")
    parser.add_argument("dir", help="results folder written by fmpc run / fmpc compare")
    parser.add_argument("--formats", default="png", help="comma-separated: png, svg (default png)")
    parser.add_argument("--style", default="screen", choices=("screen", "paper"),
                        help="screen: the report's figure set; paper: Figs. 3-8, two controllers, PDF")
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
    if args.style == "paper":
        return _paper(args, results, formats, log)
    try:
        figures = fmpc_figures.write_figures(results, formats, log)
        report = None
        if not args.no_html:
            report = fmpc_html.write_report(results, figures, fmpc_figures.colour_of(results))
        drawn = {stem for stem, _ in figures}
        written = [f"figures/{stem}.{fmt}" for stem in drawn for fmt in formats]
        removed = [f"figures/{stem}.{fmt}" for stem, _, _ in fmpc_figures.FIGURES
                   for fmt in fmpc_figures.FORMATS
                   if stem not in drawn or fmt not in formats]  # write_figures removed them
        update_manifest(args.dir, sorted(written) + (["report.html"] if report else []), removed)
    except OSError as err:
        print(f"fmpc: figures not written: {describe_os_error(err)}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    except KeyboardInterrupt:  # list the figures already in place, so a later run removes them
        present = [f"figures/{stem}.{fmt}" for stem, _, _ in fmpc_figures.FIGURES
                   for fmt in fmpc_figures.FORMATS
                   if os.path.isfile(os.path.join(args.dir, "figures", f"{stem}.{fmt}"))]
        update_manifest(args.dir, present, [])
        raise
    done = time.perf_counter()
    if log:
        log(f"loaded {len(results.runs)} run(s) in {loaded - start:.2f} s, "
            f"wrote {len(figures)} figure(s) and the report in {done - loaded:.2f} s")
    if report and not args.quiet:
        print(f"report: {os.path.abspath(report)}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except KeyboardInterrupt:  # SIGINT/SIGTERM (fmpc forwards its own): temporaries are removed
        print("fmpc: figures interrupted", file=sys.stderr)
        sys.exit(130)
