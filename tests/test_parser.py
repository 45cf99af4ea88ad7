"""The parser: a conflict-free grammar, exact spans, contextual keywords, precedence, recovery.

Expressions are compared as s-expressions (`(- (- a b) c)`), which shows associativity at a
glance; recovery is checked code by code with exact positions, "expected" lists and fixes.
"""

from __future__ import annotations

import pytest
from lark import Lark
from lark.exceptions import GrammarError

from genhrl_dsl.diagnostics import Applicability, Diagnostic
from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax.grammar import grammar_text, parser
from genhrl_dsl.syntax.parser import ParseResult, parse_bytes, parse_text

HEADER = "genhrl 0.1;\n"


def parse_ok(text: str) -> ast.Module:
    result = parse_text(text, "spec.genhrl")
    assert result.diagnostics == (), [d.message for d in result.diagnostics]
    assert result.module is not None
    return result.module


def sexp(node) -> str:
    """An expression node as a compact s-expression (numbers keep their unit: `2m/s`)."""
    if isinstance(node, ast.NumberLit):
        return node.text + (node.unit or "")
    if isinstance(node, ast.NameRef):
        return node.name
    if isinstance(node, ast.BoolLit):
        return "true" if node.value else "false"
    if isinstance(node, ast.Member):
        return f"{sexp(node.base)}.{node.name.name}"
    if isinstance(node, ast.Unary):
        return f"({node.op} {sexp(node.operand)})"
    if isinstance(node, ast.Binary):
        return f"({node.op} {sexp(node.left)} {sexp(node.right)})"
    if isinstance(node, ast.Compare):
        parts = [sexp(node.operands[0])]
        for op, operand in zip(node.ops, node.operands[1:]):
            parts += [op, sexp(operand)]
        return "(cmp " + " ".join(parts) + ")"
    if isinstance(node, ast.Call):
        return f"({node.func.name} " + " ".join(sexp(a) for a in node.args) + ")"
    if isinstance(node, ast.VectorLit):
        return "[" + " ".join(sexp(e) for e in node.elements) + "]" + (node.unit or "")
    raise TypeError(type(node).__name__)


def let_value(expression: str) -> str:
    module = parse_ok(HEADER + f"skill s level 0 {{ let x = {expression}; }}\n")
    (skill,) = module.items
    (let,) = skill.body
    return sexp(let.value)


def diagnostics_of(text: str) -> tuple[Diagnostic, ...]:
    return parse_text(text, "spec.genhrl").diagnostics


def at(diagnostic: Diagnostic) -> tuple[str, int, int]:
    return diagnostic.code, diagnostic.span.line, diagnostic.span.column


# ---------------------------------------------------------------- the grammar


def test_grammar_builds_strict_without_cache() -> None:
    fresh = Lark(grammar_text(), parser="lalr", lexer="contextual", strict=True)
    assert fresh.options.strict and parser().options.strict
    assert parser().options.parser == "lalr"


def test_strict_mode_would_reject_an_ambiguous_rule() -> None:
    # The check above has teeth: an ambiguous operator rule is a shift/reduce conflict, which
    # plain LALR resolves silently and strict mode refuses.
    ambiguous = grammar_text() + '\nextra: extra "+" extra | NAME\n'
    Lark(ambiguous, parser="lalr", lexer="contextual", start=["start", "extra"])
    with pytest.raises(GrammarError):
        Lark(ambiguous, parser="lalr", lexer="contextual", strict=True, start=["start", "extra"])


# ---------------------------------------------------------------- spans


SPANNED = HEADER + (
    "scene course {\n"
    "  object wall : box { size [0.3, 5, 0.5] m; pos [3, 0, 0.25] m; static; }\n"
    "}\n"
    "skill walk level 0 {\n"
    "  success g1.pelvis.pos.x > wall.pos.x + 0.5 m for 1 s;\n"
    "  timeout 10 s;\n"
    "}\n"
)


