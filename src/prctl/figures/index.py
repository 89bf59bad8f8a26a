"""`index.html`: the run's summary and its figures, one self-contained page.

No external assets: the CSS is inline and every PNG is embedded as a base64 data URI, so
the page alone can be mailed or archived and still shows its figures (the PNG files
beside it stay for whoever wants them one by one).
"""

from __future__ import annotations

import base64
from html import escape
from pathlib import Path

from prctl.atomic import write_text_atomic
from prctl.figures.summary import summary_rows
from prctl.records.reader import RunRecord
from prctl.units import DEFAULT_LENGTH_UNIT

CSS = """
body { font-family: sans-serif; margin: 2em; color: #222; }
table { border-collapse: collapse; margin-bottom: 2em; }
th, td { text-align: left; padding: 0.2em 1em; border-bottom: 1px solid #ddd; }
th { font-weight: normal; color: #555; }
figure { margin: 0 0 2em 0; }
img { max-width: 100%; border: 1px solid #ccc; }
"""


def png_data_uri(png: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(png.read_bytes()).decode("ascii")


def write_index(
    out_dir: Path,
    record: RunRecord,
    images: list[tuple[Path, str]],
    length_unit: str = DEFAULT_LENGTH_UNIT,
) -> Path:
    """Write `out_dir/index.html` with `images` ((png path, caption)) embedded."""
    title = f"Run {record.path.resolve().name}"
    rows = "\n".join(
        f"<tr><th>{escape(label)}</th><td>{escape(value)}</td></tr>"
        for label, value in summary_rows(record, length_unit)
    )
    figures = "\n".join(
        f'<figure><img src="{png_data_uri(png)}" title="{escape(png.name)}" '
        f'alt="{escape(caption)}"><figcaption>{escape(caption)}</figcaption></figure>'
        for png, caption in images
    )
    page = (
        "<!DOCTYPE html>\n"
        f'<html lang="en"><head><meta charset="utf-8"><title>{escape(title)}</title>'
        f"<style>{CSS}</style></head>\n<body>\n<h1>{escape(title)}</h1>\n"
        f"<p>{escape(str(record.path))}</p>\n<table>\n{rows}\n</table>\n{figures}\n"
        "</body></html>\n"
    )
    path = out_dir / "index.html"
    write_text_atomic(path, page)
    return path
