"""Check the Snakemake HTML report in a real headless browser (Debian's ``chromium``).

Usage, in a folder where the main job has run::

    snakemake --workflow-profile workflow/profiles/default --report report.html
    python -m analysis.report.browser --report report.html --summary results/main/summary.json \\
        --screenshot report.png

What it checks:

1. The first page (the report as it opens) is rendered by chromium and its DOM (``--dump-dom``,
   after the page's scripts ran) holds the final-optimum table of the run: a ``<table>`` whose text
   contains the run's optimal cycle parameters, its verified F and both margins, formatted as in
   ``summary.json`` (:func:`analysis.report.render.final_table`). A screenshot of that page is written.
2. The Summary entry of the run is ``text/html``, so the report shows it inside itself instead of
   offering a download: a copy of the report that opens that entry the way a click on it does
   (``app.setView``) renders it in an ``<iframe>`` whose source is the entry (checked in the DOM,
   screenshot ``<stem>_summary_in_report.png``).
3. That page, rendered by chromium on its own (the iframe's DOM is not part of the report's),
   holds every table of :func:`analysis.report.render.run_tables` as a ``<table>`` whose text contains
   every cell (screenshot ``<stem>_summary.png``).

It prints one line per check and exits 0 when all pass, 1 when one fails, and 2 when chromium or
an input file is missing (``apt-get install -y chromium``).
"""

from __future__ import annotations

import argparse
import base64
import json
import re
import shutil
import subprocess
import sys
import tempfile
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote_to_bytes

from analysis.report.render import Table, final_table, run_tables
from analysis.report.summary import RunSummary
from fea.core.atomic import atomic_path, write_text_atomic

CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "/usr/bin/chromium")
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars",
                  "--virtual-time-budget=15000", "--window-size=1600,1100")


class CheckError(RuntimeError):
    """A check of the report failed."""


def find_chromium() -> str | None:
    """The path of a chromium executable, or None when there is none."""
    for name in CHROMIUM_CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def run_chromium(chromium: str, url: str, *args: str, timeout: float = 120.0) -> str:
    """Run headless chromium on ``url`` with ``args`` (``--dump-dom`` or ``--screenshot=...``); return stdout.

    Each call uses a fresh, temporary profile folder.
    """
    with tempfile.TemporaryDirectory(prefix="gc_chromium_") as profile:
        cmd = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args, url]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if out.returncode != 0:
        raise CheckError(f"chromium exited {out.returncode} on {url}: {out.stderr.strip()[-500:]}")
    return out.stdout


class _Tables(HTMLParser):
    """The whitespace-normalised text of every ``<table>`` of an HTML document (nested tables included)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tables: list[str] = []
        self._open: list[list[str]] = []

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self._open.append([])
        elif tag in ("td", "th") and self._open:
            self._open[-1].append(" | ")

    def handle_endtag(self, tag):
        if tag == "table" and self._open:
            self.tables.append(" ".join("".join(self._open.pop()).split()))

    def handle_data(self, data):
        for parts in self._open:
            parts.append(data)


def table_texts(html: str) -> list[str]:
    """The text of every ``<table>`` in ``html``, cells separated by `` | ``."""
    parser = _Tables()
    parser.feed(html)
    return parser.tables


def _normal(text: str) -> str:
    return " ".join(text.split())


def assert_table_rendered(table: Table, html: str, where: str) -> str:
    """Check that one ``<table>`` of ``html`` holds every cell of ``table``; return that table's text."""
    cells = [_normal(c) for c in (*table.header, *(c for row in table.rows for c in row))]
    for text in table_texts(html):
        if all(c in text for c in cells):
            return text
    raise CheckError(f"{where}: no rendered <table> holds every cell of '{table.title}' "
                     f"(first cells: {cells[:6]})")


def results_entries(report_html: str) -> dict:
    """The ``results`` object Snakemake embeds in a single-file report."""
    match = re.search(r"var results = (\{.*?\});\s*</script>", report_html, flags=re.S)
    if match is None:
        raise CheckError("the report holds no 'var results = {...}' (not a Snakemake HTML report?)")
    return json.loads(match.group(1))


def summary_entry(report_html: str, run: str) -> tuple[str, dict]:
    """The key and the entry (``mime_type``, ``data_uri``, ...) of the run's ``summary.html`` in the report."""
    entries = {k: v for k, v in results_entries(report_html).items() if k.endswith(f"{run}/summary.html")}
    if len(entries) != 1:
        raise CheckError(f"expected one report entry results/{run}/summary.html, found {sorted(entries)}")
    return next(iter(entries.items()))


def _data(uri: str) -> bytes:
    header, _, payload = uri.partition(",")
    return base64.b64decode(payload) if header.endswith(";base64") else unquote_to_bytes(payload)


