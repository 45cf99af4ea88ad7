"""`genhrlc fmt`: exact layouts, the round-trip / idempotence / comment properties, and GH704.

The properties run over every spec under specs/ and examples/, the golden fixtures that parse,
the samples below and a set of messy inputs; a hypothesis test prints random expression trees
and parses them back, which proves the minimal-parenthesis printer keeps every tree.
"""

from __future__ import annotations

import re
import time
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from genhrl_dsl.check.passes import formatting
from genhrl_dsl.check.sources import load, load_text
from genhrl_dsl.diagnostics import Applicability, Severity, SourceFile, Span, lookup_code
from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax.format import format_module, format_source
from genhrl_dsl.syntax.format_expr import render_expr
from genhrl_dsl.syntax.parser import parse_text
from genhrl_dsl.syntax.tokens import UNITS

REPO = Path(__file__).resolve().parents[1]
GOLDEN_FIXTURE = REPO / "tests" / "golden" / "GH704_non_canonical_format.genhrl"

CANONICAL = """\
// The standard obstacle course, first part.
genhrl 0.1;

import "lib/common.genhrl";

robot g1 : unitree_g1 {
  ctrl_dt 0.02 s;
  alias torso = body torso_link;  // the binding's name for the torso
  keyframe_noise 0.05;
}

scene course {
  object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
  object large_sphere : sphere { radius 1.0 m; pos [7.3, 0, 1.0] m; mass 100 kg; free; }
  object high_wall : box {
    size [0.3, 5.0, 1.0] m;
    pos [10.65, 0, 0.5] m;
    euler [0, 0, 90] deg;
    mass 200 kg;
    friction 0.9;
    free;
  }
}

skill course level 2 {
  children [jump_over_low_wall, push_large_sphere];
  success g1.pelvis.pos.x > high_wall.back.x + 0.5 m for 1 s;
}

skill jump_low_wall level 0 {
  init after walk_to_low_wall;  // starts from its success states
  observe [low_wall];
  let takeoff = low_wall.front.x - 0.3 m;

  // Rewards: progress over the wall, then staying upright.
  reward {
    main cross = g1.pelvis.pos.x - (low_wall.pos.x + 0.5 m) scale 1.0 m clip [-1, 0];
    shape clear = min(g1.left_foot.pos.z, g1.right_foot.pos.z) - low_wall.top.z
        scale 0.1 m clip [-2, 1] weight 0.3 when g1.pelvis.pos.x < low_wall.pos.x + 0.3 m;
    penalty effort = sum_sq(g1.action) weight 0.01;
    auto_shape weight 0.1 clip [-2, 0];
  }
  success g1.pelvis.pos.x - low_wall.pos.x > 0.5 m
      and upright(g1, 20 deg)
      and contact(g1.left_ankle_roll_link, floor)
      and not contact(g1.torso_link, low_wall)
      for 0.5 s;
  failure fell: g1.pelvis.pos.z < 0.35 m;
  failure stuck: norm(g1.pelvis.vel) < 0.05 m/s for 2 s;
  timeout 10 s;
  train { envs 2048; seed 3; }
}

train { envs 4096; budget 200_000_000 steps or 2000 successes; seed 0; }
"""

