"""The reward pass (GH3xx): each check on a spec that trips it and on one that does not."""

from __future__ import annotations

import time
from pathlib import Path

from genhrl_dsl.check import check_path, check_text
from genhrl_dsl.check.passes import predicates, rewards
from genhrl_dsl.diagnostics import Diagnostic, Severity
from tests.conftest import requires_g1

pytestmark = requires_g1

REPO = Path(__file__).resolve().parents[1]
HEADER = """genhrl 0.1;
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
scene course {
  object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
  object ball : sphere { radius 0.2 m; pos [6, 0, 0.2] m; mass 1 kg; free; }
}
"""
APPROACH = "main approach = -abs(g1.pelvis.pos.x - stop_x) scale 1 m clip [-4, 0];"
SUCCESS = "success abs(g1.pelvis.pos.x - stop_x) < 0.15 m and g1.pelvis.pos.z > 0.6 m for 1 s;"


def walk(*terms: str, reward: bool = True) -> str:
    block = "  reward {\n" + "".join(f"    {t}\n" for t in terms) + "  }\n" if reward else ""
    return (
        "skill walk level 0 {\n  let stop_x = low_wall.front.x - 0.4 m;\n"
        + block + f"  {SUCCESS}\n  failure fell: g1.pelvis.pos.z < 0.35 m;\n  timeout 10 s;\n}}\n"
    )


def diagnose(text: str) -> list[Diagnostic]:
    result = check_text(HEADER + text, passes=False)
    assert not result.errors, result.diagnostics
    return rewards.run(result.program, result.context)


def found(text: str, code: str) -> list[Diagnostic]:
    return [d for d in diagnose(text) if d.code == code]


def test_a_clean_reward_has_no_diagnostics() -> None:
    text = walk(APPROACH, "shape align = -abs(g1.pelvis.pos.y - low_wall.pos.y) scale 0.3 m clip [-3, 0] weight 0.2;",
                "penalty effort = sum_sq(g1.action) weight 0.01;")
    assert diagnose(text) == []


def test_missing_and_several_main_terms() -> None:
    [missing] = found(walk("shape approach = -abs(g1.pelvis.pos.x - stop_x) scale 1 m clip [-4, 0];"), "GH301")
    assert missing.severity is Severity.ERROR and "no `main` term" in missing.message
    [no_reward] = found(walk(reward=False), "GH301")
    assert "has no reward" in no_reward.message and no_reward.span.line == 7
    several = found(walk(APPROACH, "main stay = g1.pelvis.pos.z - 0.7 m scale 0.1 m clip [-1, 0];"), "GH302")
    assert [d.span.line for d in several] == [11] and several[0].labels[0].span.line == 10
    assert found(walk(APPROACH), "GH301") == found(walk(APPROACH), "GH302") == []


def test_unbounded_term_points_at_the_division() -> None:
    [diagnostic] = found(walk(APPROACH, "shape near = 1 / dist(g1.pelvis, ball) scale 1 / 1 m weight 0.1;"), "GH303")
    assert "[0.0" in diagnostic.message and diagnostic.message.endswith("inf]")
    assert "divisor can be 0" in diagnostic.labels[0].message
    clipped = walk(APPROACH, "shape near = 1 / dist(g1.pelvis, ball) scale 1 / 1 m clip [0, 5] weight 0.1;")
    bounded = walk(APPROACH, "shape near = exp(-dist(g1.pelvis, ball) / 0.5 m) weight 0.1;")
    assert found(clipped, "GH303") == found(bounded, "GH303") == []


def test_unbounded_term_inside_its_gate_is_judged_where_the_gate_holds() -> None:
    gated = walk(APPROACH, "shape push = 1 / (g1.pelvis.pos.x - 1 m) scale 1 / 1 m weight 0.1 when g1.pelvis.pos.x > 2 m;")
    assert found(gated, "GH303") == []


def test_constant_terms_by_bounds_and_by_sampling() -> None:
    [saturated] = found(walk(APPROACH, "shape lift = clip(g1.pelvis.pos.z, 4 m, 5 m) scale 1 m weight 0.1;"), "GH304")
    assert "always 4" in saturated.message and "interval bounds" in saturated.message
    [cancelled] = found(walk(APPROACH, "shape nothing = g1.pelvis.pos.x - g1.pelvis.pos.x scale 1 m weight 0.1;"), "GH304")
    assert "sampled states" in cancelled.message
    slow = walk(APPROACH, "penalty nudge = norm_xy(ball.vel) scale 0.1 m/s clip [0, 2] weight 0.1;")
    assert found(slow, "GH304") == []
    bonus = walk(APPROACH, "shape alive = 1 when g1.pelvis.pos.z > 0.5 m weight 0.1;")
    assert found(bonus, "GH304") == []


def test_a_term_that_dominates_the_main_term() -> None:
    [diagnostic] = found(walk(APPROACH, "shape align = -abs(g1.pelvis.pos.y) scale 0.02 m;"), "GH305")
    assert "275 per second" in diagnostic.message and "68.8x" in diagnostic.message and "0.0145" in diagnostic.help
    fine = walk(APPROACH, "shape align = -abs(g1.pelvis.pos.y) scale 0.3 m clip [-3, 0] weight 0.2;")
    assert found(fine, "GH305") == []


