"""Robots as data: bindings (which MJCF, aliases, keyframe, action scale, motion bounds) and the
body/site/joint tables of their MJCF, computed with plain `mujoco` and cached.

This package sits at the bottom of the stage order, beside `diagnostics`, because the checker
needs it: it imports only the standard library, pydantic and (lazily, on a cache miss) `mujoco`,
never JAX. Importing it imports neither `mujoco` nor `mujoco_menagerie`.
"""

from genhrl_dsl.robots.binding import (
    BINDINGS,
    MemberKind,
    RobotBinding,
    binding_for_mjcf,
    get_binding,
)
from genhrl_dsl.robots.resolve import (
    ASSETS_DIR,
    RobotResolutionError,
    resolve_mjcf,
    resolve_project_mjcf,
)
from genhrl_dsl.robots.tables import (
    BodyInfo,
    JointInfo,
    RobotTables,
    SiteInfo,
    find_name,
    load_tables,
    suggest,
)

__all__ = [
    "ASSETS_DIR",
    "BINDINGS",
    "BodyInfo",
    "JointInfo",
    "MemberKind",
    "RobotBinding",
    "RobotResolutionError",
    "RobotTables",
    "SiteInfo",
    "binding_for_mjcf",
    "find_name",
    "get_binding",
    "load_tables",
    "resolve_mjcf",
    "resolve_project_mjcf",
    "suggest",
]
