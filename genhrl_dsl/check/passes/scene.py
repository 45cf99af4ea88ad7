"""Scene checks (GH6xx): objects that penetrate each other, the robot or the floor, float, or
cannot move the way a skill's success needs. Markers never collide, so they may overlap
anything and float anywhere; nothing rests on them either.

Collision tests run in two phases. The broad phase compares world axis-aligned boxes in pure
Python; it is exact for two axis-aligned boxes and for two spheres. Only pairs it cannot decide
reach the narrow phase, which imports trimesh (about 0.6 s) and asks its collision manager
(python-fcl) for the penetration depth of primitive meshes, so a well-separated scene never
imports it. Objects may touch: only penetration deeper than `TOLERANCE` counts.

The robot's start pose is its bodies at their keyframe positions, each a sphere of the
binding's `body_radius`, joined to its parent body by a capsule of the same radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterator, Literal

from genhrl_dsl.check import ir
from genhrl_dsl.check.geometry import ObjectGeometry, Vec3
from genhrl_dsl.check.passes import scene_codes as codes
from genhrl_dsl.check.program import ProgramContext
from genhrl_dsl.check.traversal import walk
from genhrl_dsl.check.units import UNITS
from genhrl_dsl.diagnostics import Applicability, Diagnostic, Edit, Fix, Label, Severity, Span
from genhrl_dsl.syntax import ast

TOLERANCE = 0.01
"""Metres of penetration (or of height above a support) that still count as touching."""

HEAVY_FACTOR = 5.0
"""A free object heavier than this many robots is taken to be immovable by the robot."""

POSE_ATTRIBUTES = frozenset({"pos", "vel", "angvel", "up", "top", "bottom", "front", "back", "left", "right"})


def run(program: ir.Program, context: ProgramContext) -> list[Diagnostic]:
    objects = [ObjectGeometry(obj) for obj in program.scene.objects if not obj.marker]
    diagnostics = _object_overlaps(objects, context)
    if context.binding is not None and context.tables is not None:
        diagnostics += _robot_overlaps(objects, context)
    diagnostics += _floor_and_support(objects, context)
    if context.tables is not None:
        diagnostics += _heavy_objects(program, context.tables.total_mass)
    diagnostics += _static_objects_expected_to_move(program, context)
    return diagnostics


# ---------------------------------------------------------------- solids and collision


@dataclass(frozen=True)
class Solid:
    """A primitive shape at a world pose; `extent` holds full box sides, else (radius, length)."""

    shape: Literal["box", "sphere", "cylinder", "capsule"]
    extent: tuple[float, ...]
    pos: Vec3
    rotation: tuple[Vec3, Vec3, Vec3]
    bounds: tuple[Vec3, Vec3]

    @property
    def axis_aligned(self) -> bool:
        return all(abs(self.rotation[i][j] - (i == j)) < 1e-12 for i in range(3) for j in range(3))


def object_solid(geometry: ObjectGeometry) -> Solid:
    obj = geometry.object
    extent = obj.size if obj.shape == "box" else (obj.radius or 0.0, obj.length or 0.0)
    return Solid(obj.shape, tuple(extent), obj.pos, geometry.rotation, geometry.bounds())


def robot_solids(tables, radius: float) -> list[tuple[str, Solid]]:
    """The robot at its keyframe: a sphere per body, a capsule from each body to its parent."""
    identity = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    solids = []
    for name, body in tables.bodies.items():
        solids.append((name, Solid("sphere", (radius, 0.0), body.keyframe_pos, identity, _box_around([body.keyframe_pos], radius))))
        parent = tables.bodies.get(body.parent) if body.parent else None
        if parent is None:
            continue
        a, b = parent.keyframe_pos, body.keyframe_pos
        length = math.dist(a, b)
        if length < 1e-6:
            continue
        centre = tuple((p + q) / 2 for p, q in zip(a, b))
        axis = _rotation_onto_z(tuple((q - p) / length for p, q in zip(a, b)))
        solids.append((name, Solid("capsule", (radius, length), centre, axis, _box_around([a, b], radius))))
    return solids


def _box_around(points: list[Vec3], radius: float) -> tuple[Vec3, Vec3]:
    return (
        tuple(min(p[i] for p in points) - radius for i in range(3)),
        tuple(max(p[i] for p in points) + radius for i in range(3)),
    )


def _rotation_onto_z(direction: Vec3) -> tuple[Vec3, Vec3, Vec3]:
    """A rotation whose third column (the local z axis) is `direction` (a unit vector)."""
    helper = (1.0, 0.0, 0.0) if abs(direction[0]) < 0.9 else (0.0, 1.0, 0.0)
    x = _normalised(_cross(helper, direction))
    y = _cross(direction, x)
    return tuple((x[i], y[i], direction[i]) for i in range(3))  # type: ignore[return-value]


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _normalised(v: Vec3) -> Vec3:
    length = math.sqrt(sum(c * c for c in v))
    return tuple(c / length for c in v)  # type: ignore[return-value]


def _box_overlap(a: tuple[Vec3, Vec3], b: tuple[Vec3, Vec3]) -> float:
    """Smallest overlap of two axis-aligned boxes over the three axes (negative: a gap)."""
    return min(min(a[1][i], b[1][i]) - max(a[0][i], b[0][i]) for i in range(3))


Pair = tuple[int, int]


def penetrating_pairs(first: list[Solid], second: list[Solid] | None = None) -> set[Pair]:
    """Index pairs of solids that penetrate by more than `TOLERANCE`.

    Pairs (i, j) of `first` x `second`, or of `first` with itself (i < j) when `second` is
    None. Boxes decide what they can; all undecided pairs go to trimesh in one query.
    """
    within = second is None
    others = first if second is None else second
    decided: set[Pair] = set()
    undecided: list[Pair] = []
    for i, a in enumerate(first):
        for j, b in enumerate(others):
            if (within and j <= i) or _box_overlap(a.bounds, b.bounds) <= TOLERANCE:
                continue
            if a.shape == b.shape == "box" and a.axis_aligned and b.axis_aligned:
                decided.add((i, j))
            elif a.shape == b.shape == "sphere":
                if a.extent[0] + b.extent[0] - math.dist(a.pos, b.pos) > TOLERANCE:
                    decided.add((i, j))
            else:
                undecided.append((i, j))
    if undecided:
        depths = mesh_depths(first, others, undecided)
        decided |= {pair for pair in undecided if depths[pair] > TOLERANCE}
    return decided


def mesh_depths(first: list[Solid], second: list[Solid], pairs: list[Pair]) -> dict[Pair, float]:
    """Penetration depth of each pair, from trimesh's collision manager on primitive meshes."""
    import trimesh.collision

    left, right = trimesh.collision.CollisionManager(), trimesh.collision.CollisionManager()
    for i in sorted({i for i, _ in pairs}):
        left.add_object(f"a{i}", _mesh(first[i]), transform=_transform(first[i]))
    for j in sorted({j for _, j in pairs}):
        right.add_object(f"b{j}", _mesh(second[j]), transform=_transform(second[j]))
    _, contacts = left.in_collision_other(right, return_data=True)
    depths = dict.fromkeys(pairs, 0.0)
    for contact in contacts:
        a, b = sorted(contact.names)
        pair = (int(a[1:]), int(b[1:]))
        if pair in depths:
            depths[pair] = max(depths[pair], contact.depth)
    return depths


