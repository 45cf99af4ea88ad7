"""Robot bindings, MJCF resolution and the cached body/site/joint tables, against real MuJoCo.

The G1 comes from the offline Menagerie copy at ../shared/menagerie (never the network); every
test gets its own empty tables cache.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from genhrl_dsl.robots import (
    BINDINGS,
    RobotBinding,
    RobotResolutionError,
    RobotTables,
    binding_for_mjcf,
    find_name,
    get_binding,
    load_tables,
    resolve_mjcf,
    suggest,
)

REPO = Path(__file__).resolve().parents[1]
MENAGERIE = (REPO / ".." / "shared" / "menagerie").resolve()
G1_DIR = MENAGERIE / "unitree_g1"


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    """An empty tables cache for this test."""
    monkeypatch.setenv("GENHRL_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache" / "robots"


@pytest.fixture
def menagerie(monkeypatch, cache) -> Path:
    """MENAGERIE_ROOT pointed at the offline copy, so nothing is ever downloaded."""
    if not (G1_DIR / "scene_mjx.xml").is_file():
        pytest.skip(f"offline Menagerie copy not found at {MENAGERIE} (../shared/menagerie)")
    monkeypatch.setenv("MENAGERIE_ROOT", str(MENAGERIE))
    return MENAGERIE


@pytest.fixture
def g1(menagerie) -> RobotTables:
    return load_tables(get_binding("unitree_g1"))


def _full_g1_model() -> mujoco.MjModel:
    """The G1 scene compiled the ordinary way, meshes included: the reference to compare with."""
    return mujoco.MjModel.from_xml_path(str(G1_DIR / "scene_mjx.xml"))


def test_g1_tables_hold_the_named_members(g1):
    assert {"pelvis", "torso_link", "left_ankle_roll_link", "right_ankle_roll_link"} <= set(g1.bodies)
    assert set(g1.sites) == {
        "imu_in_pelvis", "imu_in_torso", "left_foot", "right_foot", "left_palm", "right_palm"
    }
    assert g1.sites["left_foot"].body == "left_ankle_roll_link"
    assert g1.bodies["pelvis"].parent is None
    assert g1.bodies["torso_link"].parent == "waist_roll_link"
    assert g1.joints["floating_base_joint"].kind == "free"
    hip = g1.joints["left_hip_pitch_joint"]
    assert (hip.kind, hip.body, hip.qpos_index, hip.dof_index) == ("hinge", "left_hip_pitch_link", 7, 6)
    assert g1.keyframes == ("home", "knees_bent")
    assert g1.default_keyframe == "knees_bent"
    assert g1.timestep == 0.004
    assert g1.world_geoms == ("floor",)
    assert ("left_foot1_collision", "floor") in g1.contact_pairs


def test_g1_knee_ranges_equal_the_mjcf(g1):
    root = ET.parse(G1_DIR / "g1_mjx.xml").getroot()
    knee = root.find(".//default[@class='knee']/joint")
    expected = tuple(float(v) for v in knee.get("range").split())
    assert expected == (-0.087267, 2.8798)
    assert g1.joints["left_knee_joint"].range == expected
    assert g1.joints["right_knee_joint"].range == expected


def test_g1_keyframe_positions_and_masses_equal_mujoco(g1):
    model = _full_g1_model()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("knees_bent").id)
    mujoco.mj_kinematics(model, data)
    pelvis = data.xpos[model.body("pelvis").id]
    assert 0.6 < g1.standing_height < 0.9
    assert g1.standing_height == pytest.approx(pelvis[2], abs=1e-12)
    assert g1.root_keyframe_pos == pytest.approx(tuple(pelvis), abs=1e-12)
    assert len(g1.bodies) == model.nbody - 1
    for name, body in g1.bodies.items():
        assert body.keyframe_pos == pytest.approx(tuple(data.xpos[model.body(name).id]), abs=1e-9)
        assert body.mass == pytest.approx(model.body_mass[model.body(name).id])
    palm = data.site_xpos[model.site("left_palm").id]
    assert g1.sites["left_palm"].keyframe_pos == pytest.approx(tuple(palm), abs=1e-9)
    assert g1.total_mass == pytest.approx(model.body_mass.sum())


def test_g1_actuators_match_the_mjcf(g1):
    declared = ET.parse(G1_DIR / "g1_mjx.xml").getroot().findall("./actuator/position")
    assert g1.nu == len(declared) == _full_g1_model().nu == 29
    assert g1.actuators == tuple(a.get("name") for a in declared)
    assert g1.actuator_joints == tuple(a.get("joint") for a in declared)


def test_g1_collision_geoms_are_the_paired_primitives(g1):
    """Rule: contype/conaffinity non-zero or named in a <pair>; the G1's meshes are visual only."""
    geoms = [g for body in g1.bodies.values() for g in body.collision_geoms]
    assert len(geoms) == len(set(geoms)) == 27
    assert all(g.endswith("_collision") for g in geoms)
    assert g1.bodies["pelvis"].collision_geoms == ("pelvis_collision",)
    assert set(g1.bodies["left_ankle_roll_link"].collision_geoms) == {
        "left_foot_box_collision", "left_foot1_collision", "left_foot2_collision", "left_foot3_collision"
    }
    assert {g for pair in g1.contact_pairs for g in pair} == {*geoms, "floor"}