MESSY = [
    # everything on a few lines, no spaces, redundant parentheses
    "genhrl 0.1;robot g1:unitree_g1{ctrl_dt 0.02 s;}scene s{object w:box{size[1,1,1]m;pos[2,0,0.5]m;static;}}"
    "skill a level 0{reward{main m=-((abs((g1.pelvis.pos.x-w.pos.x))))scale 1 m clip[-3,0];}"
    "success ((g1.pelvis.pos.x>1 m))and(not(g1.pelvis.pos.z<0.3 m))for 1 s;timeout 5 s;}",
    # comments everywhere, blank-line runs, tabs, CRLF line endings
    "// top\r\n\r\n\r\ngenhrl 0.1; // header\r\nrobot g1 : unitree_g1 { // robot\r\n\tctrl_dt 0.02 s;\r\n"
    "\t// about aliases\r\n\talias torso = body torso_link;\r\n}\r\n\r\n\r\n"
    "skill a level 0 {\r\n\r\n  timeout 10 s;   \r\n\r\n\r\n\r\n  // success\r\n"
    "  success g1.pelvis.pos.x > 1 m // inside\r\n    and g1.pelvis.pos.z > 0.5 m;\r\n\r\n"
    "  // dangling\r\n}\r\n// end of file\r\n",
    # comments inside headers, inside one-line-able blocks, between tokens of an expression
    """genhrl 0.1;
robot g1 // the robot
  : unitree_g1 { ctrl_dt 0.02 s; }
scene s {
  object w : box { size [1, 1, 1] m;  // unit cube
    pos [2, 0, 0.5] m; static; }
  object b : sphere { radius 0.2 m; pos [4, 0, 0.2] m; mass 1 kg; free; } // the ball
}
skill a level 0 { reward // terms
  { main m = -abs(
      // distance along x
      g1.pelvis.pos.x - b.pos.x) scale 1 m clip [-3, 0]; // progress
  }
  success dist(g1.pelvis, b) < 0.3 m; timeout 5 s; }  // a after the brace
""",
    # operators: chains, powers, unary, comparison chains, vectors with units, members of calls
    """genhrl 0.1;
robot pm : point_mass { ctrl_dt 0.02 s; }
skill a level 0 {
  let v = [1,2,3] m;
  let w = (v).x + (a - (b - c)) - (d + e) * (f / (g * h)) / i;
  let p = (-x) ^ 2 + -x ^ 2 + x ^ -2 + x ^ (y ^ z) + (x ^ y) ^ z + 2 m/s ^ 2 + 1 m/s^2;
  let q = (a < b) == (c <= d) and (0 < x < 1) or not (a and b) or (a or b) and not (not c);
  let r = f(x, (y + z)).pos.x + (a + b).x + [1, 2, 3] m.x + 0.50 m + 1_000 + 3.0E-2 + + +x - -y;
  let t = g(   ) + min( a , b );
  reward { main m = -abs(v.x) scale 1 m clip [-1, 0]; }
  success true and not false for 0.5 s;
  timeout 1e1 s;
}
""",
    # long statements that must wrap, trailing commas, budgets in both orders, init default
    """genhrl 0.1;
robot g1 : mjcf "robots/g1.xml" { ctrl_dt 0.02 s; action_scale 0.25; keyframe_noise 0.05; keyframe stand; }
skill very_long_skill_name_for_wrapping level 0 {
  children [first_child_skill, second_child_skill, third_child_skill, ];
  init default;
  observe [];
  reward {
    main approach_the_target = -dist_xy(g1.pelvis.pos, [target_x, target_y, g1.pelvis.pos.z]) scale 1 m clip [-5, 0];
    shape a_very_long_term_name = first_quantity_with_a_long_name + second_quantity_with_a_long_name - third_quantity_with_a_long_name * 2 scale 1 m weight 0.5;
    auto_shape weight 0.1 clip [-2, 0] scale 1.0 when g1.pelvis.pos.z > 0.5 m and g1.pelvis.pos.z < 1.5 m and upright(g1, 30 deg);
  }
  success abs(g1.pelvis.pos.x - target_x) < 0.15 m and abs(g1.pelvis.pos.y - target_y) < 0.3 m and upright(g1, 15 deg) for 1 s;
  train { budget 500 successes or 1000 steps; envs 8; }
}
train { budget 10 steps; }
""",
]


def spec_files() -> list[Path]:
    found = sorted((REPO / "specs").glob("**/*.genhrl")) + sorted((REPO / "examples").glob("**/*.genhrl"))
    golden = [p for p in sorted((REPO / "tests" / "golden").glob("*.genhrl")) if parse_text(p.read_text(encoding="utf-8")).ok]
    return found + golden


def corpus() -> list[tuple[str, str]]:
    named = [(str(path.relative_to(REPO)), path.read_text(encoding="utf-8")) for path in spec_files()]
    named.append(("canonical", CANONICAL))
    named.extend((f"messy{i}", text) for i, text in enumerate(MESSY))
    return named


def fmt(text: str) -> str:
    result = format_source(text)
    assert result.text is not None, [d.message for d in result.diagnostics]
    return result.text


def comment_texts(text: str) -> Counter:
    return Counter(c.text.rstrip() for c in parse_text(text).comments)


