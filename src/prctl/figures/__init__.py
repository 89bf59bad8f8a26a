"""Figures of a run record: one module per figure, each returning its matplotlib Figure.

Figures are built on `matplotlib.figure.Figure` with the Agg canvas, never through
pyplot, so no display or global figure state is involved and tests inspect the objects.

matplotlib reads `MPLBACKEND` when it is imported and stops with a traceback at a name it
does not know, although these figures never use a backend but Agg: every module here
imports matplotlib after this package, so the variable is set to Agg first.
"""

import os

os.environ["MPLBACKEND"] = "agg"
