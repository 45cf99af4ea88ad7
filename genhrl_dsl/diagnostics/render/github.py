"""GitHub Actions workflow commands, which show diagnostics as annotations on a pull request.

One `::error file=...::message` line per diagnostic; the runner parses these lines out of the job
log, so messages and property values are escaped by the runner's own rules or a stray `,`, `:` or
newline would cut them short.
"""

from __future__ import annotations

from collections.abc import Mapping

from genhrl_dsl.diagnostics import Diagnostic, Severity, SourceFile
from genhrl_dsl.diagnostics.render.json_format import code_name
from genhrl_dsl.diagnostics.render.text import last_line

_COMMAND = {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.NOTE: "notice"}


def escape_data(text: str) -> str:
    """Escape a command's message (what follows the final `::`)."""
    return text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def escape_property(text: str) -> str:
    """Escape a property value, where `:` and `,` would also end the value."""
    return escape_data(text).replace(":", "%3A").replace(",", "%2C")


def annotation(diagnostic: Diagnostic) -> str:
    """One workflow command. Columns go only on single-line spans: GitHub rejects them otherwise.

    A span ending at column 1 ends at the line break before, so it does not reach that line.
    """
    properties: list[tuple[str, str]] = []
    span = diagnostic.span
    if span is not None:
        one_line = span.end_line == span.line
        properties.append(("file", span.file.replace("\\", "/")))
        properties.append(("line", str(span.line)))
        if one_line:
            properties.append(("col", str(span.column)))
        properties.append(("endLine", str(last_line(span))))
        if one_line:
            properties.append(("endColumn", str(span.end_column)))
    name = code_name(diagnostic.code)
    properties.append(("title", f"{diagnostic.code} {name}" if name else diagnostic.code))
    message = diagnostic.message
    if diagnostic.help is not None:
        message = f"{message}\nhelp: {diagnostic.help}"
    listed = ",".join(f"{key}={escape_property(value)}" for key, value in properties)
    return f"::{_COMMAND[diagnostic.severity]} {listed}::{escape_data(message)}"


def render_github(diagnostics: list[Diagnostic], sources: Mapping[str, SourceFile]) -> str:
    """One annotation line per diagnostic in source order (`sources` is taken for a uniform API)."""
    return "".join(f"{annotation(d)}\n" for d in sorted(diagnostics, key=Diagnostic.sort_key))
