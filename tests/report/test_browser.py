#!/usr/bin/python3
"""Renders DIR/report.html in headless Chromium and checks what a reader sees.

    test_browser.py DIR

DIR is a results folder whose figures and report were already written (by
`fmpc compare paper --out DIR`, or by `make_fixture.py DIR --plot`). Checks:
  * the screenshot (1280x4000) is not blank: thousands of distinct colours,
    no colour covering more than 90 % of the page, and many pixels in the
    runs' line colours, i.e. the figure images really rendered;
  * the DOM as Chromium built it (--dump-dom) has the metrics table with one
    column per run of summary.json and one row per metric, and an <img> for
    every figure file in DIR/figures, each of which exists;
  * nothing is fetched from the network (no http:, https: or // references);
  * the report's generated parts: a "what this shows" list before the metrics,
    and the settings that differ from the defaults before the others (folded);
  * no table cell breaks a word: a copy of the page with a measuring script
    (the report itself has none) asks Chromium for the line boxes of every
    word in every visible cell, at 1280 and at 900 px wide.
Exit 0 pass, 1 fail, 77 (ctest skip) when chromium is not installed.
"""

import html
import html.parser
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from fmpc_figures import COLOURS  # noqa: E402

SKIP = 77
WINDOW = (1280, 4000)  # tall enough to reach the figures below the findings and metrics
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--hide-scrollbars", "--mute-audio"]


class Dom(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.refs = [], []
        self.in_metrics = False
        self.metric_keys, self.header_cells, self.row_cells = [], 0, {}
        self._row = None
        self._in_head = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.images.append(a.get("src", ""))
        self.refs += [a[k] for k in ("src", "href") if k in a]
        if tag == "table" and a.get("id") == "metrics":
            self.in_metrics = True
        if not self.in_metrics:
            return
        if tag == "thead":
            self._in_head = True
        if tag == "th" and self._in_head:
            self.header_cells += 1
        if tag == "tr" and "data-key" in a:
            self._row = a["data-key"]
            self.metric_keys.append(self._row)
            self.row_cells[self._row] = 0
        if tag == "td" and self._row is not None and "unit" not in a.get("class", ""):
            self.row_cells[self._row] += 1

    def handle_endtag(self, tag):
        if tag == "table":
            self.in_metrics = False
        if tag == "thead":
            self._in_head = False
        if tag == "tr":
            self._row = None


def colour_rgb(hex_colour):
    return np.array([int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)])


def flatten(value, prefix=""):
    if isinstance(value, dict):
        out = []
        for k, v in value.items():
            out += flatten(v, f"{prefix}.{k}" if prefix else k)
        return out
    return [prefix]


def chromium(binary, url, *extra, profile):
    cmd = [binary, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *extra, url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180)


# Appended to a copy of the page: records every word of a visible table cell
# that Chromium laid out on more than one line.
MEASURE = """<script>
const broken = [];
for (const cell of document.querySelectorAll('td, th')) {
  const walker = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT);
  for (let node = walker.nextNode(); node; node = walker.nextNode()) {
    for (const m of node.data.matchAll(/\\S+/g)) {
      const range = document.createRange();
      range.setStart(node, m.index);
      range.setEnd(node, m.index + m[0].length);
      const tops = new Set([...range.getClientRects()].filter(r => r.width > 0).map(r => Math.round(r.top)));
      if (tops.size > 1) broken.push(m[0]);
    }
  }
}
document.body.setAttribute('data-broken', JSON.stringify(broken));
document.body.setAttribute('data-cells', String(document.querySelectorAll('td, th').length));
</script>"""


def broken_words(binary, directory, report, width, work):
    """(words broken across lines, number of cells) as Chromium lays the page out."""
    with open(report, encoding="utf-8") as f:
        page = f.read()
    base = f'<base href="file://{directory}/">'
    probe = os.path.join(work, f"probe_{width}.html")
    with open(probe, "w", encoding="utf-8") as f:
        f.write(page.replace("<head>", "<head>" + base, 1).replace("</body>", MEASURE + "</body>", 1))
    proc = chromium(binary, "file://" + probe, "--dump-dom", f"--window-size={width},2400",
                    profile=os.path.join(work, f"profile_{width}"))
    found = re.search(r'data-broken="([^"]*)"', proc.stdout)
    cells = re.search(r'data-cells="(\d+)"', proc.stdout)
    if not found or not cells:
        return None, 0
    return json.loads(html.unescape(found.group(1))), int(cells.group(1))


