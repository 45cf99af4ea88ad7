"""What a chain of names such as `g1.pelvis.pos` denotes, and which members may follow it.

Names resolve as the checker resolves them (`check/expressions.py`): the robot's members against
its MJCF tables (aliases first, then bodies, sites, joints: `robots.find_name`), then the
attribute tables of robots, parts and objects, then the components of a 3-vector. Only which
attributes are 3-vectors is restated here, because completion after `g1.pelvis.pos.` must know it
while the text is still too broken for the checker to type it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from genhrl_dsl.check.expressions import (
    COMPONENTS,
    JOINT_ATTRIBUTES,
    OBJECT_ATTRIBUTES,
    PART_ATTRIBUTES,
    ROBOT_ATTRIBUTES,
    SITE_ATTRIBUTES,
)
from genhrl_dsl.lsp.symbols import SymbolIndex
from genhrl_dsl.robots import RobotTables
from genhrl_dsl.robots.binding import get_binding
from genhrl_dsl.syntax import ast

ROBOT_VECTORS = frozenset({"pos", "vel", "up", "com", "com_vel"})
"""Robot attributes that are 3-vectors (`action`, `joint_pos`, `joint_vel` have one entry per
actuator or joint and no components)."""
OBJECT_SCALARS = frozenset({"radius", "length", "mass"})
"""Object attributes that are scalars; the others are 3-vectors."""

TargetKind = Literal["robot", "body", "site", "joint", "object", "floor", "vector", "value"]


@dataclass(frozen=True)
class Target:
    """What a chain of names denotes; `name` is the MJCF or object name, or the attribute."""

    kind: TargetKind
    name: str
    via_alias: str | None = None


@dataclass(frozen=True)
class Member:
    name: str
    kind: Literal["body", "site", "joint", "alias", "attribute", "component"]
    detail: str


@dataclass(frozen=True)
class World:
    """What names mean in one document: its declarations, its robot's tables and aliases."""

    index: SymbolIndex
    tables: RobotTables | None
    aliases: dict[str, tuple[str, str]]

    @classmethod
    def of(cls, index: SymbolIndex, module: ast.Module | None, tables: RobotTables | None) -> "World":
        aliases: dict[str, tuple[str, str]] = {}
        robot = next((item for item in (module.items if module else ()) if isinstance(item, ast.RobotDecl)), None)
        if tables is not None:
            aliases.update(tables.aliases)
        elif robot is not None and robot.source.kind == "menagerie" and (binding := get_binding(robot.source.value)):
            aliases.update(binding.aliases)
        for alias in robot.aliases if robot is not None else ():
            aliases[alias.name.name] = (alias.target_kind, alias.target.name)
        return cls(index, tables, aliases)

    @property
    def robot(self) -> str | None:
        return self.index.robots[0] if self.index.robots else None

    def robot_member(self, name: str) -> Target | None:
        if name in self.aliases:
            kind, target = self.aliases[name]
            return Target(kind, target, via_alias=name)  # type: ignore[arg-type]
        if self.tables is None:
            return None
        for kind, table in (("body", self.tables.bodies), ("site", self.tables.sites), ("joint", self.tables.joints)):
            if name in table:
                return Target(kind, name)  # type: ignore[arg-type]
        return None

    def resolve(self, path: tuple[str, ...]) -> Target | None:
        """The target of a whole chain, or None where a name in it means nothing known."""
        if not path:
            return None
        first = path[0]
        if first == self.robot:
            target: Target | None = Target("robot", first)
        elif first in self.index.objects:
            target = Target("object", first)
        elif first == "floor":
            target = Target("floor", first)
        else:
            return None
        for name in path[1:]:
            if target is None:
                return None
            target = self._step(target, name)
        return target

    def _step(self, target: Target, name: str) -> Target | None:
        if target.kind == "robot":
            part = self.robot_member(name)
            if part is not None:
                return part
            if name in ROBOT_ATTRIBUTES:
                return Target("vector" if name in ROBOT_VECTORS else "value", name)
            return None
        if target.kind in ("body", "site") and name in (PART_ATTRIBUTES if target.kind == "body" else SITE_ATTRIBUTES):
            return Target("vector", name)
        if target.kind == "joint" and name in JOINT_ATTRIBUTES:
            return Target("value", name)
        if target.kind == "object" and name in OBJECT_ATTRIBUTES:
            return Target("value" if name in OBJECT_SCALARS else "vector", name)
        if target.kind == "vector" and name in COMPONENTS:
            return Target("value", name)
        return None

    def members(self, target: Target) -> list[Member]:
        """The names that may follow `target.`"""
        if target.kind == "robot":
            found = [Member(name, "alias", f"{kind} {to}") for name, (kind, to) in self.aliases.items()]
            if self.tables is not None:
                found += [Member(name, "body", _body_detail(self.tables, name)) for name in self.tables.bodies]
                found += [Member(name, "site", f"site on {site.body}") for name, site in self.tables.sites.items()]
                found += [Member(name, "joint", f"{joint.kind} joint") for name, joint in self.tables.joints.items()]
            found += [Member(name, "attribute", _vector_or_value(name in ROBOT_VECTORS)) for name in ROBOT_ATTRIBUTES]
            return _unique(found)
        if target.kind == "body":
            return [Member(name, "attribute", "3-vector") for name in PART_ATTRIBUTES]
        if target.kind == "site":
            return [Member(name, "attribute", "3-vector") for name in SITE_ATTRIBUTES]
        if target.kind == "joint":
            return [Member(name, "attribute", "scalar") for name in JOINT_ATTRIBUTES]
        if target.kind == "object":
            decl = self.index.objects.get(target.name)
            return [
                Member(name, "attribute", _vector_or_value(name not in OBJECT_SCALARS))
                for name in OBJECT_ATTRIBUTES
                if decl is None or _object_has(decl, name)
            ]
        if target.kind == "vector":
            return [Member(name, "component", "scalar component") for name in COMPONENTS]
        return []


def _object_has(decl: ast.ObjectDecl, attribute: str) -> bool:
    """Whether the checker accepts `attribute` on this object (a box has no radius, a static
    object no mass)."""
    if attribute == "radius":
        return decl.shape != "box"
    if attribute == "length":
        return decl.shape in ("cylinder", "capsule")
    if attribute == "mass":
        return any(field.key.name == "free" for field in decl.fields)
    return True


def _vector_or_value(is_vector: bool) -> str:
    return "3-vector" if is_vector else "value"


def _body_detail(tables: RobotTables, name: str) -> str:
    parent = tables.bodies[name].parent
    return f"body, child of {parent}" if parent else "body, attached to the world"


def _unique(members: list[Member]) -> list[Member]:
    """First of each name: an alias that shares its target's name (`left_foot`) is listed once."""
    seen: dict[str, Member] = {}
    for member in members:
        seen.setdefault(member.name, member)
    return list(seen.values())
