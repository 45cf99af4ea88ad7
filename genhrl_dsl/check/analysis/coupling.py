"""Physical couplings between state variables, which a box (one interval per variable) misses.

The box lets every variable range independently, so it contains states no robot can be in: the
torso a metre from the pelvis, a foot touching a wall it is nowhere near. Before asking "is
there a state where P holds?", the analyses conjoin P with `couplings(P)`, the physical laws
that tie together what P reads:

- kinematic chain: every body, site and the centre of mass read stays, on each axis, within
  `StateSpace.chain_length` of the root body (that length of links lies between them);
- contact: a body touching the floor has its frame no higher than `CONTACT_REACH`; touching
  an object, its frame lies within `CONTACT_REACH` of the object's bounding box (a static
  object's box at its declared pose; for a free object, which may turn or topple, its centre
  plus the radius of the sphere around it). Contacts of the robot as a whole are left free.

These are implications over IR expressions, so contraction, sampling and concrete evaluation
all respect them without knowing about them.
"""

from __future__ import annotations

import math

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis.statebox import StateSpace
from genhrl_dsl.check.analysis.variables import ROBOT_POSITIONS, Var, reads
from genhrl_dsl.check.geometry import local_half_extents
from genhrl_dsl.check.types import BOOL, scalar, vec3
from genhrl_dsl.check.units import LENGTH

CONTACT_REACH = 0.3
"""How far (m) a body's frame may be from what its collision geoms touch (generous for the G1)."""

_LENGTH = scalar(LENGTH)
_VEC3 = vec3(LENGTH)


def physical(space: StateSpace, predicate: ir.Expr) -> ir.Expr:
    """`predicate` and the couplings between what it reads."""
    laws = couplings(space, predicate)
    result = predicate
    for law in laws:
        result = _node(ir.Binary, op="and", left=result, right=law, type=BOOL, span=predicate.span)
    return result


def couplings(space: StateSpace, predicate: ir.Expr) -> list[ir.Expr]:
    variables = reads(predicate)
    contacts = sorted((v for v in variables if v.quantity == "contact" and v.target is not None), key=Var.order)
    laws = [law for var in contacts for law in _cached(space, var, _contact)]
    touched = variables | {v for law in laws for v in reads(law)}
    root = space.program.robot.root_body
    parts = {(v.quantity, v.target) for v in touched if v.quantity in ROBOT_POSITIONS} - {("body_pos", root)}
    for quantity, target in sorted(parts, key=str):
        laws += _cached(space, Var(quantity, target, 2), _chain)
    return laws


def _cached(space: StateSpace, var: Var, build) -> list[ir.Expr]:
    key = (build.__name__, var)
    if key not in space.laws:
        space.laws[key] = build(space, var)
    return space.laws[key]


def _chain(space: StateSpace, var: Var) -> list[ir.Expr]:
    root = space.program.robot.root_body
    reach = space.chain_length(var)
    return [
        _within(_sub(_coordinate(var.quantity, var.target, axis), _coordinate("body_pos", root, axis)), -reach, reach)
        for axis in range(3)
    ]


def _contact(space: StateSpace, var: Var) -> list[ir.Expr]:
    touching = _node(ir.Contact, robot_body=var.target, other=var.other, type=BOOL)
    if var.other == "floor":
        law = _compare("le", _coordinate("body_pos", var.target, 2), _const(CONTACT_REACH))
        return [_implies(touching, law)]
    geometry = space.objects[var.other]
    laws = []
    for axis in range(3):
        frame = _coordinate("body_pos", var.target, axis)
        if geometry.object.movable:
            radius = math.sqrt(sum(h * h for h in local_half_extents(geometry.object))) + CONTACT_REACH
            offset = _sub(frame, _coordinate("object_pos", var.other, axis))
            laws.append(_implies(touching, _within(offset, -radius, radius)))
        else:
            low, high = geometry.bounds()
            laws.append(_implies(touching, _within(frame, low[axis] - CONTACT_REACH, high[axis] + CONTACT_REACH)))
    return laws


def _node(kind: type, **fields) -> ir.Expr:
    """An IR node built from fields known to be valid (skips pydantic's validation: it is hot)."""
    return kind.trusted(**fields)


def _coordinate(quantity: str, target: str | None, axis: int) -> ir.Expr:
    state = _node(ir.State, quantity=quantity, target=target, type=_VEC3)
    return _node(ir.Component, operand=state, index=axis, type=_LENGTH)


def _const(value: float) -> ir.Const:
    return _node(ir.Const, value=value, type=_LENGTH)


def _sub(a: ir.Expr, b: ir.Expr) -> ir.Expr:
    return _node(ir.Binary, op="sub", left=a, right=b, type=_LENGTH)


def _compare(op: str, a: ir.Expr, b: ir.Expr) -> ir.Expr:
    return _node(ir.Compare, op=op, left=a, right=b, type=BOOL)


def _within(value: ir.Expr, low: float, high: float) -> ir.Expr:
    above, below = _compare("ge", value, _const(low)), _compare("le", value, _const(high))
    return _node(ir.Binary, op="and", left=above, right=below, type=BOOL)


def _implies(condition: ir.Expr, consequence: ir.Expr) -> ir.Expr:
    negated = _node(ir.Unary, op="not", operand=condition, type=BOOL)
    return _node(ir.Binary, op="or", left=negated, right=consequence, type=BOOL)
