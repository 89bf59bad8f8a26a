"""Whether an MCC device can run a rig (prctl.boards.mcc.fit), on plain capabilities."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import pytest

from prctl.boards.mcc.fit import (
    DeviceCaps,
    fit_problems,
    input_range,
    output_range,
    range_volts,
    run_ranges,
)
from prctl.config import RigConfig, load_rig
from prctl.errors import BoardOpenError

GX_2AO = DeviceCaps(
    product="USB-1608GX-2AO",
    serial="01ABCDEF",
    ai_channels={"single-ended": 16, "differential": 8},
    ai_ranges={
        "single-ended": ("BIP10VOLTS", "BIP5VOLTS", "BIP2VOLTS", "BIP1VOLTS"),
        "differential": ("BIP10VOLTS", "BIP5VOLTS"),
    },
    ai_bits=16,
    ao_channels=2,
    ao_ranges=("BIP10VOLTS",),
    ao_bits=16,
)


@pytest.fixture(scope="module")
def rig() -> RigConfig:
    return load_rig("prototype")


def with_daq(rig: RigConfig, **changes: object) -> RigConfig:
    daq = rig.daq.model_copy(update=changes)
    return rig.model_copy(update={"daq": daq})


@pytest.mark.parametrize(
    ("name", "volts"),
    [
        ("BIP5VOLTS", (-5.0, 5.0)),
        ("BIP10VOLTS", (-10.0, 10.0)),
        ("BIP2PT5VOLTS", (-2.5, 2.5)),
        ("BIPPT625VOLTS", (-0.625, 0.625)),
        ("BIPPT005VOLTS", (-0.005, 0.005)),
        ("UNI5VOLTS", (0.0, 5.0)),
        ("UNI1PT25VOLTS", (0.0, 1.25)),
        ("MA0TO20", None),
    ],
)
def test_range_names_read_as_volts(name: str, volts: tuple[float, float] | None) -> None:
    assert range_volts(name) == volts


def test_the_prototype_runs_at_bip5_in_and_bip10_out(rig: RigConfig) -> None:
    assert fit_problems(GX_2AO, rig) == []
    assert run_ranges(GX_2AO, rig, "dev") == ("BIP5VOLTS", "BIP10VOLTS")


def test_the_narrowest_output_range_holding_the_rigs_is_chosen(rig: RigConfig) -> None:
    caps = replace(GX_2AO, ao_ranges=("BIP20VOLTS", "UNI10VOLTS", "BIP10VOLTS", "BIP5VOLTS"))
    assert output_range(caps, rig) == "BIP5VOLTS"
    assert output_range(replace(caps, ao_ranges=("BIP20VOLTS", "BIP10VOLTS")), rig) == "BIP10VOLTS"
    assert output_range(replace(caps, ao_ranges=("UNI10VOLTS", "BIP2VOLTS")), rig) is None


def test_the_input_range_must_equal_the_rigs_in_its_input_mode(rig: RigConfig) -> None:
    assert input_range(replace(GX_2AO, ai_ranges={"single-ended": ("BIP10VOLTS",)}), rig) is None
    diff = with_daq(rig, input_mode="differential")
    assert input_range(replace(GX_2AO, ai_ranges={"single-ended": ("BIP5VOLTS",)}), diff) is None
    assert input_range(GX_2AO, diff) == "BIP5VOLTS"


@pytest.mark.parametrize(
    ("caps_change", "daq_change", "problems"),
    [
        ({"ai_channels": {"single-ended": 3, "differential": 1}}, {},
         ["it has 3 single-ended A/D channels and the rig reads channels [0, 1, 2, 3] "
          "(daq.channels.ai)"]),
        ({}, {"input_mode": "differential", "channels": {"ai": (0, 1, 2, 9), "ao": (0, 1)}},
         ["it has 8 differential A/D channels and the rig reads channels [0, 1, 2, 9] "
          "(daq.channels.ai)"]),
        ({"ai_ranges": {"single-ended": ("BIP10VOLTS",)}}, {},
         ["its A/D has no -5..+5 V range in single-ended mode (daq.ai_range; it offers "
          "BIP10VOLTS)"]),
        ({"ao_channels": 1}, {},
         ["it has 1 D/A channels and the rig writes channels [0, 1] (daq.channels.ao)"]),
        ({}, {"channels": {"ai": (0, 1, 2, 3), "ao": (1, 1)}},
         ["daq.channels.ao names D/A channel 1 twice"]),
        ({"ao_ranges": ("UNI5VOLTS",), "ai_channels": {}}, {},
         ["it has 0 single-ended A/D channels and the rig reads channels [0, 1, 2, 3] "
          "(daq.channels.ai)",
          "its D/A ranges (UNI5VOLTS) do not hold the rig's -5..+5 V (daq.ao_range), so it "
          "cannot drive the bipolar amplifier; boards that fit: USB-1208HS-2AO, "
          "USB-1608GX-2AO, USB-1608HS-2AO, USB-1808"]),
    ],
)  # fmt: skip
def test_each_misfit_is_named_with_its_config_key(
    rig: RigConfig,
    caps_change: dict[str, object],
    daq_change: dict[str, Any],
    problems: list[str],
) -> None:
    changed = rig
    daq_change = dict(daq_change)  # the parameter is shared; pop a copy
    if daq_change:
        channels = daq_change.pop("channels", None)
        if channels is not None:
            daq_change["channels"] = rig.daq.channels.model_copy(update=channels)
        changed = with_daq(rig, **daq_change)
    caps = replace(GX_2AO, **caps_change)  # type: ignore[arg-type]
    assert fit_problems(caps, changed) == problems
    with pytest.raises(BoardOpenError) as refused:
        run_ranges(caps, changed, "uldaq:// (dev)")
    assert str(refused.value) == (
        f"uldaq:// (dev) cannot run rig {rig.name}: " + "; ".join(problems)
    )
