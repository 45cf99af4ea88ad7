"""Interval arithmetic and three-valued logic over IR expressions.

`bounds(expr, box)` over-approximates the value of an expression for every state in a box (a
mapping `Var -> Interval`): a scalar becomes an `Interval`, a vector a tuple of them, a boolean
a `Truth` (FALSE, TRUE or UNKNOWN). The result is sound: the concrete value at any state of the
box lies inside (tests check this on random inputs), at every state where no sub-expression
is NaN (0 / 0, `sqrt` of a negative): NaN compares false both ways, which no interval can
express. Infinite bounds mean "unbounded", e.g. a division by an interval that contains 0;
0 * inf is taken as 0, so bounds are never NaN.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Mapping

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis.variables import Var, contact_var, state_vars

INF = math.inf


@dataclass(frozen=True, slots=True)
class Interval:
    """A closed range of reals; vectors are tuples of these, so this is deliberately no tuple."""

    lo: float
    hi: float

    @property
    def bounded(self) -> bool:
        return -INF < self.lo and self.hi < INF

    @property
    def width(self) -> float:
        return self.hi - self.lo

    @property
    def magnitude(self) -> float:
        return max(abs(self.lo), abs(self.hi))

    def contains(self, value: float) -> bool:
        return self.lo <= value <= self.hi

    def intersect(self, other: "Interval") -> "Interval | None":
        lo, hi = max(self.lo, other.lo), min(self.hi, other.hi)
        return Interval(lo, hi) if lo <= hi else None

    def hull(self, other: "Interval") -> "Interval":
        return Interval(min(self.lo, other.lo), max(self.hi, other.hi))


EVERYTHING = Interval(-INF, INF)
UNIT = Interval(-1.0, 1.0)
Box = Mapping[Var, Interval]


class Truth(enum.Enum):
    FALSE = 0
    TRUE = 1
    UNKNOWN = 2

    @staticmethod
    def of(value: bool) -> "Truth":
        return Truth.TRUE if value else Truth.FALSE

    def negate(self) -> "Truth":
        return {Truth.FALSE: Truth.TRUE, Truth.TRUE: Truth.FALSE}.get(self, Truth.UNKNOWN)


def point(value: float) -> Interval:
    return Interval(value, value)


# ---------------------------------------------------------------- arithmetic


def add(a: Interval, b: Interval) -> Interval:
    return Interval(a.lo + b.lo, a.hi + b.hi)


def neg(a: Interval) -> Interval:
    return Interval(-a.hi, -a.lo)


def sub(a: Interval, b: Interval) -> Interval:
    return Interval(a.lo - b.hi, a.hi - b.lo)


def _times(x: float, y: float) -> float:
    return 0.0 if x == 0.0 or y == 0.0 else x * y


def mul(a: Interval, b: Interval) -> Interval:
    products = (_times(a.lo, b.lo), _times(a.lo, b.hi), _times(a.hi, b.lo), _times(a.hi, b.hi))
    return Interval(min(products), max(products))


def div(a: Interval, b: Interval) -> Interval:
    """a / b; a divisor touching 0 gives an infinite side (both sides if it straddles 0)."""
    if b.lo > 0 or b.hi < 0:
        return mul(a, Interval(1 / b.hi, 1 / b.lo))
    if a.lo > 0 or a.hi < 0:
        if b.lo == 0 < b.hi:
            return mul(a, Interval(1 / b.hi, INF))
        if b.lo < 0 == b.hi:
            return mul(a, Interval(-INF, 1 / b.lo))
    return EVERYTHING


def _power(x: float, exponent: float) -> float:
    try:
        return math.pow(x, exponent)
    except OverflowError:
        return INF if x > 0 or float(exponent).is_integer() and int(exponent) % 2 == 0 else -INF
    except ValueError:
        return INF


def power(a: Interval, exponent: float) -> Interval:
    if exponent == 0:
        return point(1.0)
    if float(exponent).is_integer():
        n = int(exponent)
        if n < 0:
            return div(point(1.0), power(a, -n))
        if n % 2:
            return Interval(_power(a.lo, n), _power(a.hi, n))
        low = 0.0 if a.lo <= 0 <= a.hi else min(abs(a.lo), abs(a.hi))
        return Interval(_power(low, n), _power(a.magnitude, n))
    if a.hi < 0:
        return EVERYTHING
    lo, hi = max(a.lo, 0.0), a.hi
    if exponent > 0:
        return Interval(_power(lo, exponent), _power(hi, exponent))
    return Interval(_power(hi, exponent) if hi > 0 else INF, _power(lo, exponent) if lo > 0 else INF)


def absolute(a: Interval) -> Interval:
    if a.lo >= 0:
        return a
    if a.hi <= 0:
        return neg(a)
    return Interval(0.0, max(-a.lo, a.hi))


def square(a: Interval) -> Interval:
    """`power(a, 2)`, without its general case analysis (squares are hot)."""
    low = 0.0 if a.lo <= 0 <= a.hi else min(abs(a.lo), abs(a.hi))
    return Interval(_power(low, 2), _power(a.magnitude, 2))


def sqrt(a: Interval) -> Interval:
    if a.hi < 0:
        return EVERYTHING
    return Interval(math.sqrt(max(a.lo, 0.0)), math.sqrt(a.hi))


def _exp(x: float) -> float:
    try:
        return math.exp(x)
    except OverflowError:
        return INF


def exp(a: Interval) -> Interval:
    return Interval(_exp(a.lo), _exp(a.hi))


def tanh(a: Interval) -> Interval:
    return Interval(math.tanh(a.lo), math.tanh(a.hi))


def minimum(*items: Interval) -> Interval:
    return Interval(min(i.lo for i in items), min(i.hi for i in items))


def maximum(*items: Interval) -> Interval:
    return Interval(max(i.lo for i in items), max(i.hi for i in items))


def clip(a: Interval, lo: Interval, hi: Interval) -> Interval:
    return minimum(maximum(a, lo), hi)


def sum_of(items) -> Interval:
    total = point(0.0)
    for item in items:
        total = add(total, item)
    return total


def tilt(up_z: Interval) -> Interval:
    """Angle between a unit vector with this z component and the world z axis, in [0, pi]."""
    z = up_z.intersect(UNIT) or UNIT
    return Interval(math.acos(z.hi), math.acos(z.lo))


def compare(op: str, a: Interval, b: Interval) -> Truth:
    if op in ("gt", "ge"):
        return compare("lt" if op == "gt" else "le", b, a)
    if op == "lt":
        return Truth.TRUE if a.hi < b.lo else Truth.FALSE if a.lo >= b.hi else Truth.UNKNOWN
    if op == "le":
        return Truth.TRUE if a.hi <= b.lo else Truth.FALSE if a.lo > b.hi else Truth.UNKNOWN
    if a.lo == a.hi == b.lo == b.hi:
        equal = Truth.TRUE
    elif a.hi < b.lo or b.hi < a.lo:
        equal = Truth.FALSE
    else:
        equal = Truth.UNKNOWN
    return equal if op == "eq" else equal.negate()


def conjunction(a: Truth, b: Truth) -> Truth:
    if Truth.FALSE in (a, b):
        return Truth.FALSE
    return Truth.TRUE if a is b is Truth.TRUE else Truth.UNKNOWN


def disjunction(a: Truth, b: Truth) -> Truth:
    if Truth.TRUE in (a, b):
        return Truth.TRUE
    return Truth.FALSE if a is b is Truth.FALSE else Truth.UNKNOWN


def indicator(value: Truth) -> Interval:
    return {Truth.FALSE: point(0.0), Truth.TRUE: point(1.0)}.get(value, Interval(0.0, 1.0))


# ---------------------------------------------------------------- expressions

Bounds = Interval | tuple[Interval, ...] | Truth


def bounds(expr: ir.Expr, box: Box) -> Bounds:
    """The interval (vector of intervals, or truth value) of `expr` over `box`."""
    return _RULES[type(expr)](expr, box)


def truth(expr: ir.Expr, box: Box) -> Truth:
    value = bounds(expr, box)
    assert isinstance(value, Truth), "a predicate evaluates to a truth value"
    return value


def _const(node: ir.Const, box: Box) -> Bounds:
    if isinstance(node.value, bool):
        return Truth.of(node.value)
    if isinstance(node.value, tuple):
        return tuple(point(v) for v in node.value)
    return point(node.value)


def _state(node: ir.State, box: Box) -> Bounds:
    # A component that `reads` left out cannot affect the result: it may stay unbounded.
    values = tuple(box.get(var, EVERYTHING) for var in state_vars(node))
    return values[0] if node.type.kind == "scalar" else values


def _contact(node: ir.Contact, box: Box) -> Truth:
    value = box.get(contact_var(node), Interval(0.0, 1.0))
    return Truth.TRUE if value.lo >= 0.5 else Truth.FALSE if value.hi < 0.5 else Truth.UNKNOWN


def _component(node: ir.Component, box: Box) -> Bounds:
    operand = node.operand
    if isinstance(operand, ir.State):
        return box.get(state_vars(operand)[node.index], EVERYTHING)
    return bounds(operand, box)[node.index]


def _make_vector(node: ir.MakeVector, box: Box) -> Bounds:
    return tuple(bounds(e, box) for e in node.elements)


def _unary(node: ir.Unary, box: Box) -> Bounds:
    value = bounds(node.operand, box)
    if node.op == "not":
        return value.negate()
    return tuple(neg(v) for v in value) if isinstance(value, tuple) else neg(value)


def _binary(node: ir.Binary, box: Box) -> Bounds:
    left, right = bounds(node.left, box), bounds(node.right, box)
    if node.op == "and":
        return conjunction(left, right)
    if node.op == "or":
        return disjunction(left, right)
    if node.op == "pow":
        return power(left, right.lo)
    operation = {"add": add, "sub": sub, "mul": mul, "div": div}[node.op]
    if isinstance(left, tuple) and isinstance(right, tuple):
        return tuple(operation(a, b) for a, b in zip(left, right))
    if isinstance(left, tuple):
        return tuple(operation(a, right) for a in left)
    if isinstance(right, tuple):
        return tuple(operation(left, b) for b in right)
    return operation(left, right)


def _compare(node: ir.Compare, box: Box) -> Truth:
    return compare(node.op, bounds(node.left, box), bounds(node.right, box))


def _norm(components) -> Interval:
    return sqrt(sum_of(square(c) for c in components))


def _call(node: ir.Call, box: Box) -> Bounds:
    op = node.op
    args = [bounds(a, box) for a in node.args]
    if op == "indicator":
        return indicator(args[0])
    if op == "abs":
        return tuple(absolute(v) for v in args[0]) if isinstance(args[0], tuple) else absolute(args[0])
    if op in _SCALAR_FUNCTIONS:
        return _SCALAR_FUNCTIONS[op](args[0])
    if op == "min":
        return minimum(*args)
    if op == "max":
        return maximum(*args)
    if op == "clip":
        return clip(*args)
    if op == "sum_sq":
        return sum_of(square(c) for c in args[0]) if isinstance(args[0], tuple) else square(args[0])
    if op == "norm":
        return _norm(args[0])
    if op == "norm_xy":
        return _norm(args[0][:2])
    if op in ("dist", "dist_xy"):
        difference = [sub(a, b) for a, b in zip(args[0], args[1])]
        return _norm(difference if op == "dist" else difference[:2])
    if op == "dot":
        return sum_of(mul(a, b) for a, b in zip(args[0], args[1]))
    if op == "tilt":
        return tilt(args[0][2])
    raise ValueError(f"no interval rule for builtin {op!r}")


_SCALAR_FUNCTIONS = {"sqrt": sqrt, "sq": square, "exp": exp, "tanh": tanh}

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
