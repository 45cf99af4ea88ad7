"""Lints (GH7xx, `genhrlc lint` only): unused objects and `let`s, scene constants copied as
numbers, and names that are not snake_case. All work on the syntax tree, which still holds what
lowering folds away (names of static objects, literals as written).

Magic numbers (GH703) are reported with few false positives in mind: a length literal counts
only where it stands for an absolute world coordinate, and only when it equals a coordinate of
a static object on that same axis (the positions of free objects change, so their declared
values are not constants to name). A literal is absolute when it is compared with, added to or
subtracted from a coordinate of the robot or of a free object (`g1.pelvis.pos.x > 3.15 m`), or
min/max of such coordinates, or is the whole value of a `let` named `..._x`, `..._y` or `..._z`.
On x and y it is matched against `pos` and the faces on that axis (`front`/`back`, `left`/
`right`); on z only against `top` (a height to clear or stand on), and never for the height of
the robot's root body, which is posture (a 0.5 m crouch), not a place in the scene. Zero is
never a magic number. Extents (`size`, `radius`) are not matched: they collide with common
margins and tolerances. A vector literal equal to the centre or a face point of a static
object is reported wherever it is.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from typing import Iterator

from genhrl_dsl.check import ir
from genhrl_dsl.check.geometry import ObjectGeometry
from genhrl_dsl.check.passes import lint_codes as codes
from genhrl_dsl.check.program import ProgramContext
from genhrl_dsl.check.sources import LoadedSources
from genhrl_dsl.check.units import LENGTH, UNITS
from genhrl_dsl.diagnostics import Applicability, Diagnostic, Edit, Fix, SourceFile, Span
from genhrl_dsl.syntax import ast

EPSILON = 1e-9
AXES = "xyz"
POSITIONS = frozenset({"pos", "com", "top", "bottom", "front", "back", "left", "right"})
AXIS_FACES = {"x": ("pos", "front", "back"), "y": ("pos", "left", "right"), "z": ("top",)}
SNAKE_CASE = re.compile(r"[a-z_][a-z0-9_]*\Z")


def run(program: ir.Program, context: ProgramContext, loaded: LoadedSources) -> list[Diagnostic]:
    refs = {name: _name_refs(decl) for name, decl in context.skill_decls.items()}
    diagnostics = _unused_objects(context, refs)
    for name, decl in context.skill_decls.items():
        diagnostics += _unused_lets(decl, refs[name], loaded.sources)
    diagnostics += _magic_numbers(program, context)
    diagnostics += _names(program, context, refs)
    return diagnostics


run.wants_sources = True


def nodes(root: ast.Node) -> Iterator[tuple[ast.Node, ast.Node | None]]:
    """Every syntax node under `root` (itself included) with its parent, depth first."""
    stack: list[tuple[ast.Node, ast.Node | None]] = [(root, None)]
    while stack:
        node, parent = stack.pop()
        yield node, parent
        children = []
        for name in _node_fields(type(node)):
            value = getattr(node, name)
            for item in value if isinstance(value, tuple) else (value,):
                if isinstance(item, ast.Node):
                    children.append((item, node))
        stack.extend(reversed(children))


@functools.cache
def _node_fields(kind: type) -> tuple[str, ...]:
    return tuple(name for name in kind.model_fields if name != "span")


def _name_refs(root: ast.Node) -> dict[str, list[ast.NameRef]]:
    refs: dict[str, list[ast.NameRef]] = {}
    for node, _ in nodes(root):
        if isinstance(node, ast.NameRef):
            refs.setdefault(node.name, []).append(node)
    return refs


# ---------------------------------------------------------------- unused declarations


def _unused_objects(context: ProgramContext, refs: dict[str, dict[str, list[ast.NameRef]]]) -> list[Diagnostic]:
    used: set[str] = set()
    for name, decl in context.skill_decls.items():
        used |= set(refs[name])
        used |= {ident.name for stmt in decl.body if isinstance(stmt, ast.Observe) for ident in stmt.names}
    return [
        codes.UNUSED_OBJECT.at(
            decl.name.span, f"no skill reads or observes `{name}`",
            help="remove it, or name it where it matters (a term, a predicate, `observe`)",
        )
        for name, decl in context.object_decls.items()
        if name not in used
    ]


def _unused_lets(decl: ast.SkillDecl, used: dict[str, list[ast.NameRef]], sources: dict[str, SourceFile]) -> list[Diagnostic]:
    return [
        codes.UNUSED_LET.at(
            stmt.name.span, f"`let {stmt.name.name}` is never used in skill `{decl.name.name}`",
            help="use it where its value is meant, or remove it",
            fix=Fix(message=f"remove `let {stmt.name.name}`", edits=(Edit(span=_whole_lines(stmt.span, sources), replacement=""),)),
        )
        for stmt in decl.body
        if isinstance(stmt, ast.Let) and stmt.name.name not in used
    ]


def _whole_lines(span: Span, sources: dict[str, SourceFile]) -> Span:
    """`span` widened to its whole lines (newline included) when nothing else is on them."""
    source = sources.get(span.file)
    if source is None:
        return span
    line_start = span.start - (span.column - 1)
    line_end = source.text.find("\n", span.end)
    line_end = len(source.text) if line_end < 0 else line_end + 1
    if source.text[line_start:span.start].strip() or source.text[span.end:line_end].strip():
        return span
    return source.span(line_start, line_end)


# ---------------------------------------------------------------- magic numbers


def _magic_numbers(program: ir.Program, context: ProgramContext) -> list[Diagnostic]:
    static = [ObjectGeometry(obj) for obj in program.scene.objects if not obj.movable]
    if not static:
        return []
    movers = _Movers.of(program)
    coordinates = {axis: _axis_constants(static, axis) for axis in AXES}
    points = _point_constants(static)
    diagnostics = []
    for decl in context.skill_decls.values():
        for root in _value_expressions(decl):
            pairs = list(nodes(root))
            parents = {id(node): parent for node, parent in pairs}
            for node, parent in pairs:
                if isinstance(node, ast.VectorLit):
                    point = _vector_metres(node)
                    candidates = [name for name, known in points if point and any(point) and _close(point, known)]
                else:
                    value = _scalar_metres(node, parent)
                    axis = _literal_axis(node, parents, movers) if value else None
                    candidates = [name for name, known in coordinates.get(axis, ()) if abs(known - value) < EPSILON]
                if candidates:
                    diagnostics.append(_magic(node, candidates))
    return diagnostics


def _literal_axis(node: ast.Node, parents: dict[int, ast.Node | None], movers: "_Movers") -> str | None:
    """The axis a literal is a coordinate on: from what it meets, or from its `let`'s name.

    Literal offsets are looked through, so in `g1.pelvis.pos.x > 3.3 m + 0.5 m` both numbers
    meet `g1.pelvis.pos.x` (only the one equal to a coordinate is then reported).
    """
    parent = parents[id(node)]
    while isinstance(parent, ast.Binary) and parent.op in "+-" and _literal_sum(parent.right if parent.left is node else parent.left):
        node, parent = parent, parents[id(parent)]
    if isinstance(parent, ast.Let):
        suffix = parent.name.name[-2:]
        return suffix[1] if suffix in ("_x", "_y", "_z") else None
    return _context_axis(node, parent, movers)


def _literal_sum(node: ast.Node) -> bool:
    if isinstance(node, ast.Binary) and node.op in "+-":
        return _literal_sum(node.left) and _literal_sum(node.right)
    if isinstance(node, ast.Unary):
        return _literal_sum(node.operand)
    return isinstance(node, ast.NumberLit)


def _magic(node: ast.Node, candidates: list[str]) -> Diagnostic:
    listed = " or ".join(f"`{c}`" for c in candidates)
    fix = None
    if len(candidates) == 1:
        fix = Fix(message=f"write `{candidates[0]}`", edits=(Edit(span=node.span, replacement=candidates[0]),), applicability=Applicability.UNSAFE)
    return codes.MAGIC_NUMBER.at(
        node.span, f"this number is the scene constant {listed}",
        help=f"write {listed}: it follows the object when the scene changes", fix=fix,
    )


def _axis_constants(static: list[ObjectGeometry], axis: str) -> list[tuple[str, float]]:
    index = AXES.index(axis)
    return [
        (f"{g.object.name}.{face}.{axis}", g.object.pos[index] + g.face_offset(face)[index])
        for g in static
        for face in AXIS_FACES[axis]
    ]


def _point_constants(static: list[ObjectGeometry]) -> list[tuple[str, tuple[float, ...]]]:
    faces = ("pos", "top", "bottom", "front", "back", "left", "right")
    return [(f"{g.object.name}.{face}", tuple(p + o for p, o in zip(g.object.pos, g.face_offset(face)))) for g in static for face in faces]


def _value_expressions(decl: ast.SkillDecl) -> Iterator[ast.Node]:
    """Where a spec states positions: `let`s (whole, for their names), terms, gates, predicates."""
    for stmt in decl.body:
        if isinstance(stmt, ast.Let):
            yield stmt
        elif isinstance(stmt, (ast.Success, ast.Failure)):
            yield stmt.predicate
        elif isinstance(stmt, ast.Reward):
            for item in stmt.items:
                if isinstance(item, ast.Term):
                    yield item.value
                yield from (mod.value for mod in item.modifiers if mod.key.name == "when")


def _metres(literal: ast.NumberLit, unit: str | None) -> float | None:
    entry = UNITS.get(unit or "")
    return literal.value * entry[1] if entry and entry[0] == LENGTH else None


def _scalar_metres(node: ast.Node, parent: ast.Node | None) -> float | None:
    """The value of a length literal in metres (`-x m` counts as one literal), else None."""
    if isinstance(node, ast.Unary) and node.op == "-" and isinstance(node.operand, ast.NumberLit):
        value = _metres(node.operand, node.operand.unit)
        return -value if value is not None else None
    if isinstance(node, ast.NumberLit) and not isinstance(parent, ast.Unary):
        return _metres(node, node.unit)
    return None


def _vector_metres(node: ast.VectorLit) -> tuple[float, ...] | None:
    values = []
    for element in node.elements:
        literal, sign = (element.operand, -1) if isinstance(element, ast.Unary) and element.op == "-" else (element, 1)
        if not isinstance(literal, ast.NumberLit) or (literal.unit and node.unit):
            return None
        value = _metres(literal, literal.unit or node.unit)
        if value is None:
            return None
        values.append(sign * value)
    return tuple(values) if len(values) == 3 else None


def _close(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return all(abs(x - y) < EPSILON for x, y in zip(a, b))


@dataclass(frozen=True)
class _Movers:
    """What moves: the robot and the free objects; `root_parts` name the robot's root body."""

    names: frozenset[str]
    robot: str
    root_parts: frozenset[str]

    @staticmethod
    def of(program: ir.Program) -> "_Movers":
        robot = program.robot
        aliases = {alias for alias, (kind, target) in robot.aliases.items() if kind == "body" and target == robot.root_body}
        free = {obj.name for obj in program.scene.objects if obj.movable}
        return _Movers(frozenset(free | {robot.name}), robot.name, frozenset(aliases | {robot.root_body, "pos", "com"}))


