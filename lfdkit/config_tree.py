"""``print_config=true``: the composed config as a tree before the run starts (as
lightning-hydra-template's ``extras.print_config``): one branch per top-level key, the config
groups first in the order the pipeline runs them, each branch's content as YAML. Drawn with
rich when it is installed, else as plain indented text."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import Any, TextIO

#: Top-level keys shown first, in the order the pipeline runs them.
FIRST = ("dataset", "preprocess", "representation", "learner", "generaliser", "robot", "logger")


def ordered(cfg: Mapping[str, Any]) -> list[str]:
    """The top-level keys of ``cfg``: :data:`FIRST`, then the rest as composed."""
    return [key for key in FIRST if key in cfg] + [key for key in cfg if key not in FIRST]


def _yaml(value: Any) -> str:
    import yaml

    return yaml.safe_dump(value, sort_keys=False, default_flow_style=False).rstrip()


def plain_tree(cfg: Any) -> str:
    """The tree as text: ``config`` then every key, its YAML indented under it."""
    from lfdkit.config import to_plain

    cfg = to_plain(cfg)
    lines = ["config"]
    for key in ordered(cfg):
        value = cfg[key]
        if isinstance(value, (dict, list)) and value:
            lines.append(f"  {key}")
            lines += [f"      {line}" for line in _yaml(value).splitlines()]
        else:
            lines.append(f"  {key}: {_yaml(value).removesuffix(chr(10) + '...')}")
    return "\n".join(lines)


def print_config(cfg: Any, stream: TextIO | None = None, use_rich: bool | None = None) -> None:
    """Print ``cfg`` (a DictConfig, resolved here, or a plain mapping) as a tree to
    ``stream`` (stdout); ``use_rich`` None: rich when it is installed."""
    from lfdkit.config import to_plain

    plain = to_plain(cfg)
    stream = sys.stdout if stream is None else stream
    if use_rich is None:
        import importlib.util

        use_rich = importlib.util.find_spec("rich") is not None
    if not use_rich:
        print(plain_tree(plain), file=stream, flush=True)
        return
    from rich.console import Console
    from rich.syntax import Syntax
    from rich.tree import Tree

    tree = Tree("config", guide_style="dim")
    for key in ordered(plain):
        branch = tree.add(key, style="bold")
        code = _yaml(plain[key]).removesuffix("\n...")
        text = Syntax(code, "yaml").highlight(code)
        text.rstrip()  # no padding to the terminal's width
        branch.add(text)
    Console(file=stream, soft_wrap=True).print(tree)
