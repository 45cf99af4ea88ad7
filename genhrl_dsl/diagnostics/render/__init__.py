"""Renderers: the same `Diagnostic` values as terminal text, JSON, SARIF or GitHub annotations.

Renderers only read diagnostics and sources, so every stage reports problems once and each
consumer (a person, a repair loop, code scanning, a pull request) picks its format by name.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from genhrl_dsl.diagnostics import CodeInfo, Diagnostic, SourceFile
from genhrl_dsl.diagnostics.render.github import render_github
from genhrl_dsl.diagnostics.render.json_format import render_json
from genhrl_dsl.diagnostics.render.sarif import render_sarif
from genhrl_dsl.diagnostics.render.text import render_text, summary_counts, summary_line

FORMATS = ("text", "json", "sarif", "github")

__all__ = [
    "FORMATS",
    "render",
    "render_github",
    "render_json",
    "render_sarif",
    "render_text",
    "summary_counts",
    "summary_line",
]


def render(
    format: str,
    diagnostics: list[Diagnostic],
    sources: Mapping[str, SourceFile],
    *,
    color: bool = False,
    tool_version: str = "0.1.0",
    rules: Sequence[CodeInfo] = (),
) -> str:
    """Render in the named format; `color` is for text only, `tool_version`/`rules` for SARIF."""
    if format == "text":
        return render_text(diagnostics, sources, color=color)
    if format == "json":
        return render_json(diagnostics, sources)
    if format == "sarif":
        return render_sarif(diagnostics, sources, tool_version=tool_version, rules=rules)
    if format == "github":
        return render_github(diagnostics, sources)
    raise ValueError(f"unknown diagnostic format {format!r}; expected one of {', '.join(FORMATS)}")