def _mesh(solid: Solid):
    import trimesh

    if solid.shape == "box":
        return trimesh.creation.box(extents=solid.extent)
    radius, length = solid.extent
    if solid.shape == "sphere":
        return trimesh.creation.icosphere(subdivisions=3, radius=radius)
    if solid.shape == "cylinder":
        return trimesh.creation.cylinder(radius=radius, height=length, sections=48)
    return trimesh.creation.capsule(height=length, radius=radius, count=[24, 24])


def _transform(solid: Solid):
    import numpy as np

    matrix = np.eye(4)
    matrix[:3, :3] = solid.rotation
    matrix[:3, 3] = solid.pos
    return matrix


# ---------------------------------------------------------------- placement checks


def _object_overlaps(objects: list[ObjectGeometry], context: ProgramContext) -> list[Diagnostic]:
    """Each object that penetrates an earlier one, reported once (against the first)."""
    earliest: dict[int, int] = {}
    for i, j in sorted(penetrating_pairs([object_solid(geometry) for geometry in objects])):
        earliest.setdefault(j, i)
    diagnostics = []
    for j, i in sorted(earliest.items()):
        later, first = objects[j].object, objects[i].object.name
        diagnostics.append(codes.OVERLAP.at(
            _pos_span(later, context), f"`{later.name}` overlaps `{first}`",
            labels=(Label(span=context.object_decls[first].name.span, message=f"`{first}` is here"),),
            help="move one of them; objects may touch but not penetrate",
        ))
    return diagnostics