def _context_axis(node: ast.Node, parent: ast.Node | None, movers: _Movers) -> str | None:
    """The axis of the moving coordinate `node` is compared with or offsets, if any."""
    if isinstance(parent, ast.Compare):
        siblings = [operand for operand in parent.operands if operand is not node]
    elif isinstance(parent, ast.Binary) and parent.op in "+-":
        siblings = [parent.right if parent.left is node else parent.left]
    else:
        return None
    axes = {_coordinate_axis(sibling, movers) for sibling in siblings} - {None}
    return axes.pop() if len(axes) == 1 else None


def _coordinate_axis(node: ast.Node, movers: _Movers) -> str | None:
    """`x`, `y` or `z` for a coordinate of something that moves (min/max of them too)."""
    if isinstance(node, ast.Call) and node.func.name in ("min", "max"):
        axes = {_coordinate_axis(arg, movers) for arg in node.args}
        return axes.pop() if len(axes) == 1 else None
    if not (isinstance(node, ast.Member) and node.name.name in AXES and isinstance(node.base, ast.Member) and node.base.name.name in POSITIONS):
        return None
    chain, root = [], node.base
    while isinstance(root, ast.Member):
        chain.append(root.name.name)
        root = root.base
    if not (isinstance(root, ast.NameRef) and root.name in movers.names):
        return None
    if node.name.name == "z" and root.name == movers.robot and chain[-1] in movers.root_parts:
        return None
    return node.name.name


