"""Diagnostics as data: every stage reports problems as `Diagnostic` values, never by raising.

Renderers (text, JSON, SARIF, GitHub annotations) live in `genhrl_dsl.diagnostics.render` and only
read these values.
"""

from genhrl_dsl.diagnostics.codes import CodeInfo, all_codes, define_code, lookup_code
from genhrl_dsl.diagnostics.model import (
    Applicability,
    Diagnostic,
    Edit,
    Fix,
    Label,
    Severity,
    Span,
    max_severity,
)
from genhrl_dsl.diagnostics.source import SourceFile

__all__ = [
    "Applicability",
    "CodeInfo",
    "Diagnostic",
    "Edit",
    "Fix",
    "Label",
    "Severity",
    "SourceFile",
    "Span",
    "all_codes",
    "define_code",
    "lookup_code",
    "max_severity",
]
