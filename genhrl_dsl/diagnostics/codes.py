"""The registry of diagnostic codes.

Each stage defines its codes next to the code that emits them (`define_code` at import time), with
the documentation `genhrlc explain CODE` prints: what it does, why it matters, an example, and
what to write instead. `genhrl_dsl.check.catalogue.load_all()` imports every stage so the table
is complete.
"""

from __future__ import annotations

from dataclasses import dataclass

from genhrl_dsl.diagnostics.model import Diagnostic, Fix, Label, Severity, Span

_REGISTRY: dict[str, "CodeInfo"] = {}


@dataclass(frozen=True)
class CodeInfo:
    code: str
    name: str
    severity: Severity
    summary: str
    doc: str
    category: str
    lint_only: bool = False

    def at(
        self,
        span: Span | None,
        message: str,
        *,
        labels: tuple[Label, ...] = (),
        help: str | None = None,
        fix: Fix | None = None,
        severity: Severity | None = None,
    ) -> Diagnostic:
        """A diagnostic of this code at `span` (severity defaults to the code's)."""
        return Diagnostic(
            code=self.code,
            severity=severity or self.severity,
            message=message,
            span=span,
            labels=labels,
            help=help,
            fix=fix,
        )


def define_code(
    code: str,
    name: str,
    severity: Severity,
    summary: str,
    doc: str,
    *,
    category: str,
    lint_only: bool = False,
) -> CodeInfo:
    """Register a code once; the same definition imported twice is fine, a clash is a bug."""
    info = CodeInfo(code, name, severity, summary, doc.strip("\n"), category, lint_only)
    existing = _REGISTRY.get(code)
    if existing is not None and existing != info:
        raise ValueError(f"diagnostic code {code} defined twice differently")
    _REGISTRY[code] = info
    return info


def lookup_code(code_or_name: str) -> CodeInfo | None:
    key = code_or_name.strip()
    found = _REGISTRY.get(key.upper())
    if found is not None:
        return found
    for info in _REGISTRY.values():
        if info.name == key:
            return info
    return None


def all_codes() -> list[CodeInfo]:
    return sorted(_REGISTRY.values(), key=lambda info: info.code)
