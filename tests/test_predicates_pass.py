"""The predicate pass (GH4xx): each check on a spec that trips it and on one that does not."""

from __future__ import annotations

from pathlib import Path

from genhrl_dsl.check import check_path, check_text
from genhrl_dsl.check.passes import predicates
from genhrl_dsl.diagnostics import Diagnostic, Severity
from tests.conftest import requires_g1

pytestmark = requires_g1

REPO = Path(__file__).resolve().parents[1]
HEADER = """genhrl 0.1;
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
scene course {
  object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
  object block : box { size [0.5, 0.5, 0.5] m; pos [9, 0, 0.25] m; static; }
  object ball : sphere { radius 0.2 m; pos [6, 0, 0.2] m; mass 1 kg; free; }
}
"""
UP = "g1.pelvis.pos.z > 0.6 m"
APPROACH = "main approach = -abs(g1.pelvis.pos.x - 2.6 m) scale 1 m clip [-4, 0];"
FELL = "failure fell: g1.pelvis.pos.z < 0.35 m;"


def skill(name: str = "walk", *, success: str | None = f"abs(g1.pelvis.pos.x - 2.6 m) < 0.15 m and {UP} for 1 s",
          failures: tuple[str, ...] = (FELL,), reward: str = APPROACH, extra: str = "", timeout: str = "10 s") -> str:
    lines = [f"skill {name} level 0 {{", f"  {extra}" if extra else "", f"  reward {{ {reward} }}"]
    lines += [f"  success {success};"] if success else []
    lines += [f"  {f}" for f in failures] + [f"  timeout {timeout};", "}"]
    return "\n".join(line for line in lines if line) + "\n"


def diagnose(text: str) -> list[Diagnostic]:
    result = check_text(HEADER + text, passes=False)
    assert not result.errors, result.diagnostics
    return predicates.run(result.program, result.context)


def found(text: str, code: str) -> list[Diagnostic]:
    return [d for d in diagnose(text) if d.code == code]


def test_a_clean_skill_has_no_diagnostics() -> None:
    assert diagnose(skill()) == []


def test_contacts_of_the_whole_robot_and_of_one_body_together() -> None:
    touch = "contact(g1, low_wall) and not contact(g1.pelvis, low_wall)"
    text = skill(success=f"{touch} and {UP} for 1 s", failures=(FELL, "failure sat: contact(g1.pelvis, floor);"),
                 reward=f"main near = -dist_xy(g1, low_wall) scale 1 m clip [-4, 0]; shape hit = 1 when {touch} weight 0.1;")
    assert diagnose(text) == []


def test_unreachable_success() -> None:
    [high] = found(skill(success="g1.pelvis.pos.z > 2.5 m for 1 s"), "GH401")
    assert high.severity is Severity.ERROR and "[0, 1.75]" in high.labels[0].message
    [contradiction] = found(skill(success="g1.pelvis.pos.x > 5 m and g1.pelvis.pos.x < 4 m for 1 s"), "GH401")
    assert "can never succeed" in contradiction.message
    [constant] = found(skill(success="low_wall.top.z > 1 m for 1 s"), "GH401")
    assert "does not depend on the state" in constant.message and "always false" in constant.message
    apart = "contact(g1.torso_link, low_wall) and g1.pelvis.pos.x < 1 m for 1 s"
    assert len(found(skill(success=apart), "GH401")) == 1
    assert found(skill(success=f"g1.pelvis.pos.z > 1.2 m and {UP} for 1 s"), "GH401") == []


def test_success_already_true_at_the_start() -> None:
    [start] = found(skill(success="g1.pelvis.pos.z > 0.5 m and upright(g1, 20 deg) for 1 s"), "GH402")
    assert "keyframe" in start.message and "g1.pelvis.pos.z = 0.755" in start.message
    assert found(skill(), "GH402") == []
    walk = skill("walk")
    after = skill("stay", success=f"g1.pelvis.pos.x > 2 m and {UP} for 1 s", extra="init after walk;")
    [inherited] = found(walk + after, "GH402")
    assert "wherever `walk`" in inherited.message
    onward = skill("go", success=f"g1.pelvis.pos.x > 3 m and {UP} for 1 s", extra="init after walk;")
    assert found(walk + onward, "GH402") == []


def test_success_and_failure_at_once() -> None:
    [overlap] = found(skill(success="g1.pelvis.pos.x > 3.8 m for 1 s"), "GH403")
    assert "failure `fell`" in overlap.message and "g1.pelvis.pos.z = 0." in overlap.message
    assert overlap.labels[0].message.startswith("this failure")
    bumped = "failure bumped: contact(g1.torso_link, low_wall);"
    away = skill(success=f"abs(g1.pelvis.pos.x - 2.4 m) < 0.15 m and {UP} for 1 s", failures=(FELL, bumped))
    assert found(away, "GH403") == []
    close = skill(success=f"abs(g1.pelvis.pos.x - 2.9 m) < 0.1 m and {UP} for 1 s", failures=(FELL, bumped))
    assert len(found(close, "GH403")) == 1