def test_g1_tables_build_without_the_mesh_files(menagerie, tmp_path, monkeypatch):
    bare = tmp_path / "menagerie" / "unitree_g1"
    bare.mkdir(parents=True)
    for name in ("scene_mjx.xml", "g1_mjx.xml"):
        (bare / name).write_bytes((G1_DIR / name).read_bytes())
    monkeypatch.setenv("MENAGERIE_ROOT", str(bare.parent))
    tables = load_tables(get_binding("unitree_g1"))
    assert tables.standing_height == pytest.approx(0.755)
    assert tables.mjcf_path == str(bare / "scene_mjx.xml")


def test_aliases_and_name_lookup(g1):
    assert find_name(g1, "torso") == ("body", "torso_link")
    assert find_name(g1, "left_hand") == ("site", "left_palm")
    assert find_name(g1, "left_foot") == ("site", "left_foot")
    assert find_name(g1, "pelvis") == ("body", "pelvis")
    assert find_name(g1, "left_knee_joint") == ("joint", "left_knee_joint")
    assert find_name(g1, "tail") is None
    assert suggest(g1, "torsoo")[:2] == ["torso", "torso_link"]
    assert "left_knee_joint" in suggest(g1, "left_knee_jiont")


_PROBE = """
import json, sys
from genhrl_dsl.robots import get_binding, load_tables
after_import = sorted(m for m in ("mujoco", "mujoco_menagerie", "jax") if m in sys.modules)
first = load_tables(get_binding("unitree_g1"))
second = load_tables(get_binding("unitree_g1"))
assert first == second
print(json.dumps({"after_import": after_import, "mujoco": "mujoco" in sys.modules}))
"""


def _probe() -> dict:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    out = subprocess.run(
        [sys.executable, "-W", "error", "-c", _PROBE], env=env, cwd=REPO,
        capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout)


def test_warm_cache_is_read_without_importing_mujoco(menagerie, cache):
    cold = _probe()
    assert cold == {"after_import": [], "mujoco": True}
    (entry,) = cache.iterdir()
    stamp = entry.stat().st_mtime_ns
    assert _probe() == {"after_import": [], "mujoco": False}
    assert entry.stat().st_mtime_ns == stamp


@pytest.mark.parametrize("junk", [b"", b"{not json", b'{"robot_id": "unitree_g1"}', b"\xff\xfe"])
def test_corrupt_cache_is_recomputed(menagerie, cache, junk):
    good = load_tables(get_binding("unitree_g1"))
    (entry,) = cache.iterdir()
    entry.write_bytes(junk)
    assert load_tables(get_binding("unitree_g1")) == good
    assert RobotTables.model_validate_json(entry.read_bytes()) == good


