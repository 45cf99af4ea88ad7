"""Wording and locating for the reward and predicate analyses: numbers, witnesses and spans."""

from __future__ import annotations

import math

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis import interval as iv
from genhrl_dsl.check.analysis.interval import Box, Interval, Truth
from genhrl_dsl.check.analysis.variables import Var, contact_var, state_vars
from genhrl_dsl.check.traversal import walk
from genhrl_dsl.diagnostics import Label, Span

WITNESS_VALUES = 4
"""Variables quoted when a diagnostic shows a witness state."""


def fmt(value: float) -> str:
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return f"{value:.3g}"


def label(span: Span | None, message: str) -> tuple[Label, ...]:
    return (Label(span=span, message=message),) if span is not None else ()


def describe_state(row: dict[Var, float], variables, robot: str) -> str:
    """A few variables of a witness state, e.g. `g1.pelvis.pos.x = 4.1, contact(...) = true`."""
    parts = []
    for var in sorted(variables, key=Var.order)[:WITNESS_VALUES]:
        value = row[var]
        shown = ("true" if value >= 0.5 else "false") if var.quantity == "contact" else fmt(value)
        parts.append(f"{var.describe(robot)} = {shown}")
    more = len(variables) - WITNESS_VALUES
    return ", ".join(parts) + (f" (and {more} more)" if more > 0 else "")


def span_of_var(expr: ir.Expr, var: Var) -> Span | None:
    """The span of the first node of `expr` that reads `var` (a component, a state or a contact)."""
    fallback = None
    for node in walk(expr):
        if isinstance(node, ir.Component) and isinstance(node.operand, ir.State) and node.index == var.index:
            if var in state_vars(node.operand):
                return node.span
        elif isinstance(node, ir.State) and var in state_vars(node):
            fallback = fallback or node.span
        elif isinstance(node, ir.Contact) and contact_var(node) == var:
            return node.span
    return fallback


def children(node: ir.Expr) -> list[ir.Expr]:
    """The operands of an IR node, in order."""
    found = [getattr(node, name) for name in ("operand", "left", "right") if getattr(node, name, None) is not None]
    return found + list(getattr(node, "args", ()) or ()) + list(getattr(node, "elements", ()) or ())


def structure(node: ir.Expr) -> tuple:
    """A key equal for structurally equal expressions, whatever their spans."""
    fields = tuple(getattr(node, name, None) for name in ("op", "index", "quantity", "target", "robot_body", "other"))
    value = node.value if isinstance(node, ir.Const) else None
    return (node.node, fields, value, tuple(structure(child) for child in children(node)))


def _bounded(value) -> bool:
    if isinstance(value, Truth):
        return True
    if isinstance(value, tuple):
        return all(v.bounded for v in value)
    return value.bounded


def unbounded_part(expr: ir.Expr, box: Box) -> tuple[ir.Expr, str] | None:
    """The innermost sub-expression whose bounds are infinite although its operands' are not."""
    for node in walk(expr):
        value = iv.bounds(node, box)
        if _bounded(value) or not all(_bounded(iv.bounds(child, box)) for child in children(node)):
            continue
        if isinstance(node, ir.Binary) and node.op in ("div", "pow"):
            divisor = iv.bounds(node.right, box) if node.op == "div" else iv.bounds(node.left, box)
            what = "its divisor" if node.op == "div" else "its base"
            return node, f"{what} can be 0 (it ranges over [{fmt(divisor.lo)}, {fmt(divisor.hi)}])"
        if isinstance(value, Interval):
            return node, f"this ranges over [{fmt(value.lo)}, {fmt(value.hi)}]"
        return node, "this is unbounded"
    return None
