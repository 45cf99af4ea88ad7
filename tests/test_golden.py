"""The golden corpus: one or more invalid specs per diagnostic code, with expectations inline.

A line ending in `//~ GH201` expects a GH201 diagnostic whose primary span starts on that line;
`//~ GH201@14` also pins the starting column. `//~^ GH201` points at the line above (for lines
that cannot hold a comment). Each file must produce exactly its expected (code, line) set with
`genhrlc lint` semantics, and the corpus must cover every registered code that can be reached
from a spec file.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from genhrl_dsl.check import check_path
from genhrl_dsl.check.catalogue import load_all
from genhrl_dsl.diagnostics import all_codes

GOLDEN = Path(__file__).parent / "golden"
BACK_END = {"compile": "realising a checked spec: tests/test_compile_scene.py", "test": "renderer tests"}

FORMAT_CODE = "GH704"
"""Layout is checked only in the fixture for it: the others are about their own code."""
MARKER = re.compile(r"//~(\^*)\s+((?:GH\d{3}(?:@\d+)?\s*)+)")

# Codes that a spec file cannot produce; each is tested where it can be.
NOT_FROM_A_FILE = {
    "GH006": "input limits: tests/test_bad_input.py",
    "GH007": "encoding: tests/test_bad_input.py",
    "GH010": "unreadable sources: tests/test_bad_input.py",
}


def expectations(text: str) -> set[tuple[str, int, int | None]]:
    expected = set()
    for number, line in enumerate(text.splitlines(), start=1):
        match = MARKER.search(line)
        if not match:
            continue
        target = number - len(match.group(1))
        for item in match.group(2).split():
            code, _, column = item.partition("@")
            expected.add((code, target, int(column) if column else None))
    return expected


def fixtures() -> list[Path]:
    return sorted(GOLDEN.glob("*.genhrl"))


@pytest.mark.parametrize("path", fixtures(), ids=lambda p: p.stem)
def test_golden_fixture(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    expected = expectations(text)
    assert expected, f"{path.name} has no //~ expectation"
    result = check_path(path, lint=True)
    expected_codes = {code for code, _, _ in expected}
    reported = [d for d in result.diagnostics if d.code != FORMAT_CODE or FORMAT_CODE in expected_codes]
    found = {(d.code, d.span.line if d.span else 0, d.span.column if d.span else 0) for d in reported}
    found_lines = {(code, line) for code, line, _ in found}
    expected_lines = {(code, line) for code, line, _ in expected}
    assert found_lines == expected_lines, "\n".join(
        f"{d.code} {d.span.line if d.span else '-'}:{d.span.column if d.span else '-'} {d.message}"
        for d in reported
    )
    for code, line, column in expected:
        if column is not None:
            assert (code, line, column) in found, f"{code} on line {line} does not start at column {column}"


def test_every_code_has_a_golden_fixture() -> None:
    load_all()
    covered = set()
    for path in fixtures():
        covered |= {code for code, _, _ in expectations(path.read_text(encoding="utf-8"))}
    missing = [
        info.code for info in all_codes()
        if info.code not in covered and info.code not in NOT_FROM_A_FILE and info.category not in BACK_END
    ]
    assert not missing, f"codes without a golden fixture: {missing}"
