"""Hover text: what the name under the cursor is, from the spec, the MJCF and the code registry.

Objects show their shape and fields as written; robot bodies their parent, mass, collision geoms
and keyframe position from the MJCF tables; builtins their signature and documentation; a
quantity its SI value; and a diagnostic under the cursor the documentation `genhrlc explain`
prints for its code.
"""

from __future__ import annotations

from typing import Iterable

from genhrl_dsl.check.builtins import BUILTINS
from genhrl_dsl.check.units import UNITS, describe
from genhrl_dsl.diagnostics import Diagnostic, lookup_code
from genhrl_dsl.lsp.members import Target, World
from genhrl_dsl.lsp.symbols import Occurrence, parents
from genhrl_dsl.robots import RobotTables
from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax.format_expr import render_expr

SEPARATOR = "\n\n---\n\n"


def hover_markdown(occurrence: Occurrence | None, world: World, module: ast.Module | None, diagnostics: Iterable[Diagnostic]) -> str | None:
    """Markdown for the cursor's occurrence and the diagnostics there; None when nothing is known."""
    sections = []
    if occurrence is not None:
        text = describe_occurrence(occurrence, world, module)
        if text:
            sections.append(text)
    sections.extend(explain_diagnostic(d) for d in diagnostics)
    return SEPARATOR.join(sections) if sections else None


def describe_occurrence(occurrence: Occurrence, world: World, module: ast.Module | None) -> str | None:
    kind, name = occurrence.kind, occurrence.name
    if kind == "object":
        decl = world.index.objects.get(name)
        return describe_object(decl) if decl is not None else None
    if kind == "skill":
        decl = world.index.skills.get(name)
        return describe_skill(decl, parents(module)) if decl is not None else None
    if kind == "robot":
        return describe_robot(name, world.tables)
    if kind == "alias":
        target = world.robot_member(name)
        return describe_target(target, world) if target is not None else None
    if kind == "member":
        return describe_member(occurrence, world)
    if kind == "builtin":
        builtin = BUILTINS.get(name)
        return f"```genhrl\n{builtin.signature}\n```\n{builtin.doc}" if builtin is not None else None
    if kind == "quantity":
        return describe_quantity(occurrence.node)
    if kind == "let":
        decl = next((o.node for o in world.index.definitions(occurrence)), None)
        return f"```genhrl\nlet {name} = {render_expr(decl.value)};\n```" if isinstance(decl, ast.Let) else None
    if kind == "term" and isinstance(occurrence.node, ast.Term):
        return f"**{occurrence.node.term_kind} term** `{name}` of skill `{occurrence.scope}`"
    if kind == "failure":
        return f"**failure** `{name}` of skill `{occurrence.scope}`: the episode ends as a failure once it holds"
    if kind == "name" and name == "floor":
        return "**floor**: the ground plane (z = 0), for `contact(part, floor)`"
    return None


def describe_object(decl: ast.ObjectDecl) -> str:
    mobility = [f.key.name for f in decl.fields if f.value is None]
    lines = [f"**object** `{decl.name.name}`: {decl.shape}" + (f", {', '.join(mobility)}" if mobility else "")]
    lines += [f"- {f.key.name} `{render_expr(f.value)}`" for f in decl.fields if f.value is not None]
    return "\n".join(lines)


def describe_skill(decl: ast.SkillDecl, parent_of: dict[str, str]) -> str:
    name = decl.name.name
    lines = [f"**skill** `{name}`, level {decl.level.text}"]
    parent = parent_of.get(name)
    lines.append(f"- parent: `{parent}`" if parent else "- a root of the hierarchy")
    for statement in decl.body:
        if isinstance(statement, ast.Children) and statement.names:
            lines.append("- children: " + ", ".join(f"`{child.name}`" for child in statement.names))
        elif isinstance(statement, ast.Init):
            lines.append(f"- starts after `{statement.after.name}` succeeds" if statement.after else "- starts from the default pose")
        elif isinstance(statement, ast.Reward):
            terms = [item for item in statement.items if isinstance(item, ast.Term)]
            lines.append("- reward terms: " + ", ".join(f"{t.term_kind} `{t.name.name}`" for t in terms))
    return "\n".join(lines)


