"""The open documents: their text as the client last sent it, and positions in LSP terms.

The store is ours rather than pygls's workspace because pygls splits lines with
`str.splitlines`, which also breaks at form feeds, `\\x1c`-`\\x1e`, `\\x85` and U+2028; the LSP
breaks lines only at `\\n`, `\\r\\n` and `\\r`, so incremental edits near such a character would land
in the wrong place. Documents are immutable values: an edit makes a new one, so a check running
on the worker thread always sees one consistent text and version.

Positions: our spans count code points (Python string indices) on lines split at `\\n`; the LSP
counts 0-based lines and characters in the code units the client and server agreed on at
initialisation (UTF-16 unless both chose UTF-8 or UTF-32). Everything here goes through
character offsets (`Span.start`/`Span.end`), never through a span's line and column, so a lone
`\\r` or a character outside the Basic Multilingual Plane (an emoji in a comment) cannot shift a
diagnostic. Lone surrogates (from invalid UTF-8) count as one UTF-16 unit and three UTF-8 bytes,
as clients count them.
"""

from __future__ import annotations

import bisect
import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Sequence

from lsprotocol import types
from pygls.uris import to_fs_path

from genhrl_dsl.diagnostics import Span

UTF8, UTF16, UTF32 = "utf-8", "utf-16", "utf-32"
_LINE_BREAK = re.compile(r"\r\n|\r|\n")


def units(text: str, encoding: str) -> int:
    """How many code units of `encoding` the LSP counts for `text`."""
    if encoding == UTF32 or text.isascii():
        return len(text)
    if encoding == UTF8:
        return len(text.encode("utf-8", errors="surrogatepass"))
    return len(text.encode("utf-16-le", errors="surrogatepass")) // 2


@dataclass(frozen=True)
class LineIndex:
    """The LSP's view of one text: where its lines start, and the code units of a position."""

    text: str
    encoding: str = UTF16
    line_starts: tuple[int, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        starts = [0]
        starts.extend(match.end() for match in _LINE_BREAK.finditer(self.text))
        object.__setattr__(self, "line_starts", tuple(starts))

    def line_end(self, line: int) -> int:
        """Offset just before the line break that ends 0-based `line` (or the end of the text)."""
        if line + 1 >= len(self.line_starts):
            return len(self.text)
        end = self.line_starts[line + 1]
        return end - 2 if self.text.startswith("\r\n", end - 2) else end - 1

    def position(self, offset: int) -> types.Position:
        offset = max(0, min(offset, len(self.text)))
        line = bisect.bisect_right(self.line_starts, offset) - 1
        start = self.line_starts[line]
        return types.Position(line=line, character=units(self.text[start:offset], self.encoding))

    def offset(self, position: types.Position) -> int:
        """The character offset of an LSP position; past a line's end means its end, past the last
        line the end of the text, and a position inside a character (half a surrogate pair, a
        byte of a UTF-8 sequence) means that character's start."""
        if position.line >= len(self.line_starts):
            return len(self.text)
        start, end = self.line_starts[position.line], self.line_end(position.line)
        wanted = position.character
        # A code point is at least one code unit, so the answer lies in [start, start + wanted].
        low, high = start, min(end, start + wanted)
        if units(self.text[start:high], self.encoding) <= wanted:
            return high
        while low < high:
            middle = (low + high + 1) // 2
            if units(self.text[start:middle], self.encoding) <= wanted:
                low = middle
            else:
                high = middle - 1
        return low

    def range(self, start: int, end: int) -> types.Range:
        return types.Range(start=self.position(start), end=self.position(end))

    def span_range(self, span: Span | None) -> types.Range:
        """The range of a span; a diagnostic about the whole file (no span) sits at its start."""
        if span is None:
            return self.range(0, 0)
        return self.range(span.start, span.end)

    def offsets(self, range_: types.Range) -> tuple[int, int]:
        start, end = self.offset(range_.start), self.offset(range_.end)
        return (start, end) if start <= end else (end, start)


@dataclass(frozen=True)
class Document:
    uri: str
    version: int
    text: str

    @property
    def path(self) -> Path | None:
        """The file behind a `file:` URI (which need not exist: a new, unsaved file)."""
        if not self.uri.startswith("file:"):
            return None
        path = to_fs_path(self.uri)
        return Path(path) if path else None

    @property
    def name(self) -> str:
        """How diagnostics and spans name this document."""
        path = self.path
        return str(path) if path is not None else self.uri

    def spec_dir(self, workspace_root: Path | None) -> Path:
        """The folder a spec's relative paths (an `mjcf` robot) resolve against."""
        path = self.path
        if path is not None:
            return path.parent
        return workspace_root or Path(os.getcwd())


def apply_changes(text: str, changes: Sequence[types.TextDocumentContentChangeEvent], encoding: str = UTF16) -> str:
    """The text after a didChange's edits, applied in order as the LSP prescribes."""
    for change in changes:
        if isinstance(change, types.TextDocumentContentChangePartial):
            start, end = LineIndex(text, encoding).offsets(change.range)
            text = text[:start] + change.text + text[end:]
        else:
            text = change.text
    return text


class DocumentStore:
    """Open documents by URI. Mutated only on the server's event-loop thread."""

    def __init__(self) -> None:
        self._documents: dict[str, Document] = {}

    def open(self, uri: str, version: int, text: str) -> Document:
        document = Document(uri, version, text)
        self._documents[uri] = document
        return document

    def change(self, uri: str, version: int, changes: Sequence[types.TextDocumentContentChangeEvent], encoding: str) -> Document | None:
        """Apply a didChange; a change to a document that was never opened is ignored."""
        document = self._documents.get(uri)
        if document is None:
            return None
        updated = replace(document, version=version, text=apply_changes(document.text, changes, encoding))
        self._documents[uri] = updated
        return updated

    def close(self, uri: str) -> None:
        self._documents.pop(uri, None)

    def get(self, uri: str) -> Document | None:
        return self._documents.get(uri)
