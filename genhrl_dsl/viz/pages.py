"""Self-contained replay pages of evaluation rollouts (`genhrlc eval` writes RUN/replay.html)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from genhrl_dsl.atomic import write_atomic
from genhrl_dsl.env.skill_env import TaskBuild
from genhrl_dsl.viz.replay import Rollout


def write_replay_html(
    path: Path,
    build: TaskBuild,
    qpos_trajectory,
    ctrl_dt: float,
    *,
    skill: Sequence[str] | None = None,
    spec_dir: Path | None = None,
    title: str = "genhrlc eval replay",
) -> Rollout:
    """A self-contained meshcat page replaying `qpos_trajectory` ([T, nq] of the build's scene,
    one row per control step, `skill` naming the acting skill per row), as `genhrlc view --html
    --replay` draws it. The robot's visual meshes come from its MJCF when it resolves (relative
    to `spec_dir`), its collision geoms otherwise. Returns the checked rollout."""
    from genhrl_dsl.compile.scene import robot_mjcf
    from genhrl_dsl.robots import RobotResolutionError
    from genhrl_dsl.viz.meshcat_scene import build_viewer_scene, scene_commands
    from genhrl_dsl.viz.publish import static_page
    from genhrl_dsl.viz.replay import check_fits, replay_commands

    compiled = build.scene
    qpos = np.asarray(qpos_trajectory, np.float64)
    if qpos.ndim != 2 or qpos.shape[0] == 0 or not np.isfinite(qpos).all():
        raise ValueError(f"a replay is a non-empty, finite [steps, nq] qpos array, not {list(qpos.shape)}")
    if not ctrl_dt > 0:
        raise ValueError(f"ctrl_dt must be positive seconds, not {ctrl_dt}")
    if skill is not None and len(skill) != qpos.shape[0]:
        raise ValueError(f"{len(skill)} skill names for {qpos.shape[0]} replay steps")
    rollout = Rollout(qpos=qpos, ctrl_dt=float(ctrl_dt), skill=tuple(skill) if skill is not None else None)
    check_fits(rollout, compiled.model, "the replay")
    try:
        mjcf = robot_mjcf(build.program.robot, spec_dir)
    except RobotResolutionError:
        mjcf = None
    scene = build_viewer_scene(compiled, mjcf)
    commands = scene_commands(scene) + replay_commands(scene, compiled.model, rollout)
    write_atomic(Path(path), static_page(commands, title))
    return rollout
