"""Build the fake libuldaq and run Python code against it in a subprocess.

The real ``uldaq`` package loads libuldaq when it is first imported, and the
fake reads its ``FAKE_ULDAQ_*`` configuration on its first call, so every
scenario runs in a fresh interpreter: ``LD_LIBRARY_PATH`` points at this
directory and the caller's ``env`` describes the simulated device(s).  See
README.md in this directory for the variables and the log format.

    from tests.doubles.libuldaq import harness

    proc = harness.run_python(code, {"FAKE_ULDAQ_AI": "1.5,0.25", "FAKE_ULDAQ_LOG": str(log)})
    stdout = harness.assert_ok(proc)
"""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
from pathlib import Path

LIB_DIR = Path(__file__).resolve().parent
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
    lib_dir = build()
    child_env = {k: v for k, v in os.environ.items() if not k.startswith("FAKE_ULDAQ_")}
    inherited = child_env.get("LD_LIBRARY_PATH")
    child_env["LD_LIBRARY_PATH"] = os.pathsep.join(filter(None, [str(lib_dir), inherited]))
    child_env.update(env)
    return subprocess.run(
        [sys.executable, "-c", code],
        env=child_env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def assert_ok(proc: subprocess.CompletedProcess[str]) -> str:
    """Return the child's stdout, or fail with its exit code and both streams."""
    if proc.returncode != 0:
        raise AssertionError(
            f"child exited with {proc.returncode}\n"
            f"--- stdout ---\n{proc.stdout}\n--- stderr ---\n{proc.stderr}"
        )
    return proc.stdout
