"""The analysis core: interval bounds, concrete evaluation, contraction, sampling, the state box.

Interval and contraction soundness are checked as properties on random expressions, random
boxes and random states, with fresh randomness every run (`random.Random()` unseeded): the
concrete value must always lie in the interval, a definite truth value must agree with every
state, and no state satisfying a predicate may be cut away by contraction (for states where the
expression is defined: NaN compares false both ways, which no interval can say).
"""

from __future__ import annotations

import math
import random

import pytest

from genhrl_dsl.check import check_text, ir
from genhrl_dsl.check.analysis import interval as iv
from genhrl_dsl.check.analysis.contract import contract
from genhrl_dsl.check.analysis.coupling import physical
from genhrl_dsl.check.analysis.evaluate import States, evaluate
from genhrl_dsl.check.analysis.interval import EVERYTHING, Interval, Truth
from genhrl_dsl.check.analysis.provenance import object_reads, object_references
from genhrl_dsl.check.analysis.region import states_where
from genhrl_dsl.check.analysis.sampling import sample, start_state
from genhrl_dsl.check.analysis.statebox import ARENA_PADDING, space_for
from genhrl_dsl.check.analysis.variables import Var, reads
from genhrl_dsl.check.traversal import walk
from genhrl_dsl.check.types import BOOL, scalar, vec3
from tests.conftest import requires_g1

NUMBER = scalar()
VECTOR = vec3()
PELVIS = ir.State(quantity="body_pos", target="pelvis", type=VECTOR)
UP = ir.State(quantity="body_up", target="pelvis", type=VECTOR)
KNEE = ir.State(quantity="joint_pos", target="knee", type=NUMBER)
LEAVES = [ir.Component(operand=PELVIS, index=i, type=NUMBER) for i in range(3)] + [KNEE]
VARIABLES = [Var("body_pos", "pelvis", i) for i in range(3)] + [Var("joint_pos", "knee")]
UP_VARIABLES = [Var("body_up", "pelvis", i) for i in range(3)]


def const(value: float) -> ir.Const:
    return ir.Const(value=value, type=NUMBER)


def call(op: str, *args: ir.Expr) -> ir.Call:
    return ir.Call(op=op, args=args, type=NUMBER)


def binary(op: str, left: ir.Expr, right: ir.Expr) -> ir.Binary:
    return ir.Binary(op=op, left=left, right=right, type=BOOL if op in ("and", "or") else NUMBER)


def vector(rng: random.Random, depth: int) -> ir.Expr:
    return ir.MakeVector(elements=tuple(expression(rng, depth) for _ in range(3)), type=VECTOR)


def expression(rng: random.Random, depth: int = 4) -> ir.Expr:
    """A random scalar expression over the pelvis position and a knee angle."""
    if depth == 0 or rng.random() < 0.2:
        return rng.choice(LEAVES) if rng.random() < 0.8 else const(rng.uniform(-3, 3))
    sub = lambda: expression(rng, depth - 1)  # noqa: E731
    kind = rng.randrange(12)
    if kind < 4:
        return binary(("add", "sub", "mul", "div")[kind], sub(), sub())
    if kind == 4:
        return binary("pow", sub(), const(rng.choice((2, 3, -1, 0.5))))
    if kind == 5:
        return ir.Unary(op="neg", operand=sub(), type=NUMBER)
    if kind == 6:
        return call(rng.choice(("abs", "sq", "tanh", "exp", "sqrt")), sub())
    if kind == 7:
        return call(rng.choice(("min", "max")), sub(), sub())
    if kind == 8:
        low = rng.uniform(-2, 1)
        return call("clip", sub(), const(low), const(low + rng.uniform(0, 2)))
    if kind == 9:
        return call(rng.choice(("norm", "norm_xy", "sum_sq")), vector(rng, depth - 1))
    if kind == 10:
        return call(rng.choice(("dist", "dist_xy", "dot")), vector(rng, depth - 1), PELVIS)
    return call("tilt", UP)


