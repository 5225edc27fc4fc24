"""The HTML report renders: built from the fixture store (no solves), opened in headless Chromium.

Checks: the page is self-contained (no http(s) reference, figures inline); the filter script ran and the
claims table has rows; a filter given in the address selects the right rows; every image decoded; a
screenshot is taken.  Skipped, with the reason, where no Chromium is installed.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from repro.claims import CLAIMS
from repro.report import build_report
from repro.report_html import md_to_html

from .test_figures import shared_fixture_store

pytest.importorskip("matplotlib")

BROWSER = next((b for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, object]:
    root = tmp_path_factory.mktemp("report")
    store = shared_fixture_store()
    md, page = build_report(store, root / "out", "ci")
    return md, page, store


def _chromium(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as profile:
        cmd = [
            BROWSER,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            f"--user-data-dir={profile}",
            "--virtual-time-budget=10000",
            *args,
        ]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def test_page_is_self_contained(report) -> None:
    md, page, store = report
    text = page.read_text()
    assert not re.search(r"""(src|href)\s*=\s*['"]?(https?:)?//""", text), "the page must not fetch anything"
    assert "<script>" in text and "data:image/png;base64," in text
    n_rows = text.count("<tr class='v-")
    assert n_rows == sum(len(c.solvers) for c in CLAIMS)
    for cid in ("wrinkle_wavelength_eps", "threshold_eps_c"):
        assert f"id='claim-{cid}'" in text and f"href='#claim-{cid}'" in text
    assert "id='fit-wrinkle_wavelength_eps'" in text and "id='fig-fig_wrinkled_wavelength'" in text
    # the Markdown report keeps its content
    mdt = md.read_text()
    assert "## Verdicts" in mdt and "## Evidence per claim" in mdt and "## Verdict rule" in mdt


def test_markdown_subset() -> None:
    h = md_to_html(
        "## A `b`\n\n| x | y |\n|---|---|\n| 1 | a\\|b |\n\n"
        "- **bold** item\n- *it*\n\ntext\n```\ncode <x>\n```"
    )
    assert "<h2>A <code>b</code></h2>" in h and "<td>a|b</td>" in h and "<li><b>bold</b> item</li>" in h
    assert "<i>it</i>" in h and "<pre>code &lt;x&gt;</pre>" in h
    h = md_to_html(
        "# T\n\n- one\n  two\n\nrun:\n\n    cmd --x\n\n[l](x.md) [w](https://e.org)", shift=1, top=3
    )
    assert "<h3>T</h3>" in h and "<li>one two</li>" in h and "<pre>cmd --x</pre>" in h
    assert "<a href='x.md'>l</a>" in h and "href='https" not in h


@pytest.mark.skipif(
    BROWSER is None, reason="no headless Chromium (apt-get install chromium) to render the report"
)
def test_renders_in_chromium(report, tmp_path: Path) -> None:
    md, page, store = report
    n_rows = sum(len(c.solvers) for c in CLAIMS)
    dom = _chromium("--dump-dom", page.resolve().as_uri()).stdout
    assert 'data-filter-ready="1"' in dom, "the filter script did not run"
    assert f'data-shown-rows="{n_rows}"' in dom and f"showing {n_rows} of {n_rows} rows" in dom
    m = re.search(r'data-images-ok="(\d+)/(\d+)"', dom)
    assert m and m.group(1) == m.group(2) and int(m.group(2)) > 10, (
        f"images not all decoded: {m and m.group(0)}"
    )
    claims = store.claims()
    n_fail = int(((claims.verdict == "fail") & (claims.solver == "fem")).sum())
    dom = _chromium("--dump-dom", page.resolve().as_uri() + "#solver=fem&verdict=fail").stdout
    assert f'data-shown-rows="{n_fail}"' in dom and n_fail > 0
    shot = tmp_path / "report.png"
    _chromium(f"--screenshot={shot}", "--window-size=1400,2000", page.resolve().as_uri())
    assert shot.exists() and shot.stat().st_size > 20_000