_OPEN_ENTRY = """<script>
window.addEventListener("load", () => setTimeout(() => {{
  const key = {key};
  app.setView({{content: "html", contentPath: results[key].data_uri, resultPath: key}});
}}, 500));
</script>
"""


def check_summary_in_report(chromium: str, report_html: str, key: str, entry: dict, screenshot: Path) -> None:
    """Open the summary entry inside a copy of the report as a click does; check its iframe; screenshot it."""
    if entry["mime_type"] != "text/html":
        raise CheckError(f"summary entry: mime type {entry['mime_type']!r}, so the report offers it as a "
                         "download, not a page")
    if "</body>" not in report_html:
        raise CheckError("the report has no </body>")
    end = report_html.rindex("</body>")
    patched = report_html[:end] + _OPEN_ENTRY.format(key=json.dumps(key)) + report_html[end:]
    with tempfile.TemporaryDirectory(prefix="gc_report_") as tmp:
        page = Path(tmp) / "report.html"
        write_text_atomic(page, patched)
        dom = run_chromium(chromium, page.as_uri(), "--dump-dom")
        frames = re.findall(r'<iframe[^>]*src="([^"]*)"', dom)
        if entry["data_uri"] not in [f.replace("&amp;", "&") for f in frames]:
            raise CheckError(f"summary entry: opening it shows no iframe of it (iframes: {len(frames)})")
        run_chromium(chromium, page.as_uri(), f"--screenshot={screenshot.resolve()}")


def check_front_page(chromium: str, report: Path, summary: RunSummary, screenshot: Path) -> str:
    """Render the report as it opens; check its final-optimum table; write a screenshot. Returns the table text."""
    dom = run_chromium(chromium, report.resolve().as_uri(), "--dump-dom")
    text = assert_table_rendered(final_table(summary), dom, "first page")
    if final_table(summary).title not in _normal(dom):
        raise CheckError(f"first page: no caption '{final_table(summary).title}'")
    run_chromium(chromium, report.resolve().as_uri(), f"--screenshot={screenshot.resolve()}")
    if not screenshot.is_file() or screenshot.stat().st_size < 10_000:
        raise CheckError(f"first page: no screenshot written to {screenshot}")
    return text


def check_summary_page(chromium: str, entry: dict, summary: RunSummary, screenshot: Path) -> int:
    """Check that every table of the run's summary renders in its report entry; write a screenshot.

    Returns the number of tables checked.
    """
    with tempfile.TemporaryDirectory(prefix="gc_summary_") as tmp:
        page = Path(tmp) / "summary.html"
        with atomic_path(page) as tmp:
            tmp.write_bytes(_data(entry["data_uri"]))
        dom = run_chromium(chromium, page.as_uri(), "--dump-dom")
        tables = run_tables(summary)
        for table in tables:
            assert_table_rendered(table, dom, "summary page")
        run_chromium(chromium, page.as_uri(), f"--screenshot={screenshot.resolve()}")
    return len(tables)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--report", type=Path, default=Path("report.html"), help="the single-file HTML report")
    p.add_argument("--summary", type=Path, default=Path("results/main/summary.json"),
                   help="the run summary whose tables the report must show")
    p.add_argument("--screenshot", type=Path, default=Path("report.png"),
                   help="screenshot of the first page; the summary page goes to <stem>_summary.png")
    p.add_argument("--chromium", default=None, help="chromium executable (default: found on PATH)")
    args = p.parse_args(argv)
    chromium = args.chromium or find_chromium()
    if chromium is None:
        print("check_report: chromium not found (apt-get install -y chromium)", file=sys.stderr)
        return 2
    for path in (args.report, args.summary):
        if not path.is_file():
            print(f"check_report: {path}: no such file", file=sys.stderr)
            return 2
    summary = RunSummary.read(args.summary)
    summary_png = args.screenshot.with_name(f"{args.screenshot.stem}_summary.png")
    in_report_png = args.screenshot.with_name(f"{args.screenshot.stem}_summary_in_report.png")
    try:
        text = check_front_page(chromium, args.report, summary, args.screenshot)
        print(f"first page: final optimum table rendered: {text}")
        print(f"first page: screenshot {args.screenshot}")
        report_html = args.report.read_text()
        key, entry = summary_entry(report_html, summary.run)
        check_summary_in_report(chromium, report_html, key, entry, in_report_png)
        print(f"summary entry: text/html, shown in the report's iframe; screenshot {in_report_png}")
        n = check_summary_page(chromium, entry, summary, summary_png)
        print(f"summary page: all {n} tables rendered; screenshot {summary_png}")
    except CheckError as err:
        print(f"check_report: FAILED: {err}", file=sys.stderr)
        return 1
    print("check_report: OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