def test_point_mass_moves_to_its_position_target(cache):
    binding = get_binding("point_mass")
    tables = load_tables(binding)
    assert (tables.nu, tables.timestep, tables.default_keyframe) == (2, 0.004, "home")
    assert tables.bodies["mass"].collision_geoms == ("mass_collision",)
    assert tables.sites["center"].keyframe_pos == (0.0, 0.0, 0.1)
    assert not binding.can_fall and get_binding("unitree_g1").can_fall

    model = mujoco.MjModel.from_xml_path(str(resolve_mjcf(binding)))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    touching = {(model.geom(c.geom1).name, model.geom(c.geom2).name) for c in data.contact}
    assert touching == {("floor", "mass_collision")}

    default = data.qpos.copy()
    target = default + binding.action_scale * np.array([0.5, -0.25])
    data.ctrl[:] = target
    start = np.linalg.norm(data.qpos - target)
    for _ in range(500):  # 2 s: 100 control steps of 5 physics steps
        mujoco.mj_step(model, data)
    assert start == pytest.approx(math.hypot(1.0, 0.5))
    assert np.linalg.norm(data.qpos - target) < 0.01 * start
    assert data.site_xpos[model.site("center").id][:2] == pytest.approx(target, abs=0.01)


def test_point_mass_speed_stays_under_its_bound(cache):
    binding = get_binding("point_mass")
    model = mujoco.MjModel.from_xml_path(str(resolve_mjcf(binding)))
    data = mujoco.MjData(model)
    data.qpos[:], data.ctrl[:] = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    top = 0.0
    for _ in range(500):
        mujoco.mj_step(model, data)
        top = max(top, float(np.linalg.norm(data.qvel)))
    assert 8.0 < top < binding.max_body_speed


def test_menagerie_package_agrees_with_the_fast_path(menagerie):
    import mujoco_menagerie

    binding = get_binding("unitree_g1")
    assert resolve_mjcf(binding) == mujoco_menagerie.get("unitree_g1").path() / binding.xml_file


def test_missing_menagerie_root_folder_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("MENAGERIE_ROOT", str(tmp_path / "nowhere"))
    with pytest.raises(RobotResolutionError) as err:
        resolve_mjcf(get_binding("unitree_g1"))
    message = str(err.value)
    assert "\n" not in message
    assert f"MENAGERIE_ROOT={tmp_path / 'nowhere'}" in message
    assert "set MENAGERIE_ROOT to a folder holding unitree_g1/" in message


def test_undownloaded_model_without_network_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.delenv("MENAGERIE_ROOT", raising=False)
    monkeypatch.setenv("MENAGERIE_CACHE_DIR", str(tmp_path / "menagerie-cache"))
    monkeypatch.setenv("MENAGERIE_BASE_URL", (tmp_path / "no-server").as_uri())
    with pytest.raises(RobotResolutionError, match=r"^unitree_g1 is not downloaded .*MENAGERIE_ROOT"):
        resolve_mjcf(get_binding("unitree_g1"))


TINY = """<mujoco model="arm">
  <option timestep="0.002"/>
  <worldbody>
    <geom name="ground" type="plane" size="1 1 0.1"/>
    <body name="base" pos="0 0 0.5">
      <joint name="hinge" axis="0 1 0" range="-90 90"/>
      <geom type="capsule" size="0.05" fromto="0 0 0 0.3 0 0"/>
      <site name="tip" pos="0.3 0 0"/>
      <site name="base"/>
    </body>
  </worldbody>
  <include file="actuators.xml"/>
</mujoco>
"""


def _write_tiny(folder: Path, actuator: str = "servo") -> None:
    (folder / "robot.xml").write_text(TINY)
    (folder / "actuators.xml").write_text(
        f'<mujoco><actuator><position name="{actuator}" joint="hinge" kp="10"/></actuator></mujoco>'
    )


