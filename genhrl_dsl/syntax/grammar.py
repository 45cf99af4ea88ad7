"""Loading the one grammar file, `grammar/genhrl.lark`, into LALR parsers.

`genhrl_dsl/grammar` links to the top-level `grammar/` folder, so the same file is the package
data of an installed wheel and the file a checkout edits. lark caches the parse tables, so a fresh
`genhrlc` process does not rebuild them.

Two parsers share the grammar: `syntax_parser()` builds the syntax tree as it reduces (what
`parse` uses), `parser()` builds lark's own parse tree with positions (for tools that read the
parser's stack, such as completion).
"""

from __future__ import annotations

import functools
import os
import tempfile
from pathlib import Path

from lark import Lark

GRAMMAR_NAME = "genhrl.lark"
LANGUAGE_VERSION = "0.1"


def grammar_path() -> Path:
    """The grammar inside the installed package (a folder on disk: wheels install unzipped, so
    `importlib.resources`, whose import a check would pay for, is not needed)."""
    return Path(__file__).parent.parent / "grammar" / GRAMMAR_NAME


def grammar_text() -> str:
    return grammar_path().read_text(encoding="utf-8")


def _cache_file(name: str) -> str:
    root = os.environ.get("GENHRL_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "genhrl",
    )
    try:
        os.makedirs(root, exist_ok=True)
    except OSError:
        root = tempfile.gettempdir()
    return os.path.join(root, name)


def _lark(cache_name: str, **options) -> Lark:
    """lark's `cache=` keys the stored tables on the grammar text and the table-shaping options."""
    return Lark(
        grammar_text(),
        parser="lalr",
        lexer="contextual",
        strict=True,
        maybe_placeholders=False,
        cache=_cache_file(cache_name),
        **options,
    )


@functools.cache
def parser() -> Lark:
    """The parser that builds lark's parse tree, every node with its position."""
    return _lark("lark-genhrl.cache", propagate_positions=True)


@functools.cache
def syntax_parser() -> Lark:
    """The parser whose reductions build `ast` nodes (`build.SyntaxTreeBuilder`); it keeps every
    token, punctuation too, so a node's span can run from its first token to its last."""
    from genhrl_dsl.syntax.build import SyntaxTreeBuilder

    return _lark("lark-genhrl-syntax.cache", keep_all_tokens=True, transformer=SyntaxTreeBuilder())


@functools.cache
def terminal_literals() -> dict[str, str | None]:
    """Terminal name -> the literal text it matches, or None for a regex terminal."""
    return {
        t.name: (t.pattern.value if t.pattern.type == "str" else None) for t in syntax_parser().terminals
    }