def predicate(rng: random.Random, depth: int = 2) -> ir.Expr:
    if depth == 0 or rng.random() < 0.4:
        op = rng.choice(("lt", "le", "gt", "ge", "eq", "ne"))
        return ir.Compare(op=op, left=expression(rng, 2), right=expression(rng, 1), type=BOOL)
    if rng.random() < 0.2:
        return ir.Unary(op="not", operand=predicate(rng, depth - 1), type=BOOL)
    return binary(rng.choice(("and", "or")), predicate(rng, depth - 1), predicate(rng, depth - 1))


def random_box(rng: random.Random) -> dict[Var, Interval]:
    box = {}
    for var in VARIABLES:
        low = rng.uniform(-3, 3)
        box[var] = Interval(low, low + (0.0 if rng.random() < 0.1 else rng.uniform(0, 4)))
    for var in UP_VARIABLES:
        box[var] = Interval(-1.0, 1.0)
    return box


def defined(expr: ir.Expr, states: States) -> list[bool]:
    """The states where no sub-expression is NaN: interval bounds speak only of those."""
    keep = [True] * states.count
    for node in walk(expr):
        if node.type.kind == "bool":
            continue
        value = evaluate(node, states)
        for column in value if isinstance(value, tuple) else (value,):
            keep = [k and v == v for k, v in zip(keep, column)]
    return keep


def inside(value: float, bounds: Interval) -> bool:
    """`value` in `bounds`, allowing for float rounding (the bounds are not rounded outward)."""
    if bounds.lo <= value <= bounds.hi:
        return True
    slack = 1e-9 * (1 + abs(value))
    return math.isfinite(value) and bounds.lo - slack <= value <= bounds.hi + slack


# ---------------------------------------------------------------- soundness on random inputs


def test_concrete_values_lie_in_the_interval_bounds() -> None:
    rng = random.Random()
    checked = 0
    for _ in range(300):
        expr, box = expression(rng), random_box(rng)
        bounds = iv.bounds(expr, box)
        states = sample(box, 16, seed=rng.randrange(10**6))
        for value in evaluate(expr, states.select(defined(expr, states))):
            assert inside(value, bounds), (expr, box, value, bounds)
            checked += 1
    assert checked > 2000


def test_definite_truth_values_agree_with_every_state() -> None:
    rng = random.Random()
    definite = 0
    for _ in range(300):
        expr, box = predicate(rng), random_box(rng)
        value = iv.truth(expr, box)
        if value is Truth.UNKNOWN:
            continue
        definite += 1
        states = sample(box, 16, seed=rng.randrange(10**6))
        states = states.select(defined(expr, states))
        assert set(evaluate(expr, states)) <= {value is Truth.TRUE}
    assert definite > 20


def test_contraction_keeps_every_state_where_the_predicate_holds() -> None:
    rng = random.Random()
    kept = 0
    for _ in range(300):
        expr, box = predicate(rng), random_box(rng)
        holds = rng.random() < 0.7
        narrowed = contract(box, expr, holds)
        states = sample(box, 24, seed=rng.randrange(10**6))
        states = states.select(defined(expr, states))
        for index, value in enumerate(evaluate(expr, states)):
            if value is not holds:
                continue
            assert narrowed is not None, (expr, holds, box)
            row = states.row(index)
            assert all(inside(row[var], narrowed[var]) for var in VARIABLES), (expr, holds, row, narrowed)
            kept += 1
    assert kept > 500


# ---------------------------------------------------------------- closed forms


