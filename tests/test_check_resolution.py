"""Resolution and lowering: what the checker makes of a spec, read off the IR it builds.

Each test writes a small spec, checks it without the analysis passes and asserts the computed
values: SI conversions, folded scene geometry, the shape of lowered expressions, explicit
defaults, the training order and the fixes offered for misspelt names.
"""

from __future__ import annotations

import math

import pytest

from genhrl_dsl.check import check_path, check_text, ir
from genhrl_dsl.check.units import ANGULAR_VELOCITY, LENGTH, VELOCITY
from genhrl_dsl.diagnostics import Applicability
from tests.conftest import REPO, requires_g1

pytestmark = requires_g1

ROBOT = "robot g1 : unitree_g1 { ctrl_dt 0.02 s; }"
SCENE = """scene course {
  object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
  object turned_wall : box { size [0.3, 5.0, 0.5] m; pos [9.0, 0, 0.25] m; euler [0, 0, 90] deg; static; }
  object ball : sphere { radius 20 cm; pos [6.0, 0, 0.2] m; mass 0.5 kg; free; }
  object crate : box { size [0.4, 0.4, 0.4] m; pos [12.0, 2.0, 0.2] m; mass 2 kg; free; }
}"""
REWARD = "reward { main go = g1.pelvis.pos.x scale 1 m clip [-1, 1]; }"


def spec(*skill_lines: str, scene: str = SCENE, extra: str = "") -> str:
    body = "\n  ".join(skill_lines)
    return f"genhrl 0.1;\n{ROBOT}\n{scene}\nskill probe level 0 {{\n  {body}\n}}\n{extra}"


def program(text: str) -> ir.Program:
    result = check_text(text, "probe.genhrl", passes=False)
    assert not result.errors, [f"{d.code} {d.message}" for d in result.errors]
    return result.program


def success(predicate: str, *lets: str) -> ir.Expr:
    """The lowered success predicate of a one-skill spec."""
    return program(spec(*lets, REWARD, f"success {predicate};")).skill("probe").success.expr


def errors(text: str) -> list:
    result = check_text(text, "probe.genhrl", passes=False)
    assert result.program is None
    return result.errors


# ---------------------------------------------------------------- units


@pytest.mark.parametrize(
    ("quantity", "si_value", "dimension"),
    [
        ("75 cm", 0.75, LENGTH),
        ("750 mm", 0.75, LENGTH),
        ("50 cm/s", 0.5, VELOCITY),
        ("2 m/s", 2.0, VELOCITY),
        ("90 deg/s", math.pi / 2, ANGULAR_VELOCITY),
    ],
)
def test_quantities_are_converted_to_si(quantity: str, si_value: float, dimension) -> None:
    left = {LENGTH: "g1.pelvis.pos.z", VELOCITY: "norm(g1.pelvis.vel)", ANGULAR_VELOCITY: "norm(g1.pelvis.angvel)"}
    expr = success(f"{left[dimension]} < {quantity}")
    assert isinstance(expr, ir.Compare)
    assert expr.right.value == pytest.approx(si_value)
    assert expr.right.type.dimension == dimension


def test_angles_become_radians() -> None:
    expr = success("upright(g1.torso, 20 deg)")
    assert expr.right.value == pytest.approx(math.radians(20))


def test_a_vector_unit_converts_every_element() -> None:
    scene = "scene s { object block : box { size [50, 50, 50] cm; pos [300, 0, 25] cm; static; } }"
    block = program(spec(REWARD, "success g1.pelvis.pos.x > block.back.x;", scene=scene)).object("block")
    assert block.size == pytest.approx((0.5, 0.5, 0.5))
    assert block.pos == pytest.approx((3.0, 0.0, 0.25))


@pytest.mark.parametrize("left", ["g1.pelvis.pos.z", "norm(g1.pelvis.vel)", "tilt(g1)", "ball.pos.x - low_wall.pos.x"])
def test_a_bare_zero_adapts_to_any_dimension(left: str) -> None:
    expr = success(f"{left} > 0")
    assert isinstance(expr, ir.Compare) and expr.right.value == 0.0


def test_any_other_plain_number_is_dimensionless() -> None:
    assert [d.code for d in errors(spec(REWARD, "success g1.pelvis.pos.z > 0.7;"))] == ["GH201"]


def test_zero_added_to_a_length_keeps_the_length() -> None:
    expr = success("0 + g1.pelvis.pos.z > 0.5 m")
    assert expr.left.type.dimension == LENGTH


# ---------------------------------------------------------------- scene geometry


