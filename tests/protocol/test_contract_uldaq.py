"""The uldaq backend keeps the board contract (tests/contract_suite.py), on the fake libuldaq.

One child process runs the whole suite (uldaq_contract_child.py) with the fake loaded
and writes a JUnit report; each contract test here asserts its own cases passed there.
"""

from __future__ import annotations

import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from tests import contract_suite
from tests.doubles.libuldaq import harness

ROOT = Path(__file__).resolve().parents[2]
CHILD = Path(__file__).with_name("uldaq_contract_child.py")
CONTRACT = sorted(name for name in vars(contract_suite) if name.startswith("test_"))


@pytest.fixture(scope="module")
def child_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, str | None], str]:
    """{test case: None if it passed, else why}, and the child's output."""
    tmp = tmp_path_factory.mktemp("contract-uldaq")
    report = tmp / "report.xml"
    code = textwrap.dedent(
        f"""
        import os, sys
        os.chdir({str(ROOT)!r})
        sys.path.insert(0, {str(ROOT)!r})
        import pytest
        sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", "--junitxml", {str(report)!r},
                              {str(CHILD)!r}]))
        """
    )
    proc = harness.run_python(
        code,
        {"FAKE_ULDAQ_LOG": str(tmp / "uldaq.log"), "FAKE_ULDAQ_AI": "1.25,-2.5,0.5,4.75"},
        timeout=120,
    )
    output = f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    cases: dict[str, str | None] = {}
    if report.exists():
        for case in ET.parse(report).getroot().iter("testcase"):
            bad = [e for e in case if e.tag in ("failure", "error", "skipped")]
            cases[case.attrib["name"]] = (
                "\n".join(f"{e.tag}: {e.attrib.get('message', '')}\n{e.text or ''}" for e in bad)
                or None
            )
    return cases, output


@pytest.mark.parametrize("name", CONTRACT)
def test_uldaq_keeps_the_contract(name: str, child_run: tuple[dict[str, str | None], str]) -> None:
    cases, output = child_run
    mine = {case: why for case, why in cases.items() if case.split("[")[0] == name}
    assert mine, f"{name} did not run in the child:\n{output}"
    failed = {case: why for case, why in mine.items() if why is not None}
    assert not failed, "\n".join(f"{case}: {why}" for case, why in failed.items())
