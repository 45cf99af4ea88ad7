"""Diagnostics for people at a terminal, in the rustc/ruff layout.

Each problem shows the source it is about with the exact columns underlined, so the reader needn't
count characters. Tabs and wide characters are expanded the same way in the source row and in the
underline row, or the carets would drift away from the text they mean.
"""

from __future__ import annotations

import json
import unicodedata
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from genhrl_dsl.diagnostics import Diagnostic, Edit, Fix, Severity, SourceFile, Span, max_severity

TAB_WIDTH = 4

_RESET = "\x1b[0m"
_BOLD = "\x1b[1m"
_BLUE = "\x1b[1;34m"
_RED = "\x1b[31m"
_GREEN = "\x1b[32m"
_SEVERITY_STYLE = {
    Severity.ERROR: "\x1b[1;31m",
    Severity.WARNING: "\x1b[1;33m",
    Severity.NOTE: "\x1b[1;36m",
}


def summary_counts(diagnostics: Iterable[Diagnostic]) -> dict[str, int]:
    """How many errors, warnings and notes; every format's summary is built from this."""
    counts = {"errors": 0, "warnings": 0, "notes": 0}
    for diagnostic in diagnostics:
        counts[f"{diagnostic.severity.value}s"] += 1
    return counts


def summary_line(diagnostics: Iterable[Diagnostic]) -> str:
    """`2 errors, 1 warning`, leaving out kinds that did not occur."""
    counts = summary_counts(diagnostics)
    parts = [f"{n} {kind if n != 1 else kind[:-1]}" for kind, n in counts.items() if n]
    return ", ".join(parts) if parts else "no problems found"


@dataclass(frozen=True)
class _Paint:
    """Wraps text in ANSI codes only when color is on, so plain output stays byte-clean."""

    color: bool

    def __call__(self, text: str, style: str) -> str:
        return f"{style}{text}{_RESET}" if self.color and style and text else text


@dataclass(frozen=True)
class _Mark:
    """One underline under one source row: a range of character indexes, None meaning to the end."""

    line: int
    start: int
    end: int | None
    char: str
    message: str
    style: str


def _display(line: str) -> tuple[str, list[int]]:
    """The row as a terminal shows it, and the display column at which each character starts."""
    shown: list[str] = []
    columns: list[int] = []
    width = 0
    for ch in line:
        columns.append(width)
        if ch == "\t":
            step = TAB_WIDTH - width % TAB_WIDTH
            shown.append(" " * step)
        else:
            wide = unicodedata.east_asian_width(ch) in ("W", "F")
            step = 0 if unicodedata.combining(ch) else 2 if wide else 1
            shown.append(ch)
        width += step
    columns.append(width)
    return "".join(shown), columns


def _column(columns: list[int], index: int) -> int:
    """Display column of a character index; past the end of the row, one column per index."""
    last = len(columns) - 1
    return columns[index] if index <= last else columns[last] + index - last


def last_line(span: Span) -> int:
    """The last line a span really covers: one ending at column 1 stops at the line break before."""
    if span.end_column == 1 and span.end_line > span.line:
        return span.end_line - 1
    return span.end_line


def _mark(span: Span, char: str, message: str, style: str) -> _Mark:
    last = last_line(span)
    if last > span.line:
        message = f"{message} (continues to line {last})".lstrip()
    end = span.end_column - 1 if span.end_line == span.line else None
    return _Mark(span.line, span.column - 1, end, char, message, style)


def _location(span: Span) -> str:
    return f"{span.file}:{span.line}:{span.column}"


class _Writer:
    """Renders one diagnostic; holds the gutter width so every row of it lines up."""

    def __init__(self, sources: Mapping[str, SourceFile], paint: _Paint, pad: int) -> None:
        self.sources = sources
        self.paint = paint
        self.pad = pad

    def gutter(self, number: int | None = None, sep: str = "|") -> str:
        label = "" if number is None else str(number)
        return self.paint(f"{label:>{self.pad}} {sep}", _BLUE)

    def note(self, kind: str, text: str) -> str:
        return f"{' ' * (self.pad + 1)}{self.paint('=', _BLUE)} {self.paint(kind, _BOLD)}: {text}"

    def row(self, number: int, text: str, sep: str = "|", style: str = "") -> str:
        shown = _display(text)[0].rstrip()
        return self.gutter(number, sep) + (f" {self.paint(shown, style)}" if shown else "")

    def snippet(self, source: SourceFile, marks: list[_Mark]) -> list[str]:
        """Source rows with their underlines; one skipped row is printed, longer gaps are `...`."""
        out: list[str] = []
        previous: int | None = None
        for number in sorted({mark.line for mark in marks}):
            if previous is not None and number - previous == 2:
                out.append(self.row(previous + 1, source.line_text(previous + 1)))
            elif previous is not None and number - previous > 2:
                out.append(self.paint("...", _BLUE))
            out.append(self.row(number, source.line_text(number)))
            columns = _display(source.line_text(number).rstrip("\r"))[1]
            here = [mark for mark in marks if mark.line == number]
            for mark in sorted(here, key=lambda m: (m.char != "^", m.start)):
                start = _column(columns, mark.start)
                stop = columns[-1] if mark.end is None else _column(columns, mark.end)
                underline = mark.char * max(1, stop - start)
                text = f"{underline} {mark.message}".rstrip()
                out.append(f"{self.gutter()} {' ' * start}{self.paint(text, mark.style)}")
            previous = number
        return out

    def diff(self, source: SourceFile, edits: list[Edit]) -> list[str]:
        """The lines an edit group touches, before (`-`) and after (`+`) applying it."""
        first = edits[0].span
        start = first.start - (first.column - 1)
        stop = source.text.find("\n", max(edit.span.end for edit in edits))
        stop = len(source.text) if stop < 0 else stop
        new = source.text[start:stop]
        for edit in sorted(edits, key=lambda e: e.span.start, reverse=True):
            new = new[: edit.span.start - start] + edit.replacement + new[edit.span.end - start :]
        last = max(edit.span.end_line for edit in edits)
        out = [self.row(n, source.line_text(n), "-", _RED) for n in range(first.line, last + 1)]
        lines = enumerate(new.split("\n"), start=first.line)
        return out + [self.row(number, text, "+", _GREEN) for number, text in lines]


