"""scripts/install-libuldaq.sh, short of installing anything (that is for the lab PC only).

As root it would install, so it is only run where it stops first: as an unprivileged
user (tests running as root drop to `nobody` for that) or with a bad argument.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

SCRIPT = Path(__file__).parents[2] / "scripts" / "install-libuldaq.sh"


def test_it_is_valid_bash_with_strict_mode_and_the_release_url() -> None:
    subprocess.run(["bash", "-n", str(SCRIPT)], check=True)
    text = SCRIPT.read_text()
    assert "\nset -euo pipefail\n" in text
    assert 'URL="https://github.com/mccdaq/uldaq/releases/download/v${VERSION}/${TARBALL}"' in text
    assert 'VERSION="${LIBULDAQ_VERSION:-1.2.1}"' in text
    assert os.access(SCRIPT, os.X_OK)


def test_it_refuses_to_run_without_root() -> None:
    # on stdin, so `nobody` needs no access to the checkout
    command = ["bash", "-s"]
    if os.geteuid() == 0:
        command = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", *command]
    proc = subprocess.run(
        command, input=SCRIPT.read_text(), capture_output=True, text=True, timeout=30
    )
    assert proc.returncode == 1
    assert proc.stdout == ""
    assert proc.stderr.startswith("install-libuldaq: must run as root")


def test_it_refuses_an_unknown_argument_before_anything_else() -> None:
    proc = subprocess.run(
        ["bash", str(SCRIPT), "--dry"], capture_output=True, text=True, timeout=30
    )
    assert proc.returncode == 1
    assert "unknown argument '--dry'; usage: sudo" in proc.stderr


def test_help_is_the_header_comment() -> None:
    proc = subprocess.run(
        ["bash", str(SCRIPT), "--help"], capture_output=True, text=True, timeout=30, check=True
    )
    assert proc.stdout.startswith("Build and install MCC's libuldaq on the lab PC")
    assert "Idempotent" in proc.stdout
    assert "set -euo" not in proc.stdout
