"""The viewer: a compiled scene in meshcat, live or as a static page, and rollout replays.

    scene = build_viewer_scene(build.scene, robot_mjcf(program.robot, spec_dir))
    commands = scene_commands(scene) + replay_commands(scene, build.scene.model, load_rollout(path))
    static_page(commands, title)        # or serve(commands, "127.0.0.1", None, print)

`genhrlc view` (`genhrl_dsl.viz.cli`) does exactly that. This package sits beside `env/`:
it uses `compile`, `check` and `robots`, plus MuJoCo, NumPy, trimesh and meshcat, never JAX.
Importing it imports none of them: the names below load their module on first use (PEP 562),
so `genhrl_dsl.viz.cli` stays cheap enough for genhrlc's argument parser.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "SceneNode": "meshcat_scene",
    "ViewerScene": "meshcat_scene",
    "build_viewer_scene": "meshcat_scene",
    "node_poses": "meshcat_scene",
    "scene_commands": "meshcat_scene",
    "Rollout": "replay",
    "RolloutError": "replay",
    "load_rollout": "replay",
    "replay_commands": "replay",
    "save_rollout": "replay",
    "ServeError": "publish",
    "serve": "publish",
    "static_page": "publish",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
