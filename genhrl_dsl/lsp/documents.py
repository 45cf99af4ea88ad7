"""The open documents: their text as the client last sent it, and where each spec lives.

The store is ours rather than pygls's workspace because pygls splits lines with
`str.splitlines`, which also breaks at form feeds, `\\x1c`-`\\x1e`, `\\x85` and U+2028; the LSP
breaks lines only at `\\n`, `\\r\\n` and `\\r`, so incremental edits near such a character would land
in the wrong place. Documents are immutable values: an edit makes a new one, so a check running
on the worker thread always sees one consistent text and version.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Sequence

from lsprotocol import types
from pygls.uris import to_fs_path

from genhrl_dsl.lsp.positions import UTF16, LineIndex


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