@pytest.mark.parametrize(
    ("attribute", "value"),
    [
        ("low_wall.top.z", 0.5),
        ("low_wall.bottom.z", 0.0),
        ("low_wall.front.x", 3.0),
        ("low_wall.back.x", 3.3),
        ("low_wall.left.y", 2.5),
        ("low_wall.size.y", 5.0),
        ("low_wall.back.x + 0.5 m", 3.8),
        ("ball.radius", 0.2),
        ("turned_wall.front.x", 6.5),
        ("turned_wall.left.y", 0.15),
        ("turned_wall.size.y", 5.0),
    ],
)
def test_static_geometry_folds_to_constants(attribute: str, value: float) -> None:
    expr = success(f"g1.pelvis.pos.x > {attribute}")
    assert isinstance(expr.right, ir.Const) and not expr.right.literal
    assert expr.right.value == pytest.approx(value)


def test_a_static_object_is_still_and_keeps_its_up_axis() -> None:
    scene = "scene s { object plank : box { size [2, 0.2, 0.1] m; pos [3, 0, 0.1] m; euler [90, 0, 0] deg; static; } }"
    reward = "reward { main go = g1.pelvis.pos.x - plank.pos.x scale 1 m clip [-4, 0]; }"
    probe = program(spec(reward, "success dot(g1.torso.up, plank.up) > 0.9 and norm(plank.vel) < 1 m/s;", scene=scene)).skill("probe")
    tilt, speed = probe.success.expr.left, probe.success.expr.right
    assert tilt.left.args[1].value == pytest.approx((0.0, -1.0, 0.0))
    assert speed.left.args[0].value == (0.0, 0.0, 0.0)


def test_free_objects_are_read_from_the_state() -> None:
    expr = success("ball.pos.z > 0.1 m and ball.top.z < 1 m and norm(ball.vel) < 1 m/s")
    height, top = expr.left.left.left, expr.left.right.left
    assert isinstance(height, ir.Component) and height.index == 2
    assert (height.operand.quantity, height.operand.target) == ("object_pos", "ball")
    offset = top.operand
    assert offset.op == "add" and offset.left.quantity == "object_pos"
    assert offset.right.value == pytest.approx((0.0, 0.0, 0.2))
    speed = expr.right.left
    assert (speed.op, speed.args[0].quantity, speed.args[0].target) == ("norm", "object_vel", "ball")


MARKER_SCENE = "scene s { object goal : sphere { radius 0.1 m; pos [4, 1, 1.5] m; marker; } }"


def test_a_marker_is_fixed_and_its_geometry_folds_to_constants() -> None:
    reward = "reward { main go = -dist_xy(g1, goal) scale 1 m clip [-5, 0]; }"
    result = program(spec(reward, "success g1.pelvis.pos.x > goal.front.x and norm(goal.vel) < 1 m/s;", scene=MARKER_SCENE))
    goal = result.object("goal")
    assert (goal.marker, goal.movable, goal.mass) == (True, False, None)
    front, speed = result.skill("probe").success.expr.left.right, result.skill("probe").success.expr.right.left
    assert isinstance(front, ir.Const) and front.value == pytest.approx(3.9)
    assert speed.args[0].value == (0.0, 0.0, 0.0)
    assert result.skill("probe").observe == ()
    assert ir.Program.model_validate_json(result.model_dump_json()).object("goal").marker


def test_a_marker_has_no_mass_and_no_contacts() -> None:
    (mass,) = errors(spec(REWARD, "success goal.mass > 1 kg;", scene=MARKER_SCENE))
    assert (mass.code, mass.message) == ("GH106", "marker `goal` has no mass")
    (touch,) = errors(spec(REWARD, "success contact(g1.left_ankle_roll_link, goal);", scene=MARKER_SCENE))
    assert touch.code == "GH207" and "never collides" in touch.message
    assert touch.help == "to reach the marker, compare a distance, e.g. `dist(g1.left_ankle_roll_link, goal) < 0.1 m`"


# ---------------------------------------------------------------- expressions


def test_a_let_is_inlined_where_it_is_used() -> None:
    expr = success("gap > 0.5 m and g1.pelvis.pos.x < stop_x", "let stop_x = low_wall.front.x - 0.4 m;", "let gap = g1.pelvis.pos.x - low_wall.back.x;")
    gap, stop = expr.left.left, expr.right.right
    assert isinstance(gap, ir.Binary) and gap.op == "sub"
    assert (gap.left.operand.quantity, gap.left.operand.target, gap.left.index) == ("body_pos", "pelvis", 0)
    assert gap.right.value == pytest.approx(3.3)
    assert isinstance(stop, ir.Const) and stop.value == pytest.approx(2.6)


