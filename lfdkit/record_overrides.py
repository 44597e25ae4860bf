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
"""

from __future__ import annotations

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


def main(argv: list[str]) -> int:
    """``lfdkit record``: ``argv``'s ``KEY=VALUE`` words as flags, then the recorder."""
    from lfdkit.robots.record import main as record

    return record(to_flags(argv))
