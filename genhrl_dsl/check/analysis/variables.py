"""The scalar state variables that IR expressions read, and which ones each expression reads.

An `ir.State` leaf is a vector or scalar quantity of the simulator (a body's position, the
action, one joint's angle); the analyses work on its scalar components, one `Var` each. A
`contact(part, object)` is a 0/1 variable of its own. `reads` is the dependency analysis: it
follows component selection through vector arithmetic, so `(ball.pos + offset).x` reads only
`ball.pos.x`, which is what the lateral checks need to know ("does this read any y?").
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

from genhrl_dsl.check import ir

VELOCITY_QUANTITIES = frozenset({
    "body_vel", "body_angvel", "site_vel", "object_vel", "object_angvel", "joint_vel",
    "robot_joint_vel", "robot_com_vel",
})
"""Quantities that are rates: thresholding one without a dwell is transient."""

ROBOT_POSITIONS = frozenset({"body_pos", "site_pos", "robot_com"})
"""Quantities giving a point of the robot in world coordinates."""

UNIT_VECTORS = frozenset({"body_up", "body_forward", "object_up"})

_ATTRIBUTE = {
    "body_pos": "pos", "body_vel": "vel", "body_angvel": "angvel", "body_up": "up",
    "body_forward": "forward", "site_pos": "pos", "site_vel": "vel", "object_pos": "pos",
    "object_vel": "vel", "object_angvel": "angvel", "object_up": "up", "joint_pos": "pos",
    "joint_vel": "vel", "robot_action": "action", "robot_joint_pos": "joint_pos",
    "robot_joint_vel": "joint_vel", "robot_com": "com", "robot_com_vel": "com_vel",
}
_AXES = "xyz"


class Var(NamedTuple):
    """One scalar of the state: component `index` of `quantity` of `target`.

    For a contact, `quantity` is "contact", `target` the robot body (None: any) and `other`
    the object or "floor"; its value is 1.0 while touching, else 0.0.
    """

    quantity: str
    target: str | None
    index: int = 0
    other: str | None = None

    def order(self) -> tuple[str, str, int, str]:
        """A sort key (`target` and `other` may be None, which does not compare with str)."""
        return (self.quantity, self.target or "", self.index, self.other or "")

    @property
    def is_robot(self) -> bool:
        return not self.quantity.startswith("object_") and self.quantity != "contact"

    def describe(self, robot: str) -> str:
        """The variable as a spec would write it, e.g. `g1.pelvis.pos.z` or `ball.vel.x`."""
        if self.quantity == "contact":
            part = f"{robot}.{self.target}" if self.target else robot
            return f"contact({part}, {self.other})"
        attribute = _ATTRIBUTE[self.quantity]
        if self.quantity.startswith("object_"):
            return f"{self.target}.{attribute}.{_AXES[self.index]}"
        if self.quantity.startswith("joint_"):
            return f"{robot}.{self.target}.{attribute}"
        if self.quantity in ("robot_action", "robot_joint_pos", "robot_joint_vel"):
            return f"{robot}.{attribute}[{self.index}]"
        owner = f"{robot}.{self.target}" if self.target else robot
        return f"{owner}.{attribute}.{_AXES[self.index]}"


def state_vars(node: ir.State) -> tuple[Var, ...]:
    """The scalar variables of a state leaf, in component order."""
    return _components(node.quantity, node.target, 0 if node.type.kind == "scalar" else node.type.size)


@lru_cache(maxsize=4096)
def _components(quantity: str, target: str | None, size: int) -> tuple[Var, ...]:
    if size == 0:
        return (Var(quantity, target, 0),)
    return tuple(Var(quantity, target, i) for i in range(size))


def contact_var(node: ir.Contact) -> Var:
    return Var("contact", node.robot_body, 0, node.other)


_MEMO_SIZE = 1 << 16
_memo: dict[int, tuple[ir.Expr, frozenset[Var]]] = {}


def reads(expr: ir.Expr) -> frozenset[Var]:
    """Every state variable the value of `expr` can depend on.

    Memoised by identity (the entry keeps its expression alive, so an id is never reused for
    another expression while it is cached): the analyses ask about the same nodes many times.
    """
    entry = _memo.get(id(expr))
    if entry is not None and entry[0] is expr:
        return entry[1]
    found: set[Var] = set()
    _collect(expr, None, found)
    if len(_memo) >= _MEMO_SIZE:
        _memo.clear()
    result = _memo[id(expr)] = (expr, frozenset(found))
    return result[1]


def reads_all(exprs) -> frozenset[Var]:
    found: set[Var] = set()
    for expr in exprs:
        if expr is not None:
            found |= reads(expr)
    return frozenset(found)


def _collect(node: ir.Expr, index: int | None, found: set[Var]) -> None:
    """Add what `node` reads; `index` restricts a vector node to one of its components.

    Without a component to restrict to, an operand reads what `reads` says it does: asking it
    reuses what is memoised for sub-expressions shared by many predicates (a skill's success
    inside every combination the passes build from it)."""
    if index is None and type(node) in _WHOLE_OPERANDS:
        for operand in _WHOLE_OPERANDS[type(node)](node):
            found.update(reads(operand))
        return
    if isinstance(node, ir.State):
        variables = state_vars(node)
        found.update(variables if index is None or node.type.kind == "scalar" else (variables[index],))
    elif isinstance(node, ir.Contact):
        found.add(contact_var(node))
    elif isinstance(node, ir.Component):
        _collect(node.operand, node.index, found)
    elif isinstance(node, ir.MakeVector):
        for position, element in enumerate(node.elements):
            if index is None or index == position:
                _collect(element, None, found)
    elif isinstance(node, ir.Unary):
        _collect(node.operand, index, found)
    elif isinstance(node, ir.Binary):
        _collect(node.left, index if node.left.type.kind == "vector" else None, found)
        _collect(node.right, index if node.right.type.kind == "vector" else None, found)
    elif isinstance(node, ir.Compare):
        _collect(node.left, None, found)
        _collect(node.right, None, found)
    elif isinstance(node, ir.Call):
        for arg in node.args:
            for component in _components_used(node, index):
                _collect(arg, component, found)


_WHOLE_OPERANDS = {
    ir.Unary: lambda node: (node.operand,),
    ir.Compare: lambda node: (node.left, node.right),
    ir.Binary: lambda node: (node.left, node.right),
}
"""Nodes whose operands, read without a component restriction, are read whole."""


def _components_used(node: ir.Call, index: int | None) -> tuple[int | None, ...]:
    """Which components of its vector arguments a builtin reads (None: all of them)."""
    if node.op == "abs" and node.type.kind == "vector":
        return (index,)
    if node.op == "tilt":
        return (2,)
    if node.op in ("norm_xy", "dist_xy"):
        return (0, 1)
    return (None,)
