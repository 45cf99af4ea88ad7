"""The Diagnostic value type, after ruff's: code, severity, message, labelled spans, help, fix."""

from __future__ import annotations

from enum import Enum
from typing import Iterable

from pydantic import BaseModel, ConfigDict


class Severity(str, Enum):
    ERROR = "error"
    WARNING = "warning"
    NOTE = "note"

    @property
    def rank(self) -> int:
        return {"error": 2, "warning": 1, "note": 0}[self.value]


class Span(BaseModel):
    """A half-open character range of one source file; lines and columns are 1-based."""

    model_config = ConfigDict(frozen=True)

    file: str
    start: int
    end: int
    line: int
    column: int
    end_line: int
    end_column: int

    def covers(self, other: Span) -> bool:
        return self.file == other.file and self.start <= other.start and other.end <= self.end

    def join(self, other: Span) -> Span:
        """The smallest span covering both (same file)."""
        first, last = (self, other) if self.start <= other.start else (other, self)
        end = last if last.end >= first.end else first
        return Span(
            file=self.file,
            start=first.start,
            end=end.end,
            line=first.line,
            column=first.column,
            end_line=end.end_line,
            end_column=end.end_column,
        )


class Label(BaseModel):
    """A secondary span with a short message ("defined here", "this is in seconds")."""

    model_config = ConfigDict(frozen=True)

    span: Span
    message: str


class Applicability(str, Enum):
    """How safe a fix is to apply without review, ordered as ruff orders them."""

    DISPLAY_ONLY = "display-only"
    UNSAFE = "unsafe"
    SAFE = "safe"

    @property
    def rank(self) -> int:
        return {"display-only": 0, "unsafe": 1, "safe": 2}[self.value]


class Edit(BaseModel):
    model_config = ConfigDict(frozen=True)

    span: Span
    replacement: str


class Fix(BaseModel):
    model_config = ConfigDict(frozen=True)

    message: str
    edits: tuple[Edit, ...]
    applicability: Applicability = Applicability.SAFE


class Diagnostic(BaseModel):
    model_config = ConfigDict(frozen=True)

    code: str
    severity: Severity
    message: str
    span: Span | None = None
    labels: tuple[Label, ...] = ()
    help: str | None = None
    fix: Fix | None = None

    @property
    def file(self) -> str | None:
        return self.span.file if self.span is not None else None

    def sort_key(self) -> tuple:
        if self.span is None:
            return ("", -1, -1, self.code)
        return (self.span.file, self.span.start, self.span.end, self.code)


def max_severity(diagnostics: Iterable[Diagnostic]) -> Severity | None:
    worst: Severity | None = None
    for diagnostic in diagnostics:
        if worst is None or diagnostic.severity.rank > worst.rank:
            worst = diagnostic.severity
    return worst
