"""The decoding grammar, checked offline with llguidance (the engine behind OpenAI's custom-tool
grammars and vLLM's `guidance` back end) over a byte-level vocabulary."""

from __future__ import annotations

from pathlib import Path

import pytest

from genhrl_dsl.llm.grammar import Vocabulary, llguidance_verdict, skill_grammar, spec_grammar
from genhrl_dsl.syntax.parser import parse_text
from tests.test_llm_pipeline import BLOCK, BROKEN_OUTPUTS

ROOT = Path(__file__).resolve().parents[1]
CANONICAL = sorted((ROOT / "specs").glob("*.genhrl")) + sorted((ROOT / "examples").glob("*.genhrl"))
GOLDEN = sorted((ROOT / "tests" / "golden").glob("*.genhrl"))
BEYOND_THE_GRAMMAR = ("GH005", "GH008")
"""Syntax codes the parser reports after parsing (version, number range): no grammar can see them."""
WALL = Vocabulary(skills=("walk_to_wall",), objects=("wall",), members=("pelvis", "torso_link", "left_foot"))


@pytest.fixture(scope="module")
def grammar() -> str:
    return spec_grammar()


@pytest.mark.parametrize("path", CANONICAL, ids=lambda p: p.name)
def test_every_canonical_spec_is_accepted(grammar, path):
    assert llguidance_verdict(grammar, path.read_text()) is None


@pytest.mark.parametrize("path", GOLDEN, ids=lambda p: p.name)
def test_llguidance_agrees_with_the_parser_on_every_golden_fixture(grammar, path):
    """Fixtures with syntax errors are rejected; those that parse are accepted (but unknown builtins)."""
    text = path.read_text()
    parses = parse_text(text, path.name).ok or path.name.startswith(BEYOND_THE_GRAMMAR)
    verdict = llguidance_verdict(grammar, text)
    if path.name.startswith("GH101_unknown_function"):
        assert parses and verdict is not None  # calls are limited to the builtin names
    else:
        assert (verdict is None) == parses, verdict


def test_the_skill_grammar_accepts_the_good_block_and_rejects_the_recorded_broken_outputs():
    grammar = skill_grammar("walk_to_wall", 0, WALL)
    assert llguidance_verdict(grammar, BLOCK) is None
    verdicts = {name: llguidance_verdict(grammar, text) for name, text in BROKEN_OUTPUTS.items()}
    assert verdicts["syntax"] is not None
    assert verdicts["unknown_body"] is not None and verdicts["misspelt_body"] is not None
    assert verdicts["unit_mismatch"] is None  # well-formed: units are the checker's business


@pytest.mark.parametrize("wrong", [
    BLOCK.replace("skill walk_to_wall level 0", "skill walk_to_door level 0"),
    BLOCK.replace("skill walk_to_wall level 0", "skill walk_to_wall level 1"),
    BLOCK.replace("observe [wall];", "observe [door];"),
    BLOCK.replace("sum_sq(g1.action)", "sum_of_squares(g1.action)"),
    BLOCK.replace("timeout 10 s;", "timeout 10s;"),
    BLOCK.replace("skill walk_to_wall", "skillwalk_to_wall"),
])
def test_the_skill_grammar_rejects_invented_names_and_fused_words(wrong):
    assert llguidance_verdict(skill_grammar("walk_to_wall", 0, WALL), wrong) is not None


def test_known_skill_names_are_literal_alternatives_in_children_and_init():
    grammar = skill_grammar("parent", 1, Vocabulary(skills=("parent", "a", "b")))
    good = "skill parent level 1 {\n  children [a, b];\n  init after a;\n}"
    assert llguidance_verdict(grammar, good) is None
    assert llguidance_verdict(grammar, good.replace("[a, b]", "[a, c]")) is not None
    assert llguidance_verdict(grammar, good.replace("after a", "after z")) is not None
