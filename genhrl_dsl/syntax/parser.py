"""Source text -> `ast.Module`, within the input limits, with error recovery.

`parse(source)` never raises for a user's mistake: it returns the tree it could build (or None)
with a list of diagnostics. Cheap scans refuse input beyond the limits first (too many tokens,
brackets nested too deep), so the parser and the recursive passes after it never see it; the
parser builds the syntax tree as it reduces (`build.py`) and recovers from syntax errors
(`recovery.py`).
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass

from lark.exceptions import UnexpectedInput

from genhrl_dsl.diagnostics import Diagnostic, SourceFile
from genhrl_dsl.syntax import codes, limits
from genhrl_dsl.syntax.ast import Comment, Module
from genhrl_dsl.syntax.build import building
from genhrl_dsl.syntax.grammar import LANGUAGE_VERSION, syntax_parser
from genhrl_dsl.syntax.recovery import Recovery


@dataclass(frozen=True)
class ParseResult:
    source: SourceFile
    module: Module | None
    comments: tuple[Comment, ...]
    diagnostics: tuple[Diagnostic, ...]

    @property
    def ok(self) -> bool:
        return self.module is not None and not self.diagnostics


def decode(name: str, data: bytes) -> tuple[SourceFile | None, list[Diagnostic]]:
    """Bytes -> SourceFile, refusing binary, oversized and non-UTF-8 input with a diagnostic."""
    empty = SourceFile(name, "")
    if len(data) > limits.MAX_SOURCE_BYTES:
        return None, [
            codes.LIMIT_EXCEEDED.at(
                empty.span(0, 0),
                f"file is larger than the limit of {limits.MAX_SOURCE_BYTES:,} bytes",
                help="split the spec with `import` or check that this is the right file",
            )
        ]
    if b"\x00" in data:
        offset = data.index(b"\x00")
        return None, [
            codes.INVALID_ENCODING.at(
                empty.span(0, 0),
                f"this looks like a binary file (NUL byte at offset {offset})",
                help=".genhrl specs are UTF-8 text",
            )
        ]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        prefix = data[: error.start].decode("utf-8", errors="replace")
        source = SourceFile(name, prefix)
        return None, [
            codes.INVALID_ENCODING.at(
                source.span(len(prefix), len(prefix)),
                f"invalid UTF-8 byte 0x{data[error.start]:02x} at offset {error.start}",
                help=".genhrl specs are UTF-8 text",
            )
        ]
    if text.startswith("\ufeff"):
        text = text[1:]
    return SourceFile(name, text), []


def parse_bytes(name: str, data: bytes) -> ParseResult:
    source, problems = decode(name, data)
    if source is None:
        return ParseResult(SourceFile(name, ""), None, (), tuple(problems))
    return parse(source)


def parse_text(text: str, name: str = "<input>") -> ParseResult:
    return parse(SourceFile(name, text))


def parse(source: SourceFile) -> ParseResult:
    problem = _nesting_problem(source) or _token_count_problem(source)
    if problem is not None:
        return ParseResult(source, None, (), (problem,))
    comments = scan_comments(source)
    recovery = Recovery(source)
    with building(source.name, limits.MAX_TREE_DEPTH) as build:
        try:
            module = syntax_parser().parse(source.text, on_error=recovery.on_error)
        except UnexpectedInput as error:
            recovery.record(error)
            module = None
    diagnostics = list(recovery.diagnostics)
    if module is None:
        return ParseResult(source, None, comments, tuple(diagnostics))
    if build.too_deep is not None:
        diagnostics.append(
            codes.LIMIT_EXCEEDED.at(
                build.too_deep,
                f"an expression is nested more than {limits.MAX_TREE_DEPTH} levels deep",
                help="split it with `let` bindings",
            )
        )
        return ParseResult(source, None, comments, tuple(diagnostics))
    diagnostics.extend(build.number_problems)
    if not diagnostics or module.header is not None:
        diagnostics.extend(_header_problems(module))
    return ParseResult(source, module, comments, tuple(diagnostics))


_COMMENT_OR_STRING = re.compile(r'"[^"\n]*"?|//[^\n]*')


def scan_comments(source: SourceFile) -> tuple[Comment, ...]:
    """The `//` comments of a file. Only strings can hide a `//`, and they cannot span lines."""
    return tuple(
        Comment.trusted(span=source.span(match.start(), match.end()), text=match.group())
        for match in _COMMENT_OR_STRING.finditer(source.text)
        if match.group().startswith("//")
    )


def _header_problems(module: Module) -> list[Diagnostic]:
    header = module.header
    if header is None:
        return []
    if header.version != LANGUAGE_VERSION:
        return [
            codes.UNSUPPORTED_VERSION.at(
                header.span,
                f"language version {header.version} is not supported by this genhrlc",
                help=f"this compiler reads `genhrl {LANGUAGE_VERSION};`",
            )
        ]
    return []


_BRACKET = re.compile(r'//[^\n]*|"[^"\n]*"?|[()\[\]{}]')
"""Brackets, and the comments and strings that hide them (a string ends at `"` or the line's end)."""


def _nesting_problem(source: SourceFile) -> Diagnostic | None:
    """Reject pathological bracket nesting before the parser or any recursive pass sees it."""
    depth = 0
    for match in _BRACKET.finditer(source.text):
        char = match.group()
        if char in "([{":
            depth += 1
            if depth > limits.MAX_NESTING:
                return codes.LIMIT_EXCEEDED.at(
                    source.span(match.start(), match.start() + 1),
                    f"brackets are nested more than {limits.MAX_NESTING} deep",
                    help="split the expression with `let` bindings",
                )
        elif char in ")]}":
            depth = max(0, depth - 1)
    return None


_TOKEN = re.compile(r'//[^\n]*|"[^"\n]*"?|[0-9][0-9_]*(?:\.[0-9][0-9_]*)?(?:[eE][+-]?[0-9]+)?|\w+|[<>=!]=|\S')
"""A comment, or one token as the counting sees it: a string, number, word, `<=`-like pair or symbol."""


def _token_count_problem(source: SourceFile) -> Diagnostic | None:
    """Refuse a file of more than `limits.MAX_TOKENS` tokens before parsing it: a few megabytes
    of short statements would otherwise take minutes to parse and check. A token is at least one
    character, so shorter files need no count."""
    if len(source.text) <= limits.MAX_TOKENS:
        return None
    tokens = (match for match in _TOKEN.finditer(source.text) if not match.group().startswith("//"))
    beyond = next(itertools.islice(tokens, limits.MAX_TOKENS, None), None)
    if beyond is None:
        return None
    return codes.LIMIT_EXCEEDED.at(
        source.span(beyond.start(), beyond.end()),
        f"the file has more than {limits.MAX_TOKENS:,} tokens",
        help="split the spec with `import`",
    )
