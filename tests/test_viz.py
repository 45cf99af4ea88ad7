"""The viewer: meshcat scene poses against MuJoCo, rollout files, the static page rendered in
headless Chromium, and the live server over HTTP and its websocket.

The standard course is checked and compiled once per module. Chromium tests skip when Debian's
`chromium` is not installed (`apt-get install -y chromium`).
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import colorsys
import json
import os
import queue
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import mujoco
import numpy as np
import pytest

from genhrl_dsl.check import check_path
from genhrl_dsl.compile import build_model
from genhrl_dsl.compile.scene import robot_mjcf
from genhrl_dsl.viz.cli import add_view_parser, view_command
from genhrl_dsl.viz.meshcat_scene import build_viewer_scene
from genhrl_dsl.viz.replay import (
    Rollout, RolloutError, load_rollout, qpos_joint_names, replay_commands, save_rollout,
)
from conftest import REPO, requires_g1

pytestmark = requires_g1

COURSE = REPO / "specs" / "obstacle_course.genhrl"
CHROMIUM = Path("/usr/bin/chromium")
DRIVER = (
    "import argparse, sys; from genhrl_dsl.viz.cli import add_view_parser; "
    "parser = argparse.ArgumentParser(); add_view_parser(parser.add_subparsers()); "
    "arguments = parser.parse_args(sys.argv[1:]); sys.exit(arguments.handler(arguments))"
)
"""`genhrlc view` without genhrlc's parser, so the test does not depend on its wiring."""


@pytest.fixture(scope="module")
def course():
    result = check_path(COURSE)
    assert result.program is not None, [d.message for d in result.diagnostics]
    build = build_model(result.program, spec_dir=COURSE.parent)
    assert build.scene is not None, [d.message for d in build.diagnostics]
    return result.program, build.scene


@pytest.fixture(scope="module")
def keyframe(course):
    _, compiled = course
    data = mujoco.MjData(compiled.model)
    data.qpos[:] = compiled.tables.keyframe_qpos
    mujoco.mj_forward(compiled.model, data)
    return data


@pytest.fixture(scope="module")
def course_page(tmp_path_factory) -> Path:
    """The standard course as `genhrlc view --html` writes it."""
    page = tmp_path_factory.mktemp("page") / "course.html"
    assert view_command(view_arguments(str(COURSE), "--html", str(page))) == 0
    return page


def world_pose(scene, path: str) -> np.ndarray:
    """A node's transform composed with its ancestors' (the world frame under /meshcat)."""
    transforms = {node.path: node.transform for node in scene.nodes}
    parts = path.split("/")
    pose = np.eye(4)
    for depth in range(1, len(parts) + 1):
        pose = pose @ transforms.get("/".join(parts[:depth]), np.eye(4))
    return pose


def geom_pose(position, rotation) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = np.asarray(rotation).reshape(3, 3)
    pose[:3, 3] = position
    return pose


