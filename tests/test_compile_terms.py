"""Compiled IR expressions, terms and predicates against references; `gather` against plain MuJoCo.

Every builtin and IR node kind is compiled once, evaluated in one jitted, vmapped call on fresh
random inputs and compared with a small numpy evaluator written here and with the checker's
concrete evaluator (`check/analysis/evaluate.py`). `gather` is compared with plain MuJoCo
(`mj_objectVelocity`, `mj_subtreeVel`, `mj_geomDistance`) on a small MJCF and on the G1.
JAX compiles slowly on the CPU, so all functions of one kind share one jitted call (module
fixtures). The seed of each run is in the failure messages.
"""

from __future__ import annotations

import os
from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from genhrl_dsl.check import check_path, ir
from genhrl_dsl.check.analysis.evaluate import States, evaluate
from genhrl_dsl.check.analysis.variables import contact_var, state_vars
from genhrl_dsl.check.traversal import walk
from genhrl_dsl.check.types import BOOL, scalar, vec3, vector
from genhrl_dsl.compile import build_model
from genhrl_dsl.compile.contacts import ContactPair
from genhrl_dsl.compile.lookup import JointSlots, ObjectSlots, SceneTables
from genhrl_dsl.compile.state import TermInputs, gather
from genhrl_dsl.compile.terms import (
    UnrealisableExpression,
    compile_expr,
    compile_predicate,
    compile_term,
)
from genhrl_dsl.diagnostics import Span

SEED = np.random.SeedSequence().entropy
RNG = np.random.default_rng(SEED)
BATCH = 64
CTRL_DT = 0.02
S, V, B = scalar(), vec3(), BOOL
SPAN = Span(file="spec.genhrl", start=10, end=20, line=3, column=5, end_line=3, end_column=15)


def _close(actual, expected, what: str, atol: float = 1e-4, rtol: float = 1e-4) -> None:
    np.testing.assert_allclose(
        np.asarray(actual, dtype=np.float64), np.asarray(expected, dtype=np.float64),
        rtol=rtol, atol=atol, equal_nan=True, err_msg=f"{what} (seed {SEED})",
    )


# ---------------------------------------------------------------- IR construction


def const(value, type_=S) -> ir.Const:
    return ir.Const(value=value, type=type_)


def state(quantity: str, target: str | None = None, type_=V) -> ir.State:
    return ir.State(quantity=quantity, target=target, type=type_, span=SPAN)


def call(op: str, *args: ir.Expr, type_=S) -> ir.Call:
    return ir.Call(op=op, args=args, type=type_, span=SPAN)


def binary(op: str, left: ir.Expr, right: ir.Expr, type_=S) -> ir.Binary:
    return ir.Binary(op=op, left=left, right=right, type=type_)


def compare(op: str, left: ir.Expr, right: ir.Expr) -> ir.Compare:
    return ir.Compare(op=op, left=left, right=right, type=B)


def number(low: float = -2.0, high: float = 2.0) -> float:
    return float(RNG.uniform(low, high))


def lower_spec(folder: Path, name: str, text: str) -> ir.Program:
    path = folder / f"{name}.genhrl"
    path.write_text(text, encoding="utf-8")
    result = check_path(path, passes=False)
    assert result.program is not None, [d.message for d in result.diagnostics]
    return result.program


# ---------------------------------------------------------------- a numpy reference evaluator


class Reference:
    """IR evaluated with numpy over a batch (axis 0), from state and contact lookups."""

    def __init__(self, count: int, read_state, read_contact) -> None:
        self.count, self.read_state, self.read_contact = count, read_state, read_contact

    def value(self, e: ir.Expr) -> np.ndarray:
        with np.errstate(all="ignore"):
            return getattr(self, "_" + e.node)(e)

    def _const(self, e):
        array = np.asarray(e.value, dtype=bool if isinstance(e.value, bool) else np.float64)
        return np.broadcast_to(array, (self.count,) + array.shape)

    def _state(self, e):
        return self.read_state(e)

    def _contact(self, e):
        return self.read_contact(e)

    def _component(self, e):
        return self.value(e.operand)[:, e.index]

    def _make_vector(self, e):
        return np.stack([self.value(x) for x in e.elements], axis=-1)

    def _unary(self, e):
        v = self.value(e.operand)
        return ~v if e.op == "not" else -v

    def _binary(self, e):
        a, b = self.value(e.left), self.value(e.right)
        if a.ndim < b.ndim:
            a = a[:, None]
        elif b.ndim < a.ndim:
            b = b[:, None]
        ops = {"add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide,
               "pow": np.power, "and": np.logical_and, "or": np.logical_or}
        return ops[e.op](a, b)

    def _compare(self, e):
        ops = {"lt": np.less, "le": np.less_equal, "gt": np.greater, "ge": np.greater_equal,
               "eq": np.equal, "ne": np.not_equal}
        return ops[e.op](self.value(e.left), self.value(e.right))

    def _call(self, e):
        args = [self.value(a) for a in e.args]
        norm = lambda v: np.sqrt(np.sum(v * v, axis=-1))  # noqa: E731
        ops = {
            "abs": np.abs, "sqrt": np.sqrt, "exp": np.exp, "tanh": np.tanh, "sq": np.square,
            "min": lambda *a: np.minimum.reduce(a), "max": lambda *a: np.maximum.reduce(a),
            "clip": lambda x, lo, hi: np.minimum(np.maximum(x, lo), hi),
            "norm": norm, "norm_xy": lambda v: norm(v[:, :2]),
            "dist": lambda a, b: norm(a - b), "dist_xy": lambda a, b: norm(a[:, :2] - b[:, :2]),
            "sum_sq": lambda v: np.sum(v * v, axis=-1) if v.ndim > 1 else v * v,
            "dot": lambda a, b: np.sum(a * b, axis=-1),
            "tilt": lambda up: np.arccos(np.clip(up[:, 2], -1.0, 1.0)),
            "indicator": lambda holds: holds.astype(np.float64),
        }
        return ops[e.op](*args)


