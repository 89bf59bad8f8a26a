"""Build the fake libuldaq and run Python code against it in a subprocess.

The real ``uldaq`` package loads libuldaq when it is first imported, and the
fake reads its ``FAKE_ULDAQ_*`` configuration on its first call, so every
scenario runs in a fresh interpreter: ``LD_LIBRARY_PATH`` points at this
directory and the caller's ``env`` describes the simulated device(s).  See
README.md in this directory for the variables and the log format.

    from tests.doubles.libuldaq import harness

    proc = harness.run_python(code, {"FAKE_ULDAQ_AI": "1.5,0.25", "FAKE_ULDAQ_LOG": str(log)})
    stdout = harness.assert_ok(proc)

    with harness.plant_server(rig="model") as plant:   # the rig's physics behind the A/D
        proc = harness.run_python(code, plant.env)
        theta = plant.state()["theta"]
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

LIB_DIR = Path(__file__).resolve().parent
ROOT = LIB_DIR.parents[2]
SERIAL = "01ABCDEF"  # the first simulated device's
_built = False


def build() -> Path:
    """Run ``make`` here (once per process) and return the directory holding libuldaq.so.

    Raises RuntimeError with the compiler output if the build fails (e.g. no
    ``cc``): a missing toolchain must fail the tests, not skip them.
    """
    global _built
    if not _built:
        # Parallel pytest workers must not link the same file at once.
        with (LIB_DIR / "Makefile").open("rb") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            proc = subprocess.run(
                ["make", "-C", str(LIB_DIR)], capture_output=True, text=True, check=False
            )
        if proc.returncode != 0:
            raise RuntimeError(
                f"building the fake libuldaq failed ({proc.returncode}):\n"
                f"{proc.stdout}{proc.stderr}"
            )
        _built = True
    return LIB_DIR


def run_python(
    code: str, env: dict[str, str], *, timeout: float = 60.0
) -> subprocess.CompletedProcess[str]:
    """Run ``code`` with this interpreter against the fake libuldaq; return the finished process.

    The child gets this process's environment minus any ``FAKE_ULDAQ_*``
    variables (so nothing leaks in from the shell), with this directory put
    first on ``LD_LIBRARY_PATH``, then ``env`` on top (which may override
    either).  A failing child does not raise: check ``returncode``, or use
    :func:`assert_ok`.
    """
    return subprocess.run(
        [sys.executable, "-c", code],
        env=child_env(env),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def child_env(env: dict[str, str]) -> dict[str, str]:
    """The environment of a child using the fake (see :func:`run_python`); builds it."""
    lib_dir = build()
    merged = {k: v for k, v in os.environ.items() if not k.startswith("FAKE_ULDAQ_")}
    inherited = merged.get("LD_LIBRARY_PATH")
    merged["LD_LIBRARY_PATH"] = os.pathsep.join(filter(None, [str(lib_dir), inherited]))
    merged.update(env)
    return merged


def assert_ok(proc: subprocess.CompletedProcess[str]) -> str:
    """Return the child's stdout, or fail with its exit code and both streams."""
    if proc.returncode != 0:
        raise AssertionError(
            f"child exited with {proc.returncode}\n"
            f"--- stdout ---\n{proc.stdout}\n--- stderr ---\n{proc.stderr}"
        )
    return proc.stdout


@dataclass(frozen=True)
class PlantServer:
    """A running plant_server.py: `env` attaches a child's double to it."""

    socket: Path
    process: subprocess.Popen[str]

    @property
    def env(self) -> dict[str, str]:
        return {"FAKE_ULDAQ_PLANT": str(self.socket)}

    def state(self, serial: str = SERIAL) -> dict[str, Any]:
        """The plant's state (theta rad, xoa m, dac volts, t), brought up to now unless a
        process is still attached to the device."""
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as conn:
            conn.connect(str(self.socket))
            conn.sendall(f"state {serial}\n".encode())
            reply = b""
            while not reply.endswith(b"\n"):
                chunk = conn.recv(4096)
                if not chunk:
                    break
                reply += chunk
        text = reply.decode()
        if not text.startswith("ok "):
            raise AssertionError(f"the plant server answered {text!r}")
        state: dict[str, Any] = json.loads(text[3:])
        return state


@contextmanager
def plant_server(rig: str = "model", options: str = "") -> Iterator[PlantServer]:
    """Run plant_server.py for `rig` (sim:// URL `options`: theta, xoa, noise, seed, plant)
    until the block ends; fail with its stderr if it does not start or dies."""
    build()
    directory = Path(tempfile.mkdtemp(prefix="plant-"))  # short: socket paths are limited
    path = directory / "plant.sock"
    errors = (directory / "stderr").open("w+")
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tests.doubles.libuldaq.plant_server",
            "--socket",
            str(path),
            "--rig",
            rig,
            "--options",
            options,
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=errors,
        text=True,
    )
    try:
        assert process.stdout is not None
        if process.stdout.readline().strip() != "ready":
            process.kill()
            process.wait()
            errors.seek(0)
            raise RuntimeError(f"the plant server did not start:\n{errors.read()}")
        try:
            yield PlantServer(path, process)
        except Exception as exc:
            _raise_if_died(process, errors, exc)
            raise
        _raise_if_died(process, errors, None)
    finally:
        process.terminate()
        process.wait(timeout=10)
        errors.close()
        shutil.rmtree(directory, ignore_errors=True)


def _raise_if_died(
    process: subprocess.Popen[str], errors: IO[str], cause: BaseException | None
) -> None:
    """What failed was the plant server itself: say so, with its stderr."""
    if process.poll() is not None:
        errors.seek(0)
        raise AssertionError(
            f"the plant server died ({process.returncode}):\n{errors.read()}"
        ) from cause
