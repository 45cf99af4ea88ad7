"""GH704: a spec file whose text is not its canonical formatting (`genhrlc fmt`).

The lint reads the source files themselves (`run.wants_sources`), formats every file that parsed
cleanly, the main spec and its imports, and reports one diagnostic per file that differs, at the
first differing line, with a safe fix that replaces the file with its formatted text.
"""

from __future__ import annotations

from genhrl_dsl.check import ir
from genhrl_dsl.check.program import ProgramContext
from genhrl_dsl.check.sources import LoadedSources
from genhrl_dsl.diagnostics import Applicability, Diagnostic, Edit, Fix, Severity, SourceFile, Span, define_code
from genhrl_dsl.syntax.format import format_module

NON_CANONICAL_FORMAT = define_code(
    "GH704",
    "non-canonical-format",
    Severity.WARNING,
    "A spec file whose layout differs from what `genhrlc fmt` writes.",
    """
## What it does
Reports (`genhrlc lint` only) each spec file of the program (the spec and its imports) whose
text differs from what `genhrlc fmt` writes, at the first line that differs, with a safe fix
that replaces the file with its formatted text. Formatting keeps every comment and never
changes the syntax tree. Files with syntax errors are not formatted.

## Why is this bad
One layout for every spec keeps reviews and diffs about meaning, not whitespace, and gives
language models a single style to imitate and to be compared against.

## Example
```
genhrl 0.1;
robot g1 : unitree_g1 {ctrl_dt 0.02 s;}
```

## Use instead
```
genhrl 0.1;

robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
```
(`genhrlc fmt FILE` writes this.)
""",
    category="lint",
    lint_only=True,
)


def run(program: ir.Program, context: ProgramContext, loaded: LoadedSources) -> list[Diagnostic]:
    diagnostics = []
    for parsed in loaded.parses:
        if not parsed.ok:
            continue
        formatted = format_module(parsed.module, parsed.comments, parsed.source)
        if formatted != parsed.source.text:
            diagnostics.append(_non_canonical(parsed.source, formatted))
    return diagnostics


run.wants_sources = True


def _non_canonical(source: SourceFile, formatted: str) -> Diagnostic:
    span = _first_difference(source, formatted)
    whole_file = source.span(0, len(source.text))
    return NON_CANONICAL_FORMAT.at(
        span,
        "this file is not in canonical format",
        help=f"run `genhrlc fmt {source.name}`",
        fix=Fix(
            message="reformat the file",
            edits=(Edit(span=whole_file, replacement=formatted),),
            applicability=Applicability.SAFE,
        ),
    )


def _first_difference(source: SourceFile, formatted: str) -> Span:
    """The first line of `source` that its formatted text does not have in the same place."""
    original_lines = source.text.split("\n")
    formatted_lines = formatted.split("\n")
    index = next(
        (i for i, (a, b) in enumerate(zip(original_lines, formatted_lines)) if a != b),
        min(len(original_lines), len(formatted_lines)),
    )
    index = min(index, len(original_lines) - 1)
    start = sum(len(line) + 1 for line in original_lines[:index])
    return source.span(start, start + len(original_lines[index]))
