"""The hierarchy pass (GH5xx): each check on a spec that trips it and on one that does not."""

from __future__ import annotations

from pathlib import Path

import pytest

from genhrl_dsl.check import check_path, check_text
from genhrl_dsl.check.passes import hierarchy
from genhrl_dsl.diagnostics import Applicability, Diagnostic, Severity
from tests.conftest import requires_g1

pytestmark = requires_g1

REPO = Path(__file__).resolve().parents[1]
HEADER = """genhrl 0.1;
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
scene course { object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; } }
"""


def skill(name: str, level: int, *, children: tuple[str, ...] = (), after: str | None = None, success: bool = True, extra: str = "") -> str:
    lines = [f"skill {name} level {level} {{"]
    if children:
        lines.append(f"  children [{', '.join(children)}];")
    if after:
        lines.append(f"  init after {after};")
    if extra:
        lines.append(f"  {extra}")
    if success:
        lines.append("  success g1.pelvis.pos.x > 1 m for 0.5 s;")
    lines.append("}")
    return "\n".join(lines) + "\n"


def diagnose(*skills: str) -> list[Diagnostic]:
    result = check_text(HEADER + "".join(skills), passes=False)
    assert not result.errors, result.diagnostics
    return hierarchy.run(result.program, result.context)


def codes(diagnostics: list[Diagnostic]) -> list[str]:
    return sorted(d.code for d in diagnostics)


# A clean three-level task: every first child after the previous branch's last leaf.
CLEAN = (
    skill("task", 2, children=("cross", "push")),
    skill("cross", 1, children=("approach", "jump")),
    skill("push", 1, children=("reach", "shove"), after="cross"),
    skill("approach", 0),
    skill("jump", 0, after="approach"),
    skill("reach", 0, after="jump"),
    skill("shove", 0, after="reach"),
)


def test_a_clean_hierarchy_has_no_diagnostics() -> None:
    assert diagnose(*CLEAN) == []


def test_the_obstacle_course_is_clean_and_runs_its_primitives_in_order() -> None:
    result = check_path(REPO / "specs" / "obstacle_course.genhrl", passes=False)
    assert hierarchy.run(result.program, result.context) == []
    sequences = hierarchy.execution_sequences(result.program)
    assert sequences[2] == ["obstacle_course"]
    assert sequences[1] == ["jump_over_low_wall", "push_large_sphere_to_high_wall", "kick_small_sphere_past_block", "jump_onto_block"]
    assert len(sequences[0]) == 13
    assert sequences[0][3:5] == ["land_stably_after_low_wall", "walk_to_large_sphere"]


def test_a_cycle_is_reported_once_with_its_links() -> None:
    found = diagnose(
        skill("a", 1, children=("b", "leaf_a")),
        skill("b", 1, children=("a", "leaf_b")),
        skill("leaf_a", 0),
        skill("leaf_b", 0),
    )
    assert codes(found) == ["GH501"]
    assert "a -> b -> a" in found[0].message
    assert [label.message for label in found[0].labels] == ["`a` runs `b`"]


def test_a_skill_listing_itself_is_a_cycle() -> None:
    found = diagnose(skill("a", 1, children=("a", "leaf")), skill("leaf", 0))
    assert codes(found) == ["GH501"]
    assert "a -> a" in found[0].message


def test_find_cycles_on_an_acyclic_diamond_finds_none() -> None:
    result = check_text(HEADER + "".join(CLEAN), passes=False)
    assert hierarchy.find_cycles({s.name: s for s in result.program.skills}) == []


def test_a_child_two_levels_down_breaks_level_discipline() -> None:
    found = diagnose(skill("task", 2, children=("walk",)), skill("walk", 0))
    assert codes(found) == ["GH502"]
    assert "children of level-2 `task` are level 1" in found[0].message
    assert found[0].labels[0].message == "`walk` is declared level 0 here"


def test_a_primitive_with_children() -> None:
    found = diagnose(skill("walk", 0, children=("step",)), skill("step", 0))
    assert codes(found) == ["GH502"]
    assert "`walk` is level 0 (a primitive, it outputs joint targets) but has children" in found[0].message
    assert "level 1" in found[0].help


def test_a_composite_without_children() -> None:
    found = diagnose(skill("idle", 1))
    assert codes(found) == ["GH502"]
    assert "`idle` is level 1 but has no children" in found[0].message
    assert found[0].fix.edits[0].replacement == "0" and found[0].fix.applicability is Applicability.UNSAFE


