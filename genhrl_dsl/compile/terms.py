"""IR expressions, reward terms and predicates compiled to pure JAX functions of `TermInputs`.

Compilation happens once: names resolve to ids of the compiled model, subexpressions whose
operands are all constant are folded, and what remains is a tree of closures with no Python
control flow on traced values, so the result can be jitted, vmapped over environments and
differentiated. A compiled function reads one environment's `TermInputs` (vmap it for a batch)
and keeps the span of the spec text it came from, so a NaN or a metric can point at its line.

Semantics follow `check/analysis/evaluate.py` (IEEE arithmetic: x / 0 is +-inf, sqrt of a
negative is NaN), with derivatives made finite where the math has a kink: `sqrt`, `norm` and
`dist` have derivative 0 at 0, and `tilt(up)` is `atan2(|up_xy|, up_z)`, which equals
`acos(up_z)` for a unit vector but stays differentiable when the part is upright.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from genhrl_dsl.check import ir
from genhrl_dsl.compile.lookup import SceneTables
from genhrl_dsl.compile.state import TermInputs
from genhrl_dsl.diagnostics import Span

Reader = Callable[[TermInputs], jax.Array]


class UnrealisableExpression(Exception):
    """A checked expression needs something the compiled model lacks (a body, a contact pair).

    `span` is the spec location, for the caller to turn into a diagnostic.
    """

    def __init__(self, message: str, span: Span | None) -> None:
        super().__init__(message)
        self.message = message
        self.span = span


@dataclass(frozen=True)
class CompiledFunction:
    """A compiled expression, term or predicate, remembering the spec text it came from."""

    label: str
    span: Span | None
    evaluate: Reader

    def __call__(self, inputs: TermInputs) -> jax.Array:
        return self.evaluate(inputs)

    @property
    def location(self) -> str:
        """`file:line:column` of the source, for messages about this function's values."""
        if self.span is None:
            return "<no source>"
        return f"{self.span.file}:{self.span.line}:{self.span.column}"


def compile_expr(expr: ir.Expr, tables: SceneTables, label: str = "expression") -> CompiledFunction:
    """The value of `expr`: a scalar `()`, an n-vector `(n,)` or a boolean `()`."""
    node = _ExpressionCompiler(tables).compile(expr)
    return CompiledFunction(label, expr.span, _finish(node))


def compile_term(term: ir.Term, tables: SceneTables, ctrl_dt: float) -> CompiledFunction:
    """The term's reward for one control step: `sign * weight * clip(value / scale) * ctrl_dt`,
    and 0 while its `when` gate is false."""
    compiler = _ExpressionCompiler(tables)
    factor = term.sign * term.weight * ctrl_dt
    low, high = term.clip if term.clip is not None else (-np.inf, np.inf)

    def contribution(value: jax.Array) -> jax.Array:
        return factor * jnp.minimum(jnp.maximum(value / term.scale, low), high)

    node = _apply(contribution, compiler.compile(term.value))
    if term.when is not None:
        node = _apply(_gate, compiler.compile(term.when), node)
    return CompiledFunction(f"term {term.name}", term.span or term.value.span, _finish(node))


def compile_predicate(predicate: ir.Predicate, tables: SceneTables) -> CompiledFunction:
    """Whether the predicate's expression holds now (the `for T` dwell is the env's counter)."""
    if predicate.expr.type.kind != "bool":
        raise ValueError(f"predicate {predicate.name} is not boolean: {predicate.expr.type.describe()}")
    node = _ExpressionCompiler(tables).compile(predicate.expr)
    span = predicate.span or predicate.expr.span
    return CompiledFunction(f"predicate {predicate.name}", span, _finish(node))


# ---------------------------------------------------------------- closure nodes


@dataclass(frozen=True)
class _Node:
    """A compiled subexpression: a constant folded at compile time, or a reader of the inputs."""

    constant: np.ndarray | None = None
    read: Reader | None = None

    def reader(self) -> Reader:
        if self.read is not None:
            return self.read
        value = self.constant
        return lambda inputs: value


def _constant(value) -> _Node:
    array = np.asarray(value)
    if array.dtype != np.bool_:
        array = array.astype(jax.dtypes.canonicalize_dtype(np.float64))
    return _Node(constant=array)


