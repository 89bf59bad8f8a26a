"""`check-config` reproduces the printed tau_m, tau_e, KD and currents (Tables C.2, C.4)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

OZF_IN = 0.00706155181422604

# (rig, axis, key, printed value in the key's SI unit) from Tables C.2 (c, d) and C.4 (c, d)
PRINTED = [
    ("model", "theta", "tau_m_s", 15.0e-3),
    ("model", "theta", "tau_e_s", 0.7258e-3),
    ("model", "theta", "kd_nms_per_rad", 0.0260 * OZF_IN),
    ("model", "theta", "breakout_current_a", 0.2824),
    ("model", "xoa", "tau_m_s", 14.7e-3),
    ("model", "xoa", "tau_e_s", 0.73452e-3),
    ("model", "xoa", "kd_nms_per_rad", 0.0266 * OZF_IN),
    ("model", "xoa", "breakout_current_a", 0.2609),
    ("prototype", "theta", "tau_m_s", 34.0e-3),
    ("prototype", "theta", "kd_nms_per_rad", 0.002461 * OZF_IN),
    ("prototype", "xoa", "tau_m_s", 29.2e-3),
    ("prototype", "xoa", "kd_nms_per_rad", 0.002868 * OZF_IN),
    ("prototype", "xoa", "breakout_current_a", 0.108),
    ("prototype", "xoa", "running_current_a", 0.078),
]


def check_config(*args: str) -> dict[str, dict[str, dict[str, float | None]]]:
    out = subprocess.run(
        [sys.executable, "-m", "prctl", "check-config", *args, "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout)  # type: ignore[no-any-return]


Derived = dict[str, dict[str, dict[str, float | None]]]


@pytest.fixture(scope="module")
def derived() -> dict[str, dict[str, Derived]]:
    """check-config's output by source: the printed tables (the plant overlays) and the
    controller values the shipped configs carry."""
    return {
        "tables": {
            rig: check_config(rig, "--plant", f"{rig}-tables") for rig in ("model", "prototype")
        },
        "shipped": {rig: check_config(rig) for rig in ("model", "prototype")},
    }


@pytest.fixture(scope="module")
def tables(derived: dict[str, dict[str, Derived]]) -> dict[str, Derived]:
    return derived["tables"]


@pytest.mark.parametrize("source", ["tables", "shipped"])
@pytest.mark.parametrize(("rig", "axis", "key", "printed"), PRINTED)
def test_printed_constants(
    derived: dict[str, dict[str, Derived]],
    source: str,
    rig: str,
    axis: str,
    key: str,
    printed: float,
) -> None:
    value = derived[source][rig]["axes"][axis][key]
    assert value == pytest.approx(printed, rel=0.015)


def test_prototype_has_no_electrical_time_constant(
    tables: dict[str, Derived],
) -> None:
    assert tables["prototype"]["axes"]["theta"]["tau_e_s"] is None
    assert tables["prototype"]["axes"]["xoa"]["tau_e_s"] is None


def test_prototype_rotation_breakout_as_printed_is_not_its_own_table(
    tables: dict[str, Derived],
) -> None:
    # Table C.4 (c) prints a break-out current of 0.078 A, but its own Ts/Kt is
    # 0.1850/2.8466 = 0.0650 A: the printed figure is the translation's running current
    # (C.4 d, "IC .078"), a copying slip in the seed. We derive, not copy.
    value = tables["prototype"]["axes"]["theta"]["breakout_current_a"]
    assert value == pytest.approx(0.1850 / 2.8466, rel=1e-6)
    assert value != pytest.approx(0.078, rel=0.015)
