"""The repository cites only what it contains: its own design document, never the team's
SPEC.md, and only sections docs/design.md has; no leftover drafting notes in the docs."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).parents[2]
SPEC = re.compile(r"\bSPEC(?:\.md|\s*§)")
DESIGN_SECTION = re.compile(r"docs/design\.md(?:'s)? §(\d+(?:\.\d+)?)")
LEFTOVER = "*(A section for the main README.)*"


def tracked_text_files() -> dict[str, str]:
    """Every file git tracks or would add (untracked but not ignored), by path, as text."""
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        capture_output=True,
        check=True,
        timeout=60,
    ).stdout.split(b"\0")
    files = {}
    for name in filter(None, (entry.decode() for entry in listed)):
        path = ROOT / name
        if not path.is_file():
            continue
        try:
            files[name] = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue  # a binary file cites nothing
    return files


def test_nothing_cites_spec_md() -> None:
    citing = [
        f"{name}:{text.count(chr(10), 0, match.start()) + 1}: {match.group()}"
        for name, text in tracked_text_files().items()
        if name != "tests/unit/test_docs.py"
        for match in SPEC.finditer(text)
    ]
    assert citing == [], "cite docs/design.md at the same section instead"
    assert len(tracked_text_files()) > 100


def test_every_cited_design_section_exists() -> None:
    headings = set(
        re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", (ROOT / "docs/design.md").read_text(), re.M)
    )
    assert {"1", "5", "7.1", "10"} <= headings
    cited = {
        (name, section)
        for name, text in tracked_text_files().items()
        for section in DESIGN_SECTION.findall(text)
    }
    assert len(cited) > 40
    missing = sorted(f"{name}: §{section}" for name, section in cited if section not in headings)
    assert missing == []


def test_no_leftover_drafting_notes() -> None:
    for doc in ("README.md", "hal/README.md", "systemd/README.md", "docs/README.md"):
        assert LEFTOVER not in (ROOT / doc).read_text(), doc


def test_readme_links_the_design_document() -> None:
    assert "[docs/design.md](docs/design.md)" in (ROOT / "README.md").read_text()