# ---------------------------------------------------------------- properties


@pytest.mark.parametrize(("name", "text"), corpus(), ids=[name for name, _ in corpus()])
def test_format_keeps_the_tree(name: str, text: str) -> None:
    original = parse_text(text)
    assert original.ok, [d.message for d in original.diagnostics]
    assert parse_text(fmt(text)).module.model_dump() == original.module.model_dump()


@pytest.mark.parametrize(("name", "text"), corpus(), ids=[name for name, _ in corpus()])
def test_format_is_idempotent(name: str, text: str) -> None:
    once = fmt(text)
    assert fmt(once) == once


@pytest.mark.parametrize(("name", "text"), corpus(), ids=[name for name, _ in corpus()])
def test_format_keeps_every_comment(name: str, text: str) -> None:
    formatted = fmt(text)
    for comment, count in comment_texts(text).items():
        assert formatted.count(comment) == text.count(comment) >= count, comment


@pytest.mark.parametrize(("name", "text"), corpus(), ids=[name for name, _ in corpus()])
def test_format_has_no_trailing_whitespace_and_fits(name: str, text: str) -> None:
    formatted = fmt(text)
    assert formatted.endswith("\n") and not formatted.endswith("\n\n")
    assert all(line == line.rstrip() for line in formatted.split("\n"))
    assert "\n\n\n" not in formatted and "\t" not in formatted


def code_gaps(text: str) -> list[int]:
    """Offsets of whitespace between tokens (outside comments), where a comment may be inserted."""
    comment_spans = [(c.span.start, c.span.end) for c in parse_text(text).comments]
    return [
        index for index, char in enumerate(text)
        if char in " \n" and not any(start <= index < end for start, end in comment_spans)
    ]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.sampled_from(code_gaps(CANONICAL)), min_size=1, max_size=10, unique=True))
def test_comments_anywhere_survive(offsets: list[int]) -> None:
    text = CANONICAL
    for number, offset in enumerate(sorted(offsets, reverse=True)):
        text = f"{text[:offset]} // note {number}\n{text[offset:]}"
    formatted = fmt(text)
    assert parse_text(formatted).module.model_dump() == parse_text(CANONICAL).module.model_dump()
    assert fmt(formatted) == formatted
    for number in range(len(offsets)):
        assert len(re.findall(rf"// note {number}\b", formatted)) == 1, number


def test_the_canonical_sample_is_a_fixed_point() -> None:
    assert fmt(CANONICAL) == CANONICAL


# ---------------------------------------------------------------- exact layouts


def test_messy_one_liner_layout() -> None:
    assert fmt(MESSY[0]) == """\
genhrl 0.1;

robot g1 : unitree_g1 { ctrl_dt 0.02 s; }

scene s {
  object w : box { size [1, 1, 1] m; pos [2, 0, 0.5] m; static; }
}

skill a level 0 {
  reward {
    main m = -abs(g1.pelvis.pos.x - w.pos.x) scale 1 m clip [-3, 0];
  }
  success g1.pelvis.pos.x > 1 m and not g1.pelvis.pos.z < 0.3 m for 1 s;
  timeout 5 s;
}
"""


def test_marker_flag_layout() -> None:
    messy = "genhrl 0.1;\nscene s{object goal:sphere{radius 0.05 m;pos[1.2,0.6,0.05]m;\n  marker ;}}\n"
    canonical = "genhrl 0.1;\n\nscene s {\n  object goal : sphere { radius 0.05 m; pos [1.2, 0.6, 0.05] m; marker; }\n}\n"
    assert fmt(messy) == canonical
    assert fmt(canonical) == canonical


def test_comments_and_blank_lines_layout() -> None:
    assert fmt(MESSY[1]) == """\
// top

genhrl 0.1;  // header

robot g1 : unitree_g1 {  // robot
  ctrl_dt 0.02 s;
  // about aliases
  alias torso = body torso_link;
}

skill a level 0 {
  timeout 10 s;

  // success
  success g1.pelvis.pos.x > 1 m and g1.pelvis.pos.z > 0.5 m;  // inside

  // dangling
}

// end of file
"""


