"""specs/LANGUAGE.md against the sources it describes, so the reference cannot drift.

Every literal of the grammar, every unit, builtin, attribute, default and limit must appear in
the reference exactly as the code has it, and every ```genhrl block must parse (a complete spec
as it stands, a fragment inside the smallest wrapper that makes it a spec). The complete specs
of the reference and the worked examples it points to (specs/, examples/) must lint clean.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from conftest import requires_g1
from genhrl_dsl.check import check_path, check_text, expressions, program
from genhrl_dsl.check.builtins import BUILTINS
from genhrl_dsl.check.units import UNITS, describe
from genhrl_dsl.syntax import limits
from genhrl_dsl.syntax.grammar import grammar_text
from genhrl_dsl.syntax.parser import parse_text
from genhrl_dsl.syntax.tokens import UNITS as GRAMMAR_UNITS

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "specs" / "LANGUAGE.md"
COURSES = ("obstacle_course.genhrl", "alternate_course.genhrl")
WORKED_EXAMPLES = [ROOT / "specs" / name for name in COURSES] + sorted((ROOT / "examples").glob("*.genhrl"))
HEADER = "genhrl 0.1;\n"

FENCE = re.compile(r"^```([^\n]*)\n(.*?)^```\s*$", re.S | re.M)
# In the grammar: a comment, a string literal or a regex terminal, whichever starts first.
GRAMMAR_TOKEN = re.compile(r'//[^\n]*|"((?:[^"\\]|\\.)*)"|/(?:[^/\\\n]|\\.)+/')

FRAGMENT_WRAPPERS = (
    "{header}{fragment}\n",
    "{header}robot r : unitree_g1 {{\n{fragment}\n}}\n",
    "{header}scene s {{\n{fragment}\n}}\n",
    "{header}skill wrapper level 0 {{\n{fragment}\n}}\n",
    "{header}skill wrapper level 0 {{ reward {{\n{fragment}\n}} }}\n",
    "{header}train {{\n{fragment}\n}}\n",
    "{header}skill wrapper level 0 {{ let e = {fragment}; }}\n",
)

ATTRIBUTE_TABLES = {
    "Robot attributes": expressions.ROBOT_ATTRIBUTES,
    "Body attributes": expressions.PART_ATTRIBUTES,
    "Site attributes": expressions.SITE_ATTRIBUTES,
    "Joint attributes": expressions.JOINT_ATTRIBUTES,
    "Object attributes": expressions.OBJECT_ATTRIBUTES,
    "Vector attributes": expressions.COMPONENTS,
}


@pytest.fixture(scope="module")
def reference() -> str:
    return REFERENCE.read_text(encoding="utf-8")


def prose(text: str) -> str:
    """The reference without its fenced code blocks."""
    return FENCE.sub("", text)


def inline_code(text: str) -> set[str]:
    return set(re.findall(r"`([^`\n]+)`", prose(text)))


def grammar_literals() -> list[str]:
    literals: list[str] = []
    for match in GRAMMAR_TOKEN.finditer(grammar_text()):
        literal = match.group(1)
        if literal is not None and literal not in literals:
            literals.append(literal)
    return literals


def section(text: str, heading: str) -> str:
    """The body under a `#...# heading` line, up to the next heading."""
    match = re.search(rf"^#+ {re.escape(heading)}\n(.*?)(?=^#|\Z)", text, re.S | re.M)
    assert match, f"LANGUAGE.md has no section {heading!r}"
    return match.group(1)


def table_rows(body: str) -> list[list[str]]:
    """The cells of the data rows of the first markdown table in `body`."""
    rows = [line for line in body.splitlines() if line.startswith("|")]
    return [[cell.strip() for cell in row.strip("|").split("|")] for row in rows[2:]]


def codes_in(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


def number_in(cell: str) -> float:
    numbers = re.findall(r"\d[\d,]*(?:\.\d+)?", cell)
    assert numbers, f"no number in {cell!r}"
    return float(numbers[-1].replace(",", ""))


def genhrl_blocks(text: str) -> list[str]:
    return [body for info, body in FENCE.findall(text) if info.strip() == "genhrl"]


# ---------------------------------------------------------------- grammar literals


def test_the_grammar_has_literals_to_check() -> None:
    literals = grammar_literals()
    assert {"genhrl", "auto_shape", "m/s^2", "<=", ";"} <= set(literals)
    assert not any(literal.startswith("[^") for literal in literals), "a regex leaked into the literals"


def test_every_grammar_literal_is_documented_as_code(reference: str) -> None:
    documented = inline_code(reference)
    missing = [literal for literal in grammar_literals() if literal not in documented]
    assert not missing, f"grammar literals not written as `code` in LANGUAGE.md: {missing}"


# ---------------------------------------------------------------- units


def test_grammar_units_and_unit_table_agree() -> None:
    assert set(GRAMMAR_UNITS) == set(UNITS)


def test_units_table_matches_the_unit_table_of_the_checker(reference: str) -> None:
    rows = table_rows(section(reference, "9.6 Units"))
    documented = {codes_in(row[0])[0]: row for row in rows}
    assert set(documented) == set(UNITS)
    for unit, (dimension, factor) in UNITS.items():
        _, _, si_unit, factor_cell = documented[unit]
        assert si_unit == describe(dimension), unit
        assert math.isclose(number_in(factor_cell), factor, rel_tol=1e-9), unit


# ---------------------------------------------------------------- builtins


def test_builtins_table_matches_the_builtins(reference: str) -> None:
    rows = table_rows(section(reference, "9.5 Builtins"))
    documented = {codes_in(row[0])[0]: row[1] for row in rows}
    assert set(documented) == {b.signature for b in BUILTINS.values()}
    for builtin in BUILTINS.values():
        assert documented[builtin.signature] == builtin.doc, builtin.name


# ---------------------------------------------------------------- attributes


@pytest.mark.parametrize("heading", list(ATTRIBUTE_TABLES))
def test_attribute_tables_list_exactly_the_checker_attributes(reference: str, heading: str) -> None:
    rows = table_rows(section(reference, heading))
    documented = [name.lstrip(".") for row in rows for name in codes_in(row[0])]
    assert sorted(documented) == sorted(ATTRIBUTE_TABLES[heading])


# ---------------------------------------------------------------- defaults and limits


def test_defaults_table_matches_the_program_builder(reference: str) -> None:
    rows = table_rows(section(reference, "10. Defaults"))
    documented = {codes_in(row[0])[0]: number_in(row[1]) for row in rows}
    actual = {name: getattr(program, name) for name in dir(program) if name.startswith("DEFAULT_")}
    assert documented.keys() == actual.keys()
    for name, value in actual.items():
        assert math.isclose(documented[name], value), name


def test_limits_table_matches_the_input_limits(reference: str) -> None:
    rows = table_rows(section(reference, "11. Limits"))
    documented = {codes_in(row[0])[0]: number_in(row[1]) for row in rows}
    actual = {name: getattr(limits, name) for name in dir(limits) if name.startswith("MAX_")}
    assert documented == actual


# ---------------------------------------------------------------- code blocks


def test_the_reference_has_complete_specs_and_fragments(reference: str) -> None:
    blocks = genhrl_blocks(reference)
    complete = [b for b in blocks if b.startswith(HEADER)]
    assert complete and len(complete) < len(blocks)


def test_every_genhrl_block_parses(reference: str) -> None:
    failures = []
    for block in genhrl_blocks(reference):
        if block.startswith(HEADER):
            candidates = [block]
        else:
            candidates = [w.format(header=HEADER, fragment=block.rstrip()) for w in FRAGMENT_WRAPPERS]
        if not any(parse_text(text, "LANGUAGE.md").ok for text in candidates):
            problems = parse_text(candidates[0], "LANGUAGE.md").diagnostics
            failures.append(f"{block.splitlines()[0]!r}: {[d.message for d in problems]}")
    assert not failures, "\n".join(failures)


def test_a_fragment_that_is_not_genhrl_fails_every_wrapper() -> None:
    candidates = [w.format(header=HEADER, fragment="skill skill;") for w in FRAGMENT_WRAPPERS]
    assert not any(parse_text(text).ok for text in candidates)


def described(diagnostics) -> list[str]:
    return [f"{d.code} {d.span.line if d.span else '-'}: {d.message}" for d in diagnostics]


@requires_g1
def test_complete_specs_in_the_reference_lint_clean(reference: str) -> None:
    """They are what people and language models imitate: no error, no warning, canonical layout."""
    for block in genhrl_blocks(reference):
        if block.startswith(HEADER):
            result = check_text(block, "LANGUAGE.md", lint=True)
            assert result.ok and not result.diagnostics, described(result.diagnostics)


@requires_g1
@pytest.mark.parametrize("path", WORKED_EXAMPLES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_worked_examples_lint_clean(path: Path) -> None:
    result = check_path(path, lint=True)
    assert result.ok and not result.diagnostics, described(result.diagnostics)


def test_the_reference_links_every_worked_example(reference: str) -> None:
    linked = set(re.findall(r"\(([\w./]+\.genhrl)\)", reference))
    assert set(COURSES) <= linked
    assert (REFERENCE.parent.parent / "examples" / "README.md").is_file()
