"""Finding a robot's MJCF file on disk, and the XML files it is made of.

A binding names its MJCF in one of three ways (see `RobotBinding`), and each has its own failure:
a Menagerie model may not be downloaded (and the GPU machine and CI have no network), a bundled
asset ships with this package, and a project MJCF is a path written in a spec. Every failure
raises `RobotResolutionError` with one line that says what to do, because the checker turns it
into a diagnostic verbatim.

This module reads XML with the standard library only: the checker resolves and hashes a robot on
every run, and that must not cost the 0.2 s of `import mujoco` (see `tables.load_tables`).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from genhrl_dsl.robots.binding import RobotBinding

ASSETS_DIR = Path(__file__).parent / "assets"
"""Where the bundled robots (the point mass) live."""


class RobotResolutionError(Exception):
    """A robot's MJCF could not be found, read or compiled; the message is one actionable line."""


def resolve_mjcf(
    binding: RobotBinding, spec_dir: Path | None = None, root: Path | None = None
) -> Path:
    """The MJCF file of `binding`, which must exist.

    Menagerie robots come from `$MENAGERIE_ROOT/<menagerie_name>/` when that variable is set (the
    offline path: no import, no network), else from `mujoco_menagerie`, which downloads on first
    use (and honours `MENAGERIE_ROOT` itself). Bundled robots come from this package. Project MJCFs
    go through `resolve_project_mjcf`.
    """
    if binding.menagerie_name is not None:
        path = _menagerie_dir(binding.menagerie_name) / binding.xml_file
    elif binding.bundled_asset is not None:
        path = ASSETS_DIR / binding.bundled_asset
    else:
        return resolve_project_mjcf(binding.xml_file, spec_dir, root)
    if not path.is_file():
        raise RobotResolutionError(f"robot {binding.id}: MJCF file {path} does not exist")
    return path


def resolve_project_mjcf(
    xml_file: str, spec_dir: Path | None = None, root: Path | None = None
) -> Path:
    """A project MJCF as a spec writes it: relative to `spec_dir` (None: the current folder).

    Absolute paths are refused because specs are data that must not reach arbitrary files; with
    `root` (the project folder) given, the file must also lie inside it once symlinks are resolved.
    """
    if Path(xml_file).is_absolute():
        raise RobotResolutionError(
            f"robot MJCF path {xml_file!r} is absolute: write it relative to the spec's folder"
        )
    path = (spec_dir or Path.cwd()) / xml_file
    if root is not None and not path.resolve().is_relative_to(root.resolve()):
        raise RobotResolutionError(
            f"robot MJCF {xml_file!r} lies outside the project folder {root}: move it inside"
        )
    if not path.is_file():
        raise RobotResolutionError(f"robot MJCF file {path} does not exist")
    return path


def _menagerie_dir(name: str) -> Path:
    """The folder of Menagerie model `name`: under `MENAGERIE_ROOT`, else `mujoco_menagerie`'s."""
    env_root = os.environ.get("MENAGERIE_ROOT")
    if env_root:
        folder = Path(env_root) / name
        if not folder.is_dir():
            raise RobotResolutionError(
                f"{name} not found under MENAGERIE_ROOT={env_root}: "
                f"set MENAGERIE_ROOT to a folder holding {name}/ (e.g. ../shared/menagerie)"
            )
        return folder
    try:
        import mujoco_menagerie
    except ImportError:
        raise RobotResolutionError(
            f"{name} needs the mujoco-menagerie package: pip install mujoco-menagerie, "
            f"or set MENAGERIE_ROOT to a folder holding {name}/"
        ) from None
    try:
        return Path(mujoco_menagerie.get(name).path())
    except (mujoco_menagerie.MenagerieError, OSError) as e:
        raise RobotResolutionError(
            f"{name} is not downloaded and could not be fetched ({e}): "
            f"set MENAGERIE_ROOT to a folder holding {name}/"
        ) from None


def read_mjcf(path: Path) -> tuple[ET.Element, list[Path]]:
    """The MJCF at `path` with every `<include>` expanded in place, and the files it was read from.

    MuJoCo resolves include paths against the folder of the top-level file, so we do too. The files
    are what the robot tables are keyed on; meshes and textures are not, because what the tables
    keep (names, kinematics, limits, masses) the XML fixes, short of a mass inferred from a mesh.
    """
    files: list[Path] = []
    return _expand(path, path.parent, files), files


def _expand(path: Path, base: Path, files: list[Path]) -> ET.Element:
    if path in files:
        raise RobotResolutionError(
            f"MJCF {path} is included twice or in a cycle: include it once"
        )
    files.append(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise RobotResolutionError(f"cannot read MJCF {path}: {e}") from None
    for parent in list(root.iter()):
        for index, child in reversed(list(enumerate(parent))):
            if child.tag == "include":
                included = _expand(base / child.get("file", ""), base, files)
                parent[index : index + 1] = list(included)
    return root


def first_root_body(root: ET.Element) -> str | None:
    """The name of the first `<body>` directly under `<worldbody>` of an expanded MJCF.

    A project robot's root is taken to be that body: it carries the free joint of a floating base,
    and it is what fall checks and the robot's frame refer to. None when there is no such body.
    """
    for worldbody in root.iter("worldbody"):
        body = worldbody.find("body")
        if body is not None:
            return body.get("name", "")
    return None