# ---------------------------------------------------------------- naming


def snake_case(name: str) -> str:
    """`WalkToWall` -> `walk_to_wall`, `HTTPServer` -> `http_server`."""
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])", "_", name).lower()


def _names(program: ir.Program, context: ProgramContext, skill_refs: dict[str, dict[str, list[ast.NameRef]]]) -> list[Diagnostic]:
    taken = set(context.skill_decls) | set(context.object_decls) | {program.robot.name, "floor"}
    skills = list(context.skill_decls.values())
    scene_refs = [_name_refs(item) for module in context.modules for item in module.items if isinstance(item, ast.SceneDecl)]
    diagnostics = []
    for decl in skills:
        diagnostics += _check_name("skill", decl.name, _skill_mentions(skills, decl.name.name), taken)
    for name, decl in context.object_decls.items():
        uses = [ref for refs in scene_refs + list(skill_refs.values()) for ref in refs.get(name, [])]
        uses += [ident for other in skills for stmt in other.body if isinstance(stmt, ast.Observe) for ident in stmt.names if ident.name == name]
        diagnostics += _check_name("object", decl.name, uses, taken)
    for decl in skills:
        terms = [item for stmt in decl.body if isinstance(stmt, ast.Reward) for item in stmt.items if isinstance(item, ast.Term)]
        lets = [stmt for stmt in decl.body if isinstance(stmt, ast.Let)]
        failures = [stmt for stmt in decl.body if isinstance(stmt, ast.Failure)]
        local = taken | {item.name.name for item in terms + lets + failures}
        refs = skill_refs[decl.name.name]
        diagnostics += [d for let in lets for d in _check_name("let", let.name, refs.get(let.name.name, []), local)]
        diagnostics += [d for item in terms for d in _check_name("term", item.name, [], local)]
        diagnostics += [d for failure in failures for d in _check_name("failure", failure.name, [], local)]
    return diagnostics