def test_an_error_in_a_let_is_reported_once_not_at_every_use() -> None:
    text = spec("let stop_x = low_wal.front.x - 0.4 m;", REWARD, "success g1.pelvis.pos.x > stop_x and g1.pelvis.pos.x < stop_x + 1 m;")
    assert [(d.code, d.message) for d in errors(text)] == [("GH101", "unknown name `low_wal`")]


def test_a_comparison_chain_becomes_a_conjunction() -> None:
    expr = success("0.3 m < g1.pelvis.pos.z <= 90 cm")
    assert isinstance(expr, ir.Binary) and expr.op == "and"
    low, high = expr.left, expr.right
    assert (low.op, low.left.value, low.right.index) == ("lt", 0.3, 2)
    assert (high.op, high.left.index, high.right.value) == ("le", 2, pytest.approx(0.9))


@pytest.mark.parametrize(("part", "body"), [("g1", "pelvis"), ("g1.torso", "torso_link"), ("g1.left_knee_link", "left_knee_link")])
def test_upright_lowers_to_a_tilt_below_the_limit(part: str, body: str) -> None:
    expr = success(f"upright({part}, 15 deg)")
    assert isinstance(expr, ir.Compare) and expr.op == "lt"
    assert expr.left.op == "tilt"
    assert (expr.left.args[0].quantity, expr.left.args[0].target) == ("body_up", body)
    assert expr.right.value == pytest.approx(math.radians(15))


def test_contact_resolves_its_body_and_object() -> None:
    expr = success("contact(g1.left_ankle_roll_link, floor) or contact(g1, low_wall)")
    assert (expr.left.robot_body, expr.left.other) == ("left_ankle_roll_link", "floor")
    assert (expr.right.robot_body, expr.right.other) == (None, "low_wall")


def test_contact_on_a_body_without_a_collision_geom_is_an_error() -> None:
    (error,) = errors(spec(REWARD, "success contact(g1.left_ankle_pitch_link, floor);"))
    assert error.code == "GH207"
    assert "left_ankle_pitch_link" in error.message
    assert "left_ankle_roll_link" in error.help


# ---------------------------------------------------------------- did-you-mean


@pytest.mark.parametrize(
    ("predicate", "typo", "code", "replacement"),
    [
        ("g1.pelvis.pos.x > low_wal.back.x", "low_wal", "GH101", "low_wall"),
        ("g1.pelvsi.pos.z > 0.5 m", "pelvsi", "GH102", "pelvis"),
        ("g1.left_ankle_rol_link.pos.z > 0.1 m", "left_ankle_rol_link", "GH102", "left_ankle_roll_link"),
        ("uprigth(g1, 20 deg)", "uprigth", "GH101", "upright"),
    ],
)
def test_a_misspelt_name_gets_a_fix_on_its_span(predicate: str, typo: str, code: str, replacement: str) -> None:
    text = spec(REWARD, f"success {predicate};")
    (error,) = errors(text)
    assert error.code == code
    (edit,) = error.fix.edits
    assert text[edit.span.start : edit.span.end] == typo
    assert edit.replacement == replacement
    assert error.fix.applicability.rank >= Applicability.UNSAFE.rank


def test_a_unique_suggestion_is_a_safe_fix() -> None:
    (error,) = errors(spec(REWARD, "success g1.pelvis.pos.x > low_wal.back.x;"))
    assert error.fix.applicability is Applicability.SAFE


# ---------------------------------------------------------------- durations and defaults


def test_durations_become_control_steps() -> None:
    probe = program(spec(REWARD, "success g1.pelvis.pos.x > 1 m for 0.5 s;", "failure fell: g1.pelvis.pos.z < 0.35 m for 100 ms;", "timeout 6000 ms;")).skill("probe")
    assert (probe.success.dwell, probe.success.dwell_steps) == (0.5, 25)
    assert (probe.failures[0].dwell, probe.failures[0].dwell_steps) == (pytest.approx(0.1), 5)
    assert (probe.timeout, probe.timeout_steps) == (6.0, 300)


def test_steps_follow_the_control_step() -> None:
    text = spec(REWARD, "success g1.pelvis.pos.x > 1 m for 0.48 s;").replace("ctrl_dt 0.02 s", "ctrl_dt 0.04 s")
    result = program(text)
    assert (result.robot.ctrl_dt, result.robot.substeps) == (0.04, 10)
    assert result.skill("probe").success.dwell_steps == 12
    assert result.skill("probe").timeout_steps == 500


