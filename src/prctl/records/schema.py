"""The shape of a run record in one place: the sample columns, the phases, the status, the meta.

`meta.json` is typed here (TypedDicts, so the JSON on disk is the dict itself), and the
writer and every reader go through these types: renaming a key is a change in this
module that mypy then walks through each place that reads it. `meta_from_json` is the
one gate from untrusted JSON to `Meta`; it refuses a document lacking what the figures
and summaries cannot do without.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from enum import StrEnum
from typing import Any, Literal, NamedTuple, NotRequired, TypedDict, TypeVar, cast, get_args

from prctl import unique_json
from prctl.errors import EXIT_ABORTED, EXIT_OK, DuplicateKeyError

T = TypeVar("T")

Mode = Literal["feedforward", "pid"]
MODES: tuple[Mode, ...] = get_args(Mode)
#: who keeps the time of a run (`prctl run --pacing`): `auto` asks for the board, else the host
Pacing = Literal["auto", "board", "host"]
PACINGS: tuple[Pacing, ...] = get_args(Pacing)

#: a tick's phase, stored in the sample buffer as its index here
MOVE, SETTLE = 0, 1
PHASES = ("move", "settle")


class SampleColumns(NamedTuple):
    """samples.csv's columns in order, a field each, named as the header names it:
    docs/design.md §8's ten first (`SAMPLE_COLUMNS`), then the loop's own. Its one
    instance, `Column`, holds each column's index in a row."""

    t_s: int
    lateness_s: int
    ai0_v: int
    ai1_v: int
    ai2_v: int
    ai3_v: int
    ao0_v: int
    ao1_v: int
    theta_rad: int
    xoa_m: int
    k: int
    phase: int
    theta_sp_rad: int
    xoa_sp_m: int
    u_theta_v: int
    u_xoa_v: int
    read_s: int
    compute_s: int
    write_s: int


#: each column's index in a row (`row[Column.theta_rad]`): a plain int, cheap in the loop
Column = SampleColumns(*range(len(SampleColumns._fields)))
#: samples.csv's header, in order
COLUMNS: tuple[str, ...] = SampleColumns._fields
#: the columns docs/design.md §8 promises, in order (the runner writes more after them)
SAMPLE_COLUMNS = COLUMNS[: Column.xoa_m + 1]


class RunStatus(StrEnum):
    RUNNING = "running"
    COMPLETED = "completed"
    ABORTED = "aborted"
    FAILED = "failed"
    #: never on disk: a reader's name for `running` left by a process that died
    #: (`records.liveness`)
    INTERRUPTED = "interrupted"

    @property
    def exit_code(self) -> int:
        """The process exit code a run ending so implies (an interrupt may override it)."""
        return EXIT_OK if self is RunStatus.COMPLETED else EXIT_ABORTED


class TargetMeta(TypedDict):
    x_m: float
    y_m: float
    #: as typed (`3.5 mm`; a bare number is inches); older records lack them
    x: NotRequired[str]
    y: NotRequired[str]


class StartMeta(TypedDict):
    theta_rad: float
    xoa_m: float
    theta_pot_v: float
    xoa_pot_v: float
    samples: int


class ClippedTable(TypedDict):
    theta: int
    xoa: int


class PlannedMeta(TypedDict):
    theta_rad: float
    xoa_m: float
    move_time_s: float
    table_ticks: int
    table_clipped: ClippedTable


class FinalMeta(TypedDict):
    theta_rad: float
    xoa_m: float
    samples: int
    #: the picture point the final pose brought under the camera; older records lack it
    picture_x_m: NotRequired[float]
    picture_y_m: NotRequired[float]


class ErrorMeta(TypedDict):
    x: float | None
    y: float | None


class CountsMeta(TypedDict):
    """Final minus planned joint, in A/D counts of its pot (signed)."""

    theta: float | None
    xoa: float | None


class SettleMeta(TypedDict):
    """How the pid mode's settle ended: `landed` (both joints within their tolerance,
    after `time_s` of settle) or `time_limit` (the config's settle time ran out)."""

    ended: Literal["landed", "time_limit"] | None
    time_s: float | None
    tolerance: dict[str, float]


