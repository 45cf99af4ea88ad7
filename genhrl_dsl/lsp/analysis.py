"""Checking one document in two stages, the way `genhrlc check` does, but reporting early.

Stage one parses and resolves (names, types, units: `check_text(..., passes=False)`); its
errors are final, since the analysis passes run only on a program without errors. Stage two runs
the registered analysis passes on the resolved program, pass by pass, giving up as soon as the
document has moved on. Splitting the work this way brings a typo's diagnostic back in the time of
a parse and a resolution instead of a whole check. Diagnostics are exactly those of
`genhrlc check` (lint-only codes excluded): an editor and CI never disagree.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Iterable

from genhrl_dsl.check import CheckResult, check_text
from genhrl_dsl.diagnostics import Diagnostic, lookup_code
from genhrl_dsl.robots import RobotTables
from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax.parser import ParseResult, parse_bytes


@dataclass(frozen=True)
class Analysis:
    """What the checker found in one version of one document."""

    uri: str
    version: int
    text: str
    parsed: ParseResult
    result: CheckResult | None
    """None when the text could not be decoded (invalid UTF-8): only `parsed` says why."""
    diagnostics: tuple[Diagnostic, ...]
    complete: bool
    """True once nothing more will be found: the passes ran, or errors keep them from running."""
    from_passes: int = 0
    """How many of the diagnostics the analysis passes reported."""

    @property
    def module(self) -> ast.Module | None:
        return self.parsed.module

    @property
    def tables(self) -> RobotTables | None:
        context = self.result.context if self.result is not None else None
        return context.tables if context is not None else None


def document_bytes(text: str) -> bytes | None:
    """The bytes a document stands for when it is not valid UTF-8 text, else None.

    Bytes that are not UTF-8 reach us as the surrogates U+DC80-U+DCFF (the server's input is
    read with `surrogateescape`), a lone surrogate sent by the client as itself; both are given
    back as bytes, so the parser reports the very byte and offset that is wrong.
    """
    try:
        text.encode("utf-8")
        return None
    except UnicodeEncodeError:
        pass
    try:
        return text.encode("utf-8", errors="surrogateescape")
    except UnicodeEncodeError:
        return b"".join(
            bytes([ord(char) - 0xDC00]) if 0xDC80 <= ord(char) <= 0xDCFF else char.encode("utf-8", errors="surrogatepass")
            for char in text
        )


def visible(diagnostics: Iterable[Diagnostic]) -> tuple[Diagnostic, ...]:
    """What `genhrlc check` shows: everything but the codes only `genhrlc lint` reports."""
    return tuple(d for d in diagnostics if not ((info := lookup_code(d.code)) and info.lint_only))


def resolve(uri: str, version: int, text: str, name: str, spec_dir: Path) -> Analysis:
    """Stage one: parse and resolve."""
    data = document_bytes(text)
    if data is not None:
        parsed = parse_bytes(name, data)
        return Analysis(uri, version, text, parsed, None, visible(parsed.diagnostics), complete=True)
    result = check_text(text, name, spec_dir=spec_dir, passes=False)
    parsed = result.loaded.parses[0]
    return Analysis(uri, version, text, parsed, result, visible(result.diagnostics), complete=result.program is None)


def run_passes(analysis: Analysis, is_current: Callable[[], bool]) -> Analysis | None:
    """Stage two: the analysis passes; None when the document changed before they finished."""
    result = analysis.result
    if analysis.complete or result is None or result.program is None:
        return analysis
    from genhrl_dsl.check.passes import all_passes

    found: list[Diagnostic] = []
    for run in all_passes():
        if not is_current():
            return None
        if getattr(run, "wants_sources", False):
            found.extend(run(result.program, result.context, result.loaded))
        else:
            found.extend(run(result.program, result.context))
    shown = visible(found)
    merged = sorted(dict.fromkeys(analysis.diagnostics + shown), key=Diagnostic.sort_key)
    return replace(analysis, diagnostics=tuple(merged), complete=True, from_passes=len(shown))