def _apply(operation: Callable[..., jax.Array], *operands: _Node) -> _Node:
    """`operation` of the operands' values; evaluated now when every operand is a constant."""
    if all(operand.read is None for operand in operands):
        return _constant(operation(*(operand.constant for operand in operands)))
    readers = tuple(operand.reader() for operand in operands)

    def read(inputs: TermInputs) -> jax.Array:
        return operation(*(reader(inputs) for reader in readers))

    return _Node(read=read)


def _finish(node: _Node) -> Reader:
    reader = node.reader()
    return lambda inputs: jnp.asarray(reader(inputs))


def _gate(when: jax.Array, value: jax.Array) -> jax.Array:
    return jnp.where(when, value, 0.0)


# ---------------------------------------------------------------- grad-safe builtins


def safe_sqrt(x: jax.Array) -> jax.Array:
    """`sqrt` with derivative 0 (not infinity) at 0; NaN for negative numbers, as in IEEE."""
    positive = x > 0
    root = jnp.sqrt(jnp.where(positive, x, 1.0))
    return jnp.where(positive, root, jnp.where(x == 0, 0.0, jnp.nan))


UNROLLED_SUM = 4
"""Vectors up to this length are summed element by element: XLA fuses those adds into the
kernel that uses them, where a `reduce` over 2 or 3 elements is a kernel of its own (the
benchmarked rewards had 4-5 fusions against a hand-written version's 3, and ran 11-15 % slower
on an H100 at batch 16,384)."""


def total(v: jax.Array) -> jax.Array:
    """The sum of a vector's entries."""
    if v.ndim == 1 and v.shape[0] <= UNROLLED_SUM:
        return functools.reduce(jnp.add, [v[i] for i in range(v.shape[0])])
    return jnp.sum(v)


def safe_norm(v: jax.Array) -> jax.Array:
    return safe_sqrt(total(v * v))


def tilt(up: jax.Array) -> jax.Array:
    """Angle (rad) between a unit z axis and the world's z axis, differentiable at 0."""
    return jnp.arctan2(safe_norm(up[:2]), up[2])


def _power(exponent: float) -> Callable[[jax.Array], jax.Array]:
    if float(exponent).is_integer():
        return lambda x: jax.lax.integer_pow(x, int(exponent))
    return lambda x: jnp.power(x, exponent)


_BUILTINS: dict[str, Callable[..., jax.Array]] = {
    "abs": jnp.abs,
    "sqrt": safe_sqrt,
    "exp": jnp.exp,
    "tanh": jnp.tanh,
    "sq": jnp.square,
    "min": lambda *args: functools.reduce(jnp.minimum, args),
    "max": lambda *args: functools.reduce(jnp.maximum, args),
    "clip": lambda x, low, high: jnp.minimum(jnp.maximum(x, low), high),
    "norm": safe_norm,
    "norm_xy": lambda v: safe_norm(v[:2]),
    "dist": lambda a, b: safe_norm(a - b),
    "dist_xy": lambda a, b: safe_norm(a[:2] - b[:2]),
    "sum_sq": lambda v: total(v * v),
    "dot": lambda a, b: total(a * b),
    "tilt": tilt,
    "indicator": lambda holds: jnp.where(holds, 1.0, 0.0),
}

_ARITHMETIC: dict[str, Callable[..., jax.Array]] = {
    "add": jnp.add,
    "sub": jnp.subtract,
    "mul": jnp.multiply,
    "div": jnp.divide,
    "and": jnp.logical_and,
    "or": jnp.logical_or,
}

_COMPARE: dict[str, Callable[..., jax.Array]] = {
    "lt": jnp.less,
    "le": jnp.less_equal,
    "gt": jnp.greater,
    "ge": jnp.greater_equal,
    "eq": jnp.equal,
    "ne": jnp.not_equal,
}

# How each state quantity reads `TermInputs`, given the id or address its target resolves to.
_BODY_READERS: dict[str, Callable[[TermInputs, int], jax.Array]] = {
    "pos": lambda x, i: x.body_pos[i],
    "vel": lambda x, i: x.body_vel[i],
    "angvel": lambda x, i: x.body_angvel[i],
    "up": lambda x, i: x.body_rot[i, :, 2],
    "forward": lambda x, i: x.body_rot[i, :, 0],
}
_WHOLE_ROBOT_READERS: dict[str, Reader] = {
    "robot_action": lambda x: x.action,
    "robot_com": lambda x: x.robot_com,
    "robot_com_vel": lambda x: x.robot_com_vel,
}


# ---------------------------------------------------------------- the compiler


