"""Walks over the IR: the sub-expressions of a node, every node of an expression, expression
sizes, and the depth-first training order of a skill hierarchy. The checker's passes, the
compiler and the trainer all walk the same trees, so the walks live beside the IR."""

from __future__ import annotations

from genhrl_dsl.check import ir


def training_order(skills: list[ir.Skill], roots: tuple[str, ...]) -> tuple[str, ...]:
    """Depth first, post-order: a skill's children (in order) before the skill itself."""
    by_name = {s.name: s for s in skills}
    order: list[str] = []
    visiting: set[str] = set()

    def visit(name: str) -> None:
        if name in order or name in visiting or name not in by_name:
            return
        visiting.add(name)
        for child in by_name[name].children:
            visit(child)
        visiting.discard(name)
        order.append(name)

    for root in roots:
        visit(root)
    for skill in skills:
        visit(skill.name)
    return tuple(order)


def operands(node: ir.Expr) -> tuple[ir.Expr, ...]:
    """The direct sub-expressions of an IR node. Dispatches on the node's class: asking a pydantic
    model for a field it lacks goes through its `__getattr__` and an exception, which is slow."""
    kind = type(node)
    if kind is ir.Binary or kind is ir.Compare:
        return (node.left, node.right)
    if kind is ir.Unary or kind is ir.Component:
        return (node.operand,)
    if kind is ir.Call:
        return node.args
    if kind is ir.MakeVector:
        return node.elements
    return ()


def walk(expr: ir.Expr):
    """Every node of an IR expression, depth first (iteratively: expressions may be deep)."""
    stack = [expr]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(operands(node))


class TreeMeasures:
    """Node count and depth of IR expressions as trees, where a `let` used twice counts twice.

    Memoised per node (by identity; an entry keeps its node alive so the id is not reused), so
    `let`s that each use the one before twice cost their few distinct nodes, not their 2^n paths.
    """

    def __init__(self) -> None:
        self._known: dict[int, tuple[int, int, ir.Expr]] = {}

    def of(self, expr: ir.Expr) -> tuple[int, int]:
        """(nodes, depth) of `expr`; computed iteratively, children before their parent."""
        known = self._known
        stack = [expr]
        while stack:
            node = stack[-1]
            if id(node) in known:
                stack.pop()
                continue
            children = operands(node)
            pending = [child for child in children if id(child) not in known]
            if pending:
                stack.extend(pending)
                continue
            stack.pop()
            nodes = 1 + sum(known[id(child)][0] for child in children)
            depth = 1 + max((known[id(child)][1] for child in children), default=0)
            known[id(node)] = (nodes, depth, node)
        nodes, depth, _ = known[id(expr)]
        return nodes, depth
