"""Bounds of a scenario's TOML text, checked on the text before it is parsed.

``tomllib`` takes time quadratic in the parts of a dotted key (``a.a.a... = 1``, ``[a.a...]``),
and a deeply nested result makes ``copy.deepcopy`` recurse past Python's limit.  One linear
pass over the text (strings and comments skipped) finds the longest dotted key -- bare, quoted
or in a table header -- and counts the keys, before ``tomllib.loads`` sees the text.
"""

from __future__ import annotations

import re

from ..errors import ScenarioError

#: a key of more dotted parts than this (``a.b.c``: 3) is refused; the schema's deepest key has 3
MAX_KEY_PARTS = 8
#: keys and table headers in one file; a scenario has a few dozen
MAX_KEYS = 10_000

_TOKEN = re.compile(
    r"""
    (?P<space>[ \t]+)
  | (?P<newline>\r?\n)
  | (?P<comment>\#[^\n]*)
  | (?P<mlbasic>\"\"\"(?:[^"\\]|\\.|"(?!""))*\"\"\"\"{0,2})
  | (?P<mlliteral>'''(?:[^']|'(?!''))*'''{0,2})
  | (?P<basic>"(?:[^"\\\n]|\\.)*")
  | (?P<literal>'[^'\n]*')
  | (?P<word>[A-Za-z0-9_+:-]+)
  | (?P<dot>\.)
  | (?P<other>.)
    """,
    re.VERBOSE | re.DOTALL,
)
_PART = ("word", "basic", "literal")


def check_toml_text(text: str, where: str) -> None:
    """Raise a one-line :class:`~pyco.errors.ScenarioError` if ``text`` has a key of more than
    :data:`MAX_KEY_PARTS` dotted parts or more than :data:`MAX_KEYS` keys; linear in the text."""
    line, parts, after_dot, keys, pos, first = 1, 0, False, 0, 0, True
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:  # (every character matches "other": unreachable)
            break
        kind, pos = m.lastgroup, m.end()
        if kind == "space":
            continue
        starts_line, first = first, kind == "newline"
        if kind in _PART:
            parts = parts + 1 if after_dot else 1
            after_dot = False
            if parts > MAX_KEY_PARTS:
                raise ScenarioError(
                    f"{where}: line {line}: a key of more than {MAX_KEY_PARTS} dotted parts, "
                    f"expected at most {MAX_KEY_PARTS} (such as controller.gain)"
                )
            continue
        after_dot = kind == "dot" and parts > 0
        if not after_dot:
            parts = 0
        if kind == "other" and (m.group() == "=" or m.group() == "[" and starts_line):
            keys += 1
            if keys > MAX_KEYS:
                raise ScenarioError(f"{where}: more than {MAX_KEYS} keys and tables, expected a scenario of a few")
        line += text.count("\n", m.start(), pos)
