"""How each simulator fault (`sim://?fault=KIND`) ends a run, one list for the commands
that run one (`run`, `identify`); `stall` is survived, so it ends nothing."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FaultEnd:
    fault: str
    status: str
    #: how the record's `reason` starts
    reason: str
    #: whether the outputs are zeroed after it (a D/A that refuses every write refuses 0 V)
    zeroed: bool = True


FAULT_ENDS = (
    FaultEnd("ai-error", "failed", "board error: simulated fault: the A/D read failed"),
    FaultEnd("ao-error", "failed", "board error: simulated fault: the D/A write failed", False),
    FaultEnd("stuck-pot", "aborted", "both potentiometer readings unchanged"),
    FaultEnd("runaway", "aborted", "theta = "),
)
SURVIVED = ("stall",)
