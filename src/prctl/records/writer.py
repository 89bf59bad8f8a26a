"""The run directory on disk while a move runs (docs/design.md §8), losing at most a second.

`meta.json` is always whole: written by `prctl.atomic` (a temporary file, fsynced,
renamed over the old one); its final version goes into space allocated when the run
starts (`ReservedJson`). `samples.csv` grows from a writer thread that, about every half
second, appends the rows the loop has published since (one `write` a batch, then fsync):
the loop never waits on the disk, and a killed process leaves every row older than the
last batch.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
import threading
from datetime import datetime
from pathlib import Path
from typing import Any

from prctl.atomic import commit, create_exclusive
from prctl.errors import ConfigError
from prctl.records.buffer import SampleBuffer
from prctl.records.schema import COLUMNS, PHASES, Column

WRITE_INTERVAL_S = 0.5


#: the longest path inside a run directory, its figures (`prctl plot`) included
LONGEST_INSIDE = "figures/loopback.png"
#: room for the `-N` a second run in the same second adds to the name
COLLISION_SUFFIX = "-999"


def run_dir_name(rig_name: str, when: datetime) -> str:
    """`YYYYmmdd-HHMMSS-<rig>`: sorts by time, names the rig in a safe charset."""
    rig = re.sub(r"[^A-Za-z0-9_.-]+", "_", rig_name) or "rig"
    return f"{when:%Y%m%d-%H%M%S}-{rig}"


def create_run_dir(runs_dir: Path, rig_name: str, when: datetime) -> Path:
    """A new, unique `YYYYmmdd-HHMMSS-<rig>` directory under `runs_dir`."""
    runs_dir.mkdir(parents=True, exist_ok=True)
    base = run_dir_name(rig_name, when)
    n = 1
    while True:
        path = runs_dir / (base if n == 1 else f"{base}-{n}")
        try:
            path.mkdir()
        except FileExistsError:
            n += 1
            continue
        return path


def check_runs_dir(runs_dir: Path, rig_name: str) -> None:
    """Refuse (`ConfigError`, one line) a runs dir a move could not record into.

    Called before the board is opened: the directory must exist or be made, be a
    directory, take a new file, and have room for the run directory's name and the
    paths inside it.
    """
    where = str(runs_dir)
    try:
        runs_dir.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ConfigError("is not a directory; give --runs-dir a directory", key=where) from None
    except OSError as exc:
        raise ConfigError(
            f"cannot be made ({exc.strerror}); create it or give another --runs-dir", key=where
        ) from None
    name = run_dir_name(rig_name, datetime.now()) + COLLISION_SUFFIX
    name_max = os.pathconf(runs_dir, "PC_NAME_MAX")
    if len(name.encode()) > name_max:
        raise ConfigError(
            f"a run directory name ({len(name.encode())} bytes with its suffix) is over this "
            f"file system's {name_max}; shorten the rig's name",
            key=where,
        )
    longest = runs_dir.resolve() / name / LONGEST_INSIDE
    path_max = os.pathconf(runs_dir, "PC_PATH_MAX")
    if len(str(longest).encode()) >= path_max:
        raise ConfigError(
            f"the paths of a run ({len(str(longest).encode())} bytes) are over this file "
            f"system's {path_max}; give a shorter --runs-dir",
            key=where,
        )
    try:
        # Root passes every permission bit, so only a real file shows a read-only mount.
        fd, probe = tempfile.mkstemp(prefix=".prctl-probe-", dir=runs_dir)
        os.close(fd)
        Path(probe).unlink()
    except OSError as exc:
        raise ConfigError(
            f"is not writable ({exc.strerror}); fix its permissions or give another --runs-dir",
            key=where,
        ) from None


def json_ready(value: Any) -> Any:
    """`value` as it reads back from JSON: tuples as lists, NaN and infinities as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    return value


def json_bytes(doc: dict[str, Any]) -> bytes:
    """`doc` as meta.json holds it: indented, NaN as null, one newline at the end."""
    return (json.dumps(json_ready(doc), indent=2, allow_nan=False) + "\n").encode()


#: what a final meta.json may add to the running one (the timing figures, the problems)
FINAL_HEADROOM = 64 * 1024


class ReservedJson:
    """The final version of a JSON file, its disk space taken when the run starts.

    A disk that fills during the move must not cost the record its ending: the space
    is allocated now (`posix_fallocate`: blocks, not a sparse file), and `replace`
    later writes into those blocks, truncates, and renames over `path`, so the final
    write needs no new block and stays atomic.
    """

    def __init__(self, path: Path, size: int) -> None:
        self.path = path
        self._fd, self._tmp = create_exclusive(path, 0o644)
        try:
            os.posix_fallocate(self._fd, 0, size)
            os.fsync(self._fd)
        except OSError:
            os.close(self._fd)
            self._tmp.unlink()
            raise

    def replace(self, doc: dict[str, Any]) -> None:
        """`doc` becomes `path`, whole; the reservation is used up."""
        data = json_bytes(doc)
        try:
            written = 0
            while written < len(data):
                written += os.pwrite(self._fd, data[written:], written)
            os.ftruncate(self._fd, len(data))
            commit(self._fd, self._tmp, self.path)
        finally:
            os.close(self._fd)

    def discard(self) -> None:
        """Give the space back unused (a record that never started)."""
        os.close(self._fd)
        self._tmp.unlink(missing_ok=True)


def format_rows(rows: list[list[float]]) -> str:
    lines = []
    for row in rows:
        cells = [f"{v:.10g}" for v in row]
        cells[Column.k] = str(int(row[Column.k]))
        cells[Column.phase] = PHASES[int(row[Column.phase])]
        lines.append(",".join(cells))
    return "".join(line + "\n" for line in lines)


class SampleWriter:
    """Appends the buffer's published rows to `samples.csv` from its own thread."""

    def __init__(self, path: Path, buffer: SampleBuffer, interval: float = WRITE_INTERVAL_S):
        self.path = path
        self.buffer = buffer
        self.interval = interval
        self.written = 0
        self.error: str | None = None
        self._stop = threading.Event()
        # A new file in the new run directory: exclusive, so nothing planted is opened.
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_APPEND | os.O_CLOEXEC
        self._fd = os.open(path, flags, 0o644)
        self._append(",".join(COLUMNS) + "\n")
        self._thread = threading.Thread(target=self._run, name="prctl-samples", daemon=True)

    def start(self) -> SampleWriter:
        self._thread.start()
        return self

    @property
    def native_id(self) -> int:
        """The writer thread's id for the scheduler (once started)."""
        assert self._thread.native_id is not None
        return self._thread.native_id

    def _append(self, text: str) -> None:
        data = text.encode()
        while data:
            data = data[os.write(self._fd, data) :]
        os.fsync(self._fd)

    def drain(self) -> None:
        """Write every published row not yet on disk."""
        count = self.buffer.count
        if count <= self.written or self.error is not None:
            return
        rows = self.buffer.data[self.written : count].tolist()
        try:
            self._append(format_rows(rows))
        except OSError as exc:
            # The move goes on with its recording stopped (README: "a full disk"); its
            # rows stay in memory for the final meta.json, which says what was lost.
            self.error = (
                f"recording stopped: writing {self.path.name} failed ({exc.strerror}); "
                f"it holds {self.written} of the move's rows"
            )
            return
        self.written = count

    def _run(self) -> None:
        while not self._stop.wait(self.interval):
            self.drain()

    def close(self) -> None:
        """Stop the thread, write the rest, close the file."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        self.drain()
        os.close(self._fd)
