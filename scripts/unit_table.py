"""Write src/prctl/unit_table.py: pint's answer for every unit expression prctl reads
from its shipped configs and its own code, and for the units an operator types most.

Every shipped rig is loaded alone and under every plant overlay, `check-config`'s view
(the thesis's units beside SI) rendered, and the common command-line units read, with
the table emptied so that each expression reaches pint; what pint answered is written.

    python scripts/unit_table.py
"""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys
from pathlib import Path

from prctl import units
from prctl.cli.config_view import show_config
from prctl.config import load_rig, with_plant
from prctl.config_files import shipped_dir
from prctl.plan.derived import derive
from prctl.unit_table import SI_FACTORS

TYPE = "dict[tuple[tuple[str, int], ...], tuple[float, tuple[tuple[str, float], ...]]]"
OUT = Path(__file__).parents[1] / "src" / "prctl" / "unit_table.py"
#: what operators type on the command line and in the API beyond the configs' units
TYPED = {
    "m": ("in", "mm", "cm", "m", "um", "µm", "ft"),
    "rad": ("rad", "mrad", "deg", "degree"),
    "s": ("s", "ms", "min"),
    "V": ("V", "mV"),
}


def main() -> None:
    answered: dict[units.Factors, tuple[float, units.Dimensions]] = {}
    ask_pint = units._pint_si_factor

    def recording(factors: units.Factors) -> tuple[float, units.Dimensions]:
        answered[factors] = ask_pint(factors)
        return answered[factors]

    SI_FACTORS.clear()  # the dict units looks in: every expression now reaches pint
    units._pint_si_factor = recording  # type: ignore[assignment]
    plants = sorted(p.stem for p in (shipped_dir() / "plants").glob("*.toml"))
    for name in sorted(p.stem for p in shipped_dir().glob("*.toml")):
        rig = load_rig(name)
        with contextlib.redirect_stdout(io.StringIO()):
            show_config(rig, {a: derive(getattr(rig, a).motor) for a in ("theta", "xoa")})
        for plant in plants:
            with_plant(rig, plant)
    for si, names in TYPED.items():
        for name in names:
            units.cli_quantity(f"1 {name}", bare_unit=si, si_unit=si, option="table")
    head = OUT.read_text(encoding="utf-8").split("SI_FACTORS")[0]
    body = [f"SI_FACTORS: {TYPE} = {{"]
    for factors in sorted(answered):
        body.append(f"    {factors!r}: {answered[factors]!r},")
    body.append("}")
    OUT.write_text(head + "\n".join(body) + "\n", encoding="utf-8")
    subprocess.run([sys.executable, "-m", "ruff", "format", "-q", str(OUT)], check=True)
    print(f"{OUT}: {len(answered)} unit expressions")


if __name__ == "__main__":
    main()