def test_constant_gates_always_and_never() -> None:
    always = walk(APPROACH, "shape up = g1.pelvis.pos.z - 0.7 m scale 0.1 m clip [-1, 0] when g1.pelvis.pos.z > -1 m;")
    [diagnostic] = found(always, "GH306")
    assert "always holds" in diagnostic.message and "unnecessary" in diagnostic.help
    never = walk(APPROACH, "shape up = g1.pelvis.pos.z - 0.7 m scale 0.1 m clip [-1, 0] when g1.pelvis.pos.z > 3 m;")
    assert "never holds" in found(never, "GH306")[0].message
    contradictory = walk(APPROACH, "shape up = g1.pelvis.pos.x scale 1 m clip [-1, 0] when g1.pelvis.pos.x > 2 m and g1.pelvis.pos.x < 1 m;")
    assert "never holds" in found(contradictory, "GH306")[0].message
    near = walk(APPROACH, "shape touch = g1.pelvis.pos.x scale 1 m clip [-1, 1] when dist(g1.pelvis, ball) < 0.3 m;")
    assert found(near, "GH306") == []


def test_height_without_a_target() -> None:
    [diagnostic] = found(walk(APPROACH, "shape tall = g1.pelvis.pos.z scale 1 m weight 0.1;"), "GH307")
    assert "g1.pelvis.pos.z" in diagnostic.message and "1.75 m" in diagnostic.message
    clearance = walk(APPROACH, "shape clear = min(g1.left_foot.pos.z, g1.right_foot.pos.z) scale 0.1 m weight 0.1;")
    assert len(found(clearance, "GH307")) == 1
    for fixed in (
        "shape tall = -abs(g1.pelvis.pos.z - 0.75 m) scale 0.1 m clip [-3, 0] weight 0.1;",
        "shape tall = clip(g1.pelvis.pos.z - 0.6 m, -1 m, 0 m) scale 1 m weight 0.1;",
        "shape tall = exp(-sq((g1.pelvis.pos.z - 0.75 m) / 0.1 m)) weight 0.1;",
        "penalty low = -g1.pelvis.pos.z scale 1 m weight 0.1;",
    ):
        assert found(walk(APPROACH, fixed), "GH307") == [], fixed


def test_one_sided_lateral_terms() -> None:
    signed = walk(APPROACH, "shape align = -(g1.pelvis.pos.y - ball.pos.y) scale 0.5 m clip [-2, 2] weight 0.2;")
    [diagnostic] = found(signed, "GH308")
    assert "falls" in diagnostic.message and "-y" in diagnostic.message
    one_sided = walk(APPROACH, "shape align = min(g1.pelvis.pos.y - ball.pos.y, 0 m) scale 1 m clip [-1, 1] weight 0.2;")
    assert "rises" in found(one_sided, "GH308")[0].message
    for fixed in (
        "shape align = -abs(g1.pelvis.pos.y - ball.pos.y) scale 0.5 m clip [-3, 0] weight 0.2;",
        "shape align = exp(-sq((g1.pelvis.pos.y - ball.pos.y) / 0.5 m)) weight 0.2;",
        "shape near = -dist_xy(g1.pelvis, ball) scale 1 m clip [-5, 0] weight 0.2;",
    ):
        assert found(walk(APPROACH, fixed), "GH308") == [], fixed


def test_redundant_terms() -> None:
    double = walk(APPROACH, "shape progress = -abs(stop_x - g1.pelvis.pos.x) scale 0.5 m clip [-8, 0] weight 0.3;")
    [diagnostic] = found(double, "GH309")
    assert "`progress` is the same signal as `approach`" in diagnostic.message
    opposite = walk(APPROACH, "shape regress = abs(g1.pelvis.pos.x - stop_x) scale 2 m clip [0, 2] weight 0.1;")
    assert "opposite" in found(opposite, "GH309")[0].message
    different = walk(APPROACH, "shape progress = -abs(g1.pelvis.pos.x - stop_x) scale 0.5 m clip [-1, 0] weight 0.3;")
    assert found(different, "GH309") == []


def test_the_specs_and_examples_have_no_reward_diagnostics() -> None:
    for path in sorted((REPO / "specs").glob("*.genhrl")) + sorted((REPO / "examples").glob("*.genhrl")):
        result = check_path(path, passes=False)
        assert result.program is not None, path
        assert rewards.run(result.program, result.context) == [], path


def test_the_semantic_passes_are_fast_enough() -> None:
    """Both semantic passes on the 18-skill obstacle course, in CPU time (a loose regression bound)."""
    result = check_path(REPO / "specs" / "obstacle_course.genhrl", passes=False)
    assert len(result.program.skills) >= 12
    start = time.process_time()
    rewards.run(result.program, result.context)
    predicates.run(result.program, result.context)
    assert time.process_time() - start < 0.4