def test_interval_arithmetic_closed_forms() -> None:
    a, b = Interval(1.0, 2.0), Interval(-3.0, 4.0)
    assert iv.mul(a, b) == Interval(-6.0, 8.0)
    assert iv.div(a, Interval(0.0, 4.0)) == Interval(0.25, math.inf)
    assert iv.div(a, Interval(-4.0, 0.0)) == Interval(-math.inf, -0.25)
    assert iv.div(a, Interval(-1.0, 1.0)) == EVERYTHING
    assert iv.div(Interval(0.0, 1.0), Interval(0.0, 1.0)) == EVERYTHING
    assert iv.power(Interval(-2.0, 3.0), 2) == Interval(0.0, 9.0)
    assert iv.power(Interval(-2.0, 3.0), 3) == Interval(-8.0, 27.0)
    assert iv.power(Interval(1.0, 4.0), 0.5) == Interval(1.0, 2.0)
    assert iv.power(Interval(-2.0, -1.0), -1) == Interval(-1.0, -0.5)
    assert iv.absolute(Interval(-3.0, 2.0)) == Interval(0.0, 3.0)
    assert iv.clip(Interval(-5.0, 5.0), iv.point(-1.0), iv.point(2.0)) == Interval(-1.0, 2.0)
    assert iv.exp(Interval(0.0, 1000.0)) == Interval(1.0, math.inf)
    lo, hi = iv.tilt(Interval(math.cos(math.radians(20)), 1.0)).lo, iv.tilt(Interval(math.cos(math.radians(20)), 1.0)).hi
    assert lo == 0.0 and math.isclose(hi, math.radians(20))
    assert iv.tilt(Interval(-5.0, 5.0)) == Interval(0.0, math.pi)


def test_three_valued_comparisons() -> None:
    low, high, mid = Interval(0.0, 1.0), Interval(2.0, 3.0), Interval(0.5, 2.5)
    assert iv.compare("lt", low, high) is Truth.TRUE
    assert iv.compare("lt", high, low) is Truth.FALSE
    assert iv.compare("gt", mid, low) is Truth.UNKNOWN
    assert iv.compare("ge", high, low) is Truth.TRUE
    assert iv.compare("eq", iv.point(1.0), iv.point(1.0)) is Truth.TRUE
    assert iv.compare("ne", low, high) is Truth.TRUE
    assert iv.conjunction(Truth.UNKNOWN, Truth.FALSE) is Truth.FALSE
    assert iv.disjunction(Truth.UNKNOWN, Truth.TRUE) is Truth.TRUE
    assert iv.indicator(Truth.UNKNOWN) == Interval(0.0, 1.0)


def test_concrete_evaluation_follows_the_float_semantics_of_the_compiled_code() -> None:
    x = LEAVES[0]
    states = States(3, {VARIABLES[0]: [0.0, 2.0, -4.0], UP_VARIABLES[2]: [1.0, 1.5, -1.0]})
    assert evaluate(binary("div", const(1.0), x), states) == [math.inf, 0.5, -0.25]
    assert math.isnan(evaluate(binary("div", x, x), states)[0])
    assert math.isnan(evaluate(call("sqrt", x), states)[2])
    assert evaluate(call("tilt", UP), states) == [0.0, 0.0, math.pi]
    assert evaluate(call("clip", x, const(-1.0), const(1.0)), states) == [0.0, 1.0, -1.0]


def test_dependency_analysis_follows_component_selection() -> None:
    ball = ir.State(quantity="object_pos", target="ball", type=VECTOR)
    shifted = ir.Binary(op="add", left=ball, right=ir.Const(value=(0.0, 1.0, 0.0), type=VECTOR), type=VECTOR)
    assert reads(ir.Component(operand=shifted, index=0, type=NUMBER)) == {Var("object_pos", "ball", 0)}
    assert reads(call("tilt", UP)) == {Var("body_up", "pelvis", 2)}
    assert reads(call("dist_xy", PELVIS, ball)) == {Var("body_pos", "pelvis", i) for i in range(2)} | {
        Var("object_pos", "ball", i) for i in range(2)
    }


def test_sampling_is_deterministic_and_draws_unit_vectors() -> None:
    box = random_box(random.Random())
    first, second = sample(box, 32), sample(box, 32)
    assert first.columns == second.columns
    for var in VARIABLES:
        assert all(inside(v, box[var]) for v in first.columns[var])
    for index in range(32):
        assert math.isclose(math.sqrt(sum(first.columns[var][index] ** 2 for var in UP_VARIABLES)), 1.0)


# ---------------------------------------------------------------- the G1 and a scene

