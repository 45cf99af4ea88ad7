"""Typing rules of the builtin functions (see `builtins.py` for their documentation)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from genhrl_dsl.check import codes, ir
from genhrl_dsl.check.builtins import BUILTINS
from genhrl_dsl.check.types import BOOL, ValueType, scalar
from genhrl_dsl.check.units import ANGLE, LENGTH
from genhrl_dsl.syntax import ast

if TYPE_CHECKING:
    from genhrl_dsl.check.expressions import Entity, ExpressionLowerer

_UNARY_FOLD = {
    "abs": abs,
    "sqrt": lambda x: math.sqrt(x) if x >= 0 else None,
    "sq": lambda x: x * x,
    "exp": lambda x: math.exp(x) if x < 700 else None,
    "tanh": math.tanh,
}


def lower_call(lowerer: "ExpressionLowerer", node: ast.Call) -> ir.Expr | None:
    name = node.func.name
    builtin = BUILTINS.get(name)
    if builtin is None:
        lowerer._unknown(
            codes.UNKNOWN_NAME, node.func.span, f"unknown function `{name}`", name, list(BUILTINS)
        )
        return None
    count = len(node.args)
    if count < builtin.min_args or (builtin.max_args is not None and count > builtin.max_args):
        expected = (
            f"{builtin.min_args}" if builtin.min_args == builtin.max_args
            else f"at least {builtin.min_args}" if builtin.max_args is None
            else f"{builtin.min_args} to {builtin.max_args}"
        )
        lowerer.error(
            codes.BAD_ARGUMENTS, node.span,
            f"`{name}` takes {expected} argument{'s' if expected != '1' else ''}, got {count}",
            help=builtin.signature,
        )
        return None
    rule = _RULES[name]
    return rule(lowerer, node)


def _call(op: str, args, type_: ValueType, node: ast.Call) -> ir.Expr:
    return ir.Call.trusted(op=op, args=tuple(args), type=type_, span=node.span)


def _scalars(lowerer, node: ast.Call) -> list[ir.Expr] | None:
    args = [lowerer.number(a, f"an argument of `{node.func.name}`") for a in node.args]
    if any(a is None for a in args):
        return None
    for arg, source in zip(args, node.args):
        if arg.type.kind != "scalar":
            lowerer.error(
                codes.SHAPE_MISMATCH, source.span,
                f"`{node.func.name}` takes scalars, found {arg.type.describe()}",
                help="take a component (`.x`, `.z`) or `norm(...)`",
            )
            return None
    return args


def _unary(op: str, dimensionless: bool = False, vectors: bool = False):
    def rule(lowerer, node: ast.Call):
        from genhrl_dsl.check.expressions import const

        arg = lowerer.number(node.args[0], f"the argument of `{op}`")
        if arg is None:
            return None
        if arg.type.kind == "vector" and not vectors:
            lowerer.error(codes.SHAPE_MISMATCH, node.args[0].span, f"`{op}` takes a scalar, found {arg.type.describe()}", help="take a component or `norm(...)`")
            return None
        dim = arg.type.dimension
        if dimensionless and not dim.is_dimensionless:
            lowerer.error(
                codes.DIMENSION_MISMATCH, node.args[0].span,
                f"`{op}` needs a dimensionless argument, found {arg.type.describe()}",
                help=f"divide by a scale in the same unit, e.g. `{op}(d / 0.5 m)`",
            )
            return None
        if op == "sqrt":
            half = dim.halve()
            if half is None:
                lowerer.error(codes.DIMENSION_MISMATCH, node.args[0].span, f"cannot take the square root of a quantity in {dim}")
                return None
            type_ = arg.type.with_dim(half)
        elif op == "sq":
            type_ = arg.type.with_dim(dim * dim)
        else:
            type_ = arg.type
        if isinstance(arg, ir.Const) and not isinstance(arg.value, tuple):
            folded = _UNARY_FOLD[op](arg.value)
            if folded is not None:
                return const(folded, type_, node.span)
        return _call(op, [arg], type_, node)

    return rule


def _same_dim(lowerer, node: ast.Call, args: list[ir.Expr]):
    from genhrl_dsl.check.expressions import is_zero_literal

    dims = {a.type.dimension for a in args if not is_zero_literal(a)}
    if len(dims) > 1:
        lowerer.error(
            codes.DIMENSION_MISMATCH, node.span,
            f"the arguments of `{node.func.name}` have different dimensions: " + ", ".join(a.type.describe() for a in args),
            help="give every argument the same unit",
        )
        return None
    return dims.pop() if dims else args[0].type.dimension


def _extremum(op: str):
    def rule(lowerer, node: ast.Call):
        from genhrl_dsl.check.expressions import const

        args = _scalars(lowerer, node)
        if args is None:
            return None
        dim = _same_dim(lowerer, node, args)
        if dim is None:
            return None
        if op == "clip" and all(isinstance(a, ir.Const) for a in args[1:]) and args[1].value >= args[2].value:
            lowerer.error(codes.INVALID_VALUE, node.span, "`clip(x, lo, hi)` needs lo < hi")
            return None
        type_ = scalar(dim)
        if all(isinstance(a, ir.Const) for a in args):
            values = [a.value for a in args]
            folded = {"min": min(values), "max": max(values)}.get(op)
            if op == "clip":
                folded = min(max(values[0], values[1]), values[2])
            return const(folded, type_, node.span)
        return _call(op, args, type_, node)

    return rule


def _vector_arg(lowerer, node: ast.Call, index: int, *, vec3_only: bool) -> ir.Expr | None:
    arg = lowerer.number(node.args[index], f"the argument of `{node.func.name}`")
    if arg is None:
        return None
    if arg.type.kind != "vector" and not (node.func.name == "sum_sq" and arg.type.kind == "scalar"):
        lowerer.error(codes.SHAPE_MISMATCH, node.args[index].span, f"`{node.func.name}` takes a vector, found {arg.type.describe()}")
        return None
    if vec3_only and not arg.type.is_vec3:
        lowerer.error(codes.SHAPE_MISMATCH, node.args[index].span, f"`{node.func.name}` takes a 3-vector, found {arg.type.describe()}")
        return None
    return arg


def _norm(op: str):
    def rule(lowerer, node: ast.Call):
        arg = _vector_arg(lowerer, node, 0, vec3_only=op == "norm_xy")
        if arg is None:
            return None
        dim = arg.type.dimension
        type_ = scalar(dim * dim) if op == "sum_sq" else scalar(dim)
        return _call(op, [arg], type_, node)

    return rule


def _point(lowerer, node: ast.Expr, function: str) -> ir.Expr | None:
    """A point argument: a 3-vector in metres, or an entity standing for its position."""
    from genhrl_dsl.check.expressions import Entity

    lowered = lowerer.any(node)
    if lowered is None:
        return None
    if isinstance(lowered, Entity):
        if lowered.kind == "floor":
            lowerer.error(codes.BAD_ARGUMENTS, node.span, f"`{function}` needs a point; the floor has no position")
            return None
        if lowered.kind == "joint":
            lowerer.error(codes.BAD_ARGUMENTS, node.span, f"`{function}` needs a point; a joint has an angle, not a position")
            return None
        if lowered.kind == "robot":
            return lowerer._robot_attribute("pos", node.span)
        if lowered.kind == "object":
            return lowerer._object_attribute(lowerer.scope.objects[lowered.name], "pos", node.span, node.span)
        quantity = "body_pos" if lowered.kind == "body" else "site_pos"
        from genhrl_dsl.check.types import vec3

        return ir.State.trusted(quantity=quantity, target=lowered.name, type=vec3(LENGTH), span=node.span)
    if not lowered.type.is_vec3 or lowered.type.dimension != LENGTH:
        lowerer.error(codes.BAD_ARGUMENTS, node.span, f"`{function}` needs a position (a 3-vector in m), found {lowered.type.describe()}")
        return None
    return lowered


def _distance(op: str):
    def rule(lowerer, node: ast.Call):
        points = [_point(lowerer, a, op) for a in node.args]
        if any(p is None for p in points):
            return None
        return _call(op, points, scalar(LENGTH), node)

    return rule


def _dot(lowerer, node: ast.Call):
    a = _vector_arg(lowerer, node, 0, vec3_only=True)
    b = _vector_arg(lowerer, node, 1, vec3_only=True)
    if a is None or b is None:
        return None
    return _call("dot", [a, b], scalar(a.type.dimension * b.type.dimension), node)


def _robot_part(lowerer, node: ast.Expr, function: str) -> "Entity | None":
    from genhrl_dsl.check.expressions import Entity

    lowered = lowerer.any(node)
    if lowered is None:
        return None
    if not isinstance(lowered, Entity) or lowered.kind not in ("robot", "body"):
        what = lowered.describe() if isinstance(lowered, Entity) else lowered.type.describe()
        lowerer.error(
            codes.BAD_ARGUMENTS, node.span,
            f"`{function}` needs the robot or one of its bodies, found {what}",
            help=f"e.g. `{function}(g1.pelvis{', 20 deg' if function == 'upright' else ''})`"
            if function != "contact" else "e.g. `contact(g1.left_ankle_roll_link, block)`",
        )
        return None
    return lowered


def _tilt_of(lowerer, part: "Entity", node: ast.Call) -> ir.Expr:
    body = lowerer.scope.robot.root_body if part.kind == "robot" else part.name
    return ir.Call.trusted(op="tilt", args=(ir.State.trusted(quantity="body_up", target=body, type=_unit_vec3(), span=part.span),), type=scalar(ANGLE), span=node.span)


def _unit_vec3() -> ValueType:
    from genhrl_dsl.check.types import vec3

    return vec3()


def _tilt(lowerer, node: ast.Call):
    part = _robot_part(lowerer, node.args[0], "tilt")
    return None if part is None else _tilt_of(lowerer, part, node)


def _upright(lowerer, node: ast.Call):
    part = _robot_part(lowerer, node.args[0], "upright")
    limit = lowerer.constant(node.args[1], "the tilt limit of `upright`", ANGLE)
    if part is None or limit is None:
        return None
    return ir.Compare.trusted(op="lt", left=_tilt_of(lowerer, part, node), right=limit, type=BOOL, span=node.span)


def _contact(lowerer, node: ast.Call):
    from genhrl_dsl.check.expressions import Entity, close_matches

    part = _robot_part(lowerer, node.args[0], "contact")
    other = lowerer.any(node.args[1])
    if part is None or other is None:
        return None
    if not isinstance(other, Entity) or other.kind not in ("object", "floor"):
        what = other.describe() if isinstance(other, Entity) else other.type.describe()
        lowerer.error(codes.BAD_ARGUMENTS, node.args[1].span, f"`contact` needs a scene object or `floor` as its second argument, found {what}")
        return None
    geometry = lowerer.scope.objects.get(other.name) if other.kind == "object" else None
    if geometry is not None and geometry.object.marker:
        from genhrl_dsl.syntax.format_expr import render_expr

        lowerer.error(
            codes.BAD_ARGUMENTS, node.args[1].span,
            f"`{other.name}` is a marker, which never collides, so this contact can never happen",
            help=f"to reach the marker, compare a distance, e.g. `dist({render_expr(node.args[0])}, {other.name}) < 0.1 m`",
        )
        return None
    robot = lowerer.scope.robot
    if part.kind == "body" and part.name not in robot.collision_bodies:
        nearest = close_matches(part.name, sorted(robot.collision_bodies), n=3, cutoff=0.4)
        lowerer.error(
            codes.BAD_ARGUMENTS, node.args[0].span,
            f"body `{part.name}` has no collision geom in the robot's MJCF, so it can never touch anything",
            help=("bodies with collision geoms near it: " + ", ".join(f"`{n}`" for n in nearest)) if nearest else "use a body with a collision geom, or the robot itself",
        )
        return None
    return ir.Contact.trusted(robot_body=None if part.kind == "robot" else part.name, other=other.name, type=BOOL, span=node.span)


_RULES = {
    "abs": _unary("abs", vectors=True),
    "sqrt": _unary("sqrt"),
    "sq": _unary("sq"),
    "exp": _unary("exp", dimensionless=True),
    "tanh": _unary("tanh", dimensionless=True),
    "min": _extremum("min"),
    "max": _extremum("max"),
    "clip": _extremum("clip"),
    "norm": _norm("norm"),
    "norm_xy": _norm("norm_xy"),
    "sum_sq": _norm("sum_sq"),
    "dist": _distance("dist"),
    "dist_xy": _distance("dist_xy"),
    "dot": _dot,
    "tilt": _tilt,
    "upright": _upright,
    "contact": _contact,
}