def _robot_overlaps(objects: list[ObjectGeometry], context: ProgramContext) -> list[Diagnostic]:
    parts = robot_solids(context.tables, context.binding.body_radius)
    touched: dict[int, str] = {}
    for i, j in sorted(penetrating_pairs([solid for _, solid in parts], [object_solid(geometry) for geometry in objects])):
        touched.setdefault(j, parts[i][0])
    if not touched:
        return []
    robot = next((item for module in context.modules for item in module.items if isinstance(item, ast.RobotDecl)), None)
    keyframe = context.tables.default_keyframe or "qpos0"
    (x0, y0, _), (x1, y1, _) = _box_around([corner for _, solid in parts for corner in solid.bounds], 0.0)
    diagnostics = []
    for j, body in sorted(touched.items()):
        obj = objects[j].object
        diagnostics.append(codes.ROBOT_OVERLAP.at(
            _pos_span(obj, context), f"`{obj.name}` overlaps the robot's start pose (at body `{body}`)",
            labels=(Label(span=robot.name.span, message=f"the robot starts at keyframe `{keyframe}`"),) if robot else (),
            help=f"the robot starts within x [{x0:.2f}, {x1:.2f}] m, y [{y0:.2f}, {y1:.2f}] m; move the object clear of it",
        ))
    return diagnostics


def _floor_and_support(objects: list[ObjectGeometry], context: ProgramContext) -> list[Diagnostic]:
    bounds = [geometry.bounds() for geometry in objects]
    diagnostics = []
    for index, geometry in enumerate(objects):
        obj = geometry.object
        bottom = bounds[index][0][2]
        if bottom < -TOLERANCE:
            what = (
                "MuJoCo pushes a free object out of the floor violently at the first step" if obj.movable
                else "a static object may sink, but its size and faces then include the buried part"
            )
            diagnostics.append(codes.BURIED.at(
                _pos_span(obj, context), f"`{obj.name}` reaches {-bottom * 100:.0f} cm below the floor: {what}",
                help="raise it to rest on the floor", fix=_height_fix(obj, obj.pos[2] - bottom, context),
                severity=None if obj.movable else Severity.WARNING,
            ))
            continue
        if bottom <= TOLERANCE:
            continue
        tops = [other[1][2] for k, other in enumerate(bounds) if k != index and _under(other, bounds[index])]
        if any(top >= bottom - TOLERANCE for top in tops):
            continue
        rest = max(tops, default=0.0)
        fate = "a free object drops at the first step" if obj.movable else "a static object hangs in the air"
        diagnostics.append(codes.FLOATING.at(
            _pos_span(obj, context), f"`{obj.name}` floats {(bottom - rest) * 100:.0f} cm above what is under it: {fate}",
            help="lower it onto the floor or onto the object under it",
            fix=_height_fix(obj, obj.pos[2] - bottom + rest, context),
        ))
    return diagnostics


def _under(lower: tuple[Vec3, Vec3], upper: tuple[Vec3, Vec3]) -> bool:
    """Whether box `lower` lies under box `upper`: footprints overlap, it starts no higher up."""
    (ax0, ay0, az0), (ax1, ay1, _) = lower
    (bx0, by0, bz0), (bx1, by1, _) = upper
    return min(ax1, bx1) > max(ax0, bx0) and min(ay1, by1) > max(ay0, by0) and az0 - TOLERANCE <= bz0


def _height_fix(obj: ir.SceneObject, z: float, context: ProgramContext) -> Fix | None:
    """Rewrite the z of a literal `pos [x, y, z] unit` to `z` (metres)."""
    value = _pos_field(obj, context)
    if not isinstance(value, ast.VectorLit) or len(value.elements) != 3 or not isinstance(value.elements[2], ast.NumberLit):
        return None
    element = value.elements[2]
    unit = element.unit or value.unit
    if unit is None or unit not in UNITS:
        return None
    text = f"{z / UNITS[unit][1]:.6g}" + (f" {element.unit}" if element.unit else "")
    return Fix(message=f"set its height to {z:.6g} m", edits=(Edit(span=element.span, replacement=text),), applicability=Applicability.UNSAFE)


def _pos_field(obj: ir.SceneObject, context: ProgramContext) -> ast.Expr | None:
    decl = context.object_decls.get(obj.name)
    field = next((f for f in decl.fields if f.key.name == "pos"), None) if decl else None
    return field.value if field else None


def _pos_span(obj: ir.SceneObject, context: ProgramContext) -> Span | None:
    value = _pos_field(obj, context)
    return value.span if value is not None else obj.span


# ---------------------------------------------------------------- objects a success needs moved


