"""Typing and lowering of expressions: `ast.Expr` -> `ir.Expr` in SI units.

One recursive pass resolves names (robot parts against the MJCF tables, objects, `let`s),
computes each node's `ValueType` (kind, vector size, dimension) and folds constants, including
the geometry of static objects. Problems become diagnostics and the node lowers to None, so one
mistake does not cascade into others.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Literal, Sequence

from genhrl_dsl.check import codes, ir
from genhrl_dsl.check.builtins import BUILTINS
from genhrl_dsl.check.geometry import ObjectGeometry
from genhrl_dsl.check.types import BOOL, ValueType, scalar, vec3, vector
from genhrl_dsl.check.units import ANGLE, ANGULAR_VELOCITY, DIMENSIONLESS, LENGTH, UNITS, VELOCITY, Dim
from genhrl_dsl.diagnostics import Applicability, Diagnostic, Edit, Fix, Span
from genhrl_dsl.syntax import ast

EntityKind = Literal["robot", "body", "site", "joint", "object", "floor"]

ROBOT_ATTRIBUTES = ("action", "joint_pos", "joint_vel", "com", "com_vel", "pos", "vel", "up")
PART_ATTRIBUTES = ("pos", "vel", "angvel", "up", "forward")
SITE_ATTRIBUTES = ("pos", "vel")
JOINT_ATTRIBUTES = ("pos", "vel")
OBJECT_ATTRIBUTES = (
    "pos", "vel", "angvel", "up", "size", "radius", "length", "mass",
    "top", "bottom", "front", "back", "left", "right",
)
COMPONENTS = ("x", "y", "z")


@dataclass(frozen=True)
class Entity:
    """A thing a name denotes that is not itself a value (the robot, a body, an object...)."""

    kind: EntityKind
    name: str
    span: Span

    def describe(self) -> str:
        return {"robot": "the robot", "floor": "the floor"}.get(self.kind, f"{self.kind} `{self.name}`")


@dataclass(frozen=True)
class RobotScope:
    """What expressions can see of the robot: its name and a resolver for its members."""

    name: str
    root_body: str
    nu: int
    n_joints: int
    resolve: Callable[[str], tuple[str, str] | None]
    """member name -> (kind, MJCF name) for bodies, sites, joints and aliases."""
    suggestions: Callable[[str], list[str]]
    collision_bodies: frozenset[str]
    slide_joints: frozenset[str]
    """Joints whose position is a length (m), not an angle."""
    actuated_joints: frozenset[str]


@dataclass
class Scope:
    robot: RobotScope | None
    objects: dict[str, ObjectGeometry]
    broken_objects: set[str]
    """Declared objects whose declaration has an error: uses of them are not reported again."""
    lets: dict[str, "Lowered | None"]
    """None for a `let` whose value had an error (already reported)."""


Lowered = ir.Expr | Entity


def const(value, type_: ValueType, span: Span | None, literal: bool = False) -> ir.Const:
    return ir.Const.trusted(value=value, type=type_, span=span, literal=literal)


def is_zero_literal(node: ir.Expr) -> bool:
    return isinstance(node, ir.Const) and node.literal and node.value == 0.0


class ExpressionLowerer:
    def __init__(self, scope: Scope, diagnostics: list[Diagnostic]) -> None:
        self.scope = scope
        self.diagnostics = diagnostics

    def error(self, code, span: Span, message: str, **kwargs) -> None:
        self.diagnostics.append(code.at(span, message, **kwargs))

    # ------------------------------------------------------------ entry points

    def value(self, node: ast.Expr) -> ir.Expr | None:
        """Lower an expression that must be a value (not an entity)."""
        lowered = self.any(node)
        if isinstance(lowered, Entity):
            hint = ".pos" if lowered.kind in ("body", "site", "object", "joint") else ".pelvis.pos"
            self.error(
                codes.SHAPE_MISMATCH, node.span,
                f"{lowered.describe()} is not a value",
                help=f"use one of its attributes, e.g. `{_source_name(node)}{hint}`",
            )
            return None
        return lowered

    def predicate(self, node: ast.Expr) -> ir.Expr | None:
        lowered = self.value(node)
        if lowered is not None and lowered.type.kind != "bool":
            self.error(
                codes.BOOL_NUMBER_MISMATCH, node.span,
                f"expected a predicate, found {lowered.type.describe()}",
                help="compare it with something, e.g. `... > 0.5 m`",
            )
            return None
        return lowered

    def number(self, node: ast.Expr, what: str) -> ir.Expr | None:
        lowered = self.value(node)
        if lowered is not None and lowered.type.kind == "bool":
            self.error(codes.BOOL_NUMBER_MISMATCH, node.span, f"{what} must be a number, found a boolean")
            return None
        return lowered

    def constant(self, node: ast.Expr, what: str, dim: Dim | None, kind: str = "scalar") -> ir.Const | None:
        """Lower a compile-time constant of a given dimension (None: any dimension)."""
        lowered = self.number(node, what)
        if lowered is None:
            return None
        if not isinstance(lowered, ir.Const):
            self.error(codes.NOT_CONSTANT, node.span, f"{what} must be a constant, not depend on the state")
            return None
        if lowered.type.kind != kind:
            self.error(codes.SHAPE_MISMATCH, node.span, f"{what} must be {'a scalar' if kind == 'scalar' else 'a vector'}, found {lowered.type.describe()}")
            return None
        if dim is not None and lowered.type.dimension != dim and not is_zero_literal(lowered):
            self.error(
                codes.DIMENSION_MISMATCH, node.span,
                f"{what} must be in {_unit_hint(dim)}, found {lowered.type.describe()}",
                help=_unit_help(dim),
            )
            return None
        return lowered

    # ------------------------------------------------------------ dispatch

    def any(self, node: ast.Expr) -> Lowered | None:
        return getattr(self, "_" + node.kind)(node)

    def _number(self, node: ast.NumberLit) -> ir.Const:
        if node.unit is None:
            return const(node.value, scalar(), node.span, literal=True)
        dim, factor = UNITS[node.unit]
        return const(node.value * factor, scalar(dim), node.span, literal=True)

    def _bool(self, node: ast.BoolLit) -> ir.Const:
        return const(node.value, BOOL, node.span, literal=True)

    def _vector(self, node: ast.VectorLit) -> ir.Expr | None:
        if node.unit is not None:
            dim, factor = UNITS[node.unit]
            values = []
            for element in node.elements:
                number = _plain_number(element)
                if number is None:
                    self.error(
                        codes.DIMENSION_MISMATCH, element.span,
                        f"a unit after `]` applies to plain numbers only",
                        help=f"write the unit on each element instead: `[... {node.unit}, ...]`",
                    )
                    return None
                values.append(number * factor)
            return const(tuple(values), vector(len(values), dim), node.span, literal=True)
        elements = [self.number(e, "a vector element") for e in node.elements]
        if any(e is None for e in elements):
            return None
        for element, source in zip(elements, node.elements):
            if element.type.kind != "scalar":
                self.error(codes.SHAPE_MISMATCH, source.span, f"vector elements must be scalars, found {element.type.describe()}")
                return None
        dims = {e.type.dimension for e in elements if not is_zero_literal(e)}
        if len(dims) > 1:
            self.error(codes.DIMENSION_MISMATCH, node.span, "vector elements have different dimensions: " + ", ".join(sorted(str(d) for d in dims)))
            return None
        dim = dims.pop() if dims else DIMENSIONLESS
        type_ = vector(len(elements), dim)
        if all(isinstance(e, ir.Const) for e in elements):
            return const(tuple(float(e.value) for e in elements), type_, node.span, literal=all(e.literal for e in elements))
        return ir.MakeVector.trusted(elements=tuple(elements), type=type_, span=node.span)

    def _name(self, node: ast.NameRef) -> Lowered | None:
        name = node.name
        if name in self.scope.lets:
            return self.scope.lets[name]
        robot = self.scope.robot
        if robot is not None and name == robot.name:
            return Entity("robot", name, node.span)
        if name in self.scope.objects:
            return Entity("object", name, node.span)
        if name in self.scope.broken_objects:
            return None
        if name == "floor":
            return Entity("floor", name, node.span)
        if name in BUILTINS:
            self.error(codes.UNKNOWN_NAME, node.span, f"`{name}` is a builtin function; call it as `{name}(...)`")
            return None
        candidates = list(self.scope.lets) + list(self.scope.objects) + ([robot.name] if robot else []) + ["floor"]
        self._unknown(codes.UNKNOWN_NAME, node.span, f"unknown name `{name}`", name, candidates)
        return None

    def _unknown(self, code, span: Span, message: str, name: str, candidates: Sequence[str], extra: list[str] | None = None) -> None:
        matches = extra if extra is not None else close_matches(name, candidates, n=3)
        if matches:
            self.error(
                code, span, message,
                help="did you mean " + " or ".join(f"`{m}`" for m in matches) + "?",
                fix=Fix(
                    message=f"rename to `{matches[0]}`",
                    edits=(Edit(span=span, replacement=matches[0]),),
                    applicability=Applicability.SAFE if len(matches) == 1 else Applicability.UNSAFE,
                ),
            )
        else:
            self.error(code, span, message)

    def _member(self, node: ast.Member) -> Lowered | None:
        base = self.any(node.base)
        if base is None:
            return None
        attribute = node.name.name
        span = node.span
        if isinstance(base, Entity):
            return self._entity_member(base, attribute, node)
        if base.type.is_vec3 and attribute in COMPONENTS:
            index = COMPONENTS.index(attribute)
            type_ = scalar(base.type.dimension)
            if isinstance(base, ir.Const):
                return const(base.value[index], type_, span, literal=base.literal)
            if isinstance(base, ir.MakeVector):
                return base.elements[index]
            return ir.Component.trusted(operand=base, index=index, type=type_, span=span)
        options = COMPONENTS if base.type.is_vec3 else ()
        self._unknown(codes.UNKNOWN_ATTRIBUTE, node.name.span, f"{base.type.describe()} has no attribute `{attribute}`", attribute, options)
        return None

    def _entity_member(self, base: Entity, attribute: str, node: ast.Member) -> Lowered | None:
        span = node.span
        robot = self.scope.robot
        if base.kind == "robot":
            assert robot is not None
            resolved = robot.resolve(attribute)
            if resolved is not None:
                kind, target = resolved
                return Entity(kind, target, span)
            if attribute in ROBOT_ATTRIBUTES:
                return self._robot_attribute(attribute, span)
            self._unknown(
                codes.UNKNOWN_ROBOT_PART, node.name.span,
                f"`{attribute}` is not a body, site, joint or attribute of robot `{robot.name}`",
                attribute, (), extra=robot.suggestions(attribute) or close_matches(attribute, ROBOT_ATTRIBUTES, n=2),
            )
            return None
        if base.kind == "body" and attribute in PART_ATTRIBUTES:
            quantity = {"pos": "body_pos", "vel": "body_vel", "angvel": "body_angvel", "up": "body_up", "forward": "body_forward"}[attribute]
            return ir.State.trusted(quantity=quantity, target=base.name, type=_PART_TYPES[attribute], span=span)
        if base.kind == "site" and attribute in SITE_ATTRIBUTES:
            quantity = {"pos": "site_pos", "vel": "site_vel"}[attribute]
            return ir.State.trusted(quantity=quantity, target=base.name, type=_PART_TYPES[attribute], span=span)
        if base.kind == "joint" and attribute in JOINT_ATTRIBUTES:
            slide = base.name in self.scope.robot.slide_joints
            dim = (LENGTH if slide else ANGLE) if attribute == "pos" else (VELOCITY if slide else ANGULAR_VELOCITY)
            return ir.State.trusted(quantity=f"joint_{attribute}", target=base.name, type=scalar(dim), span=span)
        if base.kind == "object" and attribute in OBJECT_ATTRIBUTES:
            return self._object_attribute(self.scope.objects[base.name], attribute, span, node.name.span)
        options = {"body": PART_ATTRIBUTES, "site": SITE_ATTRIBUTES, "joint": JOINT_ATTRIBUTES, "object": OBJECT_ATTRIBUTES, "floor": ()}[base.kind]
        self._unknown(codes.UNKNOWN_ATTRIBUTE, node.name.span, f"{base.describe()} has no attribute `{attribute}`", attribute, options)
        return None

    def _robot_attribute(self, attribute: str, span: Span) -> ir.Expr:
        robot = self.scope.robot
        assert robot is not None
        if attribute in ("pos", "vel", "up"):
            return ir.State.trusted(quantity=f"body_{attribute}", target=robot.root_body, type=_PART_TYPES[attribute], span=span)
        slides = robot.n_joints > 0 and robot.slide_joints >= robot.actuated_joints
        types = {
            "action": vector(robot.nu),
            "joint_pos": vector(robot.n_joints, LENGTH if slides else ANGLE),
            "joint_vel": vector(robot.n_joints, VELOCITY if slides else ANGULAR_VELOCITY),
            "com": vec3(LENGTH),
            "com_vel": vec3(VELOCITY),
        }
        return ir.State.trusted(quantity=f"robot_{attribute}", type=types[attribute], span=span)

    def _object_attribute(self, geometry: ObjectGeometry, attribute: str, span: Span, name_span: Span) -> ir.Expr | None:
        obj = geometry.object
        static = not obj.movable
        if attribute in ("radius", "length"):
            value = getattr(obj, attribute)
            if value is None:
                self.error(codes.UNKNOWN_ATTRIBUTE, name_span, f"a {obj.shape} has no `{attribute}`", help="use `.size` for its full extents")
                return None
            return const(value, scalar(LENGTH), span)
        if attribute == "size":
            return const(obj.size, vec3(LENGTH), span)
        if attribute == "mass":
            if obj.mass is None:
                self.error(codes.UNKNOWN_ATTRIBUTE, name_span, f"{'marker' if obj.marker else 'static object'} `{obj.name}` has no mass")
                return None
            return const(obj.mass, scalar(Dim(mass=1)), span)
        if attribute in ("vel", "angvel"):
            type_ = vec3(VELOCITY if attribute == "vel" else ANGULAR_VELOCITY)
            if static:
                return const((0.0, 0.0, 0.0), type_, span)
            return ir.State.trusted(quantity=f"object_{attribute}", target=obj.name, type=type_, span=span)
        if attribute == "up":
            if static:
                return const(geometry.up, vec3(), span)
            return ir.State.trusted(quantity="object_up", target=obj.name, type=vec3(), span=span)
        offset = geometry.face_offset(attribute)
        if static:
            return const(tuple(p + o for p, o in zip(obj.pos, offset)), vec3(LENGTH), span)
        position = ir.State.trusted(quantity="object_pos", target=obj.name, type=vec3(LENGTH), span=span)
        if attribute == "pos":
            return position
        return ir.Binary.trusted(op="add", left=position, right=const(offset, vec3(LENGTH), span), type=vec3(LENGTH), span=span)

    def _call(self, node: ast.Call) -> ir.Expr | None:
        from genhrl_dsl.check.calls import lower_call

        return lower_call(self, node)

    def _unary(self, node: ast.Unary) -> ir.Expr | None:
        if node.op == "not":
            operand = self.predicate(node.operand)
            if operand is None:
                return None
            if isinstance(operand, ir.Const):
                return const(not operand.value, BOOL, node.span)
            return ir.Unary.trusted(op="not", operand=operand, type=BOOL, span=node.span)
        operand = self.number(node.operand, f"the operand of unary `{node.op}`")
        if operand is None or node.op == "+":
            return operand
        if isinstance(operand, ir.Const):
            value = tuple(-v for v in operand.value) if isinstance(operand.value, tuple) else -operand.value
            return const(value, operand.type, node.span, literal=operand.literal)
        return ir.Unary.trusted(op="neg", operand=operand, type=operand.type, span=node.span)

    def _binary(self, node: ast.Binary) -> ir.Expr | None:
        from genhrl_dsl.check.operators import lower_binary

        return lower_binary(self, node)

    def _compare(self, node: ast.Compare) -> ir.Expr | None:
        from genhrl_dsl.check.operators import lower_compare

        return lower_compare(self, node)


_PART_TYPES = {
    "pos": vec3(LENGTH),
    "vel": vec3(VELOCITY),
    "angvel": vec3(ANGULAR_VELOCITY),
    "up": vec3(),
    "forward": vec3(),
}


def close_matches(word: str, candidates: Sequence[str], n: int, cutoff: float = 0.6) -> list[str]:
    """`difflib.get_close_matches`, imported only when a name is wrong (a clean check never is)."""
    import difflib

    return difflib.get_close_matches(word, candidates, n=n, cutoff=cutoff)


def _plain_number(node: ast.Expr) -> float | None:
    if isinstance(node, ast.NumberLit) and node.unit is None:
        return node.value
    if isinstance(node, ast.Unary) and node.op in "+-" and isinstance(node.operand, ast.NumberLit) and node.operand.unit is None:
        return -node.operand.value if node.op == "-" else node.operand.value
    return None


def _source_name(node: ast.Expr) -> str:
    if isinstance(node, ast.NameRef):
        return node.name
    if isinstance(node, ast.Member):
        return f"{_source_name(node.base)}.{node.name.name}"
    return "..."


def _unit_hint(dim: Dim) -> str:
    from genhrl_dsl.check.units import describe

    return describe(dim)


def _unit_help(dim: Dim) -> str:
    examples = {LENGTH: "0.5 m", Dim(time=1): "2 s", ANGLE: "20 deg", DIMENSIONLESS: "1.0"}
    example = examples.get(dim)
    return f"write a quantity such as `{example}`" if example else f"give it the unit {_unit_hint(dim)}"
