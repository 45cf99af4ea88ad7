"""Every name a spec writes, with what it is and where: the index behind hover, go to
definition, find references and completion.

Built from the syntax tree alone (a recovered tree when the file is broken), so it works while the
user types. A name is classified the way the checker scopes names: a skill's `let`s shadow
nothing (a clash is an error), then scene objects, then the robot; skills are named only in
`children`, `init after` and their own declaration.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Iterator, Literal

from genhrl_dsl.diagnostics import Span
from genhrl_dsl.syntax import ast

OccurrenceKind = Literal[
    "robot", "alias", "scene", "object", "skill", "let", "term", "failure",
    "member", "builtin", "quantity", "name",
]


@dataclass(frozen=True)
class Occurrence:
    kind: OccurrenceKind
    name: str
    span: Span
    definition: bool = False
    scope: str | None = None
    """The skill a `let` (definition or use) belongs to."""
    base: tuple[str, ...] = ()
    """For a member, the names before it: `("g1", "pelvis")` for the `pos` of `g1.pelvis.pos`."""
    node: ast.Node | None = None
    """The declaration (an object's, a skill's) or literal (a quantity's) the occurrence names."""

    def key(self) -> tuple[str, str, str | None]:
        """What two occurrences of the same thing share."""
        return self.kind, self.name, self.scope


class SymbolIndex:
    """The occurrences of one module, ordered by position."""

    def __init__(self, module: ast.Module | None) -> None:
        found = list(_module_occurrences(module)) if module is not None else []
        found.sort(key=lambda o: (o.span.start, -o.span.end))
        self.occurrences: tuple[Occurrence, ...] = tuple(found)
        self._starts = [o.span.start for o in self.occurrences]
        self.objects = {o.name: o.node for o in found if o.kind == "object" and o.definition}
        self.skills = {o.name: o.node for o in found if o.kind == "skill" and o.definition}
        self.robots = [o.name for o in found if o.kind == "robot" and o.definition]

    def at(self, offset: int) -> Occurrence | None:
        """The innermost occurrence under a cursor at `offset` (just after a name counts)."""
        best: Occurrence | None = None
        for occurrence in self.occurrences[: bisect.bisect_right(self._starts, offset)]:
            span = occurrence.span
            if span.start <= offset <= span.end and (best is None or span.end - span.start <= best.span.end - best.span.start):
                best = occurrence
        return best

    def definitions(self, occurrence: Occurrence) -> list[Occurrence]:
        return [o for o in self.occurrences if o.definition and o.key() == occurrence.key()]

    def references(self, occurrence: Occurrence, include_definition: bool) -> list[Occurrence]:
        return [
            o for o in self.occurrences
            if o.key() == occurrence.key() and (include_definition or not o.definition)
        ]

    def lets(self, skill: str) -> list[str]:
        return [o.name for o in self.occurrences if o.kind == "let" and o.definition and o.scope == skill]

    def skill_at(self, offset: int) -> str | None:
        """The skill whose declaration encloses `offset`."""
        for name, decl in self.skills.items():
            if decl.span.start <= offset <= decl.span.end:
                return name
        return None


def parents(module: ast.Module | None) -> dict[str, str]:
    """Skill -> the first skill that lists it as a child (the checker's rule)."""
    found: dict[str, str] = {}
    for item in module.items if module is not None else ():
        if isinstance(item, ast.SkillDecl):
            for statement in item.body:
                if isinstance(statement, ast.Children):
                    for child in statement.names:
                        found.setdefault(child.name, item.name.name)
    return found


def member_path(expr: ast.Expr) -> tuple[str, ...]:
    """`g1.pelvis.pos` -> ("g1", "pelvis", "pos"); () for anything but a chain of names."""
    names: list[str] = []
    while isinstance(expr, ast.Member):
        names.append(expr.name.name)
        expr = expr.base
    if not isinstance(expr, ast.NameRef):
        return ()
    names.append(expr.name)
    return tuple(reversed(names))


@dataclass(frozen=True)
class _Scope:
    objects: frozenset[str]
    robots: frozenset[str]
    lets: frozenset[str] = frozenset()
    skill: str | None = None


def _module_occurrences(module: ast.Module) -> Iterator[Occurrence]:
    items = module.items
    objects = frozenset(o.name.name for item in items if isinstance(item, ast.SceneDecl) for o in item.objects)
    robots = frozenset(item.name.name for item in items if isinstance(item, ast.RobotDecl))
    top = _Scope(objects, robots)
    for item in items:
        if isinstance(item, ast.RobotDecl):
            yield Occurrence("robot", item.name.name, item.name.span, definition=True, node=item)
            for alias in item.aliases:
                yield Occurrence("alias", alias.name.name, alias.name.span, definition=True, node=alias)
                yield Occurrence("member", alias.target.name, alias.target.span, base=(item.name.name,))
            for field in item.fields:
                yield from _field(field, top)
        elif isinstance(item, ast.SceneDecl):
            yield Occurrence("scene", item.name.name, item.name.span, definition=True, node=item)
            for decl in item.objects:
                yield Occurrence("object", decl.name.name, decl.name.span, definition=True, node=decl)
                for field in decl.fields:
                    yield from _field(field, top)
        elif isinstance(item, ast.SkillDecl):
            yield from _skill(item, top)


def _field(field: ast.Field_, scope: _Scope) -> Iterator[Occurrence]:
    if field.value is not None:
        yield from _expression(field.value, scope)


def _skill(decl: ast.SkillDecl, top: _Scope) -> Iterator[Occurrence]:
    name = decl.name.name
    lets = frozenset(s.name.name for s in decl.body if isinstance(s, ast.Let))
    scope = _Scope(top.objects, top.robots, lets, name)
    yield Occurrence("skill", name, decl.name.span, definition=True, node=decl)
    for statement in decl.body:
        if isinstance(statement, ast.Children):
            yield from (Occurrence("skill", child.name, child.span) for child in statement.names)
        elif isinstance(statement, ast.Init) and statement.after is not None:
            yield Occurrence("skill", statement.after.name, statement.after.span)
        elif isinstance(statement, ast.Observe):
            yield from (Occurrence("object", item.name, item.span) for item in statement.names)
        elif isinstance(statement, ast.Let):
            yield Occurrence("let", statement.name.name, statement.name.span, definition=True, scope=name, node=statement)
            yield from _expression(statement.value, scope)
        elif isinstance(statement, ast.Reward):
            for reward_item in statement.items:
                if isinstance(reward_item, ast.Term):
                    yield Occurrence("term", reward_item.name.name, reward_item.name.span, definition=True, scope=name, node=reward_item)
                    yield from _expression(reward_item.value, scope)
                for modifier in reward_item.modifiers:
                    yield from _expression(modifier.value, scope)
        elif isinstance(statement, (ast.Success, ast.Failure)):
            if isinstance(statement, ast.Failure):
                yield Occurrence("failure", statement.name.name, statement.name.span, definition=True, scope=name, node=statement)
            yield from _expression(statement.predicate, scope)
            if statement.dwell is not None:
                yield from _expression(statement.dwell, scope)
        elif isinstance(statement, ast.Timeout):
            yield from _expression(statement.value, scope)


def _expression(root: ast.Expr, scope: _Scope) -> Iterator[Occurrence]:
    """The names in an expression, depth first without recursion (expressions may be deep)."""
    stack: list[ast.Expr] = [root]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.NameRef):
            yield _name(node, scope)
        elif isinstance(node, ast.Member):
            yield Occurrence("member", node.name.name, node.name.span, base=member_path(node.base))
            stack.append(node.base)
        elif isinstance(node, ast.Call):
            yield Occurrence("builtin", node.func.name, node.func.span)
            stack.extend(node.args)
        elif isinstance(node, ast.NumberLit):
            if node.unit is not None:
                yield Occurrence("quantity", node.unit, node.span, node=node)
        elif isinstance(node, ast.VectorLit):
            if node.unit is not None:
                yield Occurrence("quantity", node.unit, node.span, node=node)
            stack.extend(node.elements)
        elif isinstance(node, ast.Unary):
            stack.append(node.operand)
        elif isinstance(node, ast.Binary):
            stack.extend((node.left, node.right))
        elif isinstance(node, ast.Compare):
            stack.extend(node.operands)


def _name(node: ast.NameRef, scope: _Scope) -> Occurrence:
    name = node.name
    if name in scope.lets:
        return Occurrence("let", name, node.span, scope=scope.skill)
    if name in scope.objects:
        return Occurrence("object", name, node.span)
    if name in scope.robots:
        return Occurrence("robot", name, node.span)
    return Occurrence("name", name, node.span)
