"""The run record on disk (docs/design.md §8, §9): writing it during a run and reading it back.

`schema` owns the record's shape (sample columns, phases, `RunStatus`, the typed
`meta.json`) and is what every other module here, the runner, the service and the
figures go through. Writing: `buffer` (the loop's preallocated rows), `writer` (the run
directory, `samples.csv` from its own thread, whole `meta.json`), `meta` (building the
meta), `tablefile` and `legacy` (the planned table, in SI and in TRQJOHN.C's files).
Reading: `reader` (a run for figures and comparisons), `listing` (runs and outcomes as
the service reports them), `summary` (the closing lines). This package imports nothing
from the runner or the service: they stand on it.
"""
