"""Quantitative semantics of predicates (STL robustness), used by `auto_shape`.

A comparison `a > b` becomes the margin `(a - b) / s`, positive exactly when it holds, where `s`
is a characteristic scale of the compared dimension (so margins in metres and radians can be
combined); `and` becomes `min`, `or` becomes `max`, `not` negation. Atomic booleans without a
margin (`contact(...)`) count +1 when true and -1 when false.
"""

from __future__ import annotations

from genhrl_dsl.check import ir
from genhrl_dsl.check.types import scalar
from genhrl_dsl.check.units import ANGLE, ANGULAR_VELOCITY, LENGTH, TIME, VELOCITY

CHARACTERISTIC_SCALE = {
    tuple(LENGTH): 0.5,
    tuple(ANGLE): 0.5,
    tuple(VELOCITY): 1.0,
    tuple(ANGULAR_VELOCITY): 2.0,
    tuple(TIME): 1.0,
}

_NUMBER = scalar()


def _const(value: float, span) -> ir.Const:
    return ir.Const(value=value, type=_NUMBER, span=span)


def robustness(expr: ir.Expr) -> ir.Expr:
    span = expr.span
    if isinstance(expr, ir.Const):
        return _const(1.0 if expr.value else -1.0, span)
    if isinstance(expr, ir.Compare):
        scale = CHARACTERISTIC_SCALE.get(tuple(expr.left.type.dim), 1.0)
        if expr.op in ("gt", "ge"):
            margin = ir.Binary(op="sub", left=expr.left, right=expr.right, type=expr.left.type, span=span)
        elif expr.op in ("lt", "le"):
            margin = ir.Binary(op="sub", left=expr.right, right=expr.left, type=expr.left.type, span=span)
        else:
            difference = ir.Binary(op="sub", left=expr.left, right=expr.right, type=expr.left.type, span=span)
            distance = ir.Call(op="abs", args=(difference,), type=expr.left.type, span=span)
            margin = distance if expr.op == "ne" else ir.Unary(op="neg", operand=distance, type=expr.left.type, span=span)
        return ir.Binary(op="div", left=margin, right=ir.Const(value=scale, type=expr.left.type, span=span), type=_NUMBER, span=span)
    if isinstance(expr, ir.Binary) and expr.op in ("and", "or"):
        op = "min" if expr.op == "and" else "max"
        return ir.Call(op=op, args=(robustness(expr.left), robustness(expr.right)), type=_NUMBER, span=span)
    if isinstance(expr, ir.Unary) and expr.op == "not":
        return ir.Unary(op="neg", operand=robustness(expr.operand), type=_NUMBER, span=span)
    indicator = ir.Call(op="indicator", args=(expr,), type=_NUMBER, span=span)
    doubled = ir.Binary(op="mul", left=_const(2.0, span), right=indicator, type=_NUMBER, span=span)
    return ir.Binary(op="sub", left=doubled, right=_const(1.0, span), type=_NUMBER, span=span)
