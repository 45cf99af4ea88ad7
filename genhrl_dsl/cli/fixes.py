"""`genhrlc lint --fix`: apply the safe fixes of a set of diagnostics to the files on disk."""

from __future__ import annotations

from pathlib import Path

from genhrl_dsl.atomic import write_atomic
from genhrl_dsl.diagnostics import Diagnostic, SourceFile
from genhrl_dsl.diagnostics.fixes import apply_edits, safe_edits


def apply_safe_fixes(diagnostics: list[Diagnostic], sources: dict[str, SourceFile]) -> list[str]:
    """Rewrite each file that has safe fixes; returns the names of the files changed."""
    changed = []
    for file, edits in safe_edits(diagnostics).items():
        source = sources.get(file)
        if source is None:
            continue
        fixed = apply_edits(source.text, edits)
        if fixed != source.text:
            write_atomic(Path(file), fixed)
            changed.append(file)
    return changed