def test_project_mjcf_binding(tmp_path, cache):
    _write_tiny(tmp_path)
    binding = binding_for_mjcf("robot.xml", spec_dir=tmp_path)
    assert (binding.id, binding.root_body, binding.floor_geom) == ("robot", "base", "ground")
    assert not binding.can_fall
    tables = load_tables(binding, spec_dir=tmp_path)
    assert tables.joints["hinge"].range == pytest.approx((-math.pi / 2, math.pi / 2))
    assert (tables.actuators, tables.actuator_joints) == (("servo",), ("hinge",))
    assert tables.bodies["base"].collision_geoms == ("base_geom0",)
    assert tables.world_geoms == ("ground",)
    assert (tables.keyframes, tables.default_keyframe, tables.standing_height) == ((), None, 0.5)
    assert tables.sites["tip"].keyframe_pos == pytest.approx((0.3, 0.0, 0.5))
    assert find_name(tables, "base") == ("body", "base")  # bodies before sites
    assert find_name(tables, "tip") == ("site", "tip")
    assert suggest(tables, "tipp") == ["tip"]

    aliased = binding.model_copy(update={"aliases": {"base": ("site", "tip")}})
    assert find_name(load_tables(aliased, spec_dir=tmp_path), "base") == ("site", "tip")

    _write_tiny(tmp_path, actuator="motor")  # an included file changed: the cache must miss
    assert load_tables(binding, spec_dir=tmp_path).actuators == ("motor",)


def test_project_mjcf_errors(tmp_path, cache):
    _write_tiny(tmp_path)
    with pytest.raises(RobotResolutionError, match="is absolute"):
        binding_for_mjcf(str(tmp_path / "robot.xml"))
    with pytest.raises(RobotResolutionError, match="does not exist"):
        binding_for_mjcf("missing.xml", spec_dir=tmp_path)
    with pytest.raises(RobotResolutionError, match="outside the project folder"):
        binding_for_mjcf("../robot.xml", spec_dir=tmp_path / "specs", root=tmp_path / "specs")
    (tmp_path / "broken.xml").write_text("<mujoco><worldbody><body name='b'>")
    with pytest.raises(RobotResolutionError, match="cannot read MJCF .*broken.xml"):
        binding_for_mjcf("broken.xml", spec_dir=tmp_path)
    (tmp_path / "unnamed.xml").write_text("<mujoco><worldbody><body/></worldbody></mujoco>")
    with pytest.raises(RobotResolutionError, match="must exist and have a name"):
        binding_for_mjcf("unnamed.xml", spec_dir=tmp_path)
    (tmp_path / "bad.xml").write_text(
        "<mujoco><worldbody><body name='b'><joint type='spiral'/></body></worldbody></mujoco>"
    )
    with pytest.raises(RobotResolutionError, match=r"^cannot compile .*bad.xml: XML Error: invalid keyword"):
        load_tables(binding_for_mjcf("bad.xml", spec_dir=tmp_path), spec_dir=tmp_path)

    binding = binding_for_mjcf("robot.xml", spec_dir=tmp_path)
    for update, message in [
        ({"default_keyframe": "crouch"}, "no keyframe 'crouch' in robot.xml; it has none"),
        ({"aliases": {"hand": ("site", "palm")}}, "alias 'hand' names site 'palm', which the MJCF lacks"),
        ({"floor_geom": "floor"}, "floor geom 'floor' is not a world collision geom"),
        ({"root_body": "pelvis"}, "no root body 'pelvis'"),
    ]:
        with pytest.raises(RobotResolutionError, match=message):
            load_tables(binding.model_copy(update=update), spec_dir=tmp_path)


def test_registry():
    assert set(BINDINGS) == {"unitree_g1", "point_mass"}
    assert get_binding("unitree_g1").action_scale == 0.5
    assert get_binding("nao") is None
    with pytest.raises(ValueError, match="action_scale"):
        RobotBinding(**{**get_binding("point_mass").model_dump(), "action_scale": 0})