def test_spans_of_declarations_are_exact() -> None:
    scene, skill = parse_ok(SPANNED).items
    wall = scene.objects[0]
    assert (wall.name.span.line, wall.name.span.column, wall.name.span.end_column) == (3, 10, 14)
    assert (wall.shape_span.line, wall.shape_span.column) == (3, 17)
    assert (skill.span.line, skill.span.column, skill.span.end_line, skill.span.end_column) == (5, 1, 8, 2)
    assert SPANNED[skill.name.span.start : skill.name.span.end] == "walk"


def test_spans_of_expressions_are_exact() -> None:
    _, skill = parse_ok(SPANNED).items
    success, timeout = skill.body
    compare = success.predicate
    left, right = compare.operands
    assert SPANNED[left.span.start : left.span.end] == "g1.pelvis.pos.x"
    assert (left.span.line, left.span.column) == (6, 11)
    assert (right.right.span.line, right.right.span.column, right.right.span.end_column) == (6, 42, 47)
    assert SPANNED[success.dwell.span.start : success.dwell.span.end] == "1 s"
    assert SPANNED[timeout.span.start : timeout.span.end] == "timeout 10 s;"


def test_equality_ignores_layout() -> None:
    compact = parse_ok(HEADER + "skill a level 0 { timeout 10 s; }")
    spread = parse_ok(HEADER + "\n// a comment\nskill   a\n level 0 {\n  timeout 10   s;\n}\n")
    assert compact == spread and compact.items[0].span != spread.items[0].span


# ---------------------------------------------------------------- contextual keywords and units


def test_keywords_are_names_where_a_name_is_expected() -> None:
    module = parse_ok(HEADER + (
        "scene course {\n"
        "  object pos : box { size [1, 1, 1] m; pos [0, 0, 0.5] m; static; }\n"
        "  object free : sphere { radius 0.2 m; pos [2, 0, 0.2] m; free; }\n"
        "  object size : box { size [1, 1, 1] m; pos [4, 0, 0.5] m; static; }\n"
        "}\n"
        "skill scale level 0 { let d = free.pos.x - pos.size.z + size.pos.y; }\n"
    ))
    scene, skill = module.items
    assert [o.name.name for o in scene.objects] == ["pos", "free", "size"]
    assert [f.key.name for f in scene.objects[1].fields] == ["radius", "pos", "free"]
    assert skill.name.name == "scale"
    assert sexp(skill.body[0].value) == "(+ (- free.pos.x pos.size.z) size.pos.y)"


def test_marker_is_an_object_flag_and_a_name_elsewhere() -> None:
    module = parse_ok(HEADER + (
        "scene course {\n"
        "  object marker : sphere { radius 0.05 m; pos [1, 0, 0.05] m; marker; }\n"
        "}\n"
        "skill marker level 0 { let marker = marker.pos.x; }\n"
    ))
    scene, skill = module.items
    (obj,) = scene.objects
    assert obj.name.name == "marker"
    assert [(f.key.name, f.value) for f in obj.fields][-1] == ("marker", None)
    assert skill.name.name == "marker" and sexp(skill.body[0].value) == "marker.pos.x"
    assert parse_text(HEADER + "scene s { object g : sphere { marker 1; } }").diagnostics


def test_scale_after_a_number_is_the_modifier_not_a_unit() -> None:
    module = parse_ok(HEADER + "skill a level 0 { reward { main t = 0.5 scale 1 m weight 2; } }")
    (term,) = module.items[0].body[0].items
    assert sexp(term.value) == "0.5"
    assert [(m.key.name, sexp(m.value)) for m in term.modifiers] == [("scale", "1m"), ("weight", "2")]


@pytest.mark.parametrize(
    ("expression", "expected"),
    [
        ("2 m/s", "2m/s"),
        ("1 m/s^2", "1m/s^2"),
        ("0.5 ms", "0.5ms"),
        ("3 rad/s", "3rad/s"),
        ("3 m / 2 s", "(/ 3m 2s)"),
        ("[1, 2, 3] cm", "[1 2 3]cm"),
        ("1_000.5e-3 kg", "1_000.5e-3kg"),
    ],
)
def test_units(expression: str, expected: str) -> None:
    assert let_value(expression) == expected