def test_defaults_are_made_explicit() -> None:
    result = program(spec("reward { penalty effort = sum_sq(g1.action); }", "success g1.pelvis.pos.x > 1 m;"))
    probe = result.skill("probe")
    assert (probe.timeout, probe.timeout_steps) == (20.0, 1000)
    assert (probe.success.dwell, probe.success.dwell_steps) == (0.0, 0)
    (term,) = probe.terms
    assert (term.weight, term.scale, term.clip, term.when, term.sign) == (1.0, 1.0, None, None, -1)
    assert (probe.init.kind, probe.init.after) == ("default", None)
    assert result.train == ir.TrainConfig(envs=4096, max_steps=50_000_000, target_successes=None, seed=0)
    assert (result.robot.keyframe, result.robot.keyframe_noise, result.robot.action_scale) == ("knees_bent", 0.05, 0.5)
    assert (result.robot.physics_dt, result.robot.substeps) == (0.004, 5)


def test_a_skill_train_block_inherits_from_the_top_level_one() -> None:
    top = "train { envs 1024; budget 5_000_000 steps or 100 successes; seed 3; }"
    result = program(spec(REWARD, "success g1.pelvis.pos.x > 1 m;", "train { envs 256; }", extra=top))
    assert result.train == ir.TrainConfig(envs=1024, max_steps=5_000_000, target_successes=100, seed=3)
    assert result.skill("probe").train == ir.TrainConfig(envs=256, max_steps=5_000_000, target_successes=100, seed=3)


# ---------------------------------------------------------------- hierarchy, observation, auto_shape

HIERARCHY = """genhrl 0.1;
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
skill extra level 0 { REWARD success g1.pelvis.pos.x > 1 m; }
skill task level 2 { children [a, b]; success g1.pelvis.pos.x > 6 m; }
skill b level 1 { children [b1]; success g1.pelvis.pos.x > 6 m; }
skill a level 1 { children [a1, a2]; success g1.pelvis.pos.x > 3 m; }
skill b1 level 0 { REWARD success g1.pelvis.pos.x > 6 m; }
skill a2 level 0 { init after a1; REWARD success g1.pelvis.pos.x > 3 m; }
skill a1 level 0 { REWARD success g1.pelvis.pos.x > 2 m; }
""".replace("REWARD", REWARD)


def test_training_runs_depth_first_children_before_parents() -> None:
    result = program(HIERARCHY)
    assert result.roots == ("extra", "task")
    assert result.training_order == ("extra", "a1", "a2", "a", "b1", "b", "task")
    assert {s.name: s.parent for s in result.skills} == {"extra": None, "task": None, "b": "task", "a": "task", "b1": "b", "a2": "a", "a1": "a"}
    assert result.skill("a2").init == ir.Initiation(kind="after", after="a1")


def test_observe_defaults_to_the_free_objects_a_skill_reads() -> None:
    reward = "reward { main go = -dist_xy(g1, ball) scale 1 m clip [-5, 0]; }"
    result = program(spec(reward, "success ball.pos.x > low_wall.back.x and g1.pelvis.pos.x < turned_wall.front.x;"))
    assert result.skill("probe").observe == ("ball",)


def test_an_explicit_observe_replaces_the_default() -> None:
    result = program(spec("observe [crate, ball];", REWARD, "success ball.pos.x > 7 m;"))
    assert result.skill("probe").observe == ("crate", "ball")


def test_auto_shape_derives_a_term_from_success() -> None:
    reward = "reward { main go = g1.pelvis.pos.x scale 1 m clip [-1, 1]; auto_shape weight 0.1 clip [-2, 0]; }"
    probe = program(spec(reward, "success g1.pelvis.pos.x > 3.8 m and upright(g1, 20 deg);")).skill("probe")
    shaped = probe.terms[-1]
    assert (shaped.name, shaped.kind, shaped.derived_from_success) == ("auto_shape", "shape", True)
    assert (shaped.weight, shaped.clip, shaped.sign) == (0.1, (-2.0, 0.0), 1)
    assert shaped.value.op == "min"
    margin, tilt_margin = shaped.value.args
    assert (margin.op, margin.left.op, margin.right.value) == ("div", "sub", 0.5)
    assert margin.left.right.value == pytest.approx(3.8)
    assert (tilt_margin.left.left.value, tilt_margin.left.right.op) == (pytest.approx(math.radians(20)), "tilt")
    assert probe.terms[0].derived_from_success is False


def test_the_obstacle_course_resolves() -> None:
    result = check_path(REPO / "specs" / "obstacle_course.genhrl", passes=False)
    assert not result.errors
    order = result.program.training_order
    assert sorted(order) == sorted(s.name for s in result.program.skills)
    for skill in result.program.skills:
        assert all(order.index(child) < order.index(skill.name) for child in skill.children), skill.name
    assert result.program.roots == ("obstacle_course",)
