"""The lints (GH7xx): unused objects and lets, magic scene numbers, snake_case names, and fixes."""

from __future__ import annotations

from pathlib import Path

import pytest

from genhrl_dsl.check import check_path, check_text
from genhrl_dsl.check.passes import lints
from genhrl_dsl.diagnostics import Applicability, Diagnostic, Fix
from tests.conftest import requires_g1

pytestmark = requires_g1

REPO = Path(__file__).resolve().parents[1]
SCENE = """genhrl 0.1;
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
scene course {
  object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
  object ball : sphere { radius 0.2 m; pos [6, 0.7, 0.2] m; mass 1 kg; free; }
}
"""


def spec(body: str, name: str = "cross") -> str:
    return SCENE + f"skill {name} level 0 {{\n  observe [ball];\n{body}\n  success {SUCCESS} for 0.5 s;\n}}\n"


SUCCESS = "g1.pelvis.pos.x > low_wall.back.x + 0.5 m"
REWARD = "  reward { main go = g1.pelvis.pos.x - low_wall.back.x scale 1 m clip [-4, 0]; }"


def diagnose(text: str) -> list[Diagnostic]:
    result = check_text(text, passes=False)
    assert not result.errors, result.diagnostics
    return lints.run(result.program, result.context, result.loaded)


def codes(diagnostics: list[Diagnostic]) -> list[str]:
    return sorted(d.code for d in diagnostics)


def apply(text: str, *fixes: Fix) -> str:
    edits = [edit for fix in fixes for edit in fix.edits]
    for edit in sorted(edits, key=lambda e: e.span.start, reverse=True):
        text = text[: edit.span.start] + edit.replacement + text[edit.span.end :]
    return text


def test_the_obstacle_course_has_no_lints() -> None:
    result = check_path(REPO / "specs" / "obstacle_course.genhrl", passes=False)
    assert lints.run(result.program, result.context, result.loaded) == []


def test_a_clean_spec_has_no_lints() -> None:
    assert diagnose(spec(REWARD)) == []


def test_an_object_no_skill_reads_or_observes() -> None:
    found = diagnose(spec(REWARD).replace("  observe [ball];\n", ""))
    assert codes(found) == ["GH701"]
    assert found[0].message == "no skill reads or observes `ball`"
    read = spec(REWARD.replace("clip [-4, 0];", "clip [-4, 0]; penalty nudge = norm(ball.vel) scale 1 m/s clip [0, 1] weight 0.1;"))
    assert diagnose(read.replace("  observe [ball];\n", "")) == []


def test_an_unused_let_and_its_fix() -> None:
    text = spec("  let stop_x = low_wall.front.x - 0.4 m;\n" + REWARD)
    found = diagnose(text)
    assert codes(found) == ["GH702"]
    assert found[0].fix.applicability is Applicability.SAFE
    fixed = apply(text, found[0].fix)
    assert fixed == spec(REWARD)
    used = spec("  let stop_x = low_wall.front.x - 0.4 m;\n" + REWARD.replace("low_wall.back.x scale", "stop_x scale"))
    assert diagnose(used) == []


def test_an_unused_let_sharing_its_line_keeps_the_line() -> None:
    text = spec(REWARD + " let spare = 1 m;")
    found = diagnose(text)
    assert codes(found) == ["GH702"]
    assert apply(text, found[0].fix) == spec(REWARD + " ")


@pytest.mark.parametrize(
    ("predicate", "replacement"),
    [
        ("g1.pelvis.pos.x > 3.3 m", "low_wall.back.x"),
        ("g1.pelvis.pos.x > 330 cm", "low_wall.back.x"),
        ("g1.pelvis.pos.y < -2.5 m", "low_wall.right.y"),
        ("abs(g1.pelvis.pos.x - 3.15 m) < 0.2 m", "low_wall.pos.x"),
        ("g1.pelvis.pos.x > 3.3 m + 0.5 m", "low_wall.back.x"),
        ("g1.pelvis.pos.x - (0.5 m + 3.3 m) > 0 m", "low_wall.back.x"),
        ("min(g1.left_foot.pos.z, g1.right_foot.pos.z) > 0.5 m", "low_wall.top.z"),
        ("ball.pos.x > 3.3 m", "low_wall.back.x"),
        ("dist(g1.pelvis.pos, [3.15, 0, 0.5] m) < 0.5 m", "low_wall.top"),
    ],
)
def test_a_magic_number_names_the_scene_constant(predicate: str, replacement: str) -> None:
    text = spec(REWARD).replace(SUCCESS, predicate)
    found = diagnose(text)
    assert codes(found) == ["GH703"]
    assert found[0].fix.applicability is Applicability.UNSAFE
    assert found[0].fix.edits[0].replacement == replacement
    assert check_text(apply(text, found[0].fix), passes=False).errors == []


