"""Stopping long work cleanly on Ctrl-C or SIGTERM.

Inside :func:`graceful_stop` the first SIGINT (Ctrl-C) or SIGTERM does not kill the process: it
sets :attr:`StopRequest.signal`, and the work (GAN training) checks it between steps, saves a
checkpoint of the last completed epoch and raises :class:`RunInterrupted`. A second Ctrl-C
aborts at once (Python's usual ``KeyboardInterrupt``). Outside the main thread signals cannot be
caught; there the block only catches ``KeyboardInterrupt``.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

from lfdkit.errors import LfdError, one_line

log = logging.getLogger(__name__)

#: The signals :func:`graceful_stop` turns into a stop request.
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class RunInterrupted(LfdError):
    """A run stopped by SIGINT/SIGTERM after saving what it had finished.

    Attributes:
        signal_name: ``"SIGINT"`` or ``"SIGTERM"``.
        checkpoint: the checkpoint the run can resume from (``None`` when nothing was finished).
        progress: what was done, e.g. ``{"epoch": 37, "epochs": 300}``; goes to the partial
            report.
    """

    def __init__(
        self,
        message: str,
        signal_name: str,
        checkpoint: Path | None = None,
        progress: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(message)
        self.signal_name = signal_name
        self.checkpoint = checkpoint
        self.progress = dict(progress or {})

    @property
    def exit_code(self) -> int:
        """The shell's convention: 128 + the signal number (130 for Ctrl-C, 143 for SIGTERM)."""
        return 128 + int(getattr(signal, self.signal_name, signal.SIGINT))


@dataclass
class StopRequest:
    """Set by the first SIGINT/SIGTERM inside :func:`graceful_stop`; polled by the work."""

    signal: str | None = None

    @property
    def requested(self) -> bool:
        return self.signal is not None

    def request(self, name: str) -> None:
        self.signal = name


@contextmanager
def _handling(handle: Callable[[int, FrameType | None], None]) -> Iterator[None]:
    """``handle`` for SIGINT and SIGTERM inside the block, the previous handlers after it.
    Outside the main thread signals cannot be caught: nothing is installed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.getsignal(signum) for signum in SIGNALS}
    for signum in SIGNALS:
        signal.signal(signum, handle)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


@contextmanager
def graceful_stop(what: str = "training") -> Iterator[StopRequest]:
    """Catch SIGINT and SIGTERM inside the block as a :class:`StopRequest` (see module doc)."""
    stop = StopRequest()

    def handle(signum: int, frame: FrameType | None) -> None:
        name = signal.Signals(signum).name
        if stop.requested and signum == signal.SIGINT:
            raise KeyboardInterrupt  # second Ctrl-C: stop now
        stop.request(name)
        log.warning(
            "%s received: stopping %s after the current step and saving a checkpoint "
            "(Ctrl-C again to abort without saving)",
            name,
            what,
        )

    with _handling(handle):
        yield stop


@contextmanager
def exit_on_signal(farewell: Callable[[str], str]) -> Iterator[None]:
    """Inside the block SIGINT and SIGTERM end the process at once with exit code 128 + N,
    after printing ``farewell(signal name)`` to stderr (the farewell also releases what must
    not outlive the process, such as run-dir locks).

    Raising ``KeyboardInterrupt`` at an arbitrary point is not safe: numba's compiler callbacks
    swallow it (the signal is lost) or crash on it. Outside GAN training there is nothing to
    save, every file is written atomically, and ``metrics.json`` comes last, so ending the
    process is the honest answer. :func:`graceful_stop` blocks inside take precedence.
    """

    def handle(signum: int, frame: FrameType | None) -> None:
        try:
            message = farewell(signal.Signals(signum).name)
            print(one_line(message), file=sys.stderr, flush=True)
        finally:
            os._exit(128 + signum)

    with _handling(handle):
        yield