def test_comments_in_headers_and_expressions_layout() -> None:
    assert fmt(MESSY[2]) == """\
genhrl 0.1;

robot g1 : unitree_g1 {  // the robot
  ctrl_dt 0.02 s;
}

scene s {
  object w : box {
    size [1, 1, 1] m;  // unit cube
    pos [2, 0, 0.5] m;
    static;
  }
  object b : sphere { radius 0.2 m; pos [4, 0, 0.2] m; mass 1 kg; free; }  // the ball
}

skill a level 0 {
  reward {  // terms
    main m = -abs(g1.pelvis.pos.x - b.pos.x) scale 1 m clip [-3, 0];  // distance along x  // progress
  }
  success dist(g1.pelvis, b) < 0.3 m;
  timeout 5 s;
}  // a after the brace
"""


def test_minimal_parentheses_layout() -> None:
    lets = [line.strip() for line in fmt(MESSY[3]).splitlines() if line.strip().startswith("let")]
    assert lets == [
        "let v = [1, 2, 3] m;",
        "let w = v.x + (a - (b - c)) - (d + e) * (f / (g * h)) / i;",
        "let p = (-x) ^ 2 + -x ^ 2 + x ^ -2 + x ^ y ^ z + (x ^ y) ^ z + 2 m/s ^ 2 + 1 m/s^2;",
        "let q = (a < b) == (c <= d) and 0 < x < 1 or not (a and b) or (a or b) and not not c;",
        "let r = f(x, y + z).pos.x + (a + b).x + [1, 2, 3] m.x + 0.50 m + 1_000 + 3.0E-2 + ++x - -y;",
        "let t = g() + min(a, b);",
    ]


def test_long_statements_wrap() -> None:
    assert fmt(MESSY[4]) == """\
genhrl 0.1;

robot g1 : mjcf "robots/g1.xml" {
  ctrl_dt 0.02 s;
  action_scale 0.25;
  keyframe_noise 0.05;
  keyframe stand;
}

skill very_long_skill_name_for_wrapping level 0 {
  children [first_child_skill, second_child_skill, third_child_skill];
  init default;
  observe [];
  reward {
    main approach_the_target = -dist_xy(g1.pelvis.pos, [target_x, target_y, g1.pelvis.pos.z])
        scale 1 m clip [-5, 0];
    shape a_very_long_term_name = first_quantity_with_a_long_name
        + second_quantity_with_a_long_name
        - third_quantity_with_a_long_name * 2
        scale 1 m weight 0.5;
    auto_shape weight 0.1 clip [-2, 0] scale 1.0
        when g1.pelvis.pos.z > 0.5 m and g1.pelvis.pos.z < 1.5 m and upright(g1, 30 deg);
  }
  success abs(g1.pelvis.pos.x - target_x) < 0.15 m
      and abs(g1.pelvis.pos.y - target_y) < 0.3 m
      and upright(g1, 15 deg)
      for 1 s;
  train { budget 500 successes or 1000 steps; envs 8; }
}

train { budget 10 steps; }
"""


def test_a_file_with_syntax_errors_is_not_formatted() -> None:
    result = format_source("genhrl 0.1;\nskill a level 0 { timeout 10 s }\n", "bad.genhrl")
    assert result.text is None
    assert [d.code for d in result.diagnostics] == ["GH001"]


def test_deep_expressions_do_not_overflow() -> None:
    power = " ^ ".join(["x"] * 120)
    total = " + ".join(["x"] * 128)  # as deep as the parser accepts (limits.MAX_TREE_DEPTH)
    text = f"genhrl 0.1;\n\nskill a level 0 {{\n  let p = {power};\n  let s = {total};\n}}\n"
    wrapped_sum = "  let s = x\n" + "      + x\n" * 126 + "      + x;\n"
    assert fmt(text) == f"genhrl 0.1;\n\nskill a level 0 {{\n  let p = {power};\n{wrapped_sum}}}\n"


# ---------------------------------------------------------------- random expression trees

SPAN = Span(file="<generated>", start=0, end=0, line=1, column=1, end_line=1, end_column=1)
NAMES = ["a", "x", "g1", "pelvis", "low_wall", "pos", "size", "top", "free", "m", "s"]
NUMBER_TEXTS = ["0", "1", "2", "0.50", "2.5", "1e3", "1_000", "3.0E-2"]
COMPARISONS = ["<", "<=", ">", ">=", "==", "!="]