@pytest.mark.parametrize(
    "predicate",
    [
        "g1.pelvis.pos.x - low_wall.pos.x > 0.5 m",  # a margin, not a coordinate
        "g1.pelvis.pos.z > 0.5 m",  # the root body's height is posture
        "g1.pelvis.pos.x > 6 m",  # the free ball's x changes: not a constant
        "g1.pelvis.pos.x > 3.2 m",  # no coordinate is 3.2 m
        "g1.left_foot.pos.z > 0.25 m",  # on z only tops count
        "g1.pelvis.pos.y > 0 m",  # zero is never magic
    ],
)
def test_numbers_that_are_not_scene_constants(predicate: str) -> None:
    assert diagnose(spec(REWARD).replace(SUCCESS, predicate)) == []


def test_a_let_named_for_an_axis_holding_a_coordinate() -> None:
    found = diagnose(spec("  let wall_x = 3.15 m;\n" + REWARD.replace("low_wall.back.x scale", "wall_x scale")))
    assert codes(found) == ["GH703"] and found[0].fix.edits[0].replacement == "low_wall.pos.x"
    assert diagnose(spec("  let margin = 3.15 m;\n" + REWARD.replace("low_wall.back.x scale", "margin scale"))) == []


def test_two_objects_on_one_coordinate_get_help_but_no_fix() -> None:
    text = spec(REWARD).replace(SUCCESS, "g1.pelvis.pos.x > 3.3 m").replace(
        "  object ball", "  object post : box { size [0.2, 0.2, 1] m; pos [3.2, 3, 0.5] m; static; }\n  object ball"
    )
    found = [d for d in diagnose(text) if d.code == "GH703"]
    assert len(found) == 1 and found[0].fix is None
    assert "`low_wall.back.x` or `post.back.x`" in found[0].message


def test_snake_case_names_are_renamed_everywhere() -> None:
    text = (
        SCENE.replace("low_wall", "LowWall")
        + "skill Course level 1 { children [WalkTo, jump]; success g1.pelvis.pos.x > LowWall.back.x + 0.5 m for 0.5 s; }\n"
        + "skill WalkTo level 0 {\n  observe [LowWall, ball];\n  let StopX = LowWall.front.x - 0.4 m;\n"
        + "  reward { main Approach = -abs(g1.pelvis.pos.x - StopX) scale 1 m clip [-4, 0]; }\n"
        + "  success abs(g1.pelvis.pos.x - StopX) < 0.2 m for 0.5 s;\n  failure Fell: g1.pelvis.pos.z < 0.35 m;\n}\n"
        + "skill jump level 0 { init after WalkTo; success g1.pelvis.pos.x > LowWall.back.x + 0.5 m for 0.5 s; }\n"
    )
    found = diagnose(text)
    assert codes(found) == ["GH705"] * 6
    by_name = {d.message.split("`")[1]: d for d in found}
    assert set(by_name) == {"Course", "WalkTo", "LowWall", "StopX", "Approach", "Fell"}
    assert all(d.fix.applicability is Applicability.SAFE for d in found)
    assert len(by_name["WalkTo"].fix.edits) == 3
    assert len(by_name["LowWall"].fix.edits) == 5
    fixed = apply(text, *(d.fix for d in found))
    assert "LowWall" not in fixed and "walk_to" in fixed and "stop_x" in fixed
    assert check_text(fixed, passes=False).errors == []
    assert diagnose(fixed) == []


def test_a_snake_case_name_that_is_taken_gets_no_fix() -> None:
    text = spec(REWARD, name="Ball")
    found = diagnose(text)
    assert codes(found) == ["GH705"] and found[0].fix is None
    assert "`ball` is taken" in found[0].help


@pytest.mark.parametrize(("name", "expected"), [("WalkToWall", "walk_to_wall"), ("HTTPServer", "http_server"), ("jump2Wall", "jump2_wall"), ("Walk_To", "walk_to")])
def test_snake_case_conversion(name: str, expected: str) -> None:
    assert lints.snake_case(name) == expected
