"""User-supplied text made safe to quote in a one-line message.

Every refusal names what it refuses, and that came from a user: a config value, an
argument, a board URL, a request over the API. Quoted as it came, a 64 KiB value would
make one error line a screenful, and an ESC or a newline in it would recolour the
terminal or forge a second line. `shown` quotes a value cut short; `printable` escapes
the control characters of a text about to be printed.
"""

from __future__ import annotations

#: characters of a refused text quoted in its error line
_QUOTED = 40


def shown(value: object) -> str:
    """`value` quoted for an error line, cut short so a 64 KiB input stays one short line."""
    if isinstance(value, list | dict | tuple):
        return f"a {type(value).__name__}"
    text = repr(value[: _QUOTED + 1]) if isinstance(value, str) else repr(value)
    if len(text) > _QUOTED:
        return f"{text[:_QUOTED]}... ({len(str(value))} characters)"
    return text


def printable(text: str) -> str:
    """`text` safe to print as (part of) one line: control characters (an ESC that would
    recolour the terminal, a newline that would forge a second line) shown escaped."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else ascii(c)[1:-1] for c in text)
