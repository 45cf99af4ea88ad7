"""The Diagnostic value type, after ruff's: code, severity, message, labelled spans, help, fix.

Also `ValueModel`, the base of the project's immutable data (spans, diagnostics, the syntax tree,
the IR, robot tables): a clean `genhrlc check` builds all of it with `trusted` and so never
builds a pydantic validator, whose first one costs ~25 ms (pydantic's plugin discovery and lazy
imports) besides each model's own.
"""

from __future__ import annotations

import functools
from enum import Enum
from typing import Any, Iterable

from pydantic import BaseModel, ConfigDict
from typing_extensions import Self

_set_slot = object.__setattr__


class ValueModel(BaseModel):
    """A frozen model whose validator is built on first validation, not when the class is made."""

    model_config = ConfigDict(frozen=True, defer_build=True)

    @classmethod
    def trusted(cls, **fields: Any) -> Self:
        """A model from values already of the declared types, without validating them again.

        For code that builds from typed parts (tokens the grammar matched, lowered operands, a
        cache this package wrote): the result is the one `cls(**fields)` would give, with the
        same field order, defaults and set fields, at a fraction of the cost.
        """
        defaults, factories = _defaults(cls)
        values = {name: fields.get(name, default) for name, default in defaults}
        for name, factory in factories:
            if name not in fields:
                values[name] = factory()
        model = cls.__new__(cls)
        _set_slot(model, "__dict__", values)
        _set_slot(model, "__pydantic_fields_set__", set(fields))
        _set_slot(model, "__pydantic_extra__", None)
        _set_slot(model, "__pydantic_private__", None)
        return model


@functools.cache
def _defaults(cls: type[ValueModel]) -> tuple[tuple[tuple[str, Any], ...], tuple[tuple[str, Any], ...]]:
    """A model class's fields in declaration order with their defaults, and its default factories."""
    fields = cls.model_fields
    defaults = tuple((name, info.default) for name, info in fields.items())
    factories = tuple((name, info.default_factory) for name, info in fields.items() if info.default_factory is not None)
    return defaults, factories


class Severity(str, Enum):
    ERROR = "error"
    WARNING = "warning"
    NOTE = "note"

    @property
    def rank(self) -> int:
        return {"error": 2, "warning": 1, "note": 0}[self.value]


class Span(ValueModel):
    """A half-open character range of one source file; lines and columns are 1-based."""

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
        return Span.trusted(
            file=self.file,
            start=first.start,
            end=end.end,
            line=first.line,
            column=first.column,
            end_line=end.end_line,
            end_column=end.end_column,
        )


class Label(ValueModel):
    """A secondary span with a short message ("defined here", "this is in seconds")."""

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


class Edit(ValueModel):
    span: Span
    replacement: str


class Fix(ValueModel):
    message: str
    edits: tuple[Edit, ...]
    applicability: Applicability = Applicability.SAFE


class Diagnostic(ValueModel):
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