def concrete(expr: ir.Expr, count: int, read_state, read_contact) -> np.ndarray:
    """The checker's evaluator on the same states, as an array like `Reference.value`'s."""
    columns = {}
    for node in walk(expr):
        if isinstance(node, ir.State):
            values = np.asarray(read_state(node), dtype=np.float64).reshape(count, -1)
            for i, var in enumerate(state_vars(node)):
                columns[var] = values[:, i].tolist()
        elif isinstance(node, ir.Contact):
            columns[contact_var(node)] = [1.0 if c else 0.0 for c in read_contact(node)]
    result = evaluate(expr, States(count, columns))
    return np.stack([np.asarray(c) for c in result], axis=-1) if isinstance(result, tuple) else np.asarray(result)


def reference_term(term: ir.Term, reference: Reference, ctrl_dt: float) -> np.ndarray:
    low, high = term.clip or (-np.inf, np.inf)
    value = term.sign * term.weight * np.clip(reference.value(term.value) / term.scale, low, high) * ctrl_dt
    return value if term.when is None else np.where(reference.value(term.when), value, 0.0)


# ---------------------------------------------------------------- a synthetic model and random states

def _synthetic_tables() -> SceneTables:
    """A robot of three bodies with two feet, a free ball and a free crate; 17 contact slots in
    seven pairs, some pairs with several slots (as box-plane pairs have four)."""
    floor, pelvis, left, right = "floor", "pelvis", "left_foot_link", "right_foot_link"
    pairs = [  # (geom ids, sides, kind, slots)
        ((0, 2), (floor, left), "robot_floor", 4), ((0, 3), (floor, left), "robot_floor", 1),
        ((0, 4), (floor, right), "robot_floor", 4), ((2, 5), (left, "ball"), "robot_object", 1),
        ((5, 0), ("ball", floor), "object_floor", 1), ((1, 6), (pelvis, "crate"), "robot_object", 2),
        ((4, 6), (right, "crate"), "robot_object", 4),
    ]
    contact_pairs, first = [], 0
    for geom_ids, sides, kind, slots in pairs:
        contact_pairs.append(ContactPair(
            name="-".join(sides), kind=kind, geoms=(f"g{geom_ids[0]}", f"g{geom_ids[1]}"), geom_ids=geom_ids,
            bodies=sides, sides=sides, pair_index=len(contact_pairs), first_contact=first, contacts=slots, condim=3,
        ))
        first += slots
    return SceneTables(
        nq=24, nv=21, nu=3, timestep=0.004, substeps=5, ctrl_dt=CTRL_DT, root_body=pelvis, root_joint=None,
        bodies={pelvis: 1, left: 2, right: 3}, root_subtree=(1, 2, 3), root_subtree_mass=(5.0, 1.0, 1.0),
        body_rootid=(0, 1, 1, 1, 4, 5), site_bodyid=(2, 3), sites={"left_foot": 0, "right_foot": 1},
        joints={name: JointSlots(id=k + 1, kind="hinge", qpos=7 + k, qvel=6 + k) for k, name in enumerate(("knee", "hip", "ankle"))},
        actuator_joints=("knee", "hip", "ankle"), feet=(left, right),
        robot_geoms={pelvis: (1,), left: (2, 3), right: (4,)},
        objects={
            "ball": ObjectSlots(body=4, geom=5, movable=True, qpos=10, qvel=9),
            "crate": ObjectSlots(body=5, geom=6, movable=True, qpos=17, qvel=15),
        },
        floor_geom=0, floor=floor, contact_pairs=tuple(contact_pairs), ncon=first,
        keyframe=None, keyframe_qpos=(0.0,) * 24, keyframe_ctrl=(0.0,) * 3,
    )


SYNTHETIC = _synthetic_tables()


def random_inputs(rng: np.random.Generator, count: int) -> TermInputs:
    q, r = np.linalg.qr(rng.normal(size=(count, 6, 3, 3)))
    rotations = q * np.sign(np.diagonal(r, axis1=-2, axis2=-1))[..., None, :]
    rotations *= np.sign(np.linalg.det(rotations))[..., None, None]
    arrays = dict(
        body_pos=rng.normal(size=(count, 6, 3)), body_rot=rotations,
        body_vel=rng.normal(size=(count, 6, 3)), body_angvel=rng.normal(size=(count, 6, 3)),
        site_pos=rng.normal(size=(count, 2, 3)), site_vel=rng.normal(size=(count, 2, 3)),
        qpos=rng.normal(size=(count, 24)), qvel=rng.normal(size=(count, 21)),
        robot_com=rng.normal(size=(count, 3)), robot_com_vel=rng.normal(size=(count, 3)),
        contact_dist=rng.normal(1.0, 1.0, size=(count, SYNTHETIC.ncon)), action=rng.uniform(-1, 1, size=(count, 3)),
    )
    return TermInputs(**{k: v.astype(np.float32) for k, v in arrays.items()})


