"""Printing expressions in canonical form with the fewest parentheses that keep the tree.

Precedence, loosest first, as the grammar nests its rules:

    or  <  and  <  not  <  comparison chain  <  + -  <  * /  <  unary + -  <  ^  <  .member  <  atom

Each position in the grammar requires a least precedence of the expression placed there, and a
child is parenthesised exactly when its own precedence is lower than that:

- `or`, `and`, `+ -`, `* /` are left-associative: the left operand may share the operator's level,
  the right one must bind tighter, so `a - (b - c)` and `a / (b * c)` keep their parentheses;
- `not` takes a `not` or anything tighter; comparison operands are sums (`(a < b) == c` keeps its
  parentheses, `a < b < c` is one chain);
- unary `-`/`+` takes a unary or tighter, so `-a ^ 2` is `-(a ^ 2)` and `(-a) ^ 2` keeps its;
- `^` is right-associative: its left operand is a member access or an atom, its right operand a
  unary, so `a ^ -b` and `a ^ b ^ c` need none;
- `.name` applies to a member access or an atom: `(a + b).x`, but `f(a).x` and `1 m.x`.

Spacing: one space around binary operators and comparisons (also `^`, which keeps `1 m/s ^ 2`
from lexing as the unit `m/s^2`), none inside brackets and parentheses, `, ` between elements,
units one space after their number or vector (`0.5 m`, `[1, 2, 3] m`). Numbers keep the text the
author wrote (`0.50`, `1_000`).

Left-associative chains are printed iteratively, so a 400-term sum (the parser's depth limit) does
not recurse 400 frames deep.
"""

from __future__ import annotations

from genhrl_dsl.syntax import ast

OR, AND, NOT, COMPARE, SUM, PRODUCT, UNARY, POWER, POSTFIX, ATOM = range(1, 11)

_BINARY_LEVEL = {"or": OR, "and": AND, "+": SUM, "-": SUM, "*": PRODUCT, "/": PRODUCT, "^": POWER}


def precedence(expr: ast.Expr) -> int:
    """How tightly `expr` binds; a position requiring more puts it in parentheses."""
    if isinstance(expr, ast.Binary):
        return _BINARY_LEVEL[expr.op]
    if isinstance(expr, ast.Unary):
        return NOT if expr.op == "not" else UNARY
    if isinstance(expr, ast.Compare):
        return COMPARE
    if isinstance(expr, ast.Member):
        return POSTFIX
    return ATOM


def render_expr(expr: ast.Expr, required: int = OR) -> str:
    """The canonical text of `expr` placed where the grammar requires precedence `required`."""
    if isinstance(expr, ast.NumberLit):
        text = expr.text if expr.unit is None else f"{expr.text} {expr.unit}"
    elif isinstance(expr, ast.NameRef):
        text = expr.name
    elif isinstance(expr, ast.BoolLit):
        text = "true" if expr.value else "false"
    elif isinstance(expr, ast.VectorLit):
        elements = ", ".join(render_expr(element) for element in expr.elements)
        text = f"[{elements}]" if expr.unit is None else f"[{elements}] {expr.unit}"
    elif isinstance(expr, ast.Call):
        text = f"{expr.func.name}({', '.join(render_expr(arg) for arg in expr.args)})"
    elif isinstance(expr, ast.Member):
        text = f"{render_expr(expr.base, POSTFIX)}.{expr.name.name}"
    elif isinstance(expr, ast.Unary):
        if expr.op == "not":
            text = f"not {render_expr(expr.operand, NOT)}"
        else:
            text = f"{expr.op}{render_expr(expr.operand, UNARY)}"
    elif isinstance(expr, ast.Compare):
        pieces = [render_expr(expr.operands[0], SUM)]
        for op, operand in zip(expr.ops, expr.operands[1:]):
            pieces.append(f"{op} {render_expr(operand, SUM)}")
        text = " ".join(pieces)
    elif expr.op == "^":
        text = f"{render_expr(expr.left, POSTFIX)} ^ {render_expr(expr.right, UNARY)}"
    else:
        text = " ".join(chain_pieces(expr))
    return f"({text})" if precedence(expr) < required else text


def chain_pieces(expr: ast.Expr) -> list[str]:
    """`a + b - c` -> ["a", "+ b", "- c"]: where a long line may break, before each operator.

    Only a left-associative binary operator at the top of `expr` gives more than one piece; the
    chain is the run of operators of that same level down its left spine.
    """
    if not isinstance(expr, ast.Binary) or expr.op == "^":
        return [render_expr(expr)]
    level = _BINARY_LEVEL[expr.op]
    tail: list[str] = []
    node: ast.Expr = expr
    while isinstance(node, ast.Binary) and node.op != "^" and _BINARY_LEVEL[node.op] == level:
        tail.append(f"{node.op} {render_expr(node.right, level + 1)}")
        node = node.left
    return [render_expr(node, level), *reversed(tail)]
