"""Whether a fit identified anything, judged before a rig file is written.

A value whose standard error is not finite, or is as large as the value itself, is not
determined by the data (a pot that read NaN, a shaft that never moved, a jammed plant):
writing it as "identified" would pass the config's own guess, or a number the noise
chose, for a measurement. Such a fit writes nothing and says which axis and why.

Fitted from records given with `--from`, that is bad input (exit 2); after an experiment
the rig did move, so the same refusal is exit 1 (`UnusableExperimentError`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from prctl.errors import ConfigError, PrctlError
from prctl.identify.fit import AxisFit


class NotIdentifiedError(ConfigError):
    """The records given cannot identify an axis's motor; nothing written (exit 2)."""


class UnusableExperimentError(PrctlError, RuntimeError):
    """The experiment ran, but its fit is not usable; nothing written (exit 1)."""

    def __init__(self, why: str) -> None:
        super().__init__(f"the experiment ran but its fit is not usable: {why}")


def check_fits(fits: Sequence[AxisFit]) -> None:
    """Refuse (`NotIdentifiedError`) a fit with a value the data did not determine."""
    for fit in fits:
        for key, value in fit.values.items():
            error = fit.errors.get(key, math.inf)
            if not math.isfinite(value):
                why = f"its value is {value:g}"
            elif not math.isfinite(error):
                why = f"its standard error is {error:g}"
            elif error >= abs(value):
                why = f"its standard error {error:.3g} is as large as the value {value:.3g}"
            else:
                continue
            raise NotIdentifiedError(
                f"{fit.axis}.motor.{key} is not identified ({why}): the records do not "
                "determine it; nothing written",
                source=", ".join(sorted({w.source for w in fit.windows})),
            )