# ---------------------------------------------------------------- precedence and associativity


@pytest.mark.parametrize(
    ("expression", "expected"),
    [
        ("a - b - c", "(- (- a b) c)"),
        ("a / b / c", "(/ (/ a b) c)"),
        ("a ^ b ^ c", "(^ a (^ b c))"),
        ("-a ^ 2", "(- (^ a 2))"),
        ("a ^ -b", "(^ a (- b))"),
        ("a + b * c", "(+ a (* b c))"),
        ("(a + b) * c", "(* (+ a b) c)"),
        ("not a < b and c", "(and (not (cmp a < b)) c)"),
        ("a or b and c", "(or a (and b c))"),
        ("not not a", "(not (not a))"),
        ("a < b <= c", "(cmp a < b <= c)"),
        ("0 m <= x.pos.z - 1 m < y == z", "(cmp 0m <= (- x.pos.z 1m) < y == z)"),
        ("-g1.pelvis.pos.x", "(- g1.pelvis.pos.x)"),
        ("min(a, b + 1) * 2", "(* (min a (+ b 1)) 2)"),
        ("f()", "(f )"),
    ],
)
def test_precedence_and_associativity(expression: str, expected: str) -> None:
    assert let_value(expression) == expected


# ---------------------------------------------------------------- recovery


THREE_ERRORS = HEADER + (
    "robot g1 : unitree_g1 { ctrl_dt 0.02 s }\n"
    "scene s { object w : box { size [1, 1, 1] m; pos [0, 0, 0.5] m static; } }\n"
    "skill a level 0 {\n"
    "  timeout 10 s;\n"
    "  success g1.pelvis.pos.x > > 1 m;\n"
    "}\n"
)


def test_three_separate_errors_give_three_diagnostics() -> None:
    first, second, third = diagnostics_of(THREE_ERRORS)
    assert [at(d) for d in (first, second, third)] == [("GH001", 2, 39), ("GH001", 3, 63), ("GH001", 6, 29)]
    assert first.message == "missing ';' before '}'"
    assert second.message == "missing ';' before 'static'"
    assert third.message == "unexpected '>'"
    assert THREE_ERRORS[third.span.start : third.span.end] == ">"
    # the "expected" lists are the parser state's, not a guess
    assert third.help == "expected one of: '(', '+' or '-', '[', 'false', 'true', a name, a number"
    assert "';'" in first.help and "'static'" not in first.help and "a unit" not in first.help


def test_missing_semicolon_has_a_safe_fix_at_the_end_of_the_statement() -> None:
    text = HEADER + "skill a level 0 {\n  timeout 10 s\n  success x > 1 m;\n}\n"
    (diagnostic,) = diagnostics_of(text)
    assert at(diagnostic) == ("GH001", 3, 15)
    assert diagnostic.message == "missing ';' before 'success'"
    fix = diagnostic.fix
    assert fix is not None and fix.applicability is Applicability.SAFE
    (edit,) = fix.edits
    assert edit.replacement == ";" and edit.span.start == edit.span.end == text.index("10 s") + 4
    assert diagnostic.labels[0].span.start == text.index("success")
    repaired = text[: edit.span.start] + ";" + text[edit.span.end :]
    assert parse_text(repaired).ok


def test_two_missing_semicolons_in_one_block_are_both_reported() -> None:
    text = HEADER + "skill a level 0 {\n  timeout 10 s\n  success x > 1 m\n}\n"
    diagnostics = diagnostics_of(text)
    assert [at(d) for d in diagnostics] == [("GH001", 3, 15), ("GH001", 4, 18)]
    assert all(d.fix is not None for d in diagnostics)