def _heavy_objects(program: ir.Program, robot_mass: float) -> list[Diagnostic]:
    heavy = {obj.name: obj for obj in program.scene.objects if obj.movable and obj.mass and obj.mass > HEAVY_FACTOR * robot_mass}
    diagnostics = []
    for skill in program.skills:
        if skill.success is None or not heavy:
            continue
        reported: set[str] = set()
        for compare in (node for node in walk(skill.success.expr) if isinstance(node, ir.Compare)):
            reads = list(walk(compare))
            if any(isinstance(n, ir.Contact) or (isinstance(n, ir.State) and not n.quantity.startswith("object_")) for n in reads):
                continue
            for state in (n for n in reads if isinstance(n, ir.State) and n.target in heavy and n.target not in reported):
                reported.add(state.target)
                obj = heavy[state.target]
                diagnostics.append(codes.TOO_HEAVY.at(
                    state.span,
                    f"`{skill.name}` needs `{obj.name}` to move, but it weighs {obj.mass:g} kg,"
                    f" {obj.mass / robot_mass:.0f} times the robot ({robot_mass:.1f} kg)",
                    help=f"lighten `{obj.name}` (below {HEAVY_FACTOR * robot_mass:.0f} kg) or make the success not depend on moving it",
                ))
    return diagnostics


def _static_objects_expected_to_move(program: ir.Program, context: ProgramContext) -> list[Diagnostic]:
    """Comparisons that lowering folded to a constant that never holds, blamed on a static pose.

    The IR keeps a folded comparison as a boolean `Const` whose span starts where its first
    operand does; the syntax tree says which static object's pose it read and under how many
    `not`s it stands.
    """
    static = {obj.name for obj in program.scene.objects if not obj.movable}
    diagnostics = []
    for skill in program.skills:
        decl = context.skill_decls[skill.name]
        success = next((stmt for stmt in decl.body if isinstance(stmt, ast.Success)), None)
        if not static or success is None or skill.success is None:
            continue
        folded = {
            node.span.start: node.value
            for node in walk(skill.success.expr)
            if isinstance(node, ir.Const) and node.type.kind == "bool" and node.span
        }
        lets = {stmt.name.name: stmt.value for stmt in decl.body if isinstance(stmt, ast.Let)}
        for compare, negated in _comparisons(success.predicate, lets):
            if folded.get(_lowered_start(compare.operands[0], lets)) is not negated:
                continue
            read = next((node for node in _expanded(compare, lets) if _static_pose(node, static)), None)
            if read is None:
                continue
            obj = read.base.name
            kind = "a marker" if program.object(obj).marker else "static"
            diagnostics.append(codes.STATIC_MOVES.at(
                read.span,
                f"`{obj}` is {kind}, so `{obj}.{read.name.name}` never changes"
                f" and this comparison in the success of `{skill.name}` never holds",
                labels=(Label(span=context.object_decls[obj].name.span, message=f"`{obj}` is declared {kind}"),),
                help=f"declare `{obj}` `free;` with a `mass` if the robot should move it",
            ))
    return diagnostics


def _comparisons(root: ast.Expr, lets: dict[str, ast.Expr]) -> Iterator[tuple[ast.Compare, bool]]:
    """The comparisons of a predicate, each with whether an odd number of `not`s negates it."""
    stack, expanded = [(root, False)], set()
    while stack:
        node, negated = stack.pop()
        if isinstance(node, ast.Compare):
            yield node, negated
        elif isinstance(node, ast.Unary) and node.op == "not":
            stack.append((node.operand, not negated))
        elif isinstance(node, ast.Binary) and node.op in ("and", "or"):
            stack += [(node.right, negated), (node.left, negated)]
        elif isinstance(node, ast.NameRef) and node.name in lets and node.name not in expanded:
            expanded.add(node.name)
            stack.append((lets[node.name], negated))


def _lowered_start(node: ast.Expr, lets: dict[str, ast.Expr]) -> int:
    """Where the lowered form of `node` starts: a `let` name lowers to the let's value."""
    while isinstance(node, ast.NameRef) and node.name in lets:
        node = lets[node.name]
    return node.span.start


def _static_pose(node: ast.Node, static: set[str]) -> bool:
    return isinstance(node, ast.Member) and isinstance(node.base, ast.NameRef) and node.base.name in static and node.name.name in POSE_ATTRIBUTES


def _expanded(root: ast.Node, lets: dict[str, ast.Expr]) -> Iterator[ast.Node]:
    """Every expression node under `root`, reading through the skill's `let` names (each once)."""
    stack, expanded = [root], set()
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, ast.NameRef) and node.name in lets and node.name not in expanded:
            expanded.add(node.name)
            stack.append(lets[node.name])
        stack.extend(reversed(_children(node)))


def _children(node: ast.Node) -> tuple[ast.Node, ...]:
    if isinstance(node, ast.Member):
        return (node.base,)
    if isinstance(node, ast.Unary):
        return (node.operand,)
    if isinstance(node, ast.Binary):
        return (node.left, node.right)
    if isinstance(node, ast.Compare):
        return node.operands
    if isinstance(node, ast.Call):
        return node.args
    if isinstance(node, ast.VectorLit):
        return node.elements
    return ()
