"""Loading the one grammar file, `grammar/genhrl.lark`, into an LALR parser.

`genhrl_dsl/grammar` links to the top-level `grammar/` folder, so the same file is the package
data of an installed wheel and the file a checkout edits. lark caches the parse tables, so a fresh
`genhrlc` process does not rebuild them.
"""

from __future__ import annotations

import functools
import os
import tempfile
from importlib import resources
from pathlib import Path

from lark import Lark

GRAMMAR_NAME = "genhrl.lark"
LANGUAGE_VERSION = "0.1"


def grammar_path() -> Path:
    return Path(str(resources.files("genhrl_dsl").joinpath("grammar", GRAMMAR_NAME)))


def grammar_text() -> str:
    return grammar_path().read_text(encoding="utf-8")


def _cache_file() -> str | bool:
    root = os.environ.get("GENHRL_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "genhrl",
    )
    try:
        os.makedirs(root, exist_ok=True)
    except OSError:
        root = tempfile.gettempdir()
    return os.path.join(root, "lark-genhrl.cache")


@functools.cache
def parser() -> Lark:
    """The shared parser. lark's `cache=` keys the stored tables on the grammar text and options."""
    return Lark(
        grammar_text(),
        parser="lalr",
        lexer="contextual",
        strict=True,
        propagate_positions=True,
        maybe_placeholders=False,
        cache=_cache_file(),
    )


@functools.cache
def terminal_literals() -> dict[str, str | None]:
    """Terminal name -> the literal text it matches, or None for a regex terminal."""
    return {
        t.name: (t.pattern.value if t.pattern.type == "str" else None) for t in parser().terminals
    }