def synthetic_reads(inputs: TermInputs):
    """State and contact lookups of the synthetic model, written independently of `terms.py`."""
    tables = SYNTHETIC

    def read_state(node: ir.State) -> np.ndarray:
        q, t = node.quantity, node.target
        body = tables.objects[t].body if q.startswith("object_") else tables.bodies.get(t)
        table = {
            "pos": lambda: inputs.body_pos[:, body], "vel": lambda: inputs.body_vel[:, body],
            "angvel": lambda: inputs.body_angvel[:, body], "up": lambda: inputs.body_rot[:, body, :, 2],
            "forward": lambda: inputs.body_rot[:, body, :, 0],
        }
        if q.startswith(("body_", "object_")):
            return table[q.split("_", 1)[1]]().astype(np.float64)
        actuated = [tables.joints[name] for name in tables.actuator_joints]
        other = {
            "site_pos": lambda: inputs.site_pos[:, tables.sites[t]],
            "site_vel": lambda: inputs.site_vel[:, tables.sites[t]],
            "joint_pos": lambda: inputs.qpos[:, tables.joints[t].qpos],
            "joint_vel": lambda: inputs.qvel[:, tables.joints[t].qvel],
            "robot_action": lambda: inputs.action,
            "robot_joint_pos": lambda: inputs.qpos[:, [j.qpos for j in actuated]],
            "robot_joint_vel": lambda: inputs.qvel[:, [j.qvel for j in actuated]],
            "robot_com": lambda: inputs.robot_com, "robot_com_vel": lambda: inputs.robot_com_vel,
        }
        return other[q]().astype(np.float64)

    def read_contact(node: ir.Contact) -> np.ndarray:
        """By geom ids (the compiler goes by the pairs' sides)."""
        parts = [node.robot_body] if node.robot_body else list(tables.robot_geoms)
        robot = {g for part in parts for g in tables.robot_geoms[part]}
        other = {tables.floor_geom} if node.other == "floor" else {tables.objects[node.other].geom}
        slots = [
            slot for pair in tables.contact_pairs if set(pair.geom_ids) & robot and set(pair.geom_ids) & other
            for slot in range(pair.first_contact, pair.first_contact + pair.contacts)
        ]
        return (inputs.contact_dist[:, slots] < 0).any(axis=1)

    return read_state, read_contact


def _cases() -> dict[str, ir.Expr]:
    """One expression per node kind, quantity and builtin, with random constants."""
    pelvis, ball = state("body_pos", "pelvis"), state("object_pos", "ball")
    left, right = state("body_pos", "left_foot_link"), state("body_pos", "right_foot_link")
    knee, hip = state("joint_pos", "knee", S), state("joint_vel", "hip", S)
    up, speed = state("body_up", "pelvis"), state("body_vel", "pelvis")
    x = ir.Component(operand=pelvis, index=0, type=S)
    c = number()
    return {
        "const_scalar": const(c),
        "const_vector": const((number(), number(), number()), V),
        "const_bool": const(bool(RNG.integers(2)), B),
        "body_pos": pelvis, "body_vel": speed,
        "body_angvel": state("body_angvel", "left_foot_link"),
        "body_up": up, "body_forward": state("body_forward", "right_foot_link"),
        "site_pos": state("site_pos", "left_foot"), "site_vel": state("site_vel", "right_foot"),
        "object_pos": ball, "object_vel": state("object_vel", "crate"),
        "object_angvel": state("object_angvel", "ball"), "object_up": state("object_up", "crate"),
        "joint_pos": knee, "joint_vel": hip,
        "robot_action": state("robot_action", None, vector(3)),
        "robot_joint_pos": state("robot_joint_pos", None, vector(3)),
        "robot_joint_vel": state("robot_joint_vel", None, vector(3)),
        "robot_com": state("robot_com"), "robot_com_vel": state("robot_com_vel"),
        "component": ir.Component(operand=ball, index=int(RNG.integers(3)), type=S),
        "make_vector": ir.MakeVector(elements=(x, const(c), hip), type=V),
        "neg_scalar": ir.Unary(op="neg", operand=knee, type=S),
        "neg_vector": ir.Unary(op="neg", operand=ball, type=V),
        "not": ir.Unary(op="not", operand=compare("gt", knee, const(c)), type=B),
        "add_vectors": binary("add", pelvis, ball, V),
        "sub_scalars": binary("sub", x, knee),
        "mul_vector_scalar": binary("mul", ball, knee, V),
        "mul_scalar_vector": binary("mul", const(c), speed, V),
        "div_scalars": binary("div", knee, hip),
        "div_vector_scalar": binary("div", ball, const(number(1, 3))),
        "pow_square": binary("pow", knee, const(2.0)),
        "pow_inverse": binary("pow", hip, const(-1.0)),
        "pow_fraction": binary("pow", binary("add", call("abs", knee), const(0.5)), const(number(0.5, 2.5))),
        # Thresholds at the inputs' median, so each side holds about half the time and a batch of
        # fresh random states takes both branches (all-true has probability 0.75^64).
        "and": binary("and", compare("lt", knee, const(0.0)), compare("gt", hip, const(0.0)), B),
        "or": binary("or", compare("lt", knee, const(0.0)), compare("gt", hip, const(0.0)), B),
        "lt": compare("lt", knee, hip), "le": compare("le", x, const(c)),
        "gt": compare("gt", knee, hip), "ge": compare("ge", hip, const(c)),
        "eq_same": compare("eq", knee, knee), "ne": compare("ne", knee, hip),
        "abs_scalar": call("abs", knee), "abs_vector": call("abs", ball, type_=V),
        "sqrt": call("sqrt", call("sq", knee)), "exp": call("exp", hip), "tanh": call("tanh", knee),
        "sq": call("sq", hip), "min": call("min", knee, hip, const(c)), "max": call("max", knee, hip),
        "clip": call("clip", knee, const(c - 1.0), const(c + 1.0)),
        "norm": call("norm", speed), "norm_xy": call("norm_xy", speed),
        "dist": call("dist", left, right), "dist_xy": call("dist_xy", left, right),
        "sum_sq_vector": call("sum_sq", state("robot_action", None, vector(3))),
        "sum_sq_scalar": call("sum_sq", knee),
        "dot": call("dot", speed, ball), "tilt": call("tilt", up),
        "indicator": call("indicator", compare("lt", knee, hip)),
        "contact_body_floor": ir.Contact(robot_body="left_foot_link", other="floor", type=B),
        "contact_robot_ball": ir.Contact(robot_body=None, other="ball", type=B),
        "contact_body_crate": ir.Contact(robot_body="right_foot_link", other="crate", type=B),
        "contact_any_floor": ir.Contact(robot_body=None, other="floor", type=B),
    }


