"""The replay page `genhrlc eval` writes: its animation against MuJoCo's kinematics."""

from __future__ import annotations

import base64
import json
import re

import mujoco
import numpy as np
import pytest

from genhrl_dsl.check import check_path
from genhrl_dsl.env import build_task
from genhrl_dsl.viz.pages import write_replay_html
from conftest import REPO


@pytest.fixture(scope="module")
def point_mass():
    result = check_path(REPO / "genhrl_dsl" / "examples" / "03_two_level_reach.genhrl")
    assert result.program is not None, [d.message for d in result.diagnostics]
    return build_task(result.program)


def page_commands(page: str) -> list[dict]:
    """The meshcat commands a static page carries, decoded as the page's script decodes them."""
    import umsgpack

    encoded = json.loads(re.search(r"var commands = (\[.*?\]);", page, re.S).group(1))
    return [umsgpack.unpackb(base64.b64decode(text)) for text in encoded]


def test_replay_page_animates_the_robot_along_the_trajectory(point_mass, tmp_path) -> None:
    model = point_mass.scene.model
    qpos = np.tile(np.asarray(point_mass.scene.tables.keyframe_qpos), (6, 1))
    qpos[:, 0] = np.linspace(0.0, 1.0, 6)
    qpos[:, 1] = np.linspace(0.0, 0.5, 6)
    skills = ["reach_a"] * 4 + ["reach_b"] * 2
    path = tmp_path / "replay.html"
    rollout = write_replay_html(path, point_mass, qpos, 0.02, skill=skills, title="replay of reach")
    assert rollout.steps == 6 and rollout.skill == tuple(skills)
    page = path.read_text(encoding="utf-8")
    assert "<title>replay of reach</title>" in page and "MeshCat.Viewer" in page
    commands = page_commands(page)
    assert {"/meshcat/objects/post_a", "/meshcat/objects/post_b"} <= {c["path"] for c in commands if c["type"] == "set_object"}
    (animation,) = [command for command in commands if command["type"] == "set_animation"]
    clips = {entry["path"]: {track["name"]: track for track in entry["clip"]["tracks"]} for entry in animation["animations"]}
    root = point_mass.scene.tables.root_body
    body = point_mass.scene.tables.bodies[root]
    (track,) = [tracks[".position"] for name, tracks in clips.items() if name.endswith(f"/robot/{root}")]
    data = mujoco.MjData(model)
    for step in range(6):
        data.qpos[:] = qpos[step]
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(track["keys"][step]["value"], data.xpos[body])
    visible = clips["/meshcat/skills/reach_b"][".visible"]["keys"]
    assert [key["value"] for key in visible] == [False] * 4 + [True] * 2
    assert animation["animations"][0]["clip"]["fps"] == pytest.approx(50.0)


def test_replay_page_refuses_a_trajectory_of_another_scene(point_mass, tmp_path) -> None:
    nq = point_mass.scene.model.nq
    with pytest.raises(ValueError, match=f"nq = {nq}"):
        write_replay_html(tmp_path / "replay.html", point_mass, np.zeros((3, nq + 1)), 0.02)
    with pytest.raises(ValueError, match="2 skill names for 3"):
        write_replay_html(tmp_path / "replay.html", point_mass, np.zeros((3, nq)), 0.02, skill=["reach_a"] * 2)
    assert not (tmp_path / "replay.html").exists()
