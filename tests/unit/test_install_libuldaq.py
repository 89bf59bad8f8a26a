"""scripts/install-libuldaq.sh, short of installing anything (that is for the lab PC only).

As root it would install, so it is only run where it stops first: as an unprivileged
user (tests running as root drop to `nobody` for that), with a bad argument, or as root
of a user namespace without network (`unshare -r -n`), where the download fails or a
stand-in tarball's `configure` stops the build.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

#: the install script, run whole
pytestmark = pytest.mark.slow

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


def test_a_missing_local_tarball_is_one_line_before_anything_else() -> None:
    proc = subprocess.run(
        ["bash", str(SCRIPT), "/nonexistent/libuldaq-1.2.1.tar.bz2"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert proc.returncode == 1
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1
    assert proc.stderr.startswith(
        "install-libuldaq: no readable tarball at '/nonexistent/libuldaq-1.2.1.tar.bz2'"
    )


def _offline_root(
    tmp_path: Path, *args: str, tarball: Path | None = None
) -> subprocess.CompletedProcess[str]:
    """The script as root in a user namespace with no network (`unshare -r -n`), with a
    stand-in apt-get that installs nothing, so it gets as far as the tarball; --force
    passes over a libuldaq the machine may have."""
    fakes = tmp_path / "bin"
    fakes.mkdir(parents=True)
    apt = fakes / "apt-get"
    apt.write_text("#!/bin/sh\nexit 0\n")
    apt.chmod(0o755)
    env = {"PATH": f"{fakes}:{os.environ['PATH']}", "TMPDIR": str(tmp_path)}
    if tarball is not None:
        env["LIBULDAQ_TARBALL"] = str(tarball)
    return subprocess.run(
        ["unshare", "-r", "-n", "bash", str(SCRIPT), "--force", *args],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )


def test_offline_without_a_tarball_it_fails_with_one_clear_line(tmp_path: Path) -> None:
    proc = _offline_root(tmp_path)
    assert proc.returncode == 1
    (line,) = proc.stderr.splitlines()
    assert line.startswith("install-libuldaq: cannot download https://github.com/mccdaq/")
    assert "(offline?): fetch libuldaq-1.2.1.tar.bz2 elsewhere and run sudo" in line
    assert "curl" not in proc.stderr


def test_a_local_tarball_is_built_without_downloading(tmp_path: Path) -> None:
    source = tmp_path / "src" / "libuldaq-1.2.1"
    source.mkdir(parents=True)
    configure = source / "configure"
    # a stand-in that stops the build at its first step, so nothing is installed
    configure.write_text("#!/bin/sh\necho stand-in configure ran\nexit 3\n")
    configure.chmod(0o755)
    tarball = tmp_path / "libuldaq-1.2.1.tar.bz2"
    subprocess.run(["tar", "-cjf", str(tarball), "-C", str(source.parent), source.name], check=True)
    for given in ((str(tarball),), ()):
        proc = _offline_root(tmp_path / str(len(given)), *given, tarball=None if given else tarball)
        assert proc.returncode == 3, proc.stderr
        assert f"using {tarball} (nothing is downloaded)" in proc.stdout
        assert "downloading" not in proc.stdout
        assert "stand-in configure ran" in proc.stdout