def _skill_mentions(skills: list[ast.SkillDecl], name: str) -> list[ast.Ident]:
    """Where skills name the skill `name`: `children` lists and `init after`."""
    mentions = []
    for decl in skills:
        for stmt in decl.body:
            if isinstance(stmt, ast.Children):
                mentions += [ident for ident in stmt.names if ident.name == name]
            elif isinstance(stmt, ast.Init) and stmt.after is not None and stmt.after.name == name:
                mentions.append(stmt.after)
    return mentions


def _check_name(kind: str, ident: ast.Ident, uses: list[ast.Node], taken: set[str]) -> list[Diagnostic]:
    if SNAKE_CASE.match(ident.name):
        return []
    better = snake_case(ident.name)
    if better in taken:
        return [codes.NOT_SNAKE_CASE.at(
            ident.span, f"{kind} name `{ident.name}` is not snake_case", help=f"`{better}` is taken; choose another snake_case name",
        )]
    edits = tuple(Edit(span=node.span, replacement=better) for node in [ident, *uses])
    return [codes.NOT_SNAKE_CASE.at(
        ident.span, f"{kind} name `{ident.name}` is not snake_case", help=f"call it `{better}`",
        fix=Fix(message=f"rename to `{better}` everywhere", edits=edits, applicability=Applicability.SAFE),
    )]