def test_unterminated_block_points_at_its_open_brace() -> None:
    text = HEADER + "skill a level 0 {\n  timeout 10 s;\n"
    (diagnostic,) = diagnostics_of(text)
    assert diagnostic.code == "GH003" and diagnostic.span.start == len(text)
    (label,) = diagnostic.labels
    assert text[label.span.start : label.span.end] == "{"
    assert (label.span.line, label.span.column) == (2, 17)
    assert "'}'" in diagnostic.help and "'timeout'" in diagnostic.help
    # the tree built so far survives
    assert parse_text(text).module.items[0].name.name == "a"


def test_inner_unclosed_block_is_closed_before_the_next_statement() -> None:
    text = HEADER + "skill a level 0 {\n  reward { main t = 1 scale 1 m;\n  timeout 10 s;\n}\n"
    (diagnostic,) = diagnostics_of(text)
    assert diagnostic.message == "missing '}' before 'timeout'"
    (edit,) = diagnostic.fix.edits
    assert edit.span.start == text.index(" m;") + 3 and edit.replacement == "}"


def test_unknown_unit_spans_the_whole_word() -> None:
    text = HEADER + "skill a level 0 { timeout 0.5 sec; }\n"
    (diagnostic,) = diagnostics_of(text)
    assert at(diagnostic) == ("GH009", 2, 31)
    assert text[diagnostic.span.start : diagnostic.span.end] == "sec"
    assert diagnostic.message == "unknown unit 'sec' (or a missing operator)"
    assert "m/s^2" in diagnostic.help


def test_unknown_unit_after_a_vector() -> None:
    text = HEADER + "scene s { object w : box { size [1, 1, 1] meters; } }\n"
    (diagnostic,) = diagnostics_of(text)
    assert diagnostic.code == "GH009" and text[diagnostic.span.start : diagnostic.span.end] == "meters"


def test_overflowing_number_is_invalid() -> None:
    text = HEADER + "skill a level 0 { timeout 1e999 s; }\n"
    (diagnostic,) = diagnostics_of(text)
    assert at(diagnostic) == ("GH008", 2, 27)
    assert text[diagnostic.span.start : diagnostic.span.end] == "1e999"


def test_missing_header_has_a_fix_and_the_rest_is_still_read() -> None:
    text = "skill a level 0 {\n  timeout 10 s\n}\n"
    header, semicolon = diagnostics_of(text)
    assert at(header) == ("GH004", 1, 1) and text[header.span.start : header.span.end] == "skill"
    (edit,) = header.fix.edits
    assert header.fix.applicability is Applicability.SAFE
    assert (edit.span.start, edit.span.end, edit.replacement) == (0, 0, "genhrl 0.1;\n")
    assert at(semicolon) == ("GH001", 2, 15)
    fixed = edit.replacement + text
    assert [d.code for d in diagnostics_of(fixed)] == ["GH001"]


@pytest.mark.parametrize("text", ["", "\n\n", "// only a comment\n"])
def test_an_empty_file_lacks_its_header(text: str) -> None:
    (diagnostic,) = diagnostics_of(text)
    assert diagnostic.code == "GH004" and diagnostic.fix is not None


def test_unsupported_version() -> None:
    (diagnostic,) = diagnostics_of("genhrl 0.2;\n")
    assert at(diagnostic) == ("GH005", 1, 1)
    assert "0.2" in diagnostic.message and "genhrl 0.1;" in diagnostic.help


def test_unexpected_character_lists_what_the_parser_accepts() -> None:
    text = HEADER + "skill a level 0 { success x > 2 m @ 1 s; }\n"
    (diagnostic,) = diagnostics_of(text)
    assert at(diagnostic) == ("GH002", 2, 35)
    assert diagnostic.message == "unexpected character '@'"
    assert "'for'" in diagnostic.help and "';'" in diagnostic.help
    assert "'scale'" not in diagnostic.help  # accepted by the lexer state, not by the parser here


def test_unterminated_string() -> None:
    diagnostic = diagnostics_of(HEADER + 'import "lib/skills.genhrl;\n')[0]
    assert diagnostic.code == "GH002" and diagnostic.message.startswith("unterminated string")