def describe_robot(name: str, tables: RobotTables | None) -> str:
    if tables is None:
        return f"**robot** `{name}` (its MJCF is not loaded yet)"
    return "\n".join([
        f"**robot** `{name}`: {tables.robot_id}",
        f"- MJCF `{tables.mjcf_path}`",
        f"- {len(tables.bodies)} bodies, {len(tables.sites)} sites, {len(tables.joints)} joints, {tables.nu} actuators",
        f"- root body `{tables.root_body}`, standing at {tables.standing_height:.3f} m; total mass {tables.total_mass:.2f} kg",
        f"- physics timestep {tables.timestep:g} s; keyframes: {', '.join(tables.keyframes) or 'none'}",
    ])


def describe_member(occurrence: Occurrence, world: World) -> str | None:
    owner = world.resolve(occurrence.base)
    target = world.resolve(occurrence.base + (occurrence.name,))
    if target is None or owner is None:
        return None
    if target.kind in ("body", "site", "joint"):
        return describe_target(target, world)
    path = "`" + ".".join(occurrence.base + (occurrence.name,)) + "`"
    if owner.kind == "vector":
        return f"{path}: component `{occurrence.name}` of a 3-vector (scalar)"
    shape = "3-vector" if target.kind == "vector" else "scalar"
    return f"{path}: attribute `{occurrence.name}` of {owner.kind} `{owner.name}` ({shape})"


def describe_target(target: Target, world: World) -> str:
    tables = world.tables
    alias = f" (alias `{target.via_alias}`)" if target.via_alias and target.via_alias != target.name else ""
    header = f"**{target.kind}** `{target.name}`{alias} of robot `{world.robot or '?'}`"
    if tables is None:
        return header
    if target.kind == "body" and target.name in tables.bodies:
        body = tables.bodies[target.name]
        children = [name for name, info in tables.bodies.items() if info.parent == target.name]
        lines = [
            header,
            f"- parent: `{body.parent}`" if body.parent else "- parent: the world",
            f"- mass {body.mass:.3f} kg; at keyframe {_keyframe(tables)}: {_vector(body.keyframe_pos)} m",
            "- collision geoms: " + (", ".join(f"`{g}`" for g in body.collision_geoms) or "none (cannot touch objects)"),
        ]
        if children:
            lines.append("- children: " + ", ".join(f"`{c}`" for c in children))
        sites = [name for name, site in tables.sites.items() if site.body == target.name]
        if sites:
            lines.append("- sites: " + ", ".join(f"`{s}`" for s in sites))
        return "\n".join(lines)
    if target.kind == "site" and target.name in tables.sites:
        site = tables.sites[target.name]
        return f"{header}\n- on body `{site.body}`; at keyframe {_keyframe(tables)}: {_vector(site.keyframe_pos)} m"
    if target.kind == "joint" and target.name in tables.joints:
        joint = tables.joints[target.name]
        lines = [header, f"- {joint.kind} joint of body `{joint.body}`"]
        if joint.range is not None:
            low, high = joint.range
            unit = "m" if joint.kind == "slide" else "rad"
            lines.append(f"- range [{low:.4g}, {high:.4g}] {unit}")
        return "\n".join(lines)
    return header


def describe_quantity(node: ast.Node | None) -> str | None:
    if not isinstance(node, (ast.NumberLit, ast.VectorLit)) or node.unit not in UNITS:
        return None
    dim, factor = UNITS[node.unit]
    si = describe(dim)
    if isinstance(node, ast.NumberLit):
        value = f"{node.value * factor:g} {si}"
    else:
        numbers = [e.value for e in node.elements if isinstance(e, ast.NumberLit)]
        value = f"[{', '.join(f'{n * factor:g}' for n in numbers)}] {si}" if len(numbers) == len(node.elements) else si
    return f"`{render_expr(node)}` = {value} (unit `{node.unit}` = {factor:g} {si})"


def explain_diagnostic(diagnostic: Diagnostic) -> str:
    info = lookup_code(diagnostic.code)
    if info is None:
        return f"**{diagnostic.code}**: {diagnostic.message}"
    return f"**{info.code}** `{info.name}` ({info.severity.value}): {info.summary}\n\n{info.doc}"


def _keyframe(tables: RobotTables) -> str:
    return f"`{tables.default_keyframe}`" if tables.default_keyframe else "qpos0"


def _vector(values) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in values) + ")"