class PacingMeta(TypedDict):
    """Who kept the time: `used` (board or host), as `requested`, and `why`. A board-paced
    run adds the rate the board set and how late the host's polls were (its rows are
    on the board's clock, so their own lateness is 0)."""

    used: Literal["board", "host"]
    requested: Pacing
    why: str
    rate_hz: NotRequired[float]
    poll_period_s: NotRequired[float]
    polls: NotRequired[int]
    poll_lateness_p50_s: NotRequired[float | None]
    poll_lateness_p99_s: NotRequired[float | None]
    poll_lateness_max_s: NotRequired[float | None]


class TimingMeta(TypedDict):
    period_s: float
    ticks: int
    table_ticks: int
    settle_ticks: int
    clock: str
    max_overruns_in_row: int
    max_gap_s: NotRequired[float]
    # Filled in when the run ends (`runner.stats.timing_figures` and the loop's counts).
    overruns: NotRequired[int]
    skipped_periods: NotRequired[int]
    lateness_p50_s: NotRequired[float | None]
    lateness_p99_s: NotRequired[float | None]
    lateness_max_s: NotRequired[float | None]
    read_p50_s: NotRequired[float | None]
    read_p99_s: NotRequired[float | None]
    read_max_s: NotRequired[float | None]
    compute_p50_s: NotRequired[float | None]
    compute_p99_s: NotRequired[float | None]
    compute_max_s: NotRequired[float | None]
    write_p50_s: NotRequired[float | None]
    write_p99_s: NotRequired[float | None]
    write_max_s: NotRequired[float | None]


class ClippedSamples(TypedDict):
    theta: int
    xoa: int
    total: int


class SamplesMeta(TypedDict):
    file: str
    columns: list[str]
    phases: list[str]


class TimesMeta(TypedDict):
    started: str
    ended: str | None


class ReachedMeta(TypedDict):
    theta: float | None
    xoa: float | None


#: what a run record holds: a move to a picture point, or an identification experiment
Kind = Literal["move", "identify"]


class SegmentMeta(TypedDict):
    """One excited stretch of an identify run: the axis driven, table ticks [start, stop)."""

    axis: Literal["theta", "xoa"]
    start: int
    stop: int


class StretchMeta(TypedDict):
    """One of an axis's stretches (+ − − +) in an identify run, as its excitation played it."""

    axis: Literal["theta", "xoa"]
    direction: float
    start: int
    stop: int
    #: the tick its ramp saw the joint move (the first of its holds)
    ramp_stop: int
    #: the tick its square wave began, after the rest that followed its holds
    square_start: int
    #: the D/A volts (magnitude) at which its ramp saw the joint move
    breakaway_dac_v: float
    holds_dac_v: list[float]
    #: per hold: "travel" (its share of the room used) or "time" (its longest)
    holds_ended: list[str]
    holds_s: list[float]


class IdentifyMeta(TypedDict):
    """Where each axis was driven in an identify run, and how its excitation went (filled
    in as the run plays: a run stopped early names only the axes it finished)."""

    segments: list[SegmentMeta]
    stretches: list[StretchMeta]


class Meta(TypedDict):
    """`meta.json`. Keys marked NotRequired appear once the run has ended (or per mode)."""

    status: RunStatus
    reason: str
    mode: Mode
    rig: str
    rig_source: str
    board: str
    board_info: dict[str, Any]
    #: the rig's TOML as it was read (`RigConfig.raw`)
    config: dict[str, Any]
    target: TargetMeta
    start: StartMeta
    planned: PlannedMeta
    final: FinalMeta | None
    error_pu: ErrorMeta
    timing: TimingMeta
    clipped_samples: ClippedSamples
    outputs_zeroed: bool
    samples: SamplesMeta
    software: dict[str, str]
    times: TimesMeta
    pid: NotRequired[dict[str, dict[str, Any]]]
    reached: NotRequired[ReachedMeta]
    error_counts: NotRequired[CountsMeta]
    settle: NotRequired[SettleMeta]
    rt: NotRequired[dict[str, Any]]
    #: absent in records older than the serial backend's retries (`Board.link_counts`)
    board_counts: NotRequired[dict[str, int]]
    problems: NotRequired[list[str]]
    #: absent in records older than `prctl identify`: a move
    kind: NotRequired[Kind]
    identify: NotRequired[IdentifyMeta]
    #: absent in records older than board pacing: the host kept the time
    pacing: NotRequired[PacingMeta]