def _edit_groups(edits: Iterable[Edit]) -> list[list[Edit]]:
    """Edits of one file that share a line print as one diff; others each get their own."""
    groups: list[list[Edit]] = []
    for edit in sorted(edits, key=lambda e: (e.span.file, e.span.start)):
        group = groups[-1] if groups else None
        if (
            group
            and group[0].span.file == edit.span.file
            and edit.span.line <= max(e.span.end_line for e in group)
        ):
            group.append(edit)
        else:
            groups.append([edit])
    return groups


def _gutter_width(diagnostic: Diagnostic) -> int:
    numbers = [1]
    spans = [label.span for label in diagnostic.labels]
    if diagnostic.span is not None:
        spans.append(diagnostic.span)
    numbers.extend(span.end_line for span in spans)
    if diagnostic.fix is not None:
        numbers.extend(e.span.line + e.replacement.count("\n") for e in diagnostic.fix.edits)
        numbers.extend(e.span.end_line for e in diagnostic.fix.edits)
    return len(str(max(numbers)))


def _locations(
    diagnostic: Diagnostic, primary: Span, out: _Writer, style: str
) -> tuple[list[str], list[str], bool]:
    """Rows for the primary span's file, then one `:::` block per other file that labels point
    into; labels in files without source come back as notes. The flag: was any source shown."""
    rows: list[str] = []
    notes: list[str] = []
    shown = False
    files = [primary.file]
    files += sorted({label.span.file for label in diagnostic.labels} - {primary.file})
    for file in files:
        labels = [label for label in diagnostic.labels if label.span.file == file]
        if file == primary.file:
            anchor, arrow = primary, "-->"
        else:
            anchor, arrow = min((label.span for label in labels), key=lambda s: s.start), ":::"
        rows.append(f"{' ' * out.pad}{out.paint(arrow, _BLUE)} {_location(anchor)}")
        source = out.sources.get(file)
        if source is None:
            notes += [out.note("note", f"{lb.message} ({_location(lb.span)})") for lb in labels]
            continue
        marks = [_mark(label.span, "-", label.message, _BLUE) for label in labels]
        if file == primary.file:
            marks.insert(0, _mark(primary, "^", "", style))
        rows.append(out.gutter())
        rows.extend(out.snippet(source, marks))
        shown = True
    return rows, notes, shown


def _fix_notes(fix: Fix, file: str | None, out: _Writer) -> list[str]:
    """The fix's header, then a diff per edit group, or the bare edits where no source is known."""
    notes = [out.note(f"fix ({fix.applicability.value})", fix.message)]
    for group in _edit_groups(fix.edits):
        source = out.sources.get(group[0].span.file)
        if source is None:
            notes += [
                f"{' ' * (out.pad + 3)}replace {_location(e.span)}-{e.span.end_line}:"
                f"{e.span.end_column} with {json.dumps(e.replacement, ensure_ascii=False)}"
                for e in group
            ]
            continue
        if file is not None and group[0].span.file != file:
            notes.append(f"{' ' * out.pad}{out.paint(':::', _BLUE)} {group[0].span.file}")
        notes.append(out.gutter())
        notes.extend(out.diff(source, group))
    return notes


def _render_one(diagnostic: Diagnostic, sources: Mapping[str, SourceFile], paint: _Paint) -> str:
    style = _SEVERITY_STYLE[diagnostic.severity]
    header = paint(f"{diagnostic.severity.value}[{diagnostic.code}]", style)
    lines = [header + paint(f": {diagnostic.message}", _BOLD)]
    out = _Writer(sources, paint, _gutter_width(diagnostic))
    notes: list[str] = []
    shown = False
    if diagnostic.span is not None:
        rows, notes, shown = _locations(diagnostic, diagnostic.span, out, style)
        lines += rows
    if diagnostic.help is not None:
        notes.append(out.note("help", diagnostic.help))
    if diagnostic.fix is not None:
        notes += _fix_notes(diagnostic.fix, diagnostic.file, out)
    if notes and shown:
        lines.append(out.gutter())
    return "\n".join(lines + notes)


def render_text(
    diagnostics: list[Diagnostic], sources: Mapping[str, SourceFile], *, color: bool = False
) -> str:
    """All diagnostics in source order, a blank line apart, then a one-line summary."""
    paint = _Paint(color)
    blocks = [_render_one(d, sources, paint) for d in sorted(diagnostics, key=Diagnostic.sort_key)]
    worst = max_severity(diagnostics)
    blocks.append(paint(summary_line(diagnostics), _SEVERITY_STYLE[worst] if worst else _BOLD))
    return "\n\n".join(blocks) + "\n"
