"""What every child of the libuldaq double's tests runs, and how its answers are read back."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path
from typing import Any

from tests.doubles.libuldaq import harness

SERIAL = "01ABCDEF"

# Shared by every child: the imports and two small helpers.
PRELUDE = """\
import json
from uldaq import (
    AInFlag, AiInputMode, AOutFlag, AOutListFlag, DaqDevice, DaqDeviceDescriptor,
    InterfaceType, Range, ULError, ULException, get_daq_device_inventory,
)

def open_first():
    device = DaqDevice(get_daq_device_inventory(InterfaceType.USB)[0])
    device.connect()
    return device

def error_of(call, *args):
    \"\"\"None if call(*args) succeeds, else [ULError name, code, message].\"\"\"
    try:
        call(*args)
    except ULException as exc:
        assert isinstance(exc.error_code, ULError)
        return [exc.error_code.name, int(exc.error_code), exc.error_message]
    return None
"""


def run(code: str, env: dict[str, str]) -> Any:
    """Run PRELUDE + code in a child and return the JSON it printed last."""
    stdout = harness.assert_ok(harness.run_python(PRELUDE + textwrap.dedent(code), env))
    return json.loads(stdout.splitlines()[-1])


def log_lines(log: Path) -> list[str]:
    return log.read_text().splitlines()
