"""Which object coordinates an IR expression reads, including those folded into constants.

A free object's position is an `ir.State`, which `variables.reads` sees. A static object's
geometry (`low_wall.pos.x`, `block.front`) is folded to a number while lowering, so the IR no
longer says where a constant came from; its span still does. This module collects, from a
skill's syntax tree (its terms, predicates and `let`s), every reference to an object's
position-like attribute with the axes it reads, and attributes a folded constant to the
references inside its span.
"""

from __future__ import annotations

from dataclasses import dataclass

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis.variables import reads
from genhrl_dsl.check.traversal import walk
from genhrl_dsl.diagnostics import Span
from genhrl_dsl.syntax import ast

POSITIONAL = frozenset({"pos", "top", "bottom", "front", "back", "left", "right"})
AXES = {"x": 0, "y": 1, "z": 2}
ALL_AXES = frozenset({0, 1, 2})


@dataclass(frozen=True)
class ObjectReference:
    """`object` is referred to at `span`, reading the coordinates `axes` of its position."""

    object: str
    axes: frozenset[int]
    span: Span


def object_references(decl: ast.SkillDecl, objects) -> list[ObjectReference]:
    """Every positional reference to one of `objects` in the syntax tree of a skill."""
    found: list[ObjectReference] = []
    stack: list = [decl]
    while stack:
        node = stack.pop()
        reference = _reference(node, objects)
        if reference is not None:
            found.append(reference)
            continue
        stack.extend(_subnodes(node))
    return found


def _reference(node, objects) -> ObjectReference | None:
    """The reference `node` makes, if it is `obj`, `obj.attr` or `obj.attr.axis`."""
    if isinstance(node, ast.NameRef) and node.name in objects:
        return ObjectReference(node.name, ALL_AXES, node.span)
    if not isinstance(node, ast.Member):
        return None
    base = node.base
    if isinstance(base, ast.NameRef) and base.name in objects:
        if node.name.name in POSITIONAL:
            return ObjectReference(base.name, ALL_AXES, node.span)
        return ObjectReference(base.name, frozenset(), node.span)
    if node.name.name in AXES and isinstance(base, ast.Member) and isinstance(base.base, ast.NameRef):
        if base.base.name in objects and base.name.name in POSITIONAL:
            return ObjectReference(base.base.name, frozenset({AXES[node.name.name]}), node.span)
    return None


def _subnodes(node) -> list:
    children = []
    for value in node.__dict__.values():  # the node's fields, in order
        if isinstance(value, ast.Node):
            children.append(value)
        elif isinstance(value, tuple):
            children.extend(v for v in value if isinstance(v, ast.Node))
    return children


def folded_reads(expr: ir.Expr, references: list[ObjectReference]) -> set[tuple[str, int]]:
    """(object, axis) pairs that constants folded from object geometry contribute to `expr`."""
    found: set[tuple[str, int]] = set()
    for node in walk(expr):
        if isinstance(node, ir.Const) and not node.literal and node.span is not None:
            for reference in references:
                if node.span.covers(reference.span):
                    found.update((reference.object, axis) for axis in reference.axes)
    return found


def object_reads(expr: ir.Expr, references: list[ObjectReference]) -> set[tuple[str, int]]:
    """(object, axis) pairs `expr` reads: free objects' states and static objects' constants."""
    found = folded_reads(expr, references)
    found.update((var.target, var.index) for var in reads(expr) if var.quantity == "object_pos")
    return found