CASES = _cases()
KINKS = ("tilt", "dist", "dist_xy", "norm", "norm_xy", "sqrt")
"""Cases whose derivative the compiler must keep finite where the math has a kink."""


def _terms() -> dict[str, ir.Term]:
    def term(name, kind, value, clip=None, when=None):
        return ir.Term(
            name=name, kind=kind, sign=-1 if kind == "penalty" else 1, weight=number(0.1, 2.0),
            scale=number(0.2, 3.0), clip=clip, when=when, value=value, span=SPAN,
        )

    low = number(-1.5, 0.0)
    return {
        "main_clipped": term("cross", "main", CASES["sub_scalars"], clip=(low, low + number(0.2, 2.0))),
        "shape_gated": term("align", "shape", CASES["dot"], when=CASES["lt"]),
        "shape_unclipped": term("speed", "shape", CASES["norm"]),
        "penalty": term("effort", "penalty", CASES["sum_sq_vector"]),
    }


TERMS = _terms()
PREDICATE = ir.Predicate(name="success", expr=CASES["and"], dwell=0.0, dwell_steps=0, span=SPAN)


@pytest.fixture(scope="module")
def synthetic():
    """Every case, term and the predicate compiled and evaluated in one jitted, vmapped call."""
    functions = {name: compile_expr(expr, SYNTHETIC) for name, expr in CASES.items()}
    functions |= {f"term:{name}": compile_term(t, SYNTHETIC, CTRL_DT) for name, t in TERMS.items()}
    functions["predicate"] = compile_predicate(PREDICATE, SYNTHETIC)
    inputs = random_inputs(RNG, BATCH)
    run = jax.jit(jax.vmap(lambda x: {name: f(x) for name, f in functions.items()}))
    outputs = {name: np.asarray(v) for name, v in run(inputs).items()}
    reads = synthetic_reads(inputs)
    return functions, inputs, outputs, Reference(BATCH, *reads), reads


@pytest.mark.parametrize("name", list(CASES))
def test_expression_matches_numpy_reference(synthetic, name):
    _, _, outputs, reference, _ = synthetic
    expected = reference.value(CASES[name])
    assert outputs[name].shape == expected.shape
    assert (outputs[name].dtype == np.bool_) == (CASES[name].type.kind == "bool")
    _close(outputs[name], expected, name)


@pytest.mark.parametrize("name", list(CASES))
def test_expression_matches_concrete_evaluator(synthetic, name):
    _, _, outputs, _, reads = synthetic
    _close(outputs[name], concrete(CASES[name], BATCH, *reads), name)


def test_random_states_exercise_both_branches(synthetic):
    """The comparisons and contacts above are tested on states where they hold and where they don't."""
    _, _, outputs, _, _ = synthetic
    for name in ("lt", "and", "or", "contact_body_floor", "contact_robot_ball", "contact_body_crate"):
        assert 0 < outputs[name].sum() < BATCH, f"{name} (seed {SEED})"


@pytest.mark.parametrize("name", list(TERMS))
def test_term_matches_reference(synthetic, name):
    _, _, outputs, reference, _ = synthetic
    term = TERMS[name]
    expected = reference_term(term, reference, CTRL_DT)
    _close(outputs[f"term:{name}"], expected, name, atol=1e-6)
    assert outputs[f"term:{name}"].shape == (BATCH,)
    if term.kind == "penalty":
        assert (outputs[f"term:{name}"] <= 0).all()
    if term.clip is not None:
        bound = term.weight * CTRL_DT
        assert (outputs[f"term:{name}"] >= term.clip[0] * bound - 1e-6).all()
        assert (outputs[f"term:{name}"] <= term.clip[1] * bound + 1e-6).all()
    if term.when is not None:
        gate = reference.value(term.when)
        assert (outputs[f"term:{name}"][~gate] == 0).all() and gate.any() and not gate.all()


def test_predicate_matches_reference_and_keeps_its_span(synthetic):
    functions, _, outputs, reference, _ = synthetic
    np.testing.assert_array_equal(outputs["predicate"], reference.value(PREDICATE.expr))
    assert functions["predicate"].span == SPAN and functions["predicate"].location == "spec.genhrl:3:5"
    assert functions["term:penalty"].span == SPAN and functions["term:penalty"].label == "term effort"