def test_an_unlisted_primitive_is_an_orphan_only_beside_composites() -> None:
    found = diagnose(*CLEAN, skill("land", 0))
    assert codes(found) == ["GH503"]
    assert found[0].severity is Severity.WARNING
    assert diagnose(skill("walk", 0), skill("jump", 0, after="walk")) == []


def test_a_composite_root_below_the_top_level_is_an_error() -> None:
    found = diagnose(*CLEAN, skill("kick", 1, children=("swing",)), skill("swing", 0))
    assert codes(found) == ["GH504"]
    assert "`kick` (level 1) has no parent, but the task is level 2" in found[0].message


def test_init_after_a_skill_that_does_not_run_just_before() -> None:
    skills = list(CLEAN)
    skills[5] = skill("reach", 0, after="approach")
    found = diagnose(*skills)
    assert codes(found) == ["GH505"]
    assert "`reach` runs right after `jump`, not after `approach`" in found[0].message
    assert found[0].fix.edits[0].replacement == "jump"


def test_the_first_skill_of_a_level_cannot_start_after_another() -> None:
    skills = list(CLEAN)
    skills[1] = skill("cross", 1, children=("approach", "jump"), after="push")
    skills[2] = skill("push", 1, children=("reach", "shove"), extra="init default;")
    found = diagnose(*skills)
    assert codes(found) == ["GH505"]
    assert "`cross` is the first level-1 skill to run, yet starts after `push`" in found[0].message
    assert found[0].fix.edits[0].replacement == "init default;"


def test_a_skill_without_init_after_another_would_start_from_the_keyframe() -> None:
    skills = list(CLEAN)
    skills[6] = skill("shove", 0)
    text = HEADER + "".join(skills)
    found = diagnose(*skills)
    assert codes(found) == ["GH505"]
    assert "`shove` runs right after `reach` but has no `init`" in found[0].message
    (edit,) = found[0].fix.edits
    fixed = text[: edit.span.start] + edit.replacement + text[edit.span.end :]
    assert "skill shove level 0 {\n  init after reach;\n  success" in fixed
    result = check_text(fixed, passes=False)
    assert hierarchy.run(result.program, result.context) == []


def test_init_after_itself_or_another_level_is_invalid() -> None:
    skills = list(CLEAN)
    skills[4] = skill("jump", 0, after="jump")
    skills[5] = skill("reach", 0, after="cross")
    found = diagnose(*skills)
    assert codes(found) == ["GH508", "GH508"]
    assert all(d.severity is Severity.ERROR for d in found)


def test_every_skill_but_a_composite_root_needs_a_success() -> None:
    skills = list(CLEAN)
    skills[0] = skill("task", 2, children=("cross", "push"), success=False)
    assert diagnose(*skills) == []
    skills[3] = skill("approach", 0, success=False)
    found = diagnose(*skills)
    assert codes(found) == ["GH506"]
    assert "`approach` has no `success`" in found[0].message


def test_a_composite_skill_reading_the_action() -> None:
    effort = "reward { main go = g1.pelvis.pos.x scale 1 m clip [0, 1]; penalty effort = sum_sq(g1.action) weight 0.01; }"
    skills = list(CLEAN)
    skills[1] = skill("cross", 1, children=("approach", "jump"), extra=effort)
    found = diagnose(*skills)
    assert codes(found) == ["GH507"]
    skills = list(CLEAN)
    skills[3] = skill("approach", 0, extra=effort)
    assert diagnose(*skills) == []


def test_a_child_listed_by_two_parents() -> None:
    found = diagnose(
        skill("task", 2, children=("cross", "push")),
        skill("cross", 1, children=("approach", "jump")),
        skill("push", 1, children=("approach", "shove"), after="cross"),
        skill("approach", 0),
        skill("jump", 0, after="approach"),
        skill("shove", 0),
    )
    assert codes(found) == ["GH509"]
    assert found[0].labels[0].message == "first listed here"


@pytest.mark.parametrize("name", ["skill-cycle", "level-discipline", "init-after-not-previous", "missing-success"])
def test_codes_document_themselves(name: str) -> None:
    from genhrl_dsl.diagnostics import lookup_code

    info = lookup_code(name)
    assert info is not None and info.category == "hierarchy"
    for section in ("## What it does", "## Why is this bad", "## Example", "## Use instead"):
        assert section in info.doc
