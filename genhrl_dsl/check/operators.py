"""Typing rules of the arithmetic, logical and comparison operators, with constant folding."""

from __future__ import annotations

import math
import operator
from typing import TYPE_CHECKING

from genhrl_dsl.check import codes, ir
from genhrl_dsl.check.types import BOOL, ValueType
from genhrl_dsl.syntax import ast

if TYPE_CHECKING:
    from genhrl_dsl.check.expressions import ExpressionLowerer

_ARITHMETIC = {"+": "add", "-": "sub", "*": "mul", "/": "div", "^": "pow"}
_COMPARE = {"<": "lt", "<=": "le", ">": "gt", ">=": "ge", "==": "eq", "!=": "ne"}
_PY_COMPARE = {
    "lt": operator.lt, "le": operator.le, "gt": operator.gt,
    "ge": operator.ge, "eq": operator.eq, "ne": operator.ne,
}


def lower_binary(lowerer: "ExpressionLowerer", node: ast.Binary) -> ir.Expr | None:
    from genhrl_dsl.check.expressions import const

    if node.op in ("and", "or"):
        left, right = lowerer.predicate(node.left), lowerer.predicate(node.right)
        if left is None or right is None:
            return None
        if isinstance(left, ir.Const) and isinstance(right, ir.Const):
            value = (left.value and right.value) if node.op == "and" else (left.value or right.value)
            return const(bool(value), BOOL, node.span)
        return ir.Binary.trusted(op=node.op, left=left, right=right, type=BOOL, span=node.span)
    left = lowerer.number(node.left, f"the left operand of `{node.op}`")
    right = lowerer.number(node.right, f"the right operand of `{node.op}`")
    if left is None or right is None:
        return None
    op = _ARITHMETIC[node.op]
    type_ = _arithmetic_type(lowerer, node, op, left, right)
    if type_ is None:
        return None
    if isinstance(left, ir.Const) and isinstance(right, ir.Const):
        folded = _fold(op, left.value, right.value)
        if folded is not None:
            return const(folded, type_, node.span, literal=left.literal and right.literal)
    return ir.Binary.trusted(op=op, left=left, right=right, type=type_, span=node.span)


def _arithmetic_type(lowerer, node: ast.Binary, op: str, left: ir.Expr, right: ir.Expr) -> ValueType | None:
    from genhrl_dsl.check.expressions import is_zero_literal

    lt, rt = left.type, right.type
    if op in ("add", "sub"):
        if lt.kind != rt.kind or lt.size != rt.size:
            lowerer.error(
                codes.SHAPE_MISMATCH, node.span,
                f"cannot {'add' if op == 'add' else 'subtract'} {rt.describe()} {'to' if op == 'add' else 'from'} {lt.describe()}",
                help="take a component (`.x`, `.y`, `.z`) or `norm(...)` of the vector",
            )
            return None
        if is_zero_literal(left):
            return rt
        if is_zero_literal(right) or lt.dimension == rt.dimension:
            return lt
        lowerer.error(
            codes.DIMENSION_MISMATCH, node.span,
            f"cannot {'add' if op == 'add' else 'subtract'} {rt.describe()} {'to' if op == 'add' else 'from'} {lt.describe()}",
            help="give both sides the same unit (a plain number is dimensionless; write `0.5 m`)",
        )
        return None
    if op == "pow":
        if not isinstance(right, ir.Const) or right.type.kind != "scalar" or not right.type.dimension.is_dimensionless:
            lowerer.error(codes.NOT_CONSTANT, node.right.span, "an exponent must be a dimensionless constant")
            return None
        exponent = right.value
        if lt.kind != "scalar":
            lowerer.error(codes.SHAPE_MISMATCH, node.left.span, f"cannot raise {lt.describe()} to a power", help="use `sum_sq(...)` or `norm(...)`")
            return None
        if lt.dimension.is_dimensionless:
            return lt
        if float(exponent).is_integer():
            return lt.with_dim(lt.dimension ** int(exponent))
        lowerer.error(codes.DIMENSION_MISMATCH, node.span, f"a quantity in {lt.dimension} can only be raised to a whole power")
        return None
    if op == "mul":
        if lt.kind == "vector" and rt.kind == "vector":
            lowerer.error(codes.SHAPE_MISMATCH, node.span, "cannot multiply two vectors", help="use `dot(a, b)` or take components")
            return None
        result = lt if lt.kind == "vector" else rt
        return result.with_dim(lt.dimension * rt.dimension)
    if rt.kind == "vector":
        lowerer.error(codes.SHAPE_MISMATCH, node.right.span, f"cannot divide by {rt.describe()}", help="divide by a component or `norm(...)`")
        return None
    if isinstance(right, ir.Const) and right.value == 0.0:
        lowerer.error(codes.INVALID_VALUE, node.right.span, "division by zero")
        return None
    return lt.with_dim(lt.dimension / rt.dimension)


def _fold(op: str, a, b):
    if isinstance(a, tuple) or isinstance(b, tuple):
        if op in ("add", "sub") and isinstance(a, tuple) and isinstance(b, tuple):
            return tuple(x + y if op == "add" else x - y for x, y in zip(a, b))
        if op == "mul":
            vec, k = (a, b) if isinstance(a, tuple) else (b, a)
            return tuple(x * k for x in vec)
        if op == "div" and isinstance(a, tuple):
            return tuple(x / b for x in a)
        return None
    try:
        value = {"add": a + b, "sub": a - b, "mul": a * b}.get(op)
        if op == "div":
            value = a / b
        elif op == "pow":
            value = math.pow(a, b)
    except (OverflowError, ValueError, ZeroDivisionError):
        return None
    return value if value is not None and math.isfinite(value) else None


def lower_compare(lowerer: "ExpressionLowerer", node: ast.Compare) -> ir.Expr | None:
    from genhrl_dsl.check.expressions import const, is_zero_literal

    operands = [lowerer.number(o, "a compared value") for o in node.operands]
    if any(o is None for o in operands):
        return None
    for operand, source in zip(operands, node.operands):
        if operand.type.kind != "scalar":
            lowerer.error(
                codes.SHAPE_MISMATCH, source.span,
                f"cannot compare {operand.type.describe()}",
                help="compare a component (`.x`, `.z`) or `norm(...)` of the vector",
            )
            return None
    dims = {o.type.dimension for o in operands if not is_zero_literal(o)}
    if len(dims) > 1:
        described = ", ".join(o.type.describe() for o in operands)
        lowerer.error(
            codes.DIMENSION_MISMATCH, node.span,
            f"cannot compare quantities of different dimensions: {described}",
            help="give both sides the same unit (a plain number is dimensionless; write `0.5 m`)",
        )
        return None
    result: ir.Expr | None = None
    for left, op, right in zip(operands, node.ops, operands[1:]):
        code = _COMPARE[op]
        span = left.span.join(right.span) if left.span and right.span else node.span
        if isinstance(left, ir.Const) and isinstance(right, ir.Const):
            pair: ir.Expr = const(bool(_PY_COMPARE[code](left.value, right.value)), BOOL, span)
        else:
            pair = ir.Compare.trusted(op=code, left=left, right=right, type=BOOL, span=span)
        result = pair if result is None else ir.Binary.trusted(op="and", left=result, right=pair, type=BOOL, span=node.span)
    return result