def _special_inputs(count: int) -> TermInputs:
    """States at the kinks: the pelvis upright and at rest, both feet at one point, the knee at 0."""
    inputs = random_inputs(RNG, count)
    body_rot, body_pos, body_vel, qpos = map(np.array, (inputs.body_rot, inputs.body_pos, inputs.body_vel, inputs.qpos))
    body_rot[:, 1] = np.eye(3)
    body_pos[:, 3] = body_pos[:, 2]
    body_vel[:, 1] = 0.0
    qpos[:, 7] = 0.0
    return inputs._replace(body_rot=body_rot, body_pos=body_pos, body_vel=body_vel, qpos=qpos)


def test_gradients_are_finite_including_at_kinks(synthetic):
    functions, _, _, _, _ = synthetic
    numeric = [n for n, e in CASES.items() if e.type.kind != "bool"] + [f"term:{n}" for n in TERMS]

    def stacked(x):
        return jnp.stack([jnp.sum(functions[n](x)) for n in numeric])

    jacobian = jax.jit(jax.vmap(jax.jacrev(stacked)))
    for inputs in (random_inputs(RNG, 8), _special_inputs(8)):
        gradients = jacobian(inputs)
        for field, leaf in zip(TermInputs._fields, gradients):
            leaf = np.asarray(leaf)
            bad = [numeric[k] for k in range(len(numeric)) if not np.isfinite(leaf[:, k]).all()]
            assert not bad, f"non-finite d/d{field} for {bad} (seed {SEED})"
            assert leaf.any() or field in ("contact_dist",), field
    kinks = jacobian(_special_inputs(4))
    rows = [numeric.index(n) for n in KINKS]
    for leaf in kinks:
        assert np.all(np.asarray(leaf)[:, rows] == 0.0), "the derivative at a kink is 0"


def test_constant_subexpressions_are_folded_at_compile_time():
    vector = const((3.0, 4.0, 12.0), V)
    expr = binary("add", call("norm", vector), call("min", const(2.0), const(-1.0), const(5.0)))
    assert float(compile_expr(expr, SYNTHETIC)(None)) == pytest.approx(12.0)
    term = ir.Term(name="k", kind="shape", sign=1, weight=2.0, scale=0.5, clip=(-1.0, 1.0),
                   when=const(True, B), value=call("tilt", const((0.0, 1.0, 0.0), V)))
    assert float(compile_term(term, SYNTHETIC, CTRL_DT)(None)) == pytest.approx(2.0 * 1.0 * CTRL_DT)


@pytest.mark.parametrize("expr, message", [
    (state("body_pos", "head"), "no body `head`"),
    (state("object_vel", "table"), "no object `table`"),
    (state("robot_action", None, vector(5)), "5 actuators"),
    (ir.Contact(robot_body="pelvis", other="ball", type=B, span=SPAN),
     "no contact pair between body `pelvis` and `ball`"),
])
def test_unrealisable_expressions_name_their_spec_location(expr, message):
    wrapped = binary("add", const(1.0), call("norm", expr) if expr.type.kind == "vector" else call("indicator", expr))
    with pytest.raises(UnrealisableExpression, match=message) as raised:
        compile_expr(wrapped, SYNTHETIC)
    assert raised.value.span == SPAN


# ---------------------------------------------------------------- gather on a real model

SMALL_MJCF = """
<mujoco>
  <option timestep="0.004"/>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="1"/>
    <body name="base" pos="0 0 0.5">
      <freejoint name="root"/>
      <geom name="base_geom" type="box" size="0.1 0.08 0.06" mass="2"/>
      <site name="base_site" pos="0.05 0.02 0"/>
      <body name="upper" pos="0.1 0 0">
        <joint name="shoulder" axis="0 1 0" range="-2 2"/>
        <geom name="upper_geom" type="capsule" fromto="0 0 0 0.3 0 0" size="0.04" mass="0.5"/>
        <body name="lower" pos="0.3 0 0">
          <joint name="elbow" axis="0 0 1"/>
          <geom name="lower_geom" type="sphere" size="0.05" pos="0.2 0 0" mass="0.3" contype="1" conaffinity="1"/>
          <site name="tip" pos="0.25 0 0.02"/>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <pair geom1="upper_geom" geom2="floor"/>
    <pair geom1="floor" geom2="base_geom" condim="1"/>
  </contact>
  <actuator>
    <position joint="shoulder" kp="10"/>
    <motor joint="elbow"/>
  </actuator>
</mujoco>
"""
"""A free robot base with a hinge chain, explicit pairs of two condims and a contype/conaffinity
pair (the arm's sphere and the floor); the spec below adds a free crate, which the scene
compiler pairs with every collision geom of the robot and with the floor."""

SMALL_SPEC = """genhrl 0.1;
robot arm : mjcf "small.xml" { ctrl_dt 0.02 s; }
scene bench {
  object crate : box { size [0.4, 0.4, 0.4] m; pos [1, 0, 0.2] m; mass 3 kg; free; }
}
skill poke level 0 {
  reward { main reach = -dist(arm.tip.pos, crate.pos) scale 1 m clip [-4, 0]; }
  success contact(arm.lower, crate) for 0.1 s;
  timeout 5 s;
}
"""


