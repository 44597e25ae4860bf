"""What lfdkit prints to the terminal: one-line errors and escaped log lines (a leaf module,
so the CLI and the multirun machinery share it without importing each other)."""

from __future__ import annotations

import logging
import sys

from lfdkit.errors import one_line, printable

__all__ = ["EscapeForTerminal", "escape_logs", "fail"]


class EscapeForTerminal(logging.Filter):
    """A handler filter that writes every character of a record's message that would act on
    a terminal as its escape (:func:`lfdkit.errors.printable`): log lines name files, and a
    file name may hold an escape sequence."""

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        shown = printable(message)
        if shown != message:
            record.msg, record.args = shown, ()
        return True


def escape_logs() -> None:
    """Add :class:`EscapeForTerminal` to each handler of the root logger (Hydra's console and
    file handlers, configured by the time a job or a multirun starts); idempotent."""
    for handler in logging.getLogger().handlers:
        if not any(isinstance(f, EscapeForTerminal) for f in handler.filters):
            handler.addFilter(EscapeForTerminal())


def fail(message: str) -> int:
    """Print ``message`` as one ``lfdkit: error:`` line; return exit code 2."""
    print(f"lfdkit: error: {one_line(message)}", file=sys.stderr)
    return 2
