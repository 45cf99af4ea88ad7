"""Go to definition and find references.

Objects, skills and `let`s are defined in the spec; a robot's bodies, sites and joints are defined
in its MJCF, so going to `g1.pelvis` opens the XML element that declares the body (the MJCF and
the files it includes are read as text; nothing is compiled).
"""

from __future__ import annotations

import re
from pathlib import Path

from lsprotocol import types
from pygls.uris import from_fs_path

from genhrl_dsl.lsp.members import World
from genhrl_dsl.lsp.documents import LineIndex
from genhrl_dsl.lsp.symbols import Occurrence
from genhrl_dsl.robots import RobotResolutionError
from genhrl_dsl.robots.resolve import read_mjcf


def definition_locations(occurrence: Occurrence, world: World, lines: LineIndex, uri: str) -> list[types.Location]:
    if occurrence.kind in ("member", "alias"):
        target = world.resolve(occurrence.base + (occurrence.name,)) if occurrence.kind == "member" else world.robot_member(occurrence.name)
        if target is not None and target.kind in ("body", "site", "joint") and world.tables is not None:
            found = mjcf_location(Path(world.tables.mjcf_path), target.kind, target.name, lines.encoding)
            return [found] if found is not None else []
        return []
    return [types.Location(uri=uri, range=lines.span_range(o.span)) for o in world.index.definitions(occurrence)]


def reference_locations(occurrence: Occurrence, world: World, lines: LineIndex, uri: str, include_declaration: bool) -> list[types.Location]:
    """Every use of the object, skill or `let` under the cursor in this document."""
    if occurrence.kind not in ("object", "skill", "let", "robot"):
        return []
    return [
        types.Location(uri=uri, range=lines.span_range(o.span))
        for o in world.index.references(occurrence, include_declaration)
    ]


def mjcf_location(mjcf: Path, kind: str, name: str, encoding: str) -> types.Location | None:
    """Where the MJCF (or a file it includes) declares `<kind name="name">`."""
    try:
        _, files = read_mjcf(mjcf)
    except RobotResolutionError:
        return None
    element = re.compile(rf'<{kind}\b[^>]*?\bname\s*=\s*"{re.escape(name)}"')
    for file in files:
        try:
            text = file.read_text(encoding="utf-8", errors="replace")
        except OSError:
            continue
        match = element.search(text)
        if match is not None:
            uri = from_fs_path(str(file)) or file.as_uri()
            return types.Location(uri=uri, range=LineIndex(text, encoding).range(match.start(), match.end()))
    return None
