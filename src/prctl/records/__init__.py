"""The run record on disk (docs/design.md §8, §9): writing it during a run and reading it back.

`schema` owns the record's shape (sample columns, phases, `RunStatus`, the typed
`meta.json`) and is what every other module here, the runner, the service and the
figures go through. Writing: `recording` (one run's record from its start to its final
`meta.json`, the one thing a runner opens), standing on `buffer` (the loop's preallocated
rows), `writer` (the run directory, `samples.csv` from its own thread, the final
`meta.json`'s reserved space), `liveness` (the lock a live run holds), `meta` (building
the meta), `tablefile` and `legacy` (the planned table, in SI and in TRQJOHN.C's files).
Reading: `reader` (a run for figures and comparisons), `listing` (runs and outcomes as
the service reports them), `summary` (the closing lines). This package imports nothing
from the runner or the service: they stand on it.
"""
