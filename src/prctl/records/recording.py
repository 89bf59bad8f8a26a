"""A run record while it is written: opened before tick 0, filled with rows, made final.

The record's life has three rules, each so that a failure shows the right way:

- It starts whole or leaves nothing. A disk that cannot take the run directory,
  `table.csv`, the running `meta.json`, the final one's reserved space or `samples.csv`
  is `RecordError` before anything moves, and the partial directory is removed: a
  record that never started would read as `running`, then as `interrupted`.
- While it is open its directory's lock is held (`liveness`): a reader tells a live run
  by it, and a process killed with the record open leaves it `interrupted`.
- Its end cannot be lost. The final `meta.json` goes into space reserved at the start
  (`writer.ReservedJson`), so a disk that fills during the run costs rows, not the end;
  used as a context manager, a record left without `finish` (an exception the runner
  did not turn into an outcome) is made final as `failed`, naming the exception; the
  lock is released on every way out.

What fills the rows is not the record's business: the runner's fixed-rate loop writes
`samples` row by row, and any other player of a table can fill the same buffer.
"""

from __future__ import annotations

import shutil
from contextlib import ExitStack
from datetime import datetime
from pathlib import Path
from types import TracebackType

import numpy as np
from numpy.typing import NDArray

from prctl.atomic import write_bytes_atomic
from prctl.errors import RecordError
from prctl.plan.inverse_model import CommandTable
from prctl.records.buffer import SampleBuffer
from prctl.records.legacy import write_legacy_inputs
from prctl.records.liveness import RunDirLock
from prctl.records.meta import unfinished_meta
from prctl.records.schema import MOVE, Column, Meta, meta_to_json
from prctl.records.tablefile import save_table
from prctl.records.writer import (
    FINAL_HEADROOM,
    ReservedJson,
    SampleWriter,
    create_run_dir,
    json_bytes,
    json_ready,
)


class Recording:
    """One run's record from `open` to `finish`: its directory, its running `meta`, the
    `samples` its player fills. Use it as a context manager."""

    def __init__(
        self,
        run_dir: Path,
        meta: Meta,
        samples: SampleBuffer,
        writer: SampleWriter,
        final: ReservedJson,
        lock: RunDirLock,
    ) -> None:
        self.run_dir = run_dir
        #: meta.json as written when the run started (`running`)
        self.meta = meta
        self.samples = samples
        self._writer = writer
        self._final = final
        self._lock = lock
        self._rows_ended = False
        self._finished = False

    @classmethod
    def open(
        cls, runs_dir: Path, rig_name: str, table: CommandTable, meta: Meta, capacity: int
    ) -> Recording:
        """A new run directory under `runs_dir` holding `table` and the running `meta`,
        room for `capacity` rows, its writer started; `RecordError` (nothing left behind)
        when the disk cannot take it."""
        try:
            with ExitStack() as opened:
                run_dir = create_run_dir(runs_dir, rig_name, datetime.now())
                opened.callback(shutil.rmtree, run_dir, ignore_errors=True)
                lock = RunDirLock(run_dir)
                opened.callback(lock.release)
                save_table(run_dir, table)
                running = json_bytes(meta_to_json(meta))
                write_bytes_atomic(run_dir / "meta.json", running)
                final = ReservedJson(run_dir / "meta.json", len(running) + FINAL_HEADROOM)
                opened.callback(final.discard)
                samples = SampleBuffer(capacity)
                writer = SampleWriter(run_dir / "samples.csv", samples).start()
                opened.pop_all()
        except OSError as exc:
            raise RecordError(
                f"cannot start the run record under {runs_dir} "
                f"({exc.strerror or exc}); nothing moved"
            ) from None
        return cls(run_dir, meta, samples, writer, final, lock)

    @property
    def writer_thread_id(self) -> int:
        """The samples writer's native thread id (for `runner.rt.realtime`'s helpers)."""
        return self._writer.native_id

    def end_rows(self) -> list[str]:
        """No more rows: the rest of `samples.csv` written, `legacy/`'s A/D files from the
        played rows. What the record lost, if anything, one sentence each."""
        self._rows_ended = True
        self._writer.close()
        lost = [] if self._writer.error is None else [self._writer.error]
        try:
            write_legacy_inputs(self.run_dir / "legacy", self._played_inputs())
        except OSError as exc:
            lost.append(f"writing legacy/ failed ({exc.strerror})")
        return lost

    def _played_inputs(self) -> NDArray[np.float64]:
        """A/D volts of the table's ticks whose outputs were written (the legacy ch0..ch3)."""
        rows = self.samples.rows()
        played = (rows[:, Column.phase] == MOVE) & np.isfinite(rows[:, Column.ao0_v])
        ai: NDArray[np.float64] = rows[played][:, Column.ai0_v : Column.ai3_v + 1]
        return ai

    def finish(self, meta: Meta) -> Meta:
        """`meta` (after `end_rows`) made the final meta.json, into the space reserved at the
        start; the lock released. The meta as it now reads back from disk."""
        assert self._rows_ended and not self._finished, "finish once, after end_rows"
        self._finished = True
        done: Meta = json_ready(meta)
        try:
            self._final.replace(meta_to_json(done))
        finally:
            # Until here a reader shows the record `running`; from here on it is final.
            self._lock.release()
        return done

    def __enter__(self) -> Recording:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        _tb: TracebackType | None,
    ) -> None:
        if self._finished:
            return
        why = "the run left before its outcome was recorded"
        if exc is not None:
            why += f" ({type(exc).__name__}: {exc})" if str(exc) else f" ({type(exc).__name__})"
        try:
            if not self._rows_ended:
                self.end_rows()
            self.finish(unfinished_meta(self.meta, why))
        finally:
            self._lock.release()