def test_too_deep_expression_points_at_it() -> None:
    text = HEADER + "skill a level 0 {\n  timeout 1 s;\n  let x = " + " + ".join(["a"] * 600) + ";\n}\n"
    (diagnostic,) = diagnostics_of(text)
    assert diagnostic.code == "GH006" and diagnostic.span.line == 4
    assert diagnostic.span.column == len("  let x = ") + 1


def test_errors_are_capped() -> None:
    text = HEADER + "".join(f"skill s{i} level 0 {{ timeout 1 s }}\n" for i in range(40))
    result = parse_text(text)
    assert 1 <= len(result.diagnostics) <= 25


ERROR_TEXTS = [
    THREE_ERRORS,
    "skill a level 0 {}",
    HEADER + "skill a level 0 {\n",
    HEADER + "skill a level 0 { timeout 0.5 sec; }",
    HEADER + "skill a level 0 { success x > 2 m @ 1 s; }",
    HEADER + "skill a level 0 { success (x > 2 m; }",
    HEADER + "scene s { object w : pyramid { } }",
    HEADER + "train { envs 4096; budget 200M steps or 2000 wins; }",
    HEADER + "skill a level 0 { reward { main t = 1 scale; } }",
    HEADER + "robot g1 : { }",
    HEADER + "}}}}",
    HEADER + "skill a level 0 { let = 3; }",
    HEADER + 'import lib;',
    "genhrl 0.1\nskill a level 0 {}",
    HEADER + "skill a level 0 { timeout 1e999 s; }",
]


@pytest.mark.parametrize("text", ERROR_TEXTS)
def test_messages_are_one_line_and_free_of_lark_internals(text: str) -> None:
    diagnostics = diagnostics_of(text)
    assert diagnostics
    for diagnostic in diagnostics:
        for words in (diagnostic.message, diagnostic.help or "", *(label.message for label in diagnostic.labels)):
            assert "\n" not in words
            assert "Token(" not in words and "$END" not in words
            for internal in ("SEMICOLON", "RBRACE", "LBRACE", "NAME", "NUMBER", "COMPARE_OP", "ADD_OP", "__ANON"):
                assert internal not in words, words


# ---------------------------------------------------------------- bytes


def test_parse_bytes_refuses_binary_and_bad_utf8_with_positions() -> None:
    binary = parse_bytes("b.genhrl", b"genhrl 0.1;\x00")
    assert [d.code for d in binary.diagnostics] == ["GH007"] and binary.module is None
    assert "offset 11" in binary.diagnostics[0].message
    invalid = parse_bytes("u.genhrl", b"genhrl 0.1;\n\xff")
    (diagnostic,) = invalid.diagnostics
    assert diagnostic.code == "GH007" and (diagnostic.span.line, diagnostic.span.column) == (2, 1)


def test_parse_bytes_strips_a_byte_order_mark() -> None:
    result: ParseResult = parse_bytes("bom.genhrl", "\ufeffgenhrl 0.1;\n".encode())
    assert result.ok and result.module.header.version == "0.1"


@pytest.mark.parametrize(
    ("text", "word", "keyword"),
    [
        ("skill a levels 0 { timeout 1 s; }", "levels", "level"),
        ("scene s { object w : box { statics; } }", "statics", "static"),
        ("skill a level 0 { successs x > 1 m; }", "successs", "success"),
        ("skill a level 0 { timeouts 1 s; }", "timeouts", "timeout"),
        ("skill a level 0 { reward { mains t = 1; } }", "mains", "main"),
        ("skill a level 0 { success x > 1 m forr 1 s; }", "forr", "for"),
    ],
)
def test_a_keyword_with_letters_glued_on_is_reported_as_one_word(text: str, word: str, keyword: str) -> None:
    # The contextual lexer reads `timeouts` as `timeout` + `s` where no name may follow.
    source = HEADER + text
    (diagnostic,) = diagnostics_of(source)
    assert diagnostic.code == "GH001"
    assert source[diagnostic.span.start : diagnostic.span.end] == word
    assert diagnostic.message == f"unknown word {word!r}" and diagnostic.help == f"did you mean {keyword!r}?"