def main(argv):
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    directory = os.path.abspath(argv[0])
    report = os.path.join(directory, "report.html")
    binary = shutil.which("chromium") or shutil.which("chromium-browser")
    if binary is None:
        print("SKIP: chromium not installed (apt-get install chromium)", file=sys.stderr)
        return SKIP
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)
        print(("ok   " if ok else "FAIL ") + what)

    check(os.path.isfile(report), f"{report} exists")
    if failures:
        return 1
    url = "file://" + report
    work = tempfile.mkdtemp(prefix="fmpc_browser_")
    try:
        shot = os.path.join(work, "shot.png")
        proc = chromium(binary, url, f"--screenshot={shot}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
                        profile=os.path.join(work, "profile1"))
        check(proc.returncode == 0 and os.path.isfile(shot),
              f"chromium wrote a screenshot (status {proc.returncode})")
        if os.path.isfile(shot):
            image = matplotlib.image.imread(shot)
            rgb = (image[..., :3] * 255.0 + 0.5).astype(np.uint32)
            packed = ((rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]).ravel()
            values, counts = np.unique(packed, return_counts=True)
            check(image.shape[:2] == (WINDOW[1], WINDOW[0]), f"screenshot is {WINDOW[0]}x{WINDOW[1]}")
            check(len(values) > 2000, f"screenshot has {len(values)} distinct colours (> 2000)")
            top = counts.max() / packed.size
            check(top < 0.9, f"most common colour covers {100 * top:.1f} % of the page (< 90 %)")
            # pixels in the runs' line colours: the legend swatches of the
            # tables alone give ~250 per run, the rendered figures thousands
            with open(os.path.join(directory, "summary.json"), encoding="utf-8") as f:
                controllers = [r["controller"] for r in json.load(f)["runs"]]
            colours = [COLOURS.get(c) for c in controllers if c in COLOURS]
            near = sum(int((np.abs(rgb.astype(int) - colour_rgb(c)).max(axis=-1) < 40).sum())
                       for c in colours)
            want = 600 * len(colours)
            check(near > want, f"{near} pixels in the runs' line colours: figures rendered (> {want})")
        proc = chromium(binary, url, "--dump-dom", profile=os.path.join(work, "profile2"))
        check(proc.returncode == 0 and "<html" in proc.stdout, "chromium dumped the DOM")
        dom = Dom()
        dom.feed(proc.stdout)
        figures = sorted(f for f in os.listdir(os.path.join(directory, "figures")) if f.endswith(".png"))
        check(len(figures) >= 8, f"{len(figures)} PNG figures in figures/ (>= 8)")
        check(sorted(dom.images) == sorted("figures/" + f for f in figures),
              "one <img> per figure: " + ", ".join(sorted(dom.images)))
        external = [r for r in dom.refs if r.startswith(("http:", "https:", "//"))]
        check(not external, f"no network references {external}")
        missing = [r for r in dom.refs if not r.startswith("#")
                   and not os.path.exists(os.path.join(directory, r))]
        check(not missing, f"every referenced file exists {missing}")
        with open(os.path.join(directory, "summary.json"), encoding="utf-8") as f:
            summary = json.load(f)
        runs = summary["runs"]
        keys = []
        for run in runs:
            keys += [k for k in flatten(run.get("metrics", {})) if k not in keys]
        check(dom.header_cells == 2 + len(runs),
              f"metrics table has one column per run ({dom.header_cells - 2} of {len(runs)})")
        check(sorted(dom.metric_keys) == sorted(keys), f"metrics table has the {len(keys)} metric rows")
        check(all(n == len(runs) for n in dom.row_cells.values()), "every metric row has a value per run")
        page = proc.stdout
        shows = page.find('id="what-this-shows"')
        check(0 <= shows < page.find('id="metrics"'), '"what this shows" comes before the metrics')
        items = page[shows:page.find("</div>", shows)].count("<li>")
        check(items >= 3, f'"what this shows" has {items} findings (>= 3)')
        changed, folded = page.find('id="settings-changed"'), page.find('<details class="defaults"')
        check(0 <= changed < folded, "settings that differ from the defaults come first, the rest folded")
        for width in (1280, 900):
            broken, cells = broken_words(binary, directory, report, width, work)
            check(broken == [] and cells > 50,
                  f"at {width} px no word of the {cells} table cells is broken across lines {broken}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
