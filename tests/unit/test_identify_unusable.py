"""An experiment that ran but whose fit the data cannot determine: exit 1, nothing written.

The rig moved, so this is not bad input (exit 2) as the same refusal is for a `--from`
record (issue 28); the fit's own judgement is `identify.usable.check_fits`, tested with it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import prctl.cli.identify as identify_cli
from prctl.cli.app import main
from prctl.errors import EXIT_ABORTED
from prctl.identify.usable import NotIdentifiedError


def test_an_unusable_fit_after_an_experiment_exits_1_and_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    ran: list[str] = []

    def experiment(*_args: object) -> object:
        ran.append("experiment")
        return object()

    def fit_and_write(*_args: object) -> None:
        raise NotIdentifiedError("cannot fit theta: Tc is not identified; nothing written")

    monkeypatch.setattr(identify_cli, "_experiment", experiment)
    monkeypatch.setattr(identify_cli, "_fit_and_write", fit_and_write)
    out = tmp_path / "identified.toml"
    argv = ["prctl", "identify", "--rig", "prototype", "--virtual-time", "--yes"]
    monkeypatch.setattr(sys, "argv", [*argv, "--write", str(out), "--runs-dir", str(tmp_path)])
    with pytest.raises(SystemExit) as ended:
        main()
    assert ended.value.code == EXIT_ABORTED == 1
    assert ran == ["experiment"]
    (line,) = capsys.readouterr().err.splitlines()
    assert line == (
        "error: the experiment ran but its fit is not usable: cannot fit theta: Tc is not "
        "identified; nothing written"
    )
    assert not out.exists()
