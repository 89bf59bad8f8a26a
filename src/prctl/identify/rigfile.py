"""Writing a rig file: the rig's own TOML with a set of keys replaced, comments kept.

The lab's rig file carries its comments and its units (ozf*in, inches) and is what the
operator reads; so the new file is that text with only the replaced keys' lines
rewritten, each value in the unit its line already used (SI for a key it lacked), a key
the file lacks added at the end of its table. Any dotted key can be replaced (motor
values here, PID gains for a tuner); the result is validated as a rig before it is
written, atomically, so a bad result leaves no file.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from prctl.atomic import write_text_atomic
from prctl.config import RigConfig, validate_rig
from prctl.errors import ConfigError
from prctl.units import from_si

_TABLE = re.compile(r"^\s*\[([A-Za-z0-9_.\-]+)\]\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-]+)\s*=\s*(.*)$")
_QUANTITY = re.compile(r'^"\s*[-+0-9.eE]+\s+([^"]+)"')


@dataclass(frozen=True)
class Replacement:
    """A key's new value in SI, its SI unit ("" for a plain number), a note for its line
    and the value's standard error (SI), written in the line's unit."""

    value: float
    unit: str
    note: str = ""
    error: float | None = None


def _unit_of(line_value: str, si_unit: str) -> str:
    """The unit the existing line wrote its value in, else the SI unit."""
    found = _QUANTITY.match(line_value.strip())
    return found.group(1).strip() if found else si_unit


def _in(value: float, unit: str) -> float:
    return from_si(value, unit) if unit else value


def _line(key: str, replacement: Replacement, old_value: str | None) -> str:
    """`key = value  # note, ± error`, the value quoted with its unit when it has one."""
    unit = _unit_of(old_value, replacement.unit) if old_value else replacement.unit
    number = f"{_in(replacement.value, unit):.6g}"
    text = f'{key} = "{number} {unit}"' if unit else f"{key} = {number}"
    comment = replacement.note
    if replacement.error is not None:
        comment += f", ± {_in(replacement.error, unit):.2g} (1 sigma)"
    return f"{text}  # {comment}" if comment else text


def replace_keys(text: str, replacements: Mapping[str, Replacement]) -> str:
    """`text` with each dotted key's line replaced (or added to its table)."""
    lines = text.splitlines()
    table = ""
    done: set[str] = set()
    #: per table, the index after its last key line (where a missing key goes)
    table_end: dict[str, int] = {"": 0}
    for i, line in enumerate(lines):
        if header := _TABLE.match(line):
            table = header.group(1)
            table_end[table] = i + 1
            continue
        if not (key := _KEY.match(line)):
            continue
        dotted = f"{table}.{key.group(1)}" if table else key.group(1)
        table_end[table] = i + 1
        if dotted in replacements:
            lines[i] = _line(key.group(1), replacements[dotted], key.group(2))
            done.add(dotted)
    inserts: dict[int, list[str]] = {}
    appended: dict[str, list[str]] = {}
    for dotted, replacement in replacements.items():
        if dotted in done:
            continue
        table, _, name = dotted.rpartition(".")
        line = _line(name, replacement, None)
        if table in table_end:
            inserts.setdefault(table_end[table], []).append(line)
        else:
            appended.setdefault(table, []).append(line)
    for index in sorted(inserts, reverse=True):
        lines[index:index] = inserts[index]
    for table, new in appended.items():
        lines += ["", f"[{table}]", *new]
    return "\n".join(lines) + "\n"


class RigValuesError(ConfigError):
    """The values to write make a rig the config refuses (one out of its bounds)."""


def write_rig(
    rig: RigConfig, replacements: Mapping[str, Replacement], header: Sequence[str], path: Path
) -> RigConfig:
    """Write the rig's file with `replacements` and a `header` comment; returns the rig it
    loads as. Refuses (ConfigError) a rig that was not read from one file."""
    text, written = rig_file_text(rig, replacements, header, path)
    write_text_atomic(path, text)
    return written


def rig_file_text(
    rig: RigConfig, replacements: Mapping[str, Replacement], header: Sequence[str], path: Path
) -> tuple[str, RigConfig]:
    """The text `write_rig` writes as `path`, and the rig it loads as; nothing is written.

    `RigValuesError` if the config refuses the values, `ConfigError` if the rig was not
    read from one file.
    """
    source = Path(rig.source)
    if not source.is_file():
        raise ConfigError(
            "the rig was not read from one file, so there is no file to update; "
            "give --rig a rig name or a TOML file",
            key="--rig",
        )
    body = replace_keys(source.read_text(), replacements)
    text = "".join(f"# {line}\n" if line else "#\n" for line in header) + body
    try:
        written = validate_rig(tomllib.loads(text), str(path))
    except ConfigError as exc:
        raise RigValuesError(str(exc).removeprefix(f"{path}: "), source=str(path)) from None
    return text, written
