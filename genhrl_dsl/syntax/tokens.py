"""Facts about the grammar's tokens: the unit table and readable names for 'expected' lists."""

from __future__ import annotations

import functools
import re
from typing import Iterable

from genhrl_dsl.syntax.grammar import grammar_text, terminal_literals


@functools.cache
def _units() -> tuple[str, ...]:
    """The unit words of the grammar's `unit` rule, in grammar order (the grammar is the source)."""
    match = re.search(r"^!unit:(.*?)(?=^\S)", grammar_text(), flags=re.S | re.M)
    if match is None:
        raise RuntimeError("the grammar has no `unit` rule")
    return tuple(re.findall(r'"([^"]+)"', match.group(1)))


UNITS: tuple[str, ...] = _units()

_FRIENDLY = {
    "NAME": "a name",
    "NUMBER": "a number",
    "STRING": 'a string "..."',
    "COMPARE_OP": "a comparison (< <= > >= == !=)",
    "ADD_OP": "'+' or '-'",
    "MUL_OP": "'*' or '/'",
    "POW_OP": "'^'",
    "$END": "end of file",
}


def describe_expected(terminals: Iterable[str]) -> list[str]:
    """Terminal names -> sorted readable alternatives; all units collapse into one entry."""
    literals = terminal_literals()
    units = set(UNITS)
    described: set[str] = set()
    for name in terminals:
        if name in ("WS", "COMMENT"):
            continue
        if name in _FRIENDLY:
            described.add(_FRIENDLY[name])
            continue
        literal = literals.get(name)
        if literal is None:
            continue
        if literal in units:
            described.add("a unit")
        else:
            described.add(f"'{literal}'")
    return sorted(described, key=lambda text: (not text.startswith("'"), text))
