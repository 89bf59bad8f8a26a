"""Configs validated to physics: finite, within `BOUNDS`, safe names, bounded TOML; one line."""

from __future__ import annotations

import copy
import math
import re
import time
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prctl.config import load_rig, validate_rig
from prctl.config_bounds import BOUNDS
from prctl.config_files import MAX_CONFIG_BYTES, MAX_NESTING, shipped_dir
from prctl.errors import ConfigError
from tests.unit.cli import one_error_line, prctl
from tests.unit.test_config import raw


@pytest.fixture(scope="module", autouse=True)
def _registry_built() -> None:
    """Build pint's registry once, so that the fuzz deadline times validation only."""
    load_rig("prototype")


def _broken(tmp_path: Path, old: str, new: str) -> Path:
    text = (shipped_dir() / "prototype.toml").read_text()
    assert old in text
    path = tmp_path / "broken.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def _refusal(path: Path) -> str:
    start = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        load_rig(str(path))
    assert time.perf_counter() - start < 5.0  # generous: it is milliseconds
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert "\n" not in message
    assert len(message) < 300
    return message


# The cases, spelled as it spells them, and their neighbours.
CASES = [
    ("gear_ratio = 420.3", "gear_ratio = inf", r"theta\.motor\.gear_ratio: inf is not a finite"),
    ("gear_ratio = 420.3", "gear_ratio = nan", r"theta\.motor\.gear_ratio: nan is not a finite"),
    (
        "gear_ratio = 420.3",
        "gear_ratio = 1e6",
        r"gear_ratio: 1e\+06 is outside the allowed range \[0.01, 100000\]",
    ),
    ("gear_ratio = 420.3", "gear_ratio = " + "9" * 400, r"gear_ratio: 9999.* is not a finite"),
    (
        "amp_gain = 2.0",
        "amp_gain = 1e-300",
        r"daq\.amp_gain: 1e-300 is outside the allowed range \[0.01, 1000\]",
    ),
    ('sensor_gain = "0.2301 rad/V"', "sensor_gain = 0", r"theta\.sensor_gain: 0 has no unit"),
    (
        'sensor_gain = "0.2301 rad/V"',
        'sensor_gain = "0 rad/V"',
        r"sensor_gain: 0 rad/V is outside the allowed range \[1e-06, 100\] rad/V in size, either",
    ),
    ('sensor_gain = "0.0655 in/V"', 'sensor_gain = "-0.0655 in/V"', None),  # a reversed pot
    (
        'period = "10 ms"',
        'period = "1 ns"',
        r"control\.period: 1e-09 s is outside the allowed range \[0.001, 0.1\] s",
    ),
    ('period = "10 ms"', 'period = "1 s"', r"control\.period: 1 s is outside"),
    (
        'move_time = "3.6 s"',
        'move_time = "1e9 s"',
        r"move_time: 1e\+09 s is outside the allowed range \[0.002, 60\]",
    ),
    (
        'settle_time = "1 s"',
        'settle_time = "61 s"',
        r"settle_time: 61 s is outside the allowed range \[0, 60\] s",
    ),
    (
        "start_samples = 2500",
        "start_samples = 1e10",
        r"control\.start_samples: 10000000000 is outside the allowed range \[1, 10000\]",
    ),
    ("start_samples = 2500", "start_samples = 2.5", r"control\.start_samples: .*fractional"),
    ("start_samples = 2500", "start_samples = inf", r"control\.start_samples: .*finite"),
    ('R = "23.25 ohm"', 'R = "10**400 ohm"', r"theta\.motor\.R: cannot read '10\*\*400 ohm'.*"),
    ('R = "23.25 ohm"', 'R = "1e400 ohm"', r"theta\.motor\.R: cannot read .* not finite"),
    ('R = "23.25 ohm"', 'R = "1e-300 ohm"', r"theta\.motor\.R: 1e-300 ohm is outside"),
    ('J = "8.3711e-5 ozf*in*s**2"', 'J = "9**9**9 ozf"', r"theta\.motor\.J: cannot read"),
    ("ai_bits = 12", "ai_bits = 64", r"daq\.ai_bits: 64 is outside the allowed range \[8, 24\]"),
    ("ai = [0, 1, 2, 3]", "ai = [0, 1, 2, 99999]", r"daq\.channels\.ai\.3: 99999 is outside"),
    (
        'travel = ["-1.0 rad", "1.0 rad"]',
        'travel = ["-1e3 rad", "1 rad"]',
        r"theta\.travel: .*-1000",
    ),
    ('ai_range = ["-5 V", "5 V"]', 'ai_range = ["-5 V", "1e300 V"]', r"daq\.ai_range: 1e\+300 V"),
    (
        'name = "prototype"',
        f'name = "{"a" * 400}"',
        r"name: 'aaaa.*\(400 characters\) is not a safe",
    ),
    (
        'kd = "10 V*s/rad"',
        'kd = "10 V*s/rad"\nderivative_cutoff = "1 MHz"',
        r"theta\.pid\.derivative_cutoff: 1e\+06 Hz is outside the allowed range \[0.1, 10000\]",
    ),
    (
        'kd = "10 V*s/rad"',
        'kd = "10 V*s/rad"\ntolerance = "1 mm"',
        r"theta\.pid\.tolerance: '1 mm' has the wrong dimension",
    ),
    ('kd = "300 V*s/m"', 'kd = "300 V*s/m"\ntolerance = "1 m"', r"xoa\.pid\.tolerance: 1 m is"),
    (
        'kd = "10 V*s/rad"',
        'kd = "10 V*s/rad"\ntolerance = "2 mrad"\nderivative_cutoff = "5 Hz"',
        None,
    ),
    ("ao = [0, 1]", "ao = [0, 0]", r"daq\.channels: ao = \[0, 0\] names a channel twice"),
    ("ai = [0, 1, 2, 3]", "ai = [0, 1, 2, 1]", r"daq\.channels: ai = \[0, 1, 2, 1\] names a"),
    (
        'travel = ["-1.0 rad", "1.0 rad"]',
        'travel = ["-1.0 rad", 1.0]',
        r"theta\.travel: 1\.0 has no",
    ),
    ('sensor_offset = "0 rad"', "sensor_offset = 0", r"theta\.sensor_offset: 0 has no unit"),
    (
        'travel = ["-1.0 rad", "1.0 rad"]',
        'travel = ["-1.0 rad", "1.2 rad"]',
        r"toml: theta\.travel \[-1, 1\.2\] rad reaches beyond what its pot reads over "
        r"daq\.ai_range, \[-1\.1505, 1\.1505\] rad",
    ),
    (
        'travel = ["3.04645 in", "3.64645 in"]',
        'travel = ["3.04645 in", "3.7 in"]',
        r"xoa\.travel \[0\.0773798, 0\.09398\] m reaches beyond",
    ),
    ('travel = ["-1.0 rad", "1.0 rad"]', 'travel = ["-1.15 rad", "1.15 rad"]', None),
    ('name = "prototype"', 'name = "../../etc"', r"name: '\.\./\.\./etc' is not a safe name"),
    ('name = "prototype"', 'name = ".hidden"', r"name: '\.hidden' is not a safe name: use 1 to 64"),
    ('name = "prototype"', 'name = ""', r"name: '' is not a safe name"),
    ('name = "prototype"', 'name = "rig-2.b_c"', None),
    ('max_gap = "50 ms"', 'max_gap = "0.2 s"', None),
    ('max_gap = "50 ms"', "max_gap = 0.05", r"control\.max_gap: .*unit"),
    ('max_gap = "50 ms"', 'max_gap = "1 m"', r"control\.max_gap: "),
    ('max_gap = "50 ms"', 'max_gap = "1 h"', r"control\.max_gap: .*outside the allowed range"),
    ('max_gap = "50 ms"', 'max_gap = "15 ms"', r"max_gap must be at least two control periods"),
    (
        'description = "Pro',
        'description = "Two\\nlines; Pro',
        r"description: expected one printable",
    ),
]


