"""Fuzzing: no input, however broken, makes the parser, the checker or the formatter raise.

Two sources of input: arbitrary bytes and text, and valid specs mutated character by character
and token by token (which reach far deeper into the checker than noise does). When a mutant
still parses, the formatter must keep its tree and be idempotent on it.
"""

from __future__ import annotations

import re

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from genhrl_dsl.check import check_text
from genhrl_dsl.syntax.format import format_source
from genhrl_dsl.syntax.parser import parse_bytes, parse_text

FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

POINT_MASS = """genhrl 0.1;

robot pm : point_mass { ctrl_dt 0.02 s; }

scene room {
  object crate : box { size [0.4, 0.4, 0.4] m; pos [2, 0, 0.2] m; mass 5 kg; free; }
  object post : cylinder { radius 0.05 m; length 0.3 m; pos [1.2, 0.6, 0.15] m; static; }
}

skill push level 1 {
  children [reach, shove];
  success crate.pos.x > 3 m for 1 s;
  timeout 20 s;
}

skill reach level 0 {
  let goal = crate.pos - [0.4, 0, 0] m;
  observe [crate];
  reward {
    main approach = -dist_xy(pm, goal) scale 1 m clip [-3, 0];
    shape calm = -norm_xy(pm.vel) scale 1 m/s weight 0.1 when dist_xy(pm, goal) < 0.5 m;
    penalty effort = sum_sq(pm.action) weight 0.05;
  }
  success dist_xy(pm, goal) < 0.1 m and norm_xy(pm.vel) < 0.2 m/s for 0.5 s;
  failure lost: pm.pos.x > crate.pos.x + 1 m;
  timeout 5 s;
}

skill shove level 0 {
  init after reach;
  reward {
    main forward = crate.pos.x - 2 m scale 1 m clip [-1, 1];
    auto_shape weight 0.1 clip [-2, 0];
  }
  success crate.pos.x > 3 m for 1 s;
  timeout 8 s;
  train { envs 256; budget 2_000_000 steps or 500 successes; seed 1; }
}

train { envs 1024; budget 3_000_000 steps; seed 0; }
"""

G1 = """genhrl 0.1;

robot g1 : unitree_g1 { ctrl_dt 0.02 s; alias foot = body left_ankle_roll_link; }

scene course {
  object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
  object ball : sphere { radius 0.2 m; pos [6, 0, 0.2] m; mass 1 kg; free; }
}

skill jump level 0 {
  let target = low_wall.front.x - 0.4 m;
  reward {
    main cross = g1.pelvis.pos.x - low_wall.back.x scale 1 m clip [-4, 0.5];
    shape clear = min(g1.left_foot.pos.z, g1.right_foot.pos.z) - low_wall.top.z scale 0.1 m clip [-1, 1]
      when g1.pelvis.pos.x < low_wall.pos.x + 0.3 m and not contact(g1.foot, low_wall);
    penalty spin = (norm(g1.torso_link.angvel) / 2 rad/s) ^ 2 weight 0.1;
  }
  success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and upright(g1, 20 deg) and 0 m < g1.pelvis.pos.z <= 1.2 m for 0.5 s;
  failure fell: g1.pelvis.pos.z < 0.35 m for 0.1 s;
  timeout 10 s;
}
"""

SEEDS = [POINT_MASS, G1]

TOKEN = re.compile(
    r'\s+|//[^\n]*|"[^"\n]*"|[A-Za-z_]\w*|\d[\d_]*(?:\.[\d_]+)?(?:[eE][+-]?\d+)?|m/s\^2|[<>=!]=|.',
    re.S,
)
VOCABULARY = [
    ";", "{", "}", "[", "]", "(", ")", ",", ".", ":", "=", "+", "-", "*", "/", "^", "<", ">=", "==",
    "m", "s", "deg", "m/s", "kg", "for", "and", "or", "not", "when", "scale", "clip", "weight",
    "skill", "level", "object", "scene", "reward", "main", "shape", "penalty", "success", "failure",
    "timeout", "init", "after", "children", "let", "train", "import", "genhrl", "0.1", "0", "-1",
    "1e999", "1_000", "pm", "crate", "g1", "pelvis", "pos", "x", "z", "floor", "true", "abs", "min",
    "contact", "upright", "reach", "push", '"lib.genhrl"', " ", "\n", "//",
]