def view_arguments(*args: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_view_parser(parser.add_subparsers())
    return parser.parse_args(["view", *args])


def page_commands(page: str) -> list[dict]:
    """The meshcat commands a static page carries, decoded as the page's script decodes them."""
    import umsgpack

    encoded = json.loads(re.search(r"var commands = (\[.*?\]);", page, re.S).group(1))
    return [umsgpack.unpackb(base64.b64decode(text)) for text in encoded]


# ---------------------------------------------------------------- the scene


def test_scene_has_a_node_per_object_and_collision_geom_at_mujocos_pose(course, keyframe) -> None:
    _, compiled = course
    model, tables = compiled.model, compiled.tables
    scene = build_viewer_scene(compiled, robot_mjcf=None)
    assert scene.robot_geoms == "collision" and "collision geoms" in scene.robot_note
    shapes = {node.path: node for node in scene.nodes if node.shape is not None}
    expected = {f"objects/{name}": slots.geom for name, slots in tables.objects.items()}
    for body, geoms in tables.robot_geoms.items():
        expected.update({f"robot/{body}/{model.geom(g).name}": g for g in geoms})
    expected["world/floor"] = tables.floor_geom
    assert set(shapes) == set(expected)
    for path, geom in expected.items():
        wanted = geom_pose(keyframe.geom_xpos[geom], keyframe.geom_xmat[geom])
        np.testing.assert_allclose(world_pose(scene, path), wanted, atol=1e-9, err_msg=path)
    wall = shapes["objects/low_wall"]
    assert (wall.shape.lengths, wall.material.color) == ([0.3, 5.0, 0.5], 0xD9541A)
    sphere = shapes["objects/large_sphere"]
    assert sphere.shape.radius == pytest.approx(1.0)
    assert set(scene.free_objects) == {"objects/large_sphere", "objects/high_wall", "objects/small_sphere"}


def test_markers_are_drawn_see_through_where_the_spec_puts_them() -> None:
    example = REPO / "examples" / "03_two_level_reach.genhrl"
    program = check_path(example).program
    compiled = build_model(program, spec_dir=example.parent).scene
    scene = build_viewer_scene(compiled, robot_mjcf=None)
    shapes = {node.path: node for node in scene.nodes if node.shape is not None}
    for name in ("post_a", "post_b"):
        obj, node = program.object(name), shapes[f"objects/{name}"]
        assert obj.marker
        assert node.shape.radius == pytest.approx(obj.radius) and node.material.opacity == pytest.approx(0.5)
        np.testing.assert_allclose(node.transform[:3, 3], obj.pos, atol=1e-9)
    assert scene.free_objects == {}


def _visual_mjcf() -> Path:
    mjcf = Path(os.environ["MENAGERIE_ROOT"]) / "unitree_g1" / "scene_mjx.xml"
    if not (mjcf.parent / "assets" / "pelvis.STL").is_file():
        pytest.skip("the G1's STL meshes are not under MENAGERIE_ROOT/unitree_g1/assets")
    return mjcf


def test_robot_is_drawn_with_the_mjcfs_stl_meshes_at_mujocos_pose(course) -> None:
    import trimesh

    program, compiled = course
    mjcf = _visual_mjcf()
    assert robot_mjcf(program.robot, COURSE.parent) == mjcf
    scene = build_viewer_scene(compiled, mjcf)
    assert (scene.robot_geoms, scene.robot_note) == ("visual", "")
    full = mujoco.MjModel.from_xml_path(str(mjcf))
    data = mujoco.MjData(full)
    data.qpos[:] = compiled.tables.keyframe_qpos[: full.nq]
    mujoco.mj_forward(full, data)
    meshes = [g for g in range(full.ngeom) if full.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    robot_nodes = [node for node in scene.nodes if node.path.startswith("robot/") and node.shape is not None]
    assert len(robot_nodes) == len(meshes) == 35
    spec = mujoco.MjSpec.from_file(str(mjcf))
    files = {mesh.name: mjcf.parent / spec.compiler.meshdir / mesh.file for mesh in spec.meshes}
    counters: dict[str, int] = {}
    for geom in meshes:
        body = full.body(int(full.geom_bodyid[geom])).name
        index = counters.get(body, 0)
        counters[body] = index + 1
        path = f"robot/{body}/{body}_visual{index}"
        wanted = geom_pose(data.geom_xpos[geom], data.geom_xmat[geom])
        np.testing.assert_allclose(world_pose(scene, path), wanted, atol=1e-9, err_msg=path)
        stl = trimesh.load(files[full.mesh(int(full.geom_dataid[geom])).name], process=False)
        node = next(n for n in scene.nodes if n.path == path)
        assert node.shape.faces.shape == stl.faces.shape, path


def test_missing_mesh_files_fall_back_to_collision_geoms(course, tmp_path) -> None:
    _, compiled = course
    mjcf = Path(os.environ["MENAGERIE_ROOT"]) / "unitree_g1"
    for name in ("scene_mjx.xml", "g1_mjx.xml"):
        shutil.copy(mjcf / name, tmp_path / name)
    scene = build_viewer_scene(compiled, tmp_path / "scene_mjx.xml")
    assert scene.robot_geoms == "collision"
    assert "meshes did not load" in scene.robot_note and ".STL" in scene.robot_note
    assert sum(path.startswith("robot/") for path in scene.body_nodes) == len(compiled.tables.robot_geoms)


# ---------------------------------------------------------------- rollouts


def random_rollout(compiled, steps: int) -> np.ndarray:
    rng = np.random.default_rng()
    qpos = np.tile(np.asarray(compiled.tables.keyframe_qpos), (steps, 1))
    qpos[:, :3] += rng.uniform(-1.0, 1.0, size=(steps, 3))
    joints = [slots.qpos for name, slots in compiled.tables.joints.items() if slots.kind == "hinge"]
    qpos[:, joints] += rng.uniform(-0.3, 0.3, size=(steps, len(joints)))
    return qpos


def test_rollout_round_trip_keeps_every_field(course, tmp_path) -> None:
    _, compiled = course
    qpos = random_rollout(compiled, 7)
    skills = ["walk_to_low_wall"] * 4 + ["jump_over_low_wall"] * 3
    path = tmp_path / "episode.npz"
    save_rollout(path, qpos, 0.02, skill=skills, model=compiled.model)
    loaded = load_rollout(path, model=compiled.model, skills=skills)
    np.testing.assert_array_equal(loaded.qpos, qpos)
    assert (loaded.ctrl_dt, loaded.skill, loaded.steps) == (0.02, tuple(skills), 7)
    assert loaded.joints == qpos_joint_names(compiled.model) and loaded.joints[-1] == "small_sphere_free"
    with pytest.raises(FileExistsError):
        save_rollout(path, qpos, 0.02)
    save_rollout(path, qpos[:2], 0.04, overwrite=True)
    assert load_rollout(path).steps == 2


WALK = np.array(["walk_to_low_wall"] * 3)
BAD_ROLLOUTS = {
    # case: (what the error says, how the fields differ from a good 3-step rollout `q`)
    "too wide": ("nq = 57", lambda q, names: {"qpos": np.zeros((3, 58))}),
    "empty": ("non-empty", lambda q, names: {"qpos": np.zeros((0, 57))}),
    "not finite": ("not finite at step 2", lambda q, names: {"qpos": np.where(np.arange(3)[:, None] == 2, np.nan, q)}),
    "negative ctrl_dt": ("positive number", lambda q, names: {"ctrl_dt": -0.02}),
    "no ctrl_dt": ("no `ctrl_dt`", lambda q, names: {"ctrl_dt": None}),
    "short skill": ("3 strings, one per step", lambda q, names: {"skill": WALK[:2]}),
    "unknown field": ("unknown field `skills`", lambda q, names: {"skills": WALK}),
    "other joints": (
        "joint 0 is `left_hip_pitch_joint`", lambda q, names: {"joints": np.array([names[1], names[0], *names[2:]])},
    ),
    "other format": ("format 2", lambda q, names: {"format": 2}),
    "unknown skill": ("skill `dance`", lambda q, names: {"skill": np.array(["walk_to_low_wall", "dance", "dance"])}),
}


@pytest.mark.parametrize("case", sorted(BAD_ROLLOUTS))
def test_a_rollout_that_does_not_fit_the_scene_is_refused_in_one_line(course, tmp_path, case) -> None:
    program, compiled = course
    message, changes = BAD_ROLLOUTS[case]
    qpos = random_rollout(compiled, 3)
    fields = {"qpos": qpos, "ctrl_dt": 0.02} | changes(qpos, qpos_joint_names(compiled.model))
    path = tmp_path / "bad.npz"
    np.savez(path, **{name: value for name, value in fields.items() if value is not None})
    with pytest.raises(RolloutError) as caught:
        load_rollout(path, model=compiled.model, skills=[skill.name for skill in program.skills])
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_files_that_are_not_rollouts_are_refused(tmp_path) -> None:
    text = tmp_path / "notes.npz"
    text.write_text("not an archive", encoding="utf-8")
    single = tmp_path / "single.npz"
    with single.open("wb") as handle:
        np.save(handle, np.zeros(3))
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, qpos=np.array([object()], dtype=object), ctrl_dt=0.02)
    missing = tmp_path / "missing.npz"
    cases = {missing: "does not exist", text: "not a rollout", single: "single .npy", pickled: "cannot be read"}
    for path, message in cases.items():
        with pytest.raises(RolloutError, match=re.escape(message)):
            load_rollout(path)


def test_replay_animates_bodies_and_free_objects_by_mj_kinematics(course) -> None:
    _, compiled = course
    model = compiled.model
    scene = build_viewer_scene(compiled, robot_mjcf=None)
    qpos = random_rollout(compiled, 5)
    ball = compiled.tables.objects["small_sphere"].qpos
    qpos[:, ball : ball + 3] += np.linspace(0.0, 2.0, 5)[:, None]
    skills = ("walk_to_small_sphere",) * 2 + ("execute_kick_small_sphere_forward",) * 3
    rollout = Rollout(qpos=qpos, ctrl_dt=0.02, skill=skills)
    commands = replay_commands(scene, model, rollout)
    animation = commands[-1].lower()
    assert animation["type"] == "set_animation"
    clips = {entry["path"]: {track["name"]: track for track in entry["clip"]["tracks"]} for entry in animation["animations"]}
    data = mujoco.MjData(model)
    for step in range(5):
        data.qpos[:] = qpos[step]
        mujoco.mj_kinematics(model, data)
        pelvis = clips["/meshcat/robot/pelvis"]
        np.testing.assert_allclose(pelvis[".position"]["keys"][step]["value"], data.xpos[compiled.tables.bodies["pelvis"]])
        w, x, y, z = data.xquat[compiled.tables.bodies["pelvis"]]
        np.testing.assert_allclose(pelvis[".quaternion"]["keys"][step]["value"], [x, y, z, w])
        ball_track = clips["/meshcat/objects/small_sphere"][".position"]["keys"][step]
        np.testing.assert_allclose(ball_track["value"], data.geom_xpos[compiled.tables.objects["small_sphere"].geom])
        assert pelvis[".position"]["keys"][step]["time"] == step
    assert animation["animations"][0]["clip"]["fps"] == pytest.approx(50.0)
    visible = clips["/meshcat/skills/execute_kick_small_sphere_forward"][".visible"]["keys"]
    assert [key["value"] for key in visible] == [False, False, True, True, True]
    assert "/meshcat/objects/low_wall" not in clips


# ---------------------------------------------------------------- genhrlc view


def test_view_html_writes_an_offline_page_with_the_objects_and_needs_force(course, course_page, tmp_path, capsys) -> None:
    text = course_page.read_text(encoding="utf-8")
    paths = {command["path"] for command in page_commands(text) if command["type"] == "set_object"}
    assert {f"/meshcat/objects/{name}" for name in course[1].tables.objects} <= paths
    assert "/meshcat/robot/pelvis/pelvis_visual0" in paths or "/meshcat/robot/pelvis/pelvis_collision" in paths
    # Offline: no element loads a URL; the page's URLs are an XML namespace name and the
    # websocket of meshcat's `viewer.connect()`, which the page never calls.
    assert not re.search(r"<(script|link|img|iframe)[^>]*\b(src|href)\s*=", text, re.I)
    urls = set(re.findall(r"(?:https?|wss?):\/\/[^\s\"'`)]*", text))
    assert urls <= {"http://www.w3.org/1999/xhtml", "ws://${location.host}"}
    assert ".connect(" not in text.rsplit("<script>", 1)[1]
    page = tmp_path / "course.html"
    page.write_text("mine", encoding="utf-8")
    assert view_command(view_arguments(str(COURSE), "--html", str(page))) == 2
    assert page.read_text(encoding="utf-8") == "mine"
    assert "pass --force" in capsys.readouterr().err
    assert view_command(view_arguments(str(COURSE), "--html", str(page), "--force")) == 0
    assert page.stat().st_size > 1_000_000


@pytest.mark.skipif(not CHROMIUM.is_file(), reason="Debian's chromium is not installed (apt-get install -y chromium)")
def test_static_page_renders_the_course_in_headless_chromium(course, course_page, tmp_path) -> None:
    from PIL import Image

    _, compiled = course
    screenshot = tmp_path / "course.png"
    subprocess.run(
        [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
         "--host-resolver-rules=MAP * ~NOTFOUND", f"--user-data-dir={tmp_path / 'profile'}",
         f"--screenshot={screenshot}", "--window-size=1024,768", course_page.as_uri()],
        capture_output=True, timeout=120, check=True,
    )
    image = Image.open(screenshot).convert("RGB")
    assert image.size == (1024, 768)
    pixels = np.asarray(image).reshape(-1, 3)
    assert len(np.unique(pixels, axis=0)) > 500
    hsv = np.asarray(image.convert("HSV")).reshape(-1, 3) / 255.0
    for name, slots in compiled.tables.objects.items():
        hue, saturation, _ = colorsys.rgb_to_hsv(*compiled.model.geom_rgba[slots.geom][:3])
        distance = np.abs(hsv[:, 0] - hue)
        painted = (np.minimum(distance, 1 - distance) < 0.03) & (hsv[:, 1] > max(0.55, 0.75 * saturation))
        assert painted.sum() >= 30, f"{name} is not visible in the screenshot"


def test_view_reports_bad_input_in_one_line_never_a_traceback(course, tmp_path, capsys) -> None:
    _, compiled = course
    broken = tmp_path / "broken.genhrl"
    broken.write_text(COURSE.read_text(encoding="utf-8").replace("low_wall.pos.x", "low_wal.pos.x", 1), encoding="utf-8")
    assert view_command(view_arguments(str(broken), "--html", str(tmp_path / "b.html"))) == 1
    assert "low_wal" in capsys.readouterr().err and not (tmp_path / "b.html").exists()
    narrow = tmp_path / "narrow.npz"
    np.savez(narrow, qpos=np.zeros((4, 10)), ctrl_dt=0.02)
    for replay, message in ((tmp_path / "none.npz", "does not exist"), (narrow, "nq = 57")):
        assert view_command(view_arguments(str(COURSE), "--replay", str(replay), "--html", str(tmp_path / "r.html"))) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err
    assert not (tmp_path / "r.html").exists()


def imported_after(modules: str) -> list[str]:
    """Which heavy packages importing `modules` (comma-separated) loads, in a fresh Python."""
    probe = f"import sys, {modules}; print(*(m for m in ('numpy', 'mujoco', 'meshcat', 'jax') if m in sys.modules))"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.split()


def test_viewer_cli_imports_nothing_heavy_and_the_viewer_never_jax() -> None:
    assert imported_after("genhrl_dsl.viz.cli, genhrl_dsl.viz") == []
    assert "jax" not in imported_after("genhrl_dsl.viz.replay, genhrl_dsl.viz.publish, genhrl_dsl.viz.meshcat_scene")


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def listening_addresses(port: int) -> set[str]:
    """Local addresses (hex, as /proc/net/tcp* writes them) listening on `port`."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            if state == "0A" and int(local.rsplit(":", 1)[1], 16) == port:
                found.add(local.rsplit(":", 1)[0])
    return found


def test_view_serves_the_scene_on_localhost_until_interrupted(course) -> None:
    port = free_port()
    command = [sys.executable, "-c", DRIVER, "view", str(COURSE), "--port", str(port)]
    pipes = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True}
    with subprocess.Popen(command, **pipes, start_new_session=True) as server:
        lines: queue.Queue[str] = queue.Queue()
        reader = threading.Thread(target=lambda: [lines.put(line) for line in server.stdout], daemon=True)
        reader.start()
        try:
            url = _announced_url(server, lines)
            assert url == f"http://127.0.0.1:{port}/static/", server.stderr.read() if server.poll() is not None else url
            with urllib.request.urlopen(url, timeout=10) as response:
                assert response.status == 200 and b"MeshCat" in response.read()
            if Path("/proc/net/tcp").is_file():
                assert listening_addresses(port) == {"0100007F"}
            wanted = {f"/meshcat/objects/{name}" for name in course[1].tables.objects}
            seen = asyncio.run(asyncio.wait_for(_drawn_paths(port, wanted), timeout=60))
            assert any(path.startswith("/meshcat/robot/pelvis/") for path in seen)
            second = subprocess.run(command, **pipes, timeout=120)
            assert second.returncode == 2 and "Traceback" not in second.stderr
            assert f"cannot serve the viewer on 127.0.0.1:{port}: Address already in use" in second.stderr
            server.send_signal(signal.SIGINT)
            assert server.wait(timeout=30) == 0
            errors = server.stderr.read()
            assert "viewer stopped" in errors and "Traceback" not in errors
        finally:
            if server.poll() is None:
                os.killpg(server.pid, signal.SIGKILL)
                server.wait()
            reader.join(timeout=10)


def _announced_url(server: subprocess.Popen, lines: queue.Queue) -> str | None:
    """The URL `genhrlc view` prints once it serves, within two minutes (it compiles first)."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and server.poll() is None:
        try:
            match = re.search(r"viewer at (\S+)", lines.get(timeout=1))
        except queue.Empty:
            continue
        if match:
            return match.group(1)
    return None


async def _drawn_paths(port: int, wanted: set[str]) -> set[str]:
    """The paths the server's websocket draws objects at, read until all of `wanted` came."""
    import umsgpack
    from tornado.websocket import websocket_connect

    connection = await websocket_connect(f"ws://127.0.0.1:{port}/")
    seen: set[str] = set()
    while not wanted <= seen:
        command = umsgpack.unpackb(await connection.read_message())
        if command["type"] == "set_object":
            seen.add(command["path"])
    connection.close()
    return seen
