"""The unit table answers as pint does, and the shipped configs need nothing else.

`prctl.unit_table` spares every command pint's import and registry (most of a second):
each entry must be exactly what pint says, or a config would read differently with and
without it; and loading any shipped rig or plant, showing check-config, reading the
common command-line units must not import pint at all.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from prctl import units
from prctl.unit_table import SI_FACTORS


@pytest.mark.parametrize("factors", sorted(SI_FACTORS))
def test_every_entry_is_pints_own_answer(factors: units.Factors) -> None:
    units._pint_si_factor.cache_clear()
    assert units._pint_si_factor(factors) == SI_FACTORS[factors]


def test_units_outside_the_table_still_reach_pint() -> None:
    assert (("yard", 1),) not in SI_FACTORS
    assert units.cli_quantity("2 yard", bare_unit="in", si_unit="m", option="x") == 1.8288
    with pytest.raises(Exception, match="unknown unit"):
        units.cli_quantity("1 blorp", bare_unit="in", si_unit="m", option="x")


def test_shipped_configs_and_common_units_never_import_pint() -> None:
    code = """
import contextlib, io, sys
from prctl.config import load_rig, with_plant
from prctl.config_files import shipped_dir
from prctl.cli.config_view import show_config
from prctl.plan.derived import derive
from prctl.units import cli_quantity, from_si, typed_length_unit
for path in sorted(shipped_dir().glob("*.toml")):
    rig = load_rig(path.stem)
    with contextlib.redirect_stdout(io.StringIO()):
        show_config(rig, {a: derive(getattr(rig, a).motor) for a in ("theta", "xoa")})
    for plant in sorted((shipped_dir() / "plants").glob("*.toml")):
        with_plant(rig, plant.stem)
for text in ("3.5 mm", "0.1378", "3.5mm", "1 rad", "5 deg", "10 ms", "2 um"):
    unit = "s" if text.endswith("ms") else "rad" if text[-1] in "dg" else "m"
    cli_quantity(text, bare_unit="in", si_unit=unit, option="x")
typed_length_unit("3.5 mm")
from_si(1.0, "in")
print("pint" in sys.modules)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"
