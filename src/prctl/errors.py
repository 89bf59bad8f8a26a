"""The exception hierarchy: one root, each subclass also the builtin it behaves like.

Every error carries the values involved, so a caller can act on them and the CLI can
print one line naming what is wrong and how to fix it, then exit with the error's code:
the exit codes are defined here once, for the errors, the runner and the CLI alike.
"""

from __future__ import annotations

import json
from enum import StrEnum

# --- Exit codes: the one definition of what a `prctl` process returns ---------------
#: the command did what was asked (a run: `completed`)
EXIT_OK = 0
#: a run ended `aborted` or `failed`, or a board or runtime error stopped the command
EXIT_ABORTED = 1
#: bad input (config, argument, unreachable target): nothing moved
EXIT_BAD_INPUT = 2
#: SIGINT or Ctrl-C (128 + SIGINT, as a shell reports it)
EXIT_INTERRUPTED = 130
# --- end of exit codes ----------------------------------------------------------------


class PrctlError(Exception):
    """Root of every error prctl raises on purpose."""

    exit_code: int = EXIT_ABORTED


class ConfigError(PrctlError, ValueError):
    """A rig config, plant overlay or argument is wrong; nothing has moved."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, *, key: str | None = None, source: str | None = None) -> None:
        self.key = key
        self.source = source
        where = ""
        if source and key:
            where = f"{source}: {key}: "
        elif source:
            where = f"{source}: "
        elif key:
            where = f"{key}: "
        super().__init__(where + message)


class UnreachableError(PrctlError, ValueError):
    """The requested move leaves the workspace or the travel limits; nothing has moved."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, *, sample: int | None = None) -> None:
        self.sample = sample
        super().__init__(message)


class BoardUrlError(ConfigError):
    """A board URL has an unknown scheme or option."""


class DriverMissingError(PrctlError, ImportError):
    """A board backend's vendor library is not installed."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, *, hint: str) -> None:
        self.hint = hint
        super().__init__(f"{message}; {hint}")


class BoardError(PrctlError, RuntimeError):
    """The board failed: a move in progress aborts with the outputs zeroed."""

    def __init__(self, message: str, *, code: int | None = None) -> None:
        self.code = code
        super().__init__(message)


class ProtocolError(BoardError):
    """Bytes or a message that break the serial-bridge protocol (a codec refusal).

    `code` is the protocol's error code for it, the one a device answers with in its
    ERROR reply, so both sides name a refusal alike.
    """

    code: int

    def __init__(self, message: str, *, code: int) -> None:
        super().__init__(message, code=code)


class BoardOpenError(BoardError):
    """The board cannot be opened or lacks what the rig needs; nothing has moved."""

    exit_code = EXIT_BAD_INPUT


class BoardTimeoutError(BoardError, TimeoutError):
    """A board call did not answer in time."""


class SafetyError(PrctlError, RuntimeError):
    """A safety check tripped mid-move (travel, sensor range, timing)."""


class ServiceError(PrctlError, RuntimeError):
    """The service could not be reached or refused the request."""


class ServiceUnavailableError(ServiceError):
    """No service answers on the socket (not running, wrong path, no permission).

    Exit 2 like bad input: nothing moved and there is no record, so a script may fix
    the cause and try again; 1 stays the code of a move that ran and did not complete.
    """

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, *, socket_path: str) -> None:
        self.socket_path = socket_path
        super().__init__(message)


class ServiceRefusedError(ServiceError):
    """The service refused the request (`code`: its error code, see the protocol).

    Exit 2 (nothing was done), except a request the service tried and failed (`failed`,
    e.g. the board failed while measuring the start pose), which exits 1 as a failed
    move does.
    """

    def __init__(self, code: str, message: str) -> None:
        self.code = code
        self.exit_code = EXIT_ABORTED if code == "failed" else EXIT_BAD_INPUT
        super().__init__(message)


class RecordError(PrctlError, OSError):
    """The run record cannot be started (e.g. the disk is full); nothing has moved."""


class MalformedReplyError(ServiceError):
    """A reply of the wrong shape: the client cannot tell what the service did (exit 1)."""


class DuplicateKeyError(PrctlError, ValueError):
    """A JSON object names a key twice: which value counts is ambiguous (`unique_json`)."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, key: str) -> None:
        self.key = key
        # JSON's own spelling: escapes any control character a hostile key carries
        super().__init__(f"the key {json.dumps(key)} is given twice")


class MoveCancelledError(PrctlError):
    """The operator declined or stopped the move before anything moved."""

    exit_code = EXIT_INTERRUPTED


class MoveDeclinedError(MoveCancelledError):
    """The operator answered no at the confirmation: bad input's code, nothing moved."""

    exit_code = EXIT_BAD_INPUT


# -- The service API's error codes ----------------------------------------------------
# One vocabulary with the exit codes above: the code a refused request's reply carries
# in its `error` field, for a program to act on (`ServiceRefusedError.code` on the
# client's side). The values are the wire's: renaming one breaks every client.


class ApiErrorCode(StrEnum):
    """Why the service refused a request; `failed` alone means it tried."""

    #: the request or its values are wrong (e.g. an unreachable target): nothing moved
    BAD_REQUEST = "bad-request"
    #: the request line is over the protocol's limit
    TOO_LARGE = "too-large"
    #: a job is running, the service is stopping, or every connection slot is taken
    BUSY = "busy"
    #: no move is running, so there is nothing to abort
    IDLE = "idle"
    #: the move was aborted before its first tick: nothing moved
    CANCELLED = "cancelled"
    #: the service tried and failed (e.g. a board error while measuring the start pose)
    FAILED = "failed"