class _ExpressionCompiler:
    """IR -> closure nodes, one `_<node kind>` method per IR node kind."""

    def __init__(self, tables: SceneTables) -> None:
        self.tables = tables

    def compile(self, expr: ir.Expr) -> _Node:
        return getattr(self, "_" + expr.node)(expr)

    def _const(self, node: ir.Const) -> _Node:
        return _constant(node.value)

    def _component(self, node: ir.Component) -> _Node:
        index = node.index
        return _apply(lambda v: v[index], self.compile(node.operand))

    def _make_vector(self, node: ir.MakeVector) -> _Node:
        return _apply(lambda *elements: jnp.stack(elements), *(self.compile(e) for e in node.elements))

    def _unary(self, node: ir.Unary) -> _Node:
        operation = jnp.logical_not if node.op == "not" else jnp.negative
        return _apply(operation, self.compile(node.operand))

    def _binary(self, node: ir.Binary) -> _Node:
        left, right = self.compile(node.left), self.compile(node.right)
        if node.op == "pow" and right.read is None:
            return _apply(_power(float(right.constant)), left)
        operation = jnp.power if node.op == "pow" else _ARITHMETIC[node.op]
        return _apply(operation, left, right)

    def _compare(self, node: ir.Compare) -> _Node:
        return _apply(_COMPARE[node.op], self.compile(node.left), self.compile(node.right))

    def _call(self, node: ir.Call) -> _Node:
        return _apply(_BUILTINS[node.op], *(self.compile(arg) for arg in node.args))

    def _state(self, node: ir.State) -> _Node:
        quantity, target, tables = node.quantity, node.target, self.tables
        owner, _, attribute = quantity.partition("_")
        if owner == "body":
            reader, body = _BODY_READERS[attribute], self._id(tables.bodies, target, "body", node)
            return _Node(read=lambda x: reader(x, body))
        if owner == "object":
            reader, body = _BODY_READERS[attribute], self._id(tables.objects, target, "object", node).body
            return _Node(read=lambda x: reader(x, body))
        if quantity in ("site_pos", "site_vel"):
            site = self._id(tables.sites, target, "site", node)
            field = "site_pos" if quantity == "site_pos" else "site_vel"
            return _Node(read=lambda x: getattr(x, field)[site])
        if quantity == "joint_pos":
            address = self._id(tables.joints, target, "joint", node).qpos
            return _Node(read=lambda x: x.qpos[address])
        if quantity == "joint_vel":
            address = self._id(tables.joints, target, "joint", node).qvel
            return _Node(read=lambda x: x.qvel[address])
        if quantity in ("robot_joint_pos", "robot_joint_vel"):
            return self._actuated_joints(quantity, node)
        if quantity == "robot_action":
            self._expect_size(node, tables.nu, "actuators")
        return _Node(read=_WHOLE_ROBOT_READERS[quantity])

    def _actuated_joints(self, quantity: str, node: ir.State) -> _Node:
        positions = quantity == "robot_joint_pos"
        addresses = self.tables.actuator_qpos() if positions else self.tables.actuator_qvel()
        self._expect_size(node, len(addresses), "actuated joints")
        table = np.asarray(addresses, dtype=np.int32)
        if positions:
            return _Node(read=lambda x: x.qpos[table])
        return _Node(read=lambda x: x.qvel[table])

    def _contact(self, node: ir.Contact) -> _Node:
        tables = self.tables
        part = "the robot"
        if node.robot_body is not None:
            self._id(tables.robot_geoms, node.robot_body, "robot body with collision geoms", node)
            part = f"body `{node.robot_body}`"
        if node.other != "floor":
            self._id(tables.objects, node.other, "object", node)
        slots = tables.contact_slots(node.robot_body, node.other)
        if not slots:
            raise UnrealisableExpression(
                f"the compiled model has no contact pair between {part} and `{node.other}`, "
                "so this contact could never be detected",
                node.span,
            )
        slot_indices = np.asarray(slots, dtype=np.int32)
        return _Node(read=lambda x: jnp.any(x.contact_dist[slot_indices] < 0.0))

    def _id(self, table: dict, name: str | None, kind: str, node: ir.ExprNode):
        if name not in table:
            raise UnrealisableExpression(f"the compiled model has no {kind} `{name}`", node.span)
        return table[name]

    def _expect_size(self, node: ir.State, size: int, what: str) -> None:
        if node.type.size != size:
            raise UnrealisableExpression(
                f"the spec's robot has {node.type.size} {what}, the compiled model {size}", node.span
            )
