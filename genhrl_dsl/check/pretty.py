"""IR expressions as readable text (for `genhrlc review`, analysis messages and prompts).

Values print in SI units with the unit of their dimension; state reads print as the names a spec
uses (`pelvis.pos`, `ball.vel`). Parentheses are added only where precedence needs them.
"""

from __future__ import annotations

from genhrl_dsl.check import ir
from genhrl_dsl.check.units import Dim, describe

_PRECEDENCE = {"or": 1, "and": 2, "compare": 4, "add": 5, "sub": 5, "mul": 6, "div": 6, "neg": 7, "pow": 8}
_SYMBOL = {"add": "+", "sub": "-", "mul": "*", "div": "/", "pow": "^", "and": "and", "or": "or"}
_COMPARE = {"lt": "<", "le": "<=", "gt": ">", "ge": ">=", "eq": "==", "ne": "!="}
_STATE = {
    "body_pos": "pos", "body_vel": "vel", "body_angvel": "angvel", "body_up": "up",
    "body_forward": "forward", "site_pos": "pos", "site_vel": "vel", "object_pos": "pos",
    "object_vel": "vel", "object_angvel": "angvel", "object_up": "up", "joint_pos": "pos",
    "joint_vel": "vel",
}


def _quantity(value: float, dim: Dim) -> str:
    text = f"{value:g}"
    return text if dim.is_dimensionless else f"{text} {describe(dim)}"


def _const(node: ir.Const) -> str:
    dim = node.type.dimension
    if isinstance(node.value, bool):
        return "true" if node.value else "false"
    if isinstance(node.value, tuple):
        inner = ", ".join(f"{v:g}" for v in node.value)
        return f"[{inner}]" + ("" if dim.is_dimensionless else f" {describe(dim)}")
    return _quantity(node.value, dim)


def expression(node: ir.Expr) -> str:
    return _print(node)[0]


def _print(node: ir.Expr) -> tuple[str, int]:
    atom = 9
    if isinstance(node, ir.Const):
        text = _const(node)
        return text, (7 if text.startswith("-") else atom)
    if isinstance(node, ir.State):
        if node.quantity.startswith("robot_"):
            return f"robot.{node.quantity[6:]}", atom
        return f"{node.target}.{_STATE[node.quantity]}", atom
    if isinstance(node, ir.Component):
        inner, precedence = _print(node.operand)
        return f"{_wrap(inner, precedence, atom)}.{'xyz'[node.index]}", atom
    if isinstance(node, ir.MakeVector):
        return "[" + ", ".join(expression(e) for e in node.elements) + "]", atom
    if isinstance(node, ir.Contact):
        return f"contact({node.robot_body or 'robot'}, {node.other})", atom
    if isinstance(node, ir.Call):
        return f"{node.op}(" + ", ".join(expression(a) for a in node.args) + ")", atom
    if isinstance(node, ir.Unary):
        inner, precedence = _print(node.operand)
        if node.op == "not":
            return f"not {_wrap(inner, precedence, 3)}", 3
        return f"-{_wrap(inner, precedence, 8)}", 7
    if isinstance(node, ir.Compare):
        left, lp = _print(node.left)
        right, rp = _print(node.right)
        return f"{_wrap(left, lp, 5)} {_COMPARE[node.op]} {_wrap(right, rp, 5)}", 4
    if isinstance(node, ir.Binary):
        level = _PRECEDENCE[node.op]
        left, lp = _print(node.left)
        right, rp = _print(node.right)
        right_needs = level + (0 if node.op == "pow" else 1)
        left_needs = level + 1 if node.op == "pow" else level
        return f"{_wrap(left, lp, left_needs)} {_SYMBOL[node.op]} {_wrap(right, rp, right_needs)}", level
    raise TypeError(f"unknown IR node {type(node).__name__}")


def _wrap(text: str, precedence: int, needed: int) -> str:
    return f"({text})" if precedence < needed else text
