"""`prctl run` on a pseudo-terminal of a given size, as an operator's terminal shows it.

The live view is captured as the bytes rich writes (escape sequences stripped): every
frame must hold every field, and no line may exceed the terminal's width, since a
terminal wraps or cuts a longer one. The runs are in real time: on simulated time even
the longest move takes well under a wall second, which a loaded machine can let pass
before the test sees the first frame, and then its keys or its Ctrl-C come after the end.
"""

from __future__ import annotations

import fcntl
import os
import re
import select
import signal
import struct
import subprocess
import termios
import time
from pathlib import Path

import pytest

from tests.sim.runs import LONG_MOVE, LONG_POINT, RUN, SHORT_MOVE

#: wall-time moves in a real terminal
pytestmark = pytest.mark.slow

#: a move long enough for the view to draw frames and for keys typed after the first to
#: arrive mid-move; and one that lasts until the Ctrl-C; both on the patient rig
VIEWED_MOVE = (*LONG_POINT, *SHORT_MOVE)
CTRL_C_MOVE = (*LONG_POINT, *LONG_MOVE)
_ESCAPE = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b\][^\x07]*\x07|\x1b[=>]")
FIELDS = ("tick ", "measured", "set point", "D/A command", "theta", "xoa", "late max", "overruns")


class Terminal:
    """A pty of `columns` x 24 running `command`, its output collected as it comes."""

    def __init__(self, command: tuple[str, ...], columns: int) -> None:
        self.controller, self.terminal = os.openpty()
        fcntl.ioctl(self.terminal, termios.TIOCSWINSZ, struct.pack("HHHH", 24, columns, 0, 0))
        env = {**os.environ, "COLUMNS": str(columns), "LINES": "24", "TERM": "xterm-256color"}
        self.process = subprocess.Popen(
            command, stdin=self.terminal, stdout=self.terminal, stderr=self.terminal, env=env
        )
        self.output = b""

    def read_until(self, text: bytes, timeout: float = 60) -> None:
        deadline = time.monotonic() + timeout
        while text not in self.output:
            assert time.monotonic() < deadline, f"no {text!r} in {self.output[-2000:]!r}"
            self._read(0.1)

    def type(self, keys: str) -> None:
        os.write(self.controller, keys.encode())

    def finish(self, timeout: float = 60) -> int:
        deadline = time.monotonic() + timeout
        while self.process.poll() is None:
            assert time.monotonic() < deadline, "the run did not end"
            self._read(0.1)
        while self._read(0.1):
            pass
        return self.process.returncode

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        os.close(self.controller)
        os.close(self.terminal)

    def _read(self, timeout: float) -> bool:
        ready, _, _ = select.select([self.controller], [], [], timeout)
        if not ready:
            return False
        try:
            chunk = os.read(self.controller, 65536)
        except OSError:
            return False
        self.output += chunk
        return bool(chunk)

    def lines(self, raw: bytes) -> list[str]:
        """What each line of `raw` shows, the cursor's escape sequences taken out."""
        text = _ESCAPE.sub("", raw.decode(errors="replace"))
        return [line for line in re.split(r"\r\n|\r|\n", text) if line]


@pytest.mark.parametrize("columns", [80, 200])
def test_the_live_view_fits_any_width_and_keys_typed_meanwhile_do_not_show(
    tmp_path: Path, patient_rig: str, columns: int
) -> None:
    term = Terminal(
        (*RUN, "--rig", patient_rig, *VIEWED_MOVE, "--runs-dir", str(tmp_path)), columns
    )
    try:
        term.read_until(b"[y/N]: ")  # with its last space: an answer typed earlier is echoed first
        prompt = term.lines(term.output)
        term.type("y\n")
        started = len(term.output)
        term.read_until(b"late max")
        term.type("zzz")  # typed while the move runs
        code = term.finish()
        echo_after = termios.tcgetattr(term.terminal)[3] & termios.ECHO
    finally:
        term.close()
    assert code == 0, term.output[-2000:]
    assert "board: sim:// (simulated)" in prompt
    assert prompt[-1].startswith("start the move on the simulated board to x 0.3 in, y 0.3 in")
    view = term.lines(term.output[started:])
    frames = [i for i, line in enumerate(view) if re.match(r"(move|settle) +━", line)]
    assert frames, view
    for at in frames[:-1]:  # each complete frame: head, the joints' header and rows, timing
        frame = "\n".join(view[at : at + 5])
        missing = [field for field in FIELDS if field not in frame]
        assert not missing, frame
    summary = next(i for i, line in enumerate(view) if line.startswith("target: "))
    too_wide = [line for line in view[:summary] if len(line) > columns]
    assert not too_wide, too_wide
    assert b"zzz" not in term.output
    assert echo_after, "echo was not restored"
    assert any(line == "completed" for line in view)


def test_ctrl_c_leaves_no_copy_of_the_view_and_restores_the_terminal(
    tmp_path: Path, patient_rig: str
) -> None:
    term = Terminal((*RUN, "--rig", patient_rig, *CTRL_C_MOVE, "--runs-dir", str(tmp_path)), 80)
    try:
        term.read_until(b"[y/N]: ")
        term.type("y\n")
        term.read_until(b"late max")
        term.process.send_signal(signal.SIGINT)
        code = term.finish()
        echo_after = termios.tcgetattr(term.terminal)[3] & termios.ECHO
    finally:
        term.close()
    assert code == 130, term.output[-2000:]
    assert echo_after, "echo was not restored"
    # rich erases the view when it stops: each of its five lines cleared, the cursor
    # back where the view began, before the summary is printed there
    last_frame = term.output.rindex(b"late max")
    summary = term.output.index(b"target: ", last_frame)
    erased = term.output[last_frame:summary]
    assert erased.count(b"\x1b[2K") >= 5 and erased.count(b"\x1b[1A") >= 4, erased
    assert b"^C" not in term.output
