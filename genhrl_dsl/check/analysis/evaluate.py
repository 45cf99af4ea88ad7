"""Concrete evaluation of IR expressions on a batch of states, in pure Python.

States are stored by column (`States.columns[var]` holds one float per state), and every node
evaluates to a column (a scalar), a tuple of columns (a vector) or a column of bools (a
predicate), so the per-node dispatch is paid once per batch rather than once per state: this is
what keeps a few hundred sampled states within the checker's time budget without numpy.

Floating-point semantics follow what the compiled JAX functions do: x / 0 is +-inf (0 / 0 is
NaN), `sqrt` of a negative number is NaN, `exp` overflows to inf, NaN propagates through `min`
and `max`, comparisons with NaN are false, and `tilt(part)` is `acos(clip(up.z, -1, 1))`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis.variables import Var, contact_var, state_vars

NAN = math.nan
INF = math.inf

Column = list
Value = list | tuple


@dataclass(frozen=True, eq=False)
class States:
    """`count` states; `columns[var]` holds the value of `var` in each of them."""

    count: int
    columns: dict[Var, list[float]]

    def replace(self, var: Var, values: list[float]) -> "States":
        columns = dict(self.columns)
        columns[var] = values
        return States(self.count, columns)

    def select(self, keep: list[bool]) -> "States":
        """The states where `keep` is true."""
        columns = {var: [v for v, k in zip(values, keep) if k] for var, values in self.columns.items()}
        return States(sum(1 for k in keep if k), columns)

    def row(self, index: int) -> dict[Var, float]:
        return {var: values[index] for var, values in self.columns.items()}


def evaluate(expr: ir.Expr, states: States) -> Value:
    """The value of `expr` in each state: a column, a tuple of columns, or a column of bools."""
    return _RULES[type(expr)](expr, states)


def _divide(a: float, b: float) -> float:
    if b != 0.0:
        return a / b
    if a == 0.0 or a != a:
        return NAN
    return math.copysign(INF, a) * math.copysign(1.0, b)


def _power(a: float, b: float) -> float:
    try:
        return math.pow(a, b)
    except OverflowError:
        return INF if a > 0 or float(b).is_integer() and int(b) % 2 == 0 else -INF
    except ValueError:
        return INF if a == 0.0 else NAN


def _sqrt(a: float) -> float:
    return math.sqrt(a) if a >= 0 else NAN


def _exp(a: float) -> float:
    try:
        return math.exp(a)
    except OverflowError:
        return INF


def _tilt(z: float) -> float:
    return math.acos(max(-1.0, min(1.0, z))) if z == z else NAN


_ARITHMETIC = {
    "add": lambda a, b: a + b,
    "sub": lambda a, b: a - b,
    "mul": lambda a, b: a * b,
    "div": _divide,
    "pow": _power,
}

_COMPARE = {
    "lt": lambda a, b: a < b,
    "le": lambda a, b: a <= b,
    "gt": lambda a, b: a > b,
    "ge": lambda a, b: a >= b,
    "eq": lambda a, b: a == b,
    "ne": lambda a, b: a != b,
}


def _const(node: ir.Const, states: States) -> Value:
    n = states.count
    if isinstance(node.value, tuple):
        return tuple([float(v)] * n for v in node.value)
    return [node.value] * n


def _state(node: ir.State, states: States) -> Value:
    # A component that `reads` left out cannot affect the result: it may stay NaN.
    missing = [NAN] * states.count
    columns = tuple(states.columns.get(var, missing) for var in state_vars(node))
    return columns[0] if node.type.kind == "scalar" else columns


def _contact(node: ir.Contact, states: States) -> Value:
    return [value >= 0.5 for value in states.columns[contact_var(node)]]


def _component(node: ir.Component, states: States) -> Value:
    operand = node.operand
    if isinstance(operand, ir.State):
        column = states.columns.get(state_vars(operand)[node.index])
        return column if column is not None else [NAN] * states.count
    return evaluate(operand, states)[node.index]


def _make_vector(node: ir.MakeVector, states: States) -> Value:
    return tuple(evaluate(e, states) for e in node.elements)


def _unary(node: ir.Unary, states: States) -> Value:
    value = evaluate(node.operand, states)
    if node.op == "not":
        return [not v for v in value]
    if isinstance(value, tuple):
        return tuple([-v for v in column] for column in value)
    return [-v for v in value]


def _zip_with(operation, left: Value, right: Value) -> Value:
    if isinstance(left, tuple) and isinstance(right, tuple):
        return tuple([operation(a, b) for a, b in zip(x, y)] for x, y in zip(left, right))
    if isinstance(left, tuple):
        return tuple([operation(a, b) for a, b in zip(x, right)] for x in left)
    if isinstance(right, tuple):
        return tuple([operation(a, b) for a, b in zip(left, y)] for y in right)
    return [operation(a, b) for a, b in zip(left, right)]


def _binary(node: ir.Binary, states: States) -> Value:
    left, right = evaluate(node.left, states), evaluate(node.right, states)
    if node.op == "and":
        return [a and b for a, b in zip(left, right)]
    if node.op == "or":
        return [a or b for a, b in zip(left, right)]
    return _zip_with(_ARITHMETIC[node.op], left, right)


def _compare(node: ir.Compare, states: States) -> Value:
    operation = _COMPARE[node.op]
    return [operation(a, b) for a, b in zip(evaluate(node.left, states), evaluate(node.right, states))]


def _sum_of_squares(columns) -> list[float]:
    # Spelled out for the usual 2 and 3 components (hot); the same sums, in the same order.
    if len(columns) == 3:
        return [x * x + y * y + z * z for x, y, z in zip(*columns)]
    if len(columns) == 2:
        return [x * x + y * y for x, y in zip(*columns)]
    return [sum(v * v for v in values) for values in zip(*columns)]


def _norm(columns) -> list[float]:
    return [math.sqrt(v) for v in _sum_of_squares(columns)]


def _differences(a: tuple, b: tuple) -> tuple:
    return tuple([p - q for p, q in zip(x, y)] for x, y in zip(a, b))


def _call(node: ir.Call, states: States) -> Value:
    op = node.op
    args = [evaluate(a, states) for a in node.args]
    if op == "indicator":
        return [1.0 if v else 0.0 for v in args[0]]
    if op == "abs":
        return tuple([abs(v) for v in c] for c in args[0]) if isinstance(args[0], tuple) else [abs(v) for v in args[0]]
    if op in _SCALAR_FUNCTIONS:
        function = _SCALAR_FUNCTIONS[op]
        return [function(v) for v in args[0]]
    if op in ("min", "max"):
        extremum = min if op == "min" else max
        return [NAN if any(v != v for v in values) else extremum(values) for values in zip(*args)]
    if op == "clip":
        return [min(max(x, lo), hi) for x, lo, hi in zip(*args)]
    if op == "sum_sq":
        return _sum_of_squares(args[0]) if isinstance(args[0], tuple) else [v * v for v in args[0]]
    if op == "norm":
        return _norm(args[0])
    if op == "norm_xy":
        return _norm(args[0][:2])
    if op == "dist":
        return _norm(_differences(args[0], args[1]))
    if op == "dist_xy":
        return _norm(_differences(args[0][:2], args[1][:2]))
    if op == "dot":
        return [sum(p * q for p, q in pairs) for pairs in zip(*(zip(x, y) for x, y in zip(args[0], args[1])))]
    if op == "tilt":
        return [_tilt(z) for z in args[0][2]]
    raise ValueError(f"no evaluation rule for builtin {op!r}")


_SCALAR_FUNCTIONS = {"sqrt": _sqrt, "sq": lambda v: v * v, "exp": _exp, "tanh": math.tanh}

_RULES = {
    ir.Const: _const,
    ir.State: _state,
    ir.Contact: _contact,
    ir.Component: _component,
    ir.MakeVector: _make_vector,
    ir.Unary: _unary,
    ir.Binary: _binary,
    ir.Compare: _compare,
    ir.Call: _call,
}
