"""The simulated rig's physics (docs/design.md §5): two geared DC motors on the PR linkage."""

from prctl.plant.coupled import Plant
from prctl.plant.playback import SimRun, simulate_dac

__all__ = ["Plant", "SimRun", "simulate_dac"]
