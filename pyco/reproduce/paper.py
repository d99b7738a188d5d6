"""The paper's numbers: ``paper.toml`` beside this module is their one home."""

from __future__ import annotations

import functools
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

PAPER_FILE = Path(__file__).with_name("paper.toml")


@functools.lru_cache(maxsize=1)
def _data() -> dict:
    with open(PAPER_FILE, "rb") as f:
        return tomllib.load(f)


def paper(path: str):
    """The paper's value at ``path`` (``"edge_landing.fit"``, ``"robot.indoor_hover"``)."""
    node = _data()
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(f"{PAPER_FILE.name} has no {path!r}")
        node = node[part]
    return node
