"""Close-match hints for names a user typed (a leaf module: every other lfdkit module may
import it, it imports none of them)."""

from __future__ import annotations

import collections.abc as cabc
import difflib


def closest(name: str, options: cabc.Iterable[str]) -> str | None:
    """The option most like ``name`` (case-insensitive), or ``None`` if none is close."""
    lowered = {option.lower(): option for option in options}
    match = difflib.get_close_matches(name.lower(), list(lowered), n=1)
    return lowered[match[0]] if match else None


def did_you_mean(name: str, options: cabc.Iterable[str], prefix: str = "") -> str:
    """`` Did you mean '<prefix><closest option>'?``, or ``""`` when no option is close."""
    close = closest(name, options)
    return f" Did you mean '{prefix}{close}'?" if close else ""
