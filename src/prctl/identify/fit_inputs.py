"""What a fit of some records needs, gathered once: per axis its windows, the keys the
records show, the regression's start and the experiments' ramps (for `fit.fit_axes` and
`fit.fit_axis`, from the command line and the benchmark alike)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from prctl.config import RigConfig
from prctl.identify.estimate import starting_values
from prctl.identify.excitation import Axis
from prctl.identify.fit import Window
from prctl.identify.inputs import check_pots
from prctl.identify.windows import breakaway_dac, fit_keys, fit_plan, ramp_windows
from prctl.records.reader import RunRecord


@dataclass(frozen=True)
class FitInputs:
    plan: dict[Axis, list[Window]]
    keys: tuple[str, ...]
    #: per axis whose break-away an experiment showed, where the fit starts
    starts: dict[Axis, dict[str, float]]
    ramps: dict[Axis, list[Window]]


def fit_inputs(rig: RigConfig, records: Sequence[RunRecord], axes: Sequence[Axis]) -> FitInputs:
    """Refuses (ConfigError) an axis that none of the records excited (`fit_plan`), and
    (NotIdentifiedError) one whose pot says nothing (`check_pots`)."""
    plan = fit_plan(records, axes)
    check_pots(rig, plan)
    breakaways = {axis: breakaway_dac(records, axis) for axis in axes}
    return FitInputs(
        plan=plan,
        keys=fit_keys(records),
        starts=starting_values(rig, plan, breakaways),
        ramps={axis: ramp_windows(records, axis) for axis in axes},
    )
