"""The library's own error types.

Every error a user can cause (bad data, a bad config value, an unknown plugin, a full disk) is
raised as a subclass of :class:`LfdError`. The CLI turns these into a one-line message and exit
code 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class LfdError(Exception):
    """Base class of every error lfdkit raises on purpose."""


class ConfigError(LfdError, ValueError):
    """A configuration value is missing, of the wrong type or out of range."""


class DataError(LfdError, ValueError):
    """Input data (demonstrations, files, trajectories) cannot be used as given."""


class PluginError(LfdError, KeyError):
    """A plugin is unknown, registered twice, or failed to import."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class CheckpointError(LfdError):
    """A saved model or run directory cannot be loaded."""


class OutputError(LfdError):
    """A file lfdkit writes cannot be written: the disk is full, or something that is not
    lfdkit's own file (a link, a folder, a FIFO) stands where it goes."""


#: Characters that would act on a terminal rather than show: control characters (ESC starts
#: the escape sequences that recolour, move or retitle) and the bidirectional overrides.
_ACTING = {
    code: f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"
    for code in (
        *range(0x00, 0x20),
        *range(0x7F, 0xA0),
        *range(0x202A, 0x202F),
        *range(0x2066, 0x206A),
    )
}


def printable(text: str) -> str:
    """``text`` with every character that would act on a terminal written as its escape
    (``\\x1b``), so that a file name from the data never recolours or rewrites the screen."""
    return str(text).translate(_ACTING)


def one_line(message: object) -> str:
    """``message`` on one line (runs of whitespace, newlines included, become one space),
    :func:`printable`: what an ``lfdkit: error:`` line shows."""
    return printable(" ".join(str(message).split()))