@pytest.mark.parametrize(("old", "new", "message"), CASES)
def test_each_value_is_finite_and_within_its_bounds(
    tmp_path: Path, old: str, new: str, message: str | None
) -> None:
    path = _broken(tmp_path, old, new)
    if message is None:
        load_rig(str(path))
    else:
        refusal = _refusal(path)
        assert re.search(message, refusal), refusal


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a = " + "[" * 20_000 + "]" * 20_000, "a line of 40004 characters; lines are at most"),
        ("a = " + "[\n" * 10_000 + "]\n" * 10_000, f"nested deeper than {MAX_NESTING} levels"),
        ("a = " + "{b = " * 100 + "1" + "}" * 100, "nested deeper than"),
        ("[" + ".".join(["a"] * 30_000) + "]", "a line of 60001 characters"),
        ("[" + ".".join(["a"] * 500) + "]", "nested deeper than"),
        ("a = [[[[[[[[[1]]]]]]]]]", "nested deeper than"),
        ("a = 1979-02-30", "not valid TOML: Invalid date"),
        ("a = 1\n" + "#" * MAX_CONFIG_BYTES, f"larger than {MAX_CONFIG_BYTES // 1024} KiB"),
        ("a = '\udcff'", "not UTF-8 text"),
    ],
)
def test_a_hostile_toml_file_is_one_line_fast(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "hostile.toml"
    path.write_bytes(text.encode(errors="surrogateescape"))
    assert message in _refusal(path)


def test_the_bounds_are_the_loop_s() -> None:
    assert all(bound.low <= bound.high for bound in BOUNDS.values())
    assert BOUNDS["period"].text("s") == "[0.001, 0.1] s"
    assert BOUNDS["move_time"].high == BOUNDS["settle_time"].high == 60.0
    assert BOUNDS["start_samples"].high == 10_000


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("gear_ratio = 420.3", "gear_ratio = inf"),
        ('R = "23.25 ohm"', 'R = "10**400 ohm"'),
        ('name = "prototype"', f'name = "{"a" * 400}"'),
        ('board = "sim://"', 'board = "ftp://x"'),
        ('board = "sim://"', 'board = "sim://?noise=1e308"'),
        ('board = "sim://"', 'board = "sim://?seed=' + "9" * 30 + '"'),
        ('board = "sim://"', 'board = "serial:///dev/null?baud=' + "9" * 30 + '"'),
    ],
)
def test_check_config_refuses_exactly_what_run_fails_on(tmp_path: Path, old: str, new: str) -> None:
    """Both exit 2 with the same one line, and `run` has moved nothing and written nothing."""
    path = _broken(tmp_path, old, new)
    checked = prctl("check-config", path, timeout=20)
    runs = tmp_path / "runs"
    ran = prctl(
        "run", "--rig", path, "--x", "0.1378", "--y", "0.1378", "--yes", "--runs-dir", runs,
        timeout=60,
    )  # fmt: skip
    assert (checked.returncode, ran.returncode) == (2, 2), (checked.stderr, ran.stderr)
    assert one_error_line(checked) == one_error_line(ran)
    assert not runs.exists() or not any(runs.iterdir())


