"""Diagnostics as one stable JSON document, for a language-model repair loop and other programs.

A model repairing a spec needs the same facts a person gets from the text format (where, what,
the offending line, how to fix it) without parsing terminal layout. Keys are sorted and
diagnostics ordered by position, so the same input always gives the same bytes: diffs stay small
and cached prompts stay valid.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from genhrl_dsl.diagnostics import Diagnostic, Fix, SourceFile, Span, lookup_code
from genhrl_dsl.diagnostics.render.text import summary_counts

JSON_VERSION = 1


def span_json(span: Span) -> dict[str, int]:
    """A span without its file (the enclosing object names the file)."""
    return {
        "start": span.start,
        "end": span.end,
        "line": span.line,
        "column": span.column,
        "end_line": span.end_line,
        "end_column": span.end_column,
    }


def code_name(code: str) -> str | None:
    """The registered name of exactly this code (`lookup_code` also matches names)."""
    info = lookup_code(code)
    return info.name if info is not None and info.code == code else None


def _fix_json(fix: Fix) -> dict[str, Any]:
    return {
        "message": fix.message,
        "applicability": fix.applicability.value,
        "edits": [
            {"file": edit.span.file, "span": span_json(edit.span), "replacement": edit.replacement}
            for edit in sorted(fix.edits, key=lambda e: (e.span.file, e.span.start, e.span.end))
        ],
    }


def diagnostic_json(diagnostic: Diagnostic, sources: Mapping[str, SourceFile]) -> dict[str, Any]:
    """One diagnostic as plain data; `source_line` is the primary span's first line, if known."""
    span = diagnostic.span
    source = sources.get(span.file) if span is not None else None
    return {
        "code": diagnostic.code,
        "name": code_name(diagnostic.code),
        "severity": diagnostic.severity.value,
        "message": diagnostic.message,
        "file": diagnostic.file,
        "span": span_json(span) if span is not None else None,
        "source_line": (
            source.line_text(span.line).rstrip("\r")
            if span is not None and source is not None
            else None
        ),
        "labels": [
            {"file": label.span.file, "message": label.message, "span": span_json(label.span)}
            for label in diagnostic.labels
        ],
        "help": diagnostic.help,
        "fix": _fix_json(diagnostic.fix) if diagnostic.fix is not None else None,
    }


def render_json(diagnostics: list[Diagnostic], sources: Mapping[str, SourceFile]) -> str:
    """`{"version": 1, "diagnostics": [...], "summary": {...}}`, indented, keys sorted."""
    document = {
        "version": JSON_VERSION,
        "diagnostics": [
            diagnostic_json(d, sources) for d in sorted(diagnostics, key=Diagnostic.sort_key)
        ],
        "summary": summary_counts(diagnostics),
    }
    return json.dumps(document, indent=2, sort_keys=True, ensure_ascii=False) + "\n"