def test_dwell_at_least_the_timeout() -> None:
    [diagnostic] = found(skill(success=f"{UP} and g1.pelvis.pos.x > 1 m for 12 s"), "GH404")
    assert diagnostic.severity is Severity.ERROR and diagnostic.labels[0].message == "the timeout"
    assert found(skill(success=f"{UP} and g1.pelvis.pos.x > 1 m for 9 s"), "GH404") == []


def test_velocity_thresholds_need_a_dwell() -> None:
    rushed = "failure rushed: norm_xy(g1.pelvis.vel) > 4 m/s;"
    [diagnostic] = found(skill(failures=(FELL, rushed)), "GH405")
    assert "failure `rushed`" in diagnostic.message
    assert found(skill(failures=(FELL, "failure rushed: norm_xy(g1.pelvis.vel) > 4 m/s for 0.2 s;")), "GH405") == []


def test_short_success_dwell_of_a_primitive_skill() -> None:
    [short] = found(skill(success=f"abs(g1.pelvis.pos.x - 2.6 m) < 0.15 m and {UP} for 0.2 s"), "GH406")
    assert "0.2 s" in short.message
    [none] = found(skill(success=f"abs(g1.pelvis.pos.x - 2.6 m) < 0.15 m and {UP}"), "GH406")
    assert "no `for` dwell" in none.message
    kicked = skill(success="ball.pos.x > block.back.x", reward="main kick = ball.pos.x - block.back.x scale 1 m clip [-5, 0];")
    assert found(kicked, "GH406") == []


def test_success_while_fallen() -> None:
    [diagnostic] = found(skill(success="g1.pelvis.pos.x > 3.8 m and upright(g1, 20 deg) for 1 s", failures=()), "GH407")
    assert "0.35 m" in diagnostic.message and "g1.pelvis.pos.z > 0.6 m" in diagnostic.help
    torso = skill(success="g1.pelvis.pos.x > 3.8 m and g1.torso_link.pos.z > 0.9 m for 1 s", failures=())
    assert found(torso, "GH407") == []
    covered = skill(success="g1.pelvis.pos.x > 3.8 m for 1 s")
    assert found(covered, "GH407") == [] and len(found(covered, "GH403")) == 1


def test_missing_lateral_component_to_a_narrow_target() -> None:
    reach = "main reach = -abs(g1.pelvis.pos.x - block.front.x) scale 1 m clip [-4, 0];"
    text = skill(success=f"abs(g1.pelvis.pos.x - (block.front.x - 0.4 m)) < 0.2 m and {UP} for 1 s", reward=reach)
    assert sorted(d.span.line for d in found(text, "GH408")) == [9, 10]
    lateral = f"abs(g1.pelvis.pos.x - (block.front.x - 0.4 m)) < 0.2 m and abs(g1.pelvis.pos.y - block.pos.y) < 0.3 m and {UP} for 1 s"
    align = reach + " shape align = -abs(g1.pelvis.pos.y - block.pos.y) scale 0.3 m clip [-3, 0] weight 0.2;"
    assert found(skill(success=lateral, reward=align), "GH408") == []
    wide = skill(success=f"g1.pelvis.pos.x > low_wall.back.x + 0.5 m and {UP} for 1 s")
    assert found(wide, "GH408") == []


def test_failure_already_true_at_the_start() -> None:
    [diagnostic] = found(skill(success="g1.pelvis.pos.x > 2 m and g1.pelvis.pos.z > 0.8 m for 1 s",
                               failures=("failure low: g1.pelvis.pos.z < 0.8 m;",)), "GH409")
    assert diagnostic.severity is Severity.ERROR and "every episode ends at once" in diagnostic.message
    assert found(skill(), "GH409") == []


def test_parent_success_not_reached_by_its_last_child() -> None:
    def parent(success: str) -> str:
        return f"skill cross level 1 {{\n  children [walk, jump];\n  success {success};\n}}\n"

    children = skill("walk") + skill("jump", success=f"g1.pelvis.pos.x > low_wall.back.x + 0.5 m and {UP} for 1 s",
                                      extra="init after walk;")
    [diagnostic] = found(parent(f"g1.pelvis.pos.x > low_wall.back.x + 1.5 m and {UP} for 1 s") + children, "GH410")
    assert "`jump`" in diagnostic.message and diagnostic.labels[0].message == "the last child's success"
    assert found(parent("g1.pelvis.pos.x > low_wall.back.x + 0.2 m for 1 s") + children, "GH410") == []
    assert found(parent(f"g1.pelvis.pos.x > low_wall.back.x + 0.5 m and {UP} for 1 s") + children, "GH410") == []


def test_the_specs_and_examples_have_no_predicate_diagnostics() -> None:
    for path in sorted((REPO / "specs").glob("*.genhrl")) + sorted((REPO / "examples").glob("*.genhrl")):
        result = check_path(path, passes=False)
        assert result.program is not None, path
        assert predicates.run(result.program, result.context) == [], path
