"""Every refusal is one line `error: ...` with exit 2, usage errors included."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.unit.cli import one_error_line, prctl


@pytest.mark.parametrize(
    ("args", "said"),
    [
        (("run",), "Missing option '--rig'"),
        (("plan", "--rig", "model", "--out", "x", "--bogus"), "No such option: --bogus"),
        (("run", "--rig", "model", "--mode"), "Option '--mode' requires an argument"),
        (("nosuch",), "No such command 'nosuch'"),
        (("run", "--rig", "model", "--rt-priority", "high"), "Invalid value for '--rt-priority'"),
        (("status", "--rig", "model", "--json", "extra"), "unexpected extra argument"),
    ],
)
def test_a_usage_error_is_one_line_without_the_usage_box(args: tuple[str, ...], said: str) -> None:
    result = prctl(*args)
    assert result.returncode == 2
    assert said in one_error_line(result)
    assert "Usage" not in result.stdout + result.stderr


@pytest.mark.parametrize("command", ["run", "plan", "move"])
@pytest.mark.parametrize("move_time", ["61 s", "1e6", "0 s", "-1"])
def test_move_time_is_capped_as_the_service_caps_it(
    tmp_path: Path, command: str, move_time: str
) -> None:
    extra = {
        "run": ("--yes", "--runs-dir", str(tmp_path / "runs")),
        "plan": ("--out", str(tmp_path / "out")),
        "move": ("--socket", str(tmp_path / "no.sock")),
    }[command]
    result = prctl(
        command, "--rig", "model", "--x", "1", "--y", "1", "--move-time", move_time, *extra
    )
    assert result.returncode == 2, result.stderr
    assert "--move-time" in one_error_line(result)
    assert "(0, 60 s]" in result.stderr
    assert not any(tmp_path.iterdir())


def test_the_help_is_still_shown() -> None:
    result = prctl("run", "--help")
    assert result.returncode == 0
    assert "--move-time" in result.stdout