#: the meta.json keys the figures and summaries cannot do without (dotted: nested objects)
REQUIRED_KEYS = (
    "status",
    "rig",
    "target.x_m",
    "target.y_m",
    "start.theta_rad",
    "start.xoa_m",
    "timing.period_s",
)

#: what a lister of runs needs: a record it lists may still be half made
LISTED_KEYS = ("status", "rig")


def lookup(doc: object, dotted: str) -> Any:
    """A value by its dotted key (`target.x_m`) in nested dicts; None when absent."""
    node: Any = doc
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def missing_as_none(read: Callable[[], T]) -> T | None:
    """`read()`, or None where the record lacks the key (an older or half-made run).

    Readers index `Meta` inside `read` rather than calling `.get`: mypy checks an index
    against the schema, not a `.get`'s key, so a renamed key is found here too.
    """
    try:
        return read()
    except KeyError:
        return None


#: meta.json nests 4 deep, its config snapshot 8 more (`config_files.MAX_NESTING`): a deeper
#: document is not a record, and is refused before anything walks it recursively
MAX_META_NESTING = 16


def _nesting(doc: object) -> int:
    """How deep `doc`'s objects and arrays nest (walked without recursion)."""
    deepest = 0
    stack = [(doc, 1)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, dict | list):
            deepest = max(deepest, depth)
            if depth > MAX_META_NESTING:
                break
            children = node.values() if isinstance(node, dict) else node
            stack.extend((child, depth + 1) for child in children)
    return deepest


#: the largest `meta.json` read: a final one is its running size (a config snapshot of at
#: most 64 KiB and the move's settings) plus `FINAL_HEADROOM`, well under this
MAX_META_BYTES = 1024 * 1024


def parse_meta(text: str, required: tuple[str, ...] = REQUIRED_KEYS) -> Meta:
    """The text of a `meta.json` as `Meta`; ValueError, one line, when it is not a record."""
    try:
        doc = unique_json.loads(text)
    except RecursionError:
        doc = None
        deep = True
    except DuplicateKeyError as exc:
        raise ValueError(f"meta.json is ambiguous ({exc})") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"meta.json is not readable JSON ({exc})") from None
    else:
        deep = _nesting(doc) > MAX_META_NESTING
    if deep:
        raise ValueError(f"meta.json nests deeper than {MAX_META_NESTING} levels")
    return meta_from_json(doc, required)


def meta_from_json(doc: object, required: tuple[str, ...] = REQUIRED_KEYS) -> Meta:
    """Decoded `meta.json` as `Meta`; ValueError naming what is missing or wrong.

    `required` is what the caller cannot do without (`LISTED_KEYS` for a lister).
    """
    if not isinstance(doc, dict):
        raise ValueError("meta.json is not a JSON object")
    missing = [key for key in required if lookup(doc, key) is None]
    if missing:
        raise ValueError(f"meta.json lacks {', '.join(missing)}")
    try:
        status = RunStatus(doc["status"])
    except ValueError:
        known = ", ".join(s.value for s in RunStatus)
        raise ValueError(f"meta.json status {doc['status']!r} is not one of {known}") from None
    # Beyond the required keys the document is trusted as the writer made it.
    return cast(Meta, doc | {"status": status})


def meta_to_json(meta: Meta) -> dict[str, Any]:
    """`meta` as the plain JSON object written to disk (the status as its string)."""
    return dict(meta) | {"status": meta["status"].value}
