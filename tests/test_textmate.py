"""The TextMate grammar of the VS Code extension, tokenised by a real TextMate engine:
`textmate-grammar-python`, a Python port of vscode-textmate over Oniguruma (the regex engine VS
Code itself uses), so what passes here is what an editor highlights.

The grammar is checked against the language's own tables: every keyword of the lark grammar,
every unit and every builtin must get a scope of its own.
"""

from __future__ import annotations

import importlib
import json
import logging
import os
import re

import pytest

from genhrl_dsl.check.builtins import BUILTINS
from genhrl_dsl.syntax.grammar import terminal_literals
from genhrl_dsl.syntax.tokens import UNITS
from tests.conftest import REPO

EXTENSION = REPO / "editors" / "vscode"
GRAMMAR = EXTENSION / "syntaxes" / "genhrl.tmLanguage.json"
STANDARD = REPO / "specs" / "obstacle_course.genhrl"
PLAIN = {"source.genhrl", "variable.other.genhrl"}
"""Scopes that mean "nothing in particular": what a keyword must never get."""


@pytest.fixture(scope="module")
def tokenise(tmp_path_factory):
    """text -> [(line, column, token text, innermost scope)], by the TextMate engine.

    The engine creates a `.textmate_cache` folder in the working directory when imported, so it
    is imported from a scratch folder."""
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("textmate"))
    try:
        base = importlib.import_module("textmate_grammar.parsers.base")
    finally:
        os.chdir(here)
    logging.getLogger("textmate_grammar").setLevel(logging.ERROR)
    parser = base.LanguageParser(json.loads(GRAMMAR.read_text(encoding="utf-8")))

    def run(text: str) -> list[tuple[int, int, str, str]]:
        element = parser.parse_string(text if text.endswith("\n") else text + "\n")
        return [(line, column, token, scopes[-1]) for (line, column), token, scopes in element.flatten()]

    return run


def scope_of(tokens, word: str, line: int | None = None, nth: int = 0) -> str:
    found = [scope for at_line, _, token, scope in tokens if token == word and (line is None or at_line == line)]
    assert len(found) > nth, f"{word!r} is not a token of its own: {tokens}"
    return found[nth]


def test_grammar_and_manifest_fit_together():
    grammar = json.loads(GRAMMAR.read_text(encoding="utf-8"))
    manifest = json.loads((EXTENSION / "package.json").read_text(encoding="utf-8"))
    language = manifest["contributes"]["languages"][0]
    contributed = manifest["contributes"]["grammars"][0]
    assert language["id"] == contributed["language"] == "genhrl" and language["extensions"] == [".genhrl"]
    assert contributed["scopeName"] == grammar["scopeName"] == "source.genhrl"
    assert (EXTENSION / contributed["path"]).resolve() == GRAMMAR.resolve()
    configuration = json.loads((EXTENSION / language["configuration"]).read_text(encoding="utf-8"))
    assert configuration["comments"]["lineComment"] == "//"
    assert (EXTENSION / manifest["main"]).is_file()
    assert manifest["contributes"]["configuration"]["properties"]["genhrl.server.command"]["default"] == ["genhrlc", "lsp"]


def test_every_pattern_compiles_in_oniguruma_and_every_include_resolves():
    import onigurumacffi

    grammar = json.loads(GRAMMAR.read_text(encoding="utf-8"))
    patterns, includes = [], []

    def collect(node):
        if isinstance(node, dict):
            patterns.extend(node[key] for key in ("match", "begin", "end") if key in node)
            if "include" in node:
                includes.append(node["include"])
            for value in node.values():
                collect(value)
        elif isinstance(node, list):
            for value in node:
                collect(value)

    collect(grammar)
    assert len(patterns) > 30
    for pattern in patterns:
        onigurumacffi.compile(pattern)
    assert includes and all(include[1:] in grammar["repository"] for include in includes)


def test_the_standard_course_is_tokenised_with_the_expected_scopes(tokenise):
    text = STANDARD.read_text(encoding="utf-8")
    lines = text.split("\n")
    tokens = tokenise(text)
    assert {line for line, *_ in tokens} == {i for i, line in enumerate(lines) if line}
    comment = next(i for i, line in enumerate(lines) if line.startswith("//"))
    assert scope_of(tokens, "//", comment) == "punctuation.definition.comment.genhrl"
    sphere = next(i for i, line in enumerate(lines) if "object large_sphere" in line)
    assert [scope_of(tokens, word, sphere) for word in ("object", "large_sphere", "sphere", "radius", "1.0", "m", "mass", "kg", "free", ";")] == [
        "storage.type.object.genhrl", "entity.name.type.object.genhrl", "storage.type.shape.genhrl",
        "support.type.property-name.genhrl", "constant.numeric.genhrl", "keyword.other.unit.genhrl",
        "support.type.property-name.genhrl", "keyword.other.unit.genhrl", "storage.modifier.genhrl",
        "punctuation.terminator.statement.genhrl",
    ]
    main = next(i for i, line in enumerate(lines) if "main progress" in line)
    assert [scope_of(tokens, word, main) for word in ("main", "progress", "=", "dist_xy", "block", "scale", "clip")] == [
        "keyword.other.term-kind.genhrl", "entity.name.variable.term.genhrl", "keyword.operator.assignment.genhrl",
        "support.function.builtin.genhrl", "variable.other.genhrl", "keyword.other.modifier.genhrl",
        "keyword.other.modifier.genhrl",
    ]
    skill = next(i for i, line in enumerate(lines) if line.startswith("skill jump_over_low_wall"))
    assert scope_of(tokens, "jump_over_low_wall", skill) == "entity.name.function.skill.genhrl"
    assert scope_of(tokens, "level", skill) == "keyword.control.genhrl"
    member = next(i for i, line in enumerate(lines) if "g1.pelvis.pos.z >" in line)
    assert scope_of(tokens, "pelvis", member) == "variable.other.member.genhrl"
    assert scope_of(tokens, ".", member) == "punctuation.accessor.genhrl"
    assert scope_of(tokens, ">", member) == "keyword.operator.comparison.genhrl"


def test_a_vector_unit_and_a_string(tokenise):
    tokens = tokenise('import "lib/skills.genhrl";\nlet p = [1, 2, 3] cm + [0, 0, 1_000.5e-3] m/s^2;')
    assert scope_of(tokens, "import") == "keyword.other.genhrl"
    assert scope_of(tokens, "lib/skills.genhrl") == "string.quoted.double.genhrl"
    assert scope_of(tokens, "cm") == scope_of(tokens, "m/s^2") == "keyword.other.unit.genhrl"
    assert scope_of(tokens, "1_000.5e-3") == "constant.numeric.genhrl"
    assert scope_of(tokens, "p") == "entity.name.variable.let.genhrl"


def test_every_keyword_unit_and_builtin_of_the_language_is_highlighted(tokenise):
    literals = {literal for literal in terminal_literals().values() if literal and re.fullmatch(r"[A-Za-z_]+", literal)}
    keywords = sorted(literals - set(UNITS))
    assert {"skill", "reward", "auto_shape", "successes", "capsule"} <= set(keywords)
    for keyword in keywords:
        scope = tokenise(f"{keyword} x")[0][3]
        assert scope not in PLAIN, f"keyword {keyword!r} is not highlighted"
    for unit in UNITS:
        assert scope_of(tokenise(f"1 {unit}"), unit) == "keyword.other.unit.genhrl", unit
    for name in BUILTINS:
        assert scope_of(tokenise(f"{name}(x)"), name) == "support.function.builtin.genhrl", name