def test_check_config_of_a_deeply_nested_file_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * 100_000 + "]" * 100_000)  # the issue's: 100 000 deep
    result = prctl("check-config", path, timeout=20)
    assert result.returncode == 2
    assert "larger than 64 KiB" in one_error_line(result)


def _paths(data: Any, prefix: tuple[str | int, ...] = ()) -> list[tuple[str | int, ...]]:
    """Every leaf's key path in a TOML document."""
    if isinstance(data, dict):
        return [p for k, v in data.items() for p in _paths(v, (*prefix, k))]
    if isinstance(data, list):
        return [p for i, v in enumerate(data) for p in _paths(v, (*prefix, i))]
    return [prefix]


QUANTITY_LIKE = r"[-+]?[0-9.eE+]{1,12} ?(ohm|in|s|ms|rad/V|V|ozf\*in|kg|\*\*|\^)[0-9]?"
PROTOTYPE = raw()
LEAVES = _paths(PROTOTYPE)
VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats()
    | st.text(max_size=80)
    | st.from_regex(QUANTITY_LIKE, fullmatch=True),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner),
    max_leaves=8,
)


def _finite_everywhere(value: object) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_finite_everywhere(v) for v in value.values())
    if isinstance(value, list | tuple):
        return all(_finite_everywhere(v) for v in value)
    return True


@settings(max_examples=300)
@given(st.lists(st.tuples(st.sampled_from(LEAVES), VALUES), min_size=1, max_size=3))
def test_any_edited_config_loads_finite_or_is_one_config_error_line(
    edits: list[tuple[tuple[str | int, ...], object]],
) -> None:
    data = copy.deepcopy(PROTOTYPE)
    for path, value in edits:
        node: Any = data
        for part in path[:-1]:
            node = node[part]
        node[path[-1]] = value
    try:
        rig = validate_rig(data, "fuzz.toml")
    except ConfigError as exc:
        message = str(exc)
        assert message.startswith("fuzz.toml: ") and "\n" not in message
        assert len(message) < 400
    else:
        dumped = rig.model_dump(exclude={"raw"})
        assert _finite_everywhere(dumped)
