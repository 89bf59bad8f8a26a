"""Figures of a run record: one module per figure, each returning its matplotlib Figure.

Figures are built on `matplotlib.figure.Figure` with the Agg canvas, never through
pyplot, so no display or global figure state is involved and tests inspect the objects.
"""
