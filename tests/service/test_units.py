"""The systemd units: `systemd-analyze verify` silent, security exposure under 1.

systemd-analyze works offline on a root directory holding the distribution's units, our
units and a stand-in for the installed `prctl`, so no running systemd is needed.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

UNITS = Path(__file__).parents[2] / "systemd"
INSTANCE = ("prctl@prototype.service", "prctl@prototype.socket")


def _root(tmp_path: Path, service_text: str | None = None) -> Path:
    root = tmp_path / "root"
    units = root / "etc" / "systemd" / "system"
    units.mkdir(parents=True)
    shutil.copytree(
        "/usr/lib/systemd/system", root / "usr" / "lib" / "systemd" / "system", symlinks=True
    )
    exec_start = re.search(r"^ExecStart=(\S+)", (UNITS / "prctl@.service").read_text(), re.M)
    assert exec_start, "the service has an ExecStart"
    binary = root / exec_start.group(1).lstrip("/")
    binary.parent.mkdir(parents=True)
    binary.write_text("#!/bin/sh\n")
    binary.chmod(0o755)
    shutil.copy(UNITS / "prctl@.socket", units)
    service = service_text if service_text is not None else (UNITS / "prctl@.service").read_text()
    (units / "prctl@.service").write_text(service)
    return root


def verify(root: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["systemd-analyze", "verify", f"--root={root}", *INSTANCE],
        capture_output=True,
        text=True,
        cwd=root,
    )


def test_verify_prints_nothing(tmp_path: Path) -> None:
    result = verify(_root(tmp_path))
    assert result.returncode == 0
    assert result.stdout + result.stderr == ""


def test_verify_would_catch_a_broken_unit(tmp_path: Path) -> None:
    text = (UNITS / "prctl@.service").read_text().replace("Type=notify", "Type=notifyy")
    result = verify(_root(tmp_path, text))
    assert "prctl@.service:" in result.stdout + result.stderr


def _exposure(root: Path) -> float:
    result = subprocess.run(
        ["systemd-analyze", "security", "--offline=yes", f"--root={root}", INSTANCE[0]],
        capture_output=True,
        text=True,
        check=True,
    )
    found = re.search(r"Overall exposure level for \S+: (\d+\.\d+)", result.stdout)
    assert found, result.stdout[-500:]
    return float(found.group(1))


#: 0.8 measured with systemd 252 (tests/sandbox shows what the remaining relaxations are
#: for); the margin is for other systemd versions' weights
EXPOSURE_LIMIT = 1.0


def test_security_exposure_is_under_the_limit(tmp_path: Path) -> None:
    assert _exposure(_root(tmp_path)) < EXPOSURE_LIMIT


def test_exposure_measure_can_fail(tmp_path: Path) -> None:
    bare = "\n".join(
        line
        for line in (UNITS / "prctl@.service").read_text().splitlines()
        if not line.startswith(("Protect", "Private", "Restrict", "SystemCall", "Capability"))
    )
    assert _exposure(_root(tmp_path, bare)) > EXPOSURE_LIMIT


@pytest.mark.parametrize(
    ("directive", "value"),
    [
        ("Type", "notify"),
        ("Restart", "on-failure"),
        ("User", "prctl"),
        ("LimitRTPRIO", None),
        ("LimitMEMLOCK", None),
        ("StateDirectory", "prctl"),
        ("WatchdogSec", None),
        ("DevicePolicy", "closed"),
    ],
)
def test_service_has_the_directives_the_issue_asks_for(directive: str, value: str | None) -> None:
    text = (UNITS / "prctl@.service").read_text()
    found = re.search(rf"^{directive}=(.*)$", text, re.M)
    assert found, directive
    if value is not None:
        assert found.group(1) == value
    assert re.search(r"^ExecStopPost=\S+prctl zero --rig %i$", text, re.M)
    assert re.search(r"^DeviceAllow=", text, re.M)


def test_socket_is_for_the_prctl_group() -> None:
    text = (UNITS / "prctl@.socket").read_text()
    assert re.search(r"^SocketMode=0660$", text, re.M)
    assert re.search(r"^SocketGroup=prctl$", text, re.M)
    assert re.search(r"^ListenStream=/run/prctl/%i\.sock$", text, re.M)
    sysusers = (UNITS / "sysusers.d" / "prctl.conf").read_text()
    assert re.search(r"^u prctl ", sysusers, re.M)