SPEC = """genhrl 0.1;
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
scene course {
  object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
  object ball : sphere { radius 0.2 m; pos [6, 0, 0.2] m; mass 1 kg; free; }
}
skill walk level 0 {
  let stop_x = low_wall.front.x - 0.4 m;
  reward { main approach = -abs(g1.pelvis.pos.x - stop_x) scale 1 m clip [-4, 0]; }
  success abs(g1.pelvis.pos.x - stop_x) < 0.2 m and dist(g1.pelvis, ball) < 0.3 m for 1 s;
  timeout 10 s;
}
"""


@pytest.fixture(scope="module")
def course():
    result = check_text(SPEC, passes=False)
    assert result.program is not None, result.diagnostics
    return result, space_for(result.program, result.context.binding, result.context.tables)


@requires_g1
def test_the_state_box_follows_the_binding_the_tables_and_the_scene(course) -> None:
    result, space = course
    tables, binding = result.context.tables, result.context.binding
    pelvis_z = space.bound(Var("body_pos", "pelvis", 2))
    assert pelvis_z == Interval(0.0, tables.standing_height + binding.jump_height + 0.5)
    assert space.bound(Var("body_pos", "pelvis", 0)) == Interval(-ARENA_PADDING, 6.2 + ARENA_PADDING)
    assert space.bound(Var("body_vel", "pelvis", 1)) == Interval(-binding.max_body_speed, binding.max_body_speed)
    assert space.bound(Var("joint_pos", "left_knee_joint")) == Interval(*tables.joints["left_knee_joint"].range)
    assert space.bound(Var("robot_action", None, 3)) == Interval(-1.0, 1.0)
    fallen = space.fallen_box([Var("body_pos", "torso_link", 2)])
    assert fallen[Var("body_pos", "pelvis", 2)].hi < binding.fall_height
    assert fallen[Var("body_pos", "torso_link", 2)].hi < binding.fall_height + 0.1


@requires_g1
def test_the_start_state_is_the_keyframe(course) -> None:
    result, space = course
    variables = [Var("body_pos", "pelvis", 2), Var("body_vel", "pelvis", 0), Var("contact", "left_ankle_roll_link", 0, "floor"),
                 Var("contact", "pelvis", 0, "floor"), Var("object_pos", "ball", 0), Var("joint_pos", "left_knee_joint")]
    row = start_state(space, variables).row(0)
    assert row[variables[0]] == result.context.tables.standing_height
    assert row[variables[1]] == 0.0
    assert (row[variables[2]], row[variables[3]]) == (1.0, 0.0)
    assert row[variables[4]] == 6.0
    assert row[variables[5]] == 0.0


@requires_g1
def test_region_sampling_finds_a_thin_relational_region(course) -> None:
    result, space = course
    success = result.program.skill("walk").success.expr
    box = space.box(reads(success))
    assert iv.truth(success, box) is Truth.UNKNOWN
    states = states_where(box, success, 4)
    assert states.count >= 1
    assert all(evaluate(success, states))


@requires_g1
def test_couplings_rule_out_a_torso_far_from_the_pelvis(course) -> None:
    _, space = course
    torso_x = ir.Component(operand=ir.State(quantity="body_pos", target="torso_link", type=VECTOR), index=0, type=NUMBER)
    pelvis_x = LEAVES[0]
    apart = binary("and", ir.Compare(op="gt", left=torso_x, right=const(5.0), type=BOOL),
                   ir.Compare(op="lt", left=pelvis_x, right=const(4.0), type=BOOL))
    assert contract(space.box(reads(apart)), apart) is not None
    law = physical(space, apart)
    assert contract(space.box(reads(law)), law) is None


@requires_g1
def test_provenance_attributes_folded_constants_to_static_objects(course) -> None:
    result, space = course
    decl = result.context.skill_decls["walk"]
    references = object_references(decl, space.objects)
    skill = result.program.skill("walk")
    assert object_reads(skill.terms[0].value, references) == {("low_wall", 0)}
    assert ("ball", 1) in object_reads(skill.success.expr, references)