def tokens(text: str) -> list[str]:
    return TOKEN.findall(text)


@st.composite
def token_mutants(draw) -> str:
    pieces = tokens(draw(st.sampled_from(SEEDS)))
    for _ in range(draw(st.integers(1, 4))):
        index = draw(st.integers(0, len(pieces) - 1))
        operation = draw(st.sampled_from(["delete", "duplicate", "swap", "replace", "insert"]))
        if operation == "delete":
            del pieces[index]
        elif operation == "duplicate":
            pieces.insert(index, pieces[index])
        elif operation == "swap":
            other = draw(st.integers(0, len(pieces) - 1))
            pieces[index], pieces[other] = pieces[other], pieces[index]
        elif operation == "replace":
            pieces[index] = draw(st.sampled_from(VOCABULARY))
        else:
            pieces.insert(index, " " + draw(st.sampled_from(VOCABULARY)) + " ")
    return "".join(pieces)


@st.composite
def character_mutants(draw) -> str:
    text = list(draw(st.sampled_from(SEEDS)))
    for _ in range(draw(st.integers(1, 6))):
        index = draw(st.integers(0, len(text) - 1))
        operation = draw(st.sampled_from(["delete", "insert", "swap"]))
        if operation == "delete":
            del text[index]
        elif operation == "insert":
            text.insert(index, draw(st.characters(codec="utf-8") | st.sampled_from(list(';{}[]()."\n/0e-'))))
        else:
            text[index], text[index - 1] = text[index - 1], text[index]
    return "".join(text)


def assert_checks_without_raising(text: str) -> None:
    result = check_text(text, "fuzz.genhrl", lint=True)
    assert isinstance(result.diagnostics, list)
    for diagnostic in result.diagnostics:
        assert diagnostic.code.startswith("GH") and diagnostic.message
        if diagnostic.span is not None:
            assert 0 <= diagnostic.span.start <= diagnostic.span.end <= len(text.removeprefix("\ufeff"))
    if result.program is None:
        assert result.errors, "no program, yet no error says why"


def assert_formats_faithfully(text: str) -> None:
    result = format_source(text, "fuzz.genhrl")
    if result.text is None:
        assert result.diagnostics
        return
    original = parse_text(text).module
    formatted = parse_text(result.text)
    assert formatted.ok and formatted.module == original
    assert format_source(result.text).text == result.text


def test_the_seeds_are_valid() -> None:
    # mutants of an invalid seed would prove little
    for seed in SEEDS:
        result = check_text(seed, "seed.genhrl", lint=True)
        assert result.program is not None, [f"{d.code} {d.message}" for d in result.errors]
        assert "".join(tokens(seed)) == seed


@FUZZ
@given(st.binary(max_size=2000))
def test_random_bytes_never_raise(data: bytes) -> None:
    result = parse_bytes("fuzz.genhrl", data)
    assert result.diagnostics or result.module is not None


@FUZZ
@given(st.text(max_size=400) | st.text(alphabet="genhrl 0.1;skill{}[]()=<>+-*/^.,:m s\n", max_size=400))
def test_random_text_never_raises(text: str) -> None:
    assert_checks_without_raising(text)
    assert_formats_faithfully(text)


@FUZZ
@given(token_mutants())
def test_token_mutants_never_raise(text: str) -> None:
    assert_checks_without_raising(text)
    assert_formats_faithfully(text)


@FUZZ
@given(character_mutants())
def test_character_mutants_never_raise(text: str) -> None:
    assert_checks_without_raising(text)
    assert_formats_faithfully(text)
