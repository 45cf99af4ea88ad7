"""Applying fixes to source text: only SAFE fixes, never two that overlap.

Shared by `genhrlc lint --fix`, the LLM repair loop and the language server's code actions, so
all three agree on what "the safe fixes of these diagnostics" means.
"""

from __future__ import annotations

from genhrl_dsl.diagnostics.model import Applicability, Diagnostic, Edit


def apply_edits(text: str, edits: list[Edit]) -> str:
    """Apply non-overlapping edits (given in any order) to one file's text."""
    for edit in sorted(edits, key=lambda e: (e.span.start, e.span.end), reverse=True):
        text = text[: edit.span.start] + edit.replacement + text[edit.span.end :]
    return text


def safe_edits(diagnostics: list[Diagnostic]) -> dict[str, list[Edit]]:
    """The edits of SAFE fixes per file, keeping a fix only if it overlaps no fix kept before it."""
    chosen: dict[str, list[Edit]] = {}
    for diagnostic in diagnostics:
        fix = diagnostic.fix
        if fix is None or fix.applicability is not Applicability.SAFE or not fix.edits:
            continue
        file = fix.edits[0].span.file
        if any(edit.span.file != file for edit in fix.edits):
            continue
        taken = chosen.setdefault(file, [])
        if any(_overlaps(new.span, old.span) for new in fix.edits for old in taken):
            continue
        taken.extend(fix.edits)
    return chosen


def _overlaps(a, b) -> bool:
    if a.start == a.end == b.start == b.end:
        return True
    return a.start < b.end and b.start < a.end
