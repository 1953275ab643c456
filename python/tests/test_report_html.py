"""A course batch's `report.html` loaded in headless Chromium: the browser finds its tables (the
per-seed table with a row per run) and the batch's figures, with nothing fetched from elsewhere.

Chromium is Debian's (`scripts/test.sh` installs the `chromium` package).
"""

from __future__ import annotations

import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


class Tables(HTMLParser):
    """The rows of each table in a document, as the browser's DOM has them."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: list[list[list[str]]] = []
        self.cell: list[str] | None = None
        self.sources: list[str] = []

    def handle_starttag(self, tag: str, attrs: list) -> None:
        if tag == "table":
            self.tables.append([])
        elif tag == "tr" and self.tables:
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self.cell = []
        for name, value in attrs:
            if name == "src" and value:
                self.sources.append(value)

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self.cell is not None and self.tables and self.tables[-1]:
            self.tables[-1][-1].append("".join(self.cell).strip())
            self.cell = None

    def handle_data(self, data: str) -> None:
        if self.cell is not None:
            self.cell.append(data)


def browser() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        pytest.fail("no chromium: install Debian's chromium package (scripts/test.sh does)")
    return path


def test_a_course_batch_report_opens_with_its_tables(tmp_path: Path) -> None:
    out = tmp_path / "batch"
    subprocess.run(
        # The lab as test_recording.py builds it (feature record), so that neither rebuilds it.
        ["cargo", "run", "--profile", "record", "-q", "-p", "sim", "--features", "record", "--", "--scenario", "course",
         "--seeds", "1..2", "--out", str(out)],
        cwd=ROOT, check=True, stdout=subprocess.DEVNULL,
    )
    report = out / "report.html"
    assert report.is_file()
    dom = subprocess.run(
        [browser(), "--headless", "--no-sandbox", "--disable-gpu", "--dump-dom", report.as_uri()],
        check=True, capture_output=True, text=True, timeout=120,
    ).stdout
    parsed = Tables()
    parsed.feed(dom)
    assert parsed.tables, "the browser found no table"
    seeds = parsed.tables[-1]
    assert seeds[0][:3] == ["seed", "difficulty", "end"]
    assert [row[0] for row in seeds[1:]] == ["1", "2"]
    assert "goal without a fall" in dom
    assert parsed.sources == [], "the page loads nothing from elsewhere"
