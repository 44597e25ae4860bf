"""``lfdkit record KEY=VALUE ...``: the recorder's options written like every other lfdkit
command's (``lfdkit record task=lift n_demos=10 out=recordings/lift.hdf5``).

Each ``KEY=VALUE`` becomes the flag the recorders (:mod:`lfdkit.robots.record`,
:mod:`lfdkit.manipulation.record`) read, so both keep one parser:

* ``out=PATH`` -> the positional output (a folder of ``.npz`` files, or the ``.hdf5`` file);
* ``n_demos=10`` -> ``--n-demos 10`` (``_`` in a key is ``-`` in the flag);
* ``labels=[A,G]`` -> ``--labels A G``; ``origin=[0,0,0.9]`` -> ``--origin 0 0 0.9``;
* ``overwrite=true`` -> ``--overwrite`` (``false``: left out);
* ``robot.max_speed=0.1`` -> ``--set max_speed=0.1`` (a parameter of the recording robot).

The flags themselves (``--task lift --n-demos 10``) still work, and may be mixed with keys.
What the command prints (its help, its usage and its errors) spells the options as keys, the
README's form (:func:`spell_keys`).
"""

from __future__ import annotations

import argparse
import functools
import re
import typing

from lfdkit.errors import ConfigError

#: Values that switch a flag on or off.
SWITCH = {"true": True, "false": False}


def _is_override(word: str, previous: str | None) -> bool:
    """Whether ``word`` is a ``KEY=VALUE`` (not a flag, a flag's value, or ``--set``'s)."""
    if word.startswith("-") or "=" not in word or previous == "--set":
        return False
    return not word.partition("=")[0].startswith(("[", "'", '"'))


def _values(value: str) -> list[str]:
    """``[a,b]`` -> ``["a", "b"]``; anything else -> ``[value]``."""
    text = value.strip()
    if text.startswith("[") and text.endswith("]"):
        return [item.strip().strip("'\"") for item in text[1:-1].split(",") if item.strip()]
    return [value]


def to_flags(argv: list[str]) -> list[str]:
    """``argv`` with every ``KEY=VALUE`` written as the recorders' flags (module doc)."""
    flags: list[str] = []
    previous: str | None = None
    for word in argv:
        if not _is_override(word, previous):
            flags.append(word)
            previous = word
            continue
        key, _, value = word.partition("=")
        previous = word
        if not key:
            raise ConfigError(f"record: '{word}' has no key; give KEY=VALUE (lfdkit record --help)")
        if key == "out":
            flags.append(value)
        elif key.startswith("robot."):
            flags += ["--set", f"{key.removeprefix('robot.')}={value}"]
        elif value.lower() in SWITCH:
            if SWITCH[value.lower()]:
                flags.append(f"--{key.replace('_', '-')}")
        else:
            flags += [f"--{key.replace('_', '-')}", *_values(value)]
    return flags


#: A flag and what follows it: a value (a metavar such as ``N_DEMOS``, ``X Y Z``, or a given
#: value such as ``lift.hdf5``), not another flag.
_FLAG = re.compile(
    r"(?<![\w-])--(?!help\b)([a-z][a-z0-9-]*)"
    r"(?:[ =](?![-=])("
    r"(?:[A-Z][A-Z_=]*(?: (?=[A-Z]))?)+(?: \[[A-Z_]+ \.\.\.\])?"  # metavars: N_DEMOS, X Y Z
    r"|[^\s,;()]*[\d.='\"/|{][^\s,;()]*|lift|stack|door"  # a value: 5, lift.hdf5, 'a=b'
    r"))?"
)


@functools.cache
def _switches() -> frozenset[str]:
    """The flags of both recorders that take no value (``--overwrite``)."""
    from lfdkit.manipulation.record import _parser as manipulation
    from lfdkit.robots.record import _parser as handwriting

    return frozenset(
        option
        for parser in (handwriting(), manipulation())
        for action in parser._actions
        if action.nargs == 0
        for option in action.option_strings
    )


def spell_keys(text: str, switches: typing.AbstractSet[str] | None = None) -> str:
    """``text`` with the recorders' flags written as keys: ``--n-demos N_DEMOS`` ->
    ``n_demos=N_DEMOS``, ``--origin X Y Z`` -> ``origin=[X,Y,Z]``, ``--set max_speed=0.1`` ->
    ``robot.max_speed=0.1``, ``--overwrite`` -> ``overwrite=true``; ``--help`` is kept."""
    switches = _switches() if switches is None else switches

    def key(match: re.Match[str]) -> str:
        flag, value = match.group(1), match.group(2)
        name = flag.replace("-", "_")
        if f"--{flag}" in switches:
            return f"{name}=true" + (f" {value}" if value else "")
        if name == "set":
            return f"robot.{value}" if value and "=" in value else "robot.KEY=VALUE"
        if value is None:  # "--seed = -1 should be", "--labels is a handwriting option"
            return name
        if " [" in value:  # LABELS [LABELS ...]
            return f"{name}=[{value.split(' [')[0]},...]"
        if " " in value:  # X Y Z
            return f"{name}=[{','.join(value.split())}]"
        return f"{name}={value}"

    return _FLAG.sub(key, text)


class KeyParser(argparse.ArgumentParser):
    """The recorders' argument parser: its help and usage spell the options as keys
    (:func:`spell_keys`), and a bad argument is a one-line :class:`ConfigError`."""

    def format_usage(self) -> str:
        return spell_keys(super().format_usage())

    def format_help(self) -> str:
        return spell_keys(super().format_help())

    def error(self, message: str) -> typing.NoReturn:
        raise ConfigError(f"record: {message} (lfdkit record --help)")


def main(argv: list[str]) -> int:
    """``lfdkit record``: ``argv``'s ``KEY=VALUE`` words as flags, then the recorder; its
    errors spell the options as keys."""
    from lfdkit.robots.record import main as record

    try:
        return record(to_flags(argv))
    except ConfigError as err:
        raise ConfigError(spell_keys(str(err))) from err
