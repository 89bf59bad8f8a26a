"""The report copied alone into an empty directory, opened in a real headless browser:
every figure must load from the page itself (naturalWidth > 0), none from beside it.

The page has no script of its own; the probe is appended to the copy, so what loads is
the page's own content. Chromium is Debian's (`.ci/run` installs it).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from prctl.figures.render import render_run
from prctl.records.reader import load_run
from tests.synthrun import MakeRun

#: headless chromium
pytestmark = pytest.mark.slow

#: writes each image's natural width and whether it finished loading into the DOM,
#: once the page (and so every image) has loaded
PROBE = """<script>
window.addEventListener("load", () => {
  const widths = Array.from(document.images, (img) => `${img.complete}:${img.naturalWidth}`);
  document.body.setAttribute("data-probe", widths.join(","));
});
</script>"""
BROWSER_TIMEOUT_S = 120


def _chromium() -> str:
    found = shutil.which("chromium")
    assert found is not None, "chromium is not installed: apt-get install chromium (.ci/run does)"
    return found


def _dump_dom(page: Path, profile: Path) -> str:
    result = subprocess.run(
        [
            _chromium(),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--no-first-run",
            f"--user-data-dir={profile}",
            "--virtual-time-budget=10000",
            "--dump-dom",
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=BROWSER_TIMEOUT_S,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def test_the_report_copied_alone_shows_every_figure(make_run: MakeRun, tmp_path: Path) -> None:
    rendered = render_run(load_run(make_run()))
    alone = tmp_path / "mailed"
    alone.mkdir()
    page = alone / "index.html"
    page.write_text(rendered.index.read_text().replace("</body>", PROBE + "</body>"))
    assert [p.name for p in alone.iterdir()] == ["index.html"]

    probe = re.search(r'data-probe="([^"]*)"', _dump_dom(page, tmp_path / "profile"))
    assert probe is not None, "the probe did not run: the page did not load"
    images = probe.group(1).split(",")
    assert len(images) == len(rendered.pngs) == 4
    for image in images:
        complete, width = image.split(":")
        assert complete == "true" and int(width) > 0, images
