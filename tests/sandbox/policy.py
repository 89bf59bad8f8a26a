"""The seccomp part of a service unit's sandbox, read from the unit file as systemd reads it.

The point is to test the shipped unit against the real driver stack: the restrictions
come from `systemd/prctl@.service` itself, and the syscall groups (`@system-service`,
...) from the installed `systemd-analyze`, so neither can drift from what systemd would
apply. Only what seccomp (and a network namespace) can rebuild is read; the rest of the
unit (file-system views, device ACLs, capabilities) is checked by `systemd-analyze` in
tests/service/test_units.py.
"""

from __future__ import annotations

import errno
import json
import re
import socket
import subprocess
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

UNIT = Path(__file__).parents[2] / "systemd" / "prctl@.service"


@dataclass(frozen=True)
class Listed:
    """A systemd list setting after all its assignments: names allowed or names denied."""

    allow: bool
    names: frozenset[str]


@dataclass(frozen=True)
class Policy:
    """What the launcher (tests/sandbox/confine.py) applies before it executes the target."""

    #: native syscall names allowed (allow list) or denied, None: no filter
    syscalls: Listed | None
    #: errno of a filtered call; None kills the process, systemd's default
    syscall_errno: int | None
    #: address family numbers for socket(), None: no restriction
    families: Listed | None
    deny_write_execute: bool
    private_network: bool

    def to_json(self) -> str:
        def plain(listed: Listed | None) -> dict[str, object] | None:
            if listed is None:
                return None
            return {"allow": listed.allow, "names": sorted(listed.names)}

        data = asdict(self)
        data["syscalls"], data["families"] = plain(self.syscalls), plain(self.families)
        return json.dumps(data)

    @classmethod
    def from_json(cls, text: str) -> Policy:
        data = json.loads(text)

        def listed(value: dict[str, object] | None) -> Listed | None:
            if value is None:
                return None
            names = value["names"]
            assert isinstance(names, list)
            return Listed(allow=bool(value["allow"]), names=frozenset(map(str, names)))

        return cls(
            syscalls=listed(data["syscalls"]),
            syscall_errno=data["syscall_errno"],
            families=listed(data["families"]),
            deny_write_execute=data["deny_write_execute"],
            private_network=data["private_network"],
        )


def service_settings(text: str) -> list[tuple[str, str]]:
    """The `Key=value` assignments of the [Service] section, in order."""
    settings: list[tuple[str, str]] = []
    section = ""
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith(("#", ";")):
            continue
        if line.startswith("["):
            section = line
        elif section == "[Service]" and "=" in line:
            key, value = line.split("=", 1)
            settings.append((key.strip(), value.strip()))
    return settings


def merge_list(
    values: list[str],
    expand: Callable[[frozenset[str]], frozenset[str]] = lambda n: n,
    allow_base: frozenset[str] = frozenset(),
) -> Listed | None:
    """Combine the assignments of a list setting as systemd does.

    The first assignment decides: without `~` it is an allow list, with `~` a deny
    list. Later assignments of the same kind add names; of the other kind, take them
    away. An empty assignment resets the setting. Each assignment's names pass through
    `expand` first: a group taken away takes away every member it holds. An allow list
    starts from `allow_base`.
    """
    result: Listed | None = None
    for value in values:
        if not value:
            result = None
            continue
        deny = value.startswith("~")
        names = expand(frozenset(value.lstrip("~").split()))
        if result is None:
            result = Listed(allow=not deny, names=names if deny else names | allow_base)
        elif result.allow != deny:
            result = Listed(result.allow, result.names | names)
        else:
            result = Listed(result.allow, result.names - names)
    return result


def syscall_groups() -> dict[str, list[str]]:
    """Each `@group` of the installed systemd and its entries (syscalls and `@subgroups`)."""
    out = subprocess.run(
        ["systemd-analyze", "syscall-filter"], capture_output=True, text=True, check=True
    ).stdout
    groups: dict[str, list[str]] = {}
    current: list[str] = []
    for line in out.splitlines():
        if line.startswith("@"):
            current = groups.setdefault(line.strip(), [])
        elif line.startswith("    ") and not line.strip().startswith("#"):
            current.append(line.strip())
    return groups


def expand_groups(names: frozenset[str], groups: dict[str, list[str]]) -> frozenset[str]:
    """`names` with every `@group` replaced by the syscalls it holds, recursively."""
    found: set[str] = set()
    todo = list(names)
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        if name.startswith("@"):
            if name not in groups:
                raise ValueError(f"unknown syscall group {name} (systemd-analyze syscall-filter)")
            todo.extend(groups[name])
        else:
            found.add(name)
    return frozenset(found)


def _yes(value: str | None) -> bool:
    return value is not None and value.lower() in {"yes", "true", "on", "1"}


def _family(name: str) -> str:
    number = getattr(socket, name, None)
    if not re.fullmatch(r"AF_[A-Z0-9]+", name) or not isinstance(number, int):
        raise ValueError(f"RestrictAddressFamilies: unknown family {name}")
    return str(number)


def read_policy(text: str) -> Policy:
    """The seccomp-related restrictions of the unit `text`, groups expanded."""
    settings = service_settings(text)

    def values(key: str) -> list[str]:
        return [v for k, v in settings if k == key]

    def last(key: str) -> str | None:
        found = values(key)
        return found[-1] if found else None

    archs = last("SystemCallArchitectures")
    if archs not in {None, "native"}:
        raise ValueError(f"SystemCallArchitectures={archs}: only 'native' is emulated")
    groups = syscall_groups()
    syscalls = merge_list(
        values("SystemCallFilter"),
        lambda n: expand_groups(n, groups),
        # systemd starts every allow list with @default (execve, exit, ...)
        allow_base=expand_groups(frozenset({"@default"}), groups),
    )
    families = merge_list(values("RestrictAddressFamilies"), lambda n: frozenset(map(_family, n)))
    errno_name = last("SystemCallErrorNumber")
    return Policy(
        syscalls=syscalls,
        syscall_errno=getattr(errno, errno_name) if errno_name else None,
        families=families,
        deny_write_execute=_yes(last("MemoryDenyWriteExecute")),
        private_network=_yes(last("PrivateNetwork")),
    )


def with_setting(text: str, key: str, *values: str) -> str:
    """The unit `text` with its `key=` lines replaced by `key=VALUE` lines where the first was.

    No value: the setting is gone.
    """
    lines = text.splitlines(keepends=True)
    first = next((i for i, line in enumerate(lines) if line.startswith(f"{key}=")), None)
    assert first is not None, f"the unit has no {key}="
    new = [f"{key}={value}\n" for value in values]
    kept = [line for line in lines if not line.startswith(f"{key}=")]
    return "".join(kept[:first] + new + kept[first:])