def ident(name: str) -> ast.Ident:
    return ast.Ident(span=SPAN, name=name)


numbers = st.builds(
    lambda text, unit: ast.NumberLit(span=SPAN, text=text, value=float(text.replace("_", "")), unit=unit),
    st.sampled_from(NUMBER_TEXTS),
    st.none() | st.sampled_from(UNITS),
)
leaves = (
    numbers
    | st.sampled_from(NAMES).map(lambda name: ast.NameRef(span=SPAN, name=name))
    | st.booleans().map(lambda value: ast.BoolLit(span=SPAN, value=value))
)


def compound(children: st.SearchStrategy) -> st.SearchStrategy:
    operands = st.lists(children, min_size=2, max_size=3)
    return st.one_of(
        st.builds(lambda base, name: ast.Member(span=SPAN, base=base, name=ident(name)), children, st.sampled_from(NAMES)),
        st.builds(
            lambda func, args: ast.Call(span=SPAN, func=ident(func), args=tuple(args)),
            st.sampled_from(["abs", "min", "f"]),
            st.lists(children, max_size=3),
        ),
        st.builds(
            lambda elements, unit: ast.VectorLit(span=SPAN, elements=tuple(elements), unit=unit),
            st.lists(children, min_size=1, max_size=3),
            st.none() | st.sampled_from(["m", "m/s", "deg"]),
        ),
        st.builds(lambda op, operand: ast.Unary(span=SPAN, op=op, operand=operand), st.sampled_from(["-", "+", "not"]), children),
        st.builds(
            lambda op, left, right: ast.Binary(span=SPAN, op=op, left=left, right=right),
            st.sampled_from(["+", "-", "*", "/", "^", "and", "or"]),
            children,
            children,
        ),
        operands.flatmap(
            lambda items: st.lists(st.sampled_from(COMPARISONS), min_size=len(items) - 1, max_size=len(items) - 1).map(
                lambda ops: ast.Compare(span=SPAN, operands=tuple(items), ops=tuple(ops))
            )
        ),
    )


expressions = st.recursive(leaves, compound, max_leaves=24)


def spec_with(value: ast.Expr, modifier: ast.Expr, dwell: ast.Expr) -> ast.Module:
    term = ast.Term(
        span=SPAN, term_kind="main", name=ident("t"), value=value,
        modifiers=(ast.Modifier(span=SPAN, key=ident("scale"), value=modifier),),
    )
    body = (
        ast.Let(span=SPAN, name=ident("v"), value=value),
        ast.Reward(span=SPAN, items=(term,)),
        ast.Success(span=SPAN, predicate=value, dwell=dwell),
    )
    skill = ast.SkillDecl(span=SPAN, name=ident("s"), level=ast.NumberLit(span=SPAN, text="0", value=0.0), body=body)
    return ast.Module(span=SPAN, header=ast.Header(span=SPAN, version="0.1"), items=(skill,))


@settings(max_examples=400, deadline=None)
@given(expressions, expressions, expressions)
def test_printed_expressions_parse_back_to_the_same_tree(value: ast.Expr, modifier: ast.Expr, dwell: ast.Expr) -> None:
    module = spec_with(value, modifier, dwell)
    text = format_module(module, (), SourceFile("<generated>", ""))
    parsed = parse_text(text)
    assert parsed.ok, (text, [d.message for d in parsed.diagnostics])
    assert parsed.module.model_dump() == module.model_dump(), text
    assert fmt(text) == text


def let_value(text: str) -> dict | None:
    parsed = parse_text(f"genhrl 0.1;\nskill s level 0 {{ let v = {text}; }}\n")
    return parsed.module.items[0].body[0].value.model_dump() if parsed.ok else None


def grouping_parentheses(text: str) -> list[tuple[int, int]]:
    """(open, close) offsets of the parentheses that group, not those of a call."""
    pairs, stack = [], []
    for index, char in enumerate(text):
        if char == "(":
            stack.append(index)
        elif char == ")":
            start = stack.pop()
            if start == 0 or not (text[start - 1].isalnum() or text[start - 1] == "_"):
                pairs.append((start, index))
    return pairs


