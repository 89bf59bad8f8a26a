"""JSON read with every object's keys unique, for what comes from outside the process.

`json.loads` keeps the last of a key given twice, so `{"op":"status","op":"abort"}`
reads as an abort: a reader that shows or checks one value while another acts on the
other can be fooled. A request, a reply and a `meta.json` are read here instead, and a
key given twice, at any depth, is refused like any other malformed input.
"""

from __future__ import annotations

import json
from typing import Any

from prctl.errors import DuplicateKeyError


def _unique(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    decoded = dict(pairs)
    if len(decoded) != len(pairs):
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise DuplicateKeyError(key)
            seen.add(key)
    return decoded


def loads(text: str | bytes) -> Any:
    """`json.loads(text)`, or `DuplicateKeyError` (a ValueError) naming a key given twice."""
    return json.loads(text, object_pairs_hook=_unique)
