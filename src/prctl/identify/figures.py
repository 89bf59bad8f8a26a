"""Per axis: the measured pot against the model with the config's and the identified
values, and both residuals in A/D counts, over the windows the fit used."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from prctl.config import RigConfig
from prctl.figures.canvas import new_figure, save_png
from prctl.identify.fit import AxisFit, simulated_pot, with_motor
from prctl.runner.sensors import ai_lsb

#: the residual axis's range (counts): the identified residual is about the noise
RESIDUAL_LIMIT = 8


def fit_figure(rig: RigConfig, fit: AxisFit, path: Path) -> Path:
    """Draw the axis's fit to `path` (PNG); windows follow each other on one time axis."""
    identified = with_motor(rig, fit.axis, fit.values)
    period = rig.control.period
    lsb = ai_lsb(rig)
    fig, (paths, residuals) = new_figure(
        f"identify {fit.axis}: measured vs simulated "
        f"(RMS {fit.rms_counts_config:.2f} → {fit.rms_counts:.2f} counts)",
        rows=2,
    )
    offset = 0
    for i, window in enumerate(fit.windows):
        t = (offset + np.arange(window.pot.size)) * period
        offset += window.pot.size
        config_pot = simulated_pot(rig, window)
        identified_pot = simulated_pot(identified, window)
        labels = i == 0
        paths.plot(t, window.pot, "k.", ms=2, label="measured" if labels else None)
        paths.plot(t, config_pot, "r-", lw=1, label="config values" if labels else None)
        paths.plot(t, identified_pot, "b-", lw=1, label="identified values" if labels else None)
        residuals.plot(
            t,
            (config_pot - window.pot) / lsb,
            "r-",
            lw=0.7,
            label=f"config values (clipped at ±{RESIDUAL_LIMIT})" if labels else None,
        )
        residuals.plot(
            t,
            (identified_pot - window.pot) / lsb,
            "b-",
            lw=0.7,
            label="identified values" if labels else None,
        )
    paths.set_ylabel(f"{fit.axis} pot (V)")
    paths.legend(loc="upper right")
    residuals.set_ylabel("simulated − measured (counts)")
    residuals.set_xlabel("time in the fitted windows (s)")
    residuals.set_ylim(-RESIDUAL_LIMIT, RESIDUAL_LIMIT)
    residuals.legend(loc="upper right")
    for ax in (paths, residuals):
        ax.grid(True, alpha=0.3)
    return save_png(fig, path)