def _unit_quaternions(count: int) -> np.ndarray:
    q = RNG.normal(size=(count, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def small_states(model: mujoco.MjModel, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Random states; in the first half the crate swallows the arm's sphere and the base dips
    into the floor, in the second half both are well clear."""
    data = mujoco.MjData(model)
    qpos = np.tile(model.qpos0, (count, 1))
    half = np.arange(count) < count // 2
    qpos[:, 0:2] = RNG.normal(0, 0.3, (count, 2))
    qpos[:, 2] = np.where(half, RNG.uniform(0.0, 0.04, count), RNG.uniform(0.5, 0.8, count))
    qpos[:, 3:7] = _unit_quaternions(count)
    qpos[:, 7:9] = RNG.uniform(-1.5, 1.5, (count, 2))
    qpos[:, 12:16] = _unit_quaternions(count)
    sphere = model.geom("lower_geom").id
    for k in range(count):
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(model, data)
        offset = RNG.uniform(-0.1, 0.1, 3) if half[k] else np.array([3.0, 0.0, 0.0]) + RNG.normal(0, 0.2, 3)
        qpos[k, 9:12] = data.geom_xpos[sphere] + offset
        if not half[k]:
            qpos[k, 11] = RNG.uniform(0.25, 0.6)
    return qpos, RNG.normal(size=(count, model.nv))


def mujoco_reference(model: mujoco.MjModel, tables: SceneTables, qpos: np.ndarray, qvel: np.ndarray) -> dict[str, np.ndarray]:
    """What `gather` should find, computed by plain MuJoCo state by state."""
    data = mujoco.MjData(model)
    root = 1
    out = {k: [] for k in ("xpos", "xmat", "vel", "angvel", "site_pos", "site_vel", "com", "com_vel", "pair_dist")}
    velocity = np.zeros(6)
    for q, v in zip(qpos, qvel):
        data.qpos[:], data.qvel[:] = q, v
        mujoco.mj_forward(model, data)
        mujoco.mj_subtreeVel(model, data)
        bodies = []
        for b in range(model.nbody):
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_XBODY, b, velocity, 0)
            bodies.append(velocity.copy())
        sites = []
        for s in range(model.nsite):
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, s, velocity, 0)
            sites.append(velocity[3:].copy())
        out["xpos"].append(data.xpos.copy())
        out["xmat"].append(data.xmat.reshape(-1, 3, 3).copy())
        out["vel"].append(np.array(bodies)[:, 3:])
        out["angvel"].append(np.array(bodies)[:, :3])
        out["site_pos"].append(data.site_xpos.copy())
        out["site_vel"].append(np.array(sites))
        out["com"].append(data.subtree_com[root].copy())
        out["com_vel"].append(data.subtree_linvel[root].copy())
        out["pair_dist"].append([
            mujoco.mj_geomDistance(model, data, *pair.geom_ids, 10.0, None) for pair in tables.contact_pairs])
    return {k: np.array(v) for k, v in out.items()}


def _kinematics(model: mjx.Model, qpos: jax.Array, qvel: jax.Array) -> mjx.Data:
    """The parts of `mjx.forward` that `gather` reads (positions, contacts, velocities)."""
    data = mjx.make_data(model).replace(qpos=qpos, qvel=qvel)
    return mjx.com_vel(model, mjx.collision(model, mjx.com_pos(model, mjx.kinematics(model, data))))


def _pair_minima(tables: SceneTables, contact_dist: np.ndarray) -> np.ndarray:
    """The smallest slot distance of each pair, (batch, npair)."""
    return np.stack([
        contact_dist[:, pair.first_contact : pair.first_contact + pair.contacts].min(axis=1)
        for pair in tables.contact_pairs
    ], axis=1)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    folder = tmp_path_factory.mktemp("small")
    (folder / "small.xml").write_text(SMALL_MJCF)
    build = build_model(lower_spec(folder, "poke", SMALL_SPEC), spec_dir=folder)
    assert build.diagnostics == ()
    model, tables = build.scene.model, build.scene.tables
    qpos, qvel = small_states(model, 8)
    device_model = mjx.put_model(model)

    def run(q, v):
        data = mjx.forward(device_model, mjx.make_data(device_model).replace(qpos=q, qvel=v))
        return gather(tables, data, jnp.zeros(model.nu)), data._impl.contact.geom

    inputs, rows = jax.jit(jax.vmap(run))(qpos, qvel)
    return model, tables, qpos, qvel, inputs, np.asarray(rows), mujoco_reference(model, tables, qpos, qvel)


def test_gather_matches_mujoco_positions_and_velocities(small):
    model, tables, qpos, qvel, inputs, _, expected = small
    _close(inputs.body_pos, expected["xpos"], "xpos")
    _close(inputs.body_rot, expected["xmat"], "xmat")
    _close(inputs.body_vel, expected["vel"], "body origin velocity vs mj_objectVelocity(XBODY)")
    _close(inputs.body_angvel, expected["angvel"], "angular velocity")
    _close(inputs.site_pos, expected["site_pos"], "site_xpos")
    _close(inputs.site_vel, expected["site_vel"], "site velocity vs mj_objectVelocity(SITE)")
    _close(inputs.robot_com, expected["com"], "subtree_com")
    _close(inputs.robot_com_vel, expected["com_vel"], "com velocity vs mj_subtreeVel")
    _close(inputs.qpos, qpos, "qpos")
    _close(inputs.qvel, qvel, "qvel")
    free = model.joint("crate_free").dofadr[0]
    _close(inputs.body_vel[:, tables.objects["crate"].body], qvel[:, free:free + 3], "free joint linear qvel")
    assert tables.root_subtree == (1, 2, 3) and tables.objects["crate"].body == 4


def test_contact_layout_matches_mjx_slots(small):
    model, tables, _, _, _, rows, _ = small
    covered = sorted(slot for pair in tables.contact_pairs for slot in range(pair.first_contact, pair.first_contact + pair.contacts))
    assert covered == list(range(rows.shape[1])) and tables.ncon == rows.shape[1]
    for pair in tables.contact_pairs:
        assert (rows[:, pair.first_contact : pair.first_contact + pair.contacts] == pair.geom_ids).all(), pair.name
    expected = {("lower_geom", "crate"), ("upper_geom", "crate"), ("base_geom", "crate"), ("crate", "floor"),
                ("upper_geom", "floor"), ("floor", "base_geom"), ("floor", "lower_geom")}
    assert {frozenset(pair.geoms) for pair in tables.contact_pairs} == {frozenset(p) for p in expected}
    condims = [pair.condim for pair in sorted(tables.contact_pairs, key=lambda pair: pair.first_contact)]
    assert condims == sorted(condims) and condims[0] == 1 and condims[-1] == 3
    by_geoms = {frozenset(pair.geoms): pair for pair in tables.contact_pairs}
    assert by_geoms[frozenset(("floor", "lower_geom"))].pair_index is None
    assert by_geoms[frozenset(("floor", "base_geom"))].contacts == 4


def test_contact_distances_match_mujoco(small):
    """Touching or not agrees for every pair; penetration depths agree where MJX's collision
    function measures the distance itself (a plane or a sphere involved): its capsule-box and
    box-box functions give each contact point's depth along their normal, which can exceed the
    penetration depth `mj_geomDistance` finds."""
    model, tables, _, _, inputs, _, expected = small
    measured, exact = _pair_minima(tables, np.asarray(inputs.contact_dist)), expected["pair_dist"]
    clear = np.abs(exact) > 1e-4
    np.testing.assert_array_equal((measured < 0)[clear], (exact < 0)[clear], err_msg=f"seed {SEED}")
    plane_or_sphere = {int(mujoco.mjtGeom.mjGEOM_PLANE), int(mujoco.mjtGeom.mjGEOM_SPHERE)}
    exact_pairs = [bool({int(model.geom_type[g]) for g in pair.geom_ids} & plane_or_sphere) for pair in tables.contact_pairs]
    deep = (exact < 0) & np.array(exact_pairs)
    assert deep[:4].sum() >= 8, "the first half of the states penetrate the floor and the crate"
    _close(measured[deep], exact[deep], "penetration depth", atol=1e-3)
    (sphere_crate,) = tables.pairs_between("lower", "crate")
    column = tables.contact_pairs.index(sphere_crate)
    assert (measured[:4, column] < 0).all() and (measured[4:, column] > 0).all()


# ---------------------------------------------------------------- the G1 and a spec

G1_SPEC = """genhrl 0.1;
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
scene course {
  object ball : sphere { radius 0.2 m; pos [1, 0, 0.2] m; mass 1 kg; free; }
}
skill kick level 0 {
  reward {
    main reach = -dist(g1.left_foot.pos, ball.pos) scale 1 m clip [-3, 0];
    shape push = norm(ball.vel) scale 1 m/s clip [0, 2] when g1.pelvis.pos.z > 0.7 m;
    shape balance = -tilt(g1) scale 20 deg weight 0.3;
    shape centred = -abs(g1.com.x - g1.pelvis.pos.x) + dot(g1.com_vel, g1.torso.forward) * 1 s scale 0.1 m weight 0.1;
    shape knee = -abs(g1.left_knee_joint.pos) scale 1 rad weight 0.1;
    shape foot = -abs(g1.left_foot.vel.z) scale 1 m/s weight 0.1;
    penalty effort = sum_sq(g1.action) weight 0.01;
    penalty spin = norm(g1.pelvis.angvel) scale 1 rad/s weight 0.01;
    penalty joints = norm(g1.joint_vel) scale 10 rad/s weight 0.001;
    penalty posture = norm(g1.joint_pos) scale 1 rad weight 0.001;
    auto_shape weight 0.1 clip [-2, 0];
  }
  success contact(g1.left_ankle_roll_link, ball) and upright(g1, 30 deg) for 0.1 s;
  failure fell: g1.pelvis.pos.z < 0.35 m;
  failure floor: contact(g1, floor) and not contact(g1.left_ankle_roll_link, floor);
  timeout 5 s;
}
"""


class MujocoReads:
    """State and contact lookups from plain MuJoCo, by name, for a batch of states."""

    def __init__(self, model: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray, action: np.ndarray) -> None:
        self.model, self.action = model, action
        self.datas = []
        for q, v in zip(qpos, qvel):
            data = mujoco.MjData(model)
            data.qpos[:], data.qvel[:] = q, v
            mujoco.mj_forward(model, data)
            mujoco.mj_subtreeVel(model, data)
            self.datas.append(data)

    def _velocity(self, data, kind, id_):
        result = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, data, kind, id_, result, 0)
        return result

    def state(self, node: ir.State) -> np.ndarray:
        m, q, t = self.model, node.quantity, node.target
        body = mujoco.mjtObj.mjOBJ_XBODY
        actuated = [m.actuator_trnid[a, 0] for a in range(m.nu)]
        reads = {
            "body_pos": lambda d: d.xpos[m.body(t).id],
            "body_vel": lambda d: self._velocity(d, body, m.body(t).id)[3:],
            "body_angvel": lambda d: self._velocity(d, body, m.body(t).id)[:3],
            "body_up": lambda d: d.xmat[m.body(t).id].reshape(3, 3)[:, 2],
            "body_forward": lambda d: d.xmat[m.body(t).id].reshape(3, 3)[:, 0],
            "site_pos": lambda d: d.site_xpos[m.site(t).id],
            "site_vel": lambda d: self._velocity(d, mujoco.mjtObj.mjOBJ_SITE, m.site(t).id)[3:],
            "joint_pos": lambda d: d.qpos[m.joint(t).qposadr[0]],
            "joint_vel": lambda d: d.qvel[m.joint(t).dofadr[0]],
            "robot_joint_pos": lambda d: d.qpos[[m.jnt_qposadr[j] for j in actuated]],
            "robot_joint_vel": lambda d: d.qvel[[m.jnt_dofadr[j] for j in actuated]],
            "robot_com": lambda d: d.subtree_com[m.body("pelvis").id],
            "robot_com_vel": lambda d: d.subtree_linvel[m.body("pelvis").id],
        }
        if q == "robot_action":
            return self.action
        key = q.replace("object_", "body_")
        return np.array([reads[key](d) for d in self.datas], dtype=np.float64)

    def contact(self, node: ir.Contact) -> np.ndarray:
        m = self.model
        pelvis = m.body("pelvis").id
        robot = {g for g in range(m.ngeom) if (m.body_rootid[m.geom_bodyid[g]] == pelvis)
                 and (node.robot_body is None or m.geom_bodyid[g] == m.body(node.robot_body).id)}
        other = {m.geom(node.other).id}
        pairs = [(a, b) for a, b in zip(m.pair_geom1, m.pair_geom2) if {a, b} & robot and {a, b} & other]
        touching = lambda d: any(mujoco.mj_geomDistance(m, d, a, b, 1.0, None) < 0 for a, b in pairs)  # noqa: E731
        return np.array([touching(d) for d in self.datas])


@pytest.fixture(scope="module")
def g1(tmp_path_factory):
    if not (Path(os.environ.get("MENAGERIE_ROOT", "/nonexistent")) / "unitree_g1").is_dir():
        pytest.skip("the G1 model is not available offline (set MENAGERIE_ROOT)")
    program = lower_spec(tmp_path_factory.mktemp("spec"), "kick", G1_SPEC)
    skill = program.skill("kick")
    build = build_model(program)
    assert build.diagnostics == ()
    model, tables = build.scene.model, build.scene.tables
    functions = {f"term:{t.name}": compile_term(t, tables, program.robot.ctrl_dt) for t in skill.terms}
    functions |= {f"value:{t.name}": compile_expr(t.value, tables) for t in skill.terms}
    functions |= {f"predicate:{p.name}": compile_predicate(p, tables) for p in (skill.success, *skill.failures)}

    qpos = np.tile(model.key("knees_bent").qpos, (2, 1))
    qpos[:, 7:36] += RNG.normal(0, 0.05, (2, 29))
    data = mujoco.MjData(model)
    floor = model.geom("floor").id
    left_foot = [g for g in range(model.ngeom) if model.geom_bodyid[g] == model.body("left_ankle_roll_link").id]
    for k, clearance in enumerate((RNG.uniform(0.05, 0.1), -RNG.uniform(0.005, 0.015))):
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(model, data)
        lowest = min(mujoco.mj_geomDistance(model, data, g, floor, 1.0, None) for g in left_foot)
        qpos[k, 2] += clearance - lowest
    data.qpos[:] = qpos[1]
    mujoco.mj_kinematics(model, data)
    qpos[0, 36:39] = [3.0, RNG.uniform(-1, 1), 0.3]
    qpos[1, 36:39] = data.site_xpos[model.site("left_foot").id] + [RNG.uniform(-0.05, 0.05), 0.0, 0.1]
    qvel = RNG.normal(0, 0.5, (2, model.nv))
    action = RNG.uniform(-1, 1, (2, model.nu))
    device_model = mjx.put_model(model)

    def run(q, v, a):
        inputs = gather(tables, _kinematics(device_model, q, v), a)
        return inputs, {name: f(inputs) for name, f in functions.items()}

    inputs, outputs = jax.jit(jax.vmap(run))(qpos, qvel, action)
    reads = MujocoReads(model, qpos, qvel, action)
    return program, skill, tables, inputs, {k: np.asarray(v) for k, v in outputs.items()}, reads


def test_g1_gather_matches_mujoco(g1):
    _, _, tables, inputs, _, reads = g1
    for body in ("pelvis", "torso_link", "left_ankle_roll_link", "right_wrist_yaw_link"):
        node = state("body_vel", body)
        _close(inputs.body_vel[:, tables.bodies[body]], reads.state(node), f"velocity of {body}")
    ball = state("object_vel", "ball")
    _close(inputs.body_vel[:, tables.objects["ball"].body], reads.state(ball), "velocity of the ball")
    _close(inputs.robot_com, reads.state(state("robot_com")), "robot com")
    _close(inputs.robot_com_vel, reads.state(state("robot_com_vel")), "robot com velocity")


def test_g1_spec_terms_and_predicates_match_references(g1):
    program, skill, _, _, outputs, reads = g1
    reference = Reference(2, reads.state, reads.contact)
    assert any(t.derived_from_success for t in skill.terms)
    for term in skill.terms:
        value, contribution = outputs[f"value:{term.name}"], outputs[f"term:{term.name}"]
        _close(value, reference.value(term.value), term.name, atol=1e-3)
        _close(value, concrete(term.value, 2, reads.state, reads.contact), term.name, atol=1e-3)
        _close(contribution, reference_term(term, reference, program.robot.ctrl_dt), term.name, atol=1e-5)
    for predicate in (skill.success, *skill.failures):
        np.testing.assert_array_equal(outputs[f"predicate:{predicate.name}"], reference.value(predicate.expr))
    floor = reference.value(ir.Contact(robot_body="left_ankle_roll_link", other="floor", type=B))
    ball = reference.value(ir.Contact(robot_body="left_ankle_roll_link", other="ball", type=B))
    assert floor.tolist() == [False, True] and ball.tolist() == [False, True], f"seed {SEED}"