@settings(max_examples=600, deadline=None)
@given(expressions)
def test_printed_parentheses_are_all_needed(value: ast.Expr) -> None:
    text = render_expr(value)
    assert let_value(text) == value.model_dump()
    for start, end in grouping_parentheses(text):
        without = text[:start] + text[start + 1 : end] + text[end + 1 :]
        assert let_value(without) != value.model_dump(), f"{text!r}: the parentheses at {start} are not needed"


# ---------------------------------------------------------------- GH704


def test_gh704_is_registered_as_a_lint() -> None:
    info = lookup_code("GH704")
    assert (info.name, info.severity, info.category, info.lint_only) == ("non-canonical-format", Severity.WARNING, "lint", True)
    for section in ("## What it does", "## Why is this bad", "## Example", "## Use instead"):
        assert section in info.doc
    assert formatting.run.wants_sources is True


def test_gh704_points_at_the_first_differing_line_and_fixes_the_file() -> None:
    text = "genhrl 0.1;\n\nrobot g1 : unitree_g1 { ctrl_dt 0.02 s; }\n\nskill a level 0 {\n  timeout  10 s;\n}\n"
    loaded = load_text(text, "spec.genhrl")
    [diagnostic] = formatting.run(None, None, loaded)
    assert (diagnostic.code, diagnostic.span.line, diagnostic.span.column) == ("GH704", 6, 1)
    assert diagnostic.span.end_column == len("  timeout  10 s;") + 1
    assert diagnostic.help == "run `genhrlc fmt spec.genhrl`"
    [edit] = diagnostic.fix.edits
    assert diagnostic.fix.applicability is Applicability.SAFE
    assert (edit.span.start, edit.span.end) == (0, len(text))
    assert edit.replacement == text.replace("timeout  10", "timeout 10")


def test_gh704_is_silent_on_canonical_and_unparsable_files() -> None:
    assert formatting.run(None, None, load_text(CANONICAL, "ok.genhrl")) == []
    assert formatting.run(None, None, load_text("genhrl 0.1;\nskill a level 0 {", "bad.genhrl")) == []


def test_gh704_missing_final_newline_points_at_the_last_line() -> None:
    [diagnostic] = formatting.run(None, None, load_text("genhrl 0.1;\n\ntrain { seed 0; }", "x.genhrl"))
    assert diagnostic.span.line == 3


def test_gh704_reports_each_imported_file(tmp_path: Path) -> None:
    (tmp_path / "lib.genhrl").write_text("genhrl 0.1;\nskill b level 0 { timeout 1 s; }\n", encoding="utf-8")
    main = tmp_path / "main.genhrl"
    main.write_text('genhrl 0.1;\n\nimport "lib.genhrl";\n', encoding="utf-8")
    diagnostics = formatting.run(None, None, load(main))
    assert [(Path(d.span.file).name, d.span.line) for d in diagnostics] == [("lib.genhrl", 2)]


def test_gh704_golden_fixture_marks_the_first_differing_line() -> None:
    text = GOLDEN_FIXTURE.read_text(encoding="utf-8")
    marked = [n for n, line in enumerate(text.splitlines(), start=1) if re.search(r"//~ GH704\b", line)]
    diagnostics = formatting.run(None, None, load(GOLDEN_FIXTURE))
    assert [d.span.line for d in diagnostics] == marked and len(marked) == 1


# ---------------------------------------------------------------- speed


def long_spec(lines: int) -> str:
    head, skill = CANONICAL.split("skill jump_low_wall", 1)
    parts, count = [head], 0
    while sum(part.count("\n") for part in parts) < lines:
        parts.append(f"skill jump_{count}{skill.split(chr(10) + 'train {')[0]}\n")
        count += 1
    return "".join(parts).rstrip("\n") + "\n"


def test_formatting_a_5000_line_spec_takes_under_a_second() -> None:
    text = long_spec(5000)
    parsed = parse_text(text)
    assert parsed.ok and text.count("\n") >= 5000
    start = time.perf_counter()
    formatted = format_module(parsed.module, parsed.comments, parsed.source)
    elapsed = time.perf_counter() - start
    assert elapsed < 1.0, f"formatting took {elapsed:.2f} s"
    assert formatted == text
