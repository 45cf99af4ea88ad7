"""The scene compiler against real MuJoCo and MJX: objects, contact pairs, build files, physics.

Specs are written here (small, G1 and project robots) and checked with `passes=False`; the one
MJX test jits a single batched step (about 20-60 s on a 2-core CPU) and shares it.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest

from genhrl_dsl.check import check_path, ir
from genhrl_dsl.compile import build_model
from genhrl_dsl.compile.contacts import MAX_CONTACT_SLOTS
from genhrl_dsl.compile.lookup import check_members, skill_scope
from genhrl_dsl.compile.manifest import Manifest, make_manifest
from genhrl_dsl.compile.output import compile_program
from genhrl_dsl.diagnostics import lookup_code
from conftest import requires_g1

pytestmark = requires_g1

HEADER = "genhrl 0.1;\nrobot g1 : unitree_g1 { ctrl_dt 0.02 s; }\n"

YARD = HEADER + """
scene yard {
  object wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
  object crate : box { size [0.4, 0.6, 0.3] m; pos [2, 1.5, 0.15] m; euler [0, 0, 30] deg; mass 3 kg; friction 0.6; free; }
  object ball : sphere { radius 0.2 m; pos [5, 0, 0.2] m; mass 1 kg; free; }
  object block : box { size [0.5, 0.5, 0.5] m; pos [7, 0, 0.25] m; static; }
  object pebble : sphere { radius 0.1 m; pos [7, 0, 1.0] m; mass 0.5 kg; free; }
  object roller : capsule { radius 0.1 m; length 0.5 m; pos [4, -1.5, 0.1] m; euler [90, 0, 0] deg; mass 2 kg; free; }
}
skill reach_wall level 0 {
  observe [wall, ball];
  reward { main approach = -abs(g1.pelvis.pos.x - wall.front.x) scale 1 m clip [-4, 0]; }
  success contact(g1.left_ankle_roll_link, block) and g1.pelvis.pos.x > wall.back.x for 0.5 s;
  failure fell: g1.pelvis.pos.z < 0.35 m;
  timeout 5 s;
}
"""

SKILL = """
skill reach level 0 {
  reward { main approach = -abs(g1.pelvis.pos.x - 3 m) scale 1 m clip [-4, 0]; }
  success g1.pelvis.pos.x > 3 m for 0.5 s;
  timeout 5 s;
}
"""


def lower(folder: Path, name: str, text: str) -> ir.Program:
    path = folder / f"{name}.genhrl"
    path.write_text(text, encoding="utf-8")
    result = check_path(path, passes=False)
    assert result.program is not None, [d.message for d in result.diagnostics]
    return result.program


@pytest.fixture(scope="module")
def yard(tmp_path_factory):
    program = lower(tmp_path_factory.mktemp("yard"), "yard", YARD)
    build = build_model(program)
    assert build.diagnostics == ()
    return program, build.scene


def _line_of(text: str, needle: str) -> int:
    return next(n for n, line in enumerate(text.splitlines(), start=1) if needle in line)


# ---------------------------------------------------------------- objects


def test_objects_have_the_specs_names_sizes_masses_and_poses(yard) -> None:
    program, scene = yard
    model = scene.model
    expected_sizes = {
        "wall": (0.15, 2.5, 0.25), "crate": (0.2, 0.3, 0.15), "ball": (0.2, 0, 0),
        "block": (0.25, 0.25, 0.25), "pebble": (0.1, 0, 0), "roller": (0.1, 0.25, 0),
    }
    for obj in program.scene.objects:
        body, geom = model.body(obj.name), model.geom(obj.name)
        assert geom.bodyid[0] == body.id
        assert np.allclose(geom.size, expected_sizes[obj.name])
        assert np.allclose(body.pos, obj.pos) and np.allclose(body.quat, obj.quat)
        assert geom.friction[0] == pytest.approx(obj.friction)
        if obj.movable:
            joint = model.joint(f"{obj.name}_free")
            assert joint.type[0] == mujoco.mjtJoint.mjJNT_FREE and joint.bodyid[0] == body.id
            assert body.mass[0] == pytest.approx(obj.mass)
        else:
            assert body.jntnum[0] == 0 and body.weldid[0] == 0
    assert program.object("crate").friction == 0.6
    assert np.allclose(model.body("crate").quat, (math.cos(math.pi / 12), 0, 0, math.sin(math.pi / 12)))
    colours = {tuple(model.geom(obj.name).rgba[:3]) for obj in program.scene.objects}
    assert len(colours) == len(program.scene.objects)


def test_tables_address_objects_and_keyframes_hold_their_poses(yard) -> None:
    program, scene = yard
    tables, model = scene.tables, scene.model
    assert tables.keyframe == "knees_bent" and len(tables.keyframe_qpos) == model.nq
    for obj in program.scene.objects:
        slots = tables.objects[obj.name]
        assert slots.body == model.body(obj.name).id and slots.geom == model.geom(obj.name).id
        if obj.movable:
            pose = tables.keyframe_qpos[slots.qpos : slots.qpos + 7]
            assert np.allclose(pose, (*obj.pos, *obj.quat))
            assert slots.qvel == model.joint(f"{obj.name}_free").dofadr[0]
        else:
            assert slots.qpos is None and slots.qvel is None
    assert tables.keyframe_qpos[2] == pytest.approx(0.755)
    assert len(tables.actuator_joints) == tables.nu == 29 and tables.root_joint == "floating_base_joint"
    assert tables.feet == ("left_ankle_roll_link", "right_ankle_roll_link")
    assert tables.substeps == 5 and tables.timestep == pytest.approx(0.004)


# ---------------------------------------------------------------- contact pairs


def test_feet_and_hands_can_touch_every_object(yard) -> None:
    program, scene = yard
    tables = scene.tables
    hand = scene.model.body(int(scene.model.site("left_palm").bodyid[0])).name
    for obj in program.scene.objects:
        for part in ("left_ankle_roll_link", "right_ankle_roll_link", hand):
            pairs = tables.pairs_between(part, obj.name)
            assert pairs and all(p.kind == "robot_object" for p in pairs)
        foot = {p.geoms[0] if p.sides[1] == obj.name else p.geoms[1] for p in tables.pairs_between("left_ankle_roll_link", obj.name)}
        assert {"left_foot1_collision", "left_foot2_collision", "left_foot3_collision", "left_foot_box_collision"} == foot


def test_pairs_skip_static_pairs_and_take_the_lower_friction(yard) -> None:
    program, scene = yard
    pairs = {frozenset(p.sides): p for p in scene.tables.contact_pairs if p.kind in ("object_object", "object_floor")}
    static = [o.name for o in program.scene.objects if not o.movable]
    free = [o.name for o in program.scene.objects if o.movable]
    assert frozenset(static) not in pairs
    assert all(frozenset((name, "floor")) not in pairs for name in static)
    assert all(frozenset((name, "floor")) in pairs for name in free)
    assert len(pairs) == len(free) + sum(1 for i, a in enumerate(program.scene.objects)
                                         for b in program.scene.objects[i + 1:] if a.movable or b.movable)
    crate_ball = pairs[frozenset(("crate", "ball"))]
    assert scene.model.pair_friction[crate_ball.pair_index][0] == pytest.approx(0.6)
    assert all(p.condim == 3 for p in pairs.values())


def test_a_skill_scope_pairs_the_robot_only_with_what_the_skill_sees_or_reads(yard) -> None:
    program, full = yard
    scope = skill_scope(program, "reach_wall")
    assert scope == {"wall", "ball", "block"}  # observed, and read by `contact(..., block)`
    scoped = build_model(program, contact_scope=scope)
    assert scoped.diagnostics == ()
    tables = scoped.scene.tables
    objects = {obj.name for obj in program.scene.objects}
    robot_objects = {side for p in tables.contact_pairs if p.kind == "robot_object" for side in p.sides} & objects
    assert robot_objects == scope
    kept = {frozenset(p.sides) for p in full.tables.contact_pairs if p.kind in ("object_object", "object_floor")}
    assert {frozenset(p.sides) for p in tables.contact_pairs if p.kind in ("object_object", "object_floor")} == kept
    assert tables.ncon < full.tables.ncon and tables.nq == full.tables.nq and tables.nv == full.tables.nv
    assert tables.pairs_between("left_ankle_roll_link", "block") and not tables.pairs_between("left_ankle_roll_link", "crate")


def test_a_scope_that_leaves_out_a_read_contact_is_reported_for_that_skill(yard) -> None:
    program, _ = yard
    build = build_model(program, contact_scope=frozenset({"wall"}))
    assert build.diagnostics == ()  # reach_wall's own scope is larger: it is not built on this model
    reported = check_members(program, build.scene.tables)  # as if it were
    assert [d.code for d in reported] == ["GH803"] and "block" in reported[0].message


def test_a_cylinder_meets_the_robot_through_the_capsules_of_its_feet(tmp_path) -> None:
    text = HEADER + """
scene barrels {
  object drum : cylinder { radius 0.15 m; length 0.4 m; pos [2, 0, 0.2] m; mass 2 kg; free; }
  object ball : sphere { radius 0.2 m; pos [3, 0, 0.2] m; mass 1 kg; free; }
}
""" + SKILL
    scene = build_model(lower(tmp_path, "barrels", text)).scene
    geoms = {name for p in scene.tables.pairs_between("left_ankle_roll_link", "drum") for name in p.geoms}
    assert {"left_foot1_collision", "left_foot2_collision", "left_foot3_collision"} <= geoms
    assert "left_foot_box_collision" not in geoms
    assert scene.tables.pairs_between(None, "drum") and scene.model.geom("drum").type[0] == mujoco.mjtGeom.mjGEOM_CYLINDER


MARKED = HEADER + """
scene marked {
  object block : box { size [0.5, 0.5, 0.5] m; pos [2, 0, 0.25] m; static; }
  object ball : sphere { radius 0.2 m; pos [3, 0, 0.2] m; mass 1 kg; free; }
  object goal : sphere { radius 0.1 m; pos [3, 0, 0.2] m; marker; }
  object gate : cylinder { radius 0.05 m; length 1.0 m; pos [2, 0, 0.5] m; marker; }
}
""" + SKILL
MARKERS = ("goal", "gate")


@pytest.fixture(scope="module")
def marked(tmp_path_factory):
    """A scene whose markers sit inside a free ball and a static block, and the same scene
    without them."""
    folder = tmp_path_factory.mktemp("marked")
    with_markers = build_model(lower(folder, "marked", MARKED))
    unmarked = "\n".join(line for line in MARKED.splitlines() if not any(f"object {m} " in line for m in MARKERS))
    without = build_model(lower(folder, "unmarked", unmarked))
    assert with_markers.diagnostics == () and without.diagnostics == ()
    return with_markers.scene, without.scene


def test_markers_never_collide_and_add_no_pairs(marked) -> None:
    scene, unmarked = marked
    model = scene.model
    ids = {model.geom(name).id for name in MARKERS}
    for name in MARKERS:
        geom = model.geom(name)
        assert (geom.contype[0], geom.conaffinity[0]) == (0, 0)
        assert model.body(name).jntnum[0] == 0 and model.body(name).weldid[0] == 0
    assert not ids & (set(model.pair_geom1) | set(model.pair_geom2))
    assert all(not set(pair.geom_ids) & ids for pair in scene.tables.contact_pairs)
    assert model.npair == unmarked.model.npair and scene.tables.ncon == unmarked.tables.ncon
    assert [p.name for p in scene.tables.contact_pairs] == [p.name for p in unmarked.tables.contact_pairs]


def test_markers_stay_in_the_scene_file_see_through(marked) -> None:
    scene, _ = marked
    reloaded = mujoco.MjModel.from_xml_string(scene.xml)
    for name in MARKERS:
        geom = reloaded.geom(name)
        assert geom.rgba[3] == pytest.approx(0.5) and (geom.contype[0], geom.conaffinity[0]) == (0, 0)
        assert np.allclose(reloaded.body(name).pos, scene.model.body(name).pos)
    assert scene.tables.objects["goal"].movable is False


def test_a_ball_dropped_through_a_marker_lands_on_the_floor(tmp_path) -> None:
    text = HEADER + """
scene drop {
  object pad : box { size [1, 1, 0.2] m; pos [3, 0, 0.5] m; marker; }
  object ball : sphere { radius 0.2 m; pos [3, 0, 1.0] m; mass 1 kg; free; }
}
""" + SKILL
    scene = build_model(lower(tmp_path, "drop", text)).scene
    model, data = scene.model, mujoco.MjData(scene.model)
    data.qpos[:] = scene.tables.keyframe_qpos
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert data.xpos[scene.tables.objects["ball"].body][2] == pytest.approx(0.2, abs=0.01)


# ---------------------------------------------------------------- build files


def test_build_files_reload_from_another_folder(yard, tmp_path, monkeypatch) -> None:
    program, scene = yard
    result = compile_program(program, tmp_path / "build")
    assert result.ok and result.diagnostics == ()
    alone = tmp_path / "elsewhere" / "scene.xml"
    alone.parent.mkdir()
    shutil.copy(result.out_dir / "scene.xml", alone)
    monkeypatch.chdir(tmp_path)
    reloaded = mujoco.MjModel.from_xml_path(str(alone))
    model = scene.model
    assert (reloaded.nbody, reloaded.ngeom, reloaded.npair, reloaded.nq, reloaded.nkey) == (
        model.nbody, model.ngeom, model.npair, model.nq, model.nkey)
    for obj in program.scene.objects:
        assert np.allclose(reloaded.geom(obj.name).size, model.geom(obj.name).size)
    assert np.allclose(reloaded.key_qpos, model.key_qpos)
    loaded = ir.Program.model_validate_json((result.out_dir / "ir.json").read_text())
    assert loaded.model_dump() == program.model_dump()
    manifest = Manifest.model_validate_json((result.out_dir / "manifest.json").read_text())
    assert manifest == make_manifest(program, scene.tables)


def test_manifest_lays_out_state_then_privileged_extras(yard) -> None:
    program, scene = yard
    skill = make_manifest(program, scene.tables).skill("reach_wall")
    state, privileged = skill.state, skill.privileged_state
    for layout in (state, privileged):
        offsets = [entry.offset for entry in layout.entries]
        assert offsets == [sum(e.size for e in layout.entries[:i]) for i in range(len(offsets))]
    assert state.size == 3 * 29 + 3 + 3 + 1 + 2 * 9
    assert privileged.entries[: len(state.entries)] == state.entries
    assert [e.name for e in privileged.entries[len(state.entries):]] == [
        "root_linvel", "wall.angvel", "ball.angvel", "left_ankle_roll_link.contact", "right_ankle_roll_link.contact"]
    assert state.entry("ball.pos").frame == "heading" and state.entry("joint_pos").unit == "rad"
    assert skill.action.kind == "joint_targets" and skill.action.size == 29 and skill.action.scale == 0.5
    assert [(t.name, t.kind, t.weight, t.sign, t.scale, t.clip) for t in skill.terms] == [
        ("approach", "main", 1.0, 1, 1.0, (-4.0, 0.0))]
    assert skill.success.dwell_steps == 25 and skill.timeout_steps == 250


# ---------------------------------------------------------------- physics


def test_objects_rest_on_the_floor_and_a_dropped_sphere_lands_on_the_block(yard) -> None:
    program, scene = yard
    model, tables = scene.model, scene.tables
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("knees_bent").id)
    for _ in range(200):
        mujoco.mj_step(model, data)
    assert np.isfinite(data.qpos).all()
    for name in ("crate", "ball", "roller"):
        assert np.allclose(data.xpos[tables.objects[name].body], program.object(name).pos, atol=0.01), name
    block_top = program.object("block").pos[2] + 0.25
    pebble = data.xpos[tables.objects["pebble"].body]
    assert pebble[2] == pytest.approx(block_top + 0.1, abs=0.01)
    assert np.allclose(pebble[:2], (7, 0), atol=0.01)


@pytest.fixture(scope="module")
def mjx_stepped(tmp_path_factory):
    """One jitted, batched MJX step of a small G1 scene (the only MJX compile of this module)."""
    import jax
    from mujoco import mjx

    text = HEADER + """
scene shed {
  object crate : box { size [0.4, 0.6, 0.3] m; pos [0.6, 0, 0.15] m; mass 3 kg; free; }
}
""" + SKILL
    scene = build_model(lower(tmp_path_factory.mktemp("shed"), "shed", text)).scene
    model = mjx.put_model(scene.model)
    data = mjx.make_data(model).replace(
        qpos=jax.numpy.asarray(scene.tables.keyframe_qpos), ctrl=jax.numpy.asarray(scene.tables.keyframe_ctrl))
    batch = jax.tree_util.tree_map(lambda x: jax.numpy.stack([x, x]), data)
    stepped = jax.jit(jax.vmap(mjx.step, in_axes=(None, 0)))(model, batch)
    return scene, jax.device_get(stepped)


def test_an_mjx_step_is_finite_and_its_contacts_follow_the_layout(mjx_stepped) -> None:
    scene, stepped = mjx_stepped
    assert np.isfinite(stepped.qpos).all() and np.isfinite(stepped.qvel).all()
    contact = stepped._impl.contact
    assert contact.geom.shape == (2, scene.tables.ncon, 2)
    expected = np.full((scene.tables.ncon, 2), -1)
    for pair in scene.tables.contact_pairs:
        expected[pair.first_contact : pair.first_contact + pair.contacts] = pair.geom_ids
    assert (contact.geom[0] == expected).all()
    feet = list(scene.tables.contact_slots("left_ankle_roll_link", "floor"))
    assert feet and (contact.dist[0, feet] < 0.005).any()
    assert np.allclose(stepped.qpos[0, scene.tables.objects["crate"].qpos : ][:3], (0.6, 0, 0.15), atol=0.005)


# ---------------------------------------------------------------- specs that cannot be realised


def test_every_compile_code_documents_its_sections() -> None:
    for code in ("GH801", "GH802", "GH803", "GH804", "GH805"):
        doc = lookup_code(code).doc
        assert all(f"## {section}" in doc for section in ("What it does", "Why is this bad", "Example", "Use instead")), code


def test_a_cylinder_resting_on_a_box_is_unsupported_by_mjx(tmp_path) -> None:
    text = HEADER + """
scene stack {
  object block : box { size [0.5, 0.5, 0.5] m; pos [2, 0, 0.25] m; static; }
  object drum : cylinder { radius 0.15 m; length 0.4 m; pos [2, 0, 0.7] m; mass 2 kg; free; }
}
""" + SKILL
    result = compile_program(lower(tmp_path, "stack", text), tmp_path / "build")
    assert not result.ok and not (tmp_path / "build").exists()
    assert [(d.code, d.span.line) for d in result.diagnostics] == [("GH801", _line_of(text, "object drum"))]
    assert result.diagnostics[0].labels[0].span.line == _line_of(text, "object block")


def test_too_many_objects_exceed_the_contact_budget(tmp_path) -> None:
    pebbles = [
        f"  object pebble_{i} : sphere {{ radius 0.05 m; pos [{1 + i // 10}, {i % 10 - 5}, 0.05] m; mass 0.1 kg; free; }}"
        for i in range(48)
    ]

    def gravel(count: int) -> str:
        return HEADER + "scene gravel {\n" + "\n".join(pebbles[:count]) + "\n}\n" + SKILL

    text = gravel(len(pebbles))
    build = build_model(lower(tmp_path, "gravel", text))
    assert build.scene is None and [d.code for d in build.diagnostics] == ["GH802"]
    culprit = int(text.splitlines()[build.diagnostics[0].span.line - 1].split()[1].removeprefix("pebble_"))
    below = build_model(lower(tmp_path, "below", gravel(culprit))).scene
    assert below is not None and below.tables.ncon <= MAX_CONTACT_SLOTS
    assert build_model(lower(tmp_path, "above", gravel(culprit + 1))).diagnostics[0].code == "GH802"


def test_an_ir_naming_a_body_the_model_lacks_is_reported_at_its_expressions(yard) -> None:
    program, _ = yard
    pelvis = '"quantity":"body_pos","target":"pelvis"'
    stale_json = program.model_dump_json().replace(pelvis, '"quantity":"body_pos","target":"pelvis_link"')
    stale = ir.Program.model_validate_json(stale_json)
    reads = [node for skill in stale.skills for node in _expressions(skill)
             if isinstance(node, ir.State) and node.target == "pelvis_link"]
    assert len(reads) == 3
    build = build_model(stale)
    assert build.scene is None
    assert sorted((d.code, d.span.start) for d in build.diagnostics) == sorted(("GH803", n.span.start) for n in reads)
    assert all("pelvis_link" in d.message for d in build.diagnostics)


def _expressions(skill: ir.Skill):
    from genhrl_dsl.check.traversal import walk

    for root in [term.value for term in skill.terms] + [skill.success.expr] + [f.expr for f in skill.failures]:
        yield from walk(root)


def test_an_object_named_like_a_robot_body_clashes(tmp_path) -> None:
    text = HEADER + """
scene hall {
  object pelvis : box { size [0.3, 2.0, 0.4] m; pos [2, 0, 0.2] m; static; }
}
""" + SKILL
    build = build_model(lower(tmp_path, "hall", text))
    assert [(d.code, d.span.line) for d in build.diagnostics] == [("GH804", _line_of(text, "object pelvis"))]


def test_a_robot_mjx_cannot_load_is_a_diagnostic_not_a_traceback(tmp_path) -> None:
    xml = (Path(__file__).resolve().parents[1] / "genhrl_dsl/robots/assets/point_mass.xml").read_text()
    windy = xml.replace('<option timestep="0.004"', '<option timestep="0.004" integrator="implicitfast" density="1.2"', 1)
    assert windy != xml
    (tmp_path / "windy.xml").write_text(windy)
    text = """genhrl 0.1;
robot pm : mjcf "windy.xml" { ctrl_dt 0.02 s; }
skill reach level 0 {
  reward { main approach = -abs(pm.mass.pos.x - 1 m) scale 1 m clip [-4, 0]; }
  success pm.mass.pos.x > 1 m for 0.2 s;
  timeout 5 s;
}
"""
    build = build_model(lower(tmp_path, "windy", text), spec_dir=tmp_path)
    assert [d.code for d in build.diagnostics] == ["GH805"]
    assert "fluid drag" in build.diagnostics[0].message


def test_a_robot_whose_contact_layout_depends_on_the_state_is_rejected(tmp_path) -> None:
    """MJX keeps only the deepest contacts under `max_contact_points`, so slots would move."""
    xml = (Path(__file__).resolve().parents[1] / "genhrl_dsl/robots/assets/point_mass.xml").read_text()
    limited = xml.replace("<worldbody>", '<custom><numeric name="max_contact_points" data="2"/></custom>\n  <worldbody>')
    assert limited != xml
    (tmp_path / "limited.xml").write_text(limited)
    text = """genhrl 0.1;
robot pm : mjcf "limited.xml" { ctrl_dt 0.02 s; }
skill reach level 0 {
  reward { main approach = -abs(pm.mass.pos.x - 1 m) scale 1 m clip [-4, 0]; }
  success pm.mass.pos.x > 1 m for 0.2 s;
  timeout 5 s;
}
"""
    build = build_model(lower(tmp_path, "limited", text), spec_dir=tmp_path)
    assert build.scene is None and [d.code for d in build.diagnostics] == ["GH805"]
    assert "max_contact_points" in build.diagnostics[0].message


def test_a_robot_without_a_floor_gets_one_that_it_and_the_objects_stand_on(tmp_path) -> None:
    xml = (Path(__file__).resolve().parents[1] / "genhrl_dsl/robots/assets/point_mass.xml").read_text()
    floorless = "\n".join(line for line in xml.splitlines() if 'name="floor"' not in line and "rgba=\"0.3 0.4" not in line)
    assert "floor" not in floorless.split("<mujoco")[1]
    (tmp_path / "floorless.xml").write_text(floorless)
    text = """genhrl 0.1;
robot pm : mjcf "floorless.xml" { ctrl_dt 0.02 s; }
scene field {
  object puck : box { size [0.2, 0.2, 0.2] m; pos [1, 0, 0.1] m; mass 1 kg; free; }
}
skill reach level 0 {
  reward { main approach = -abs(pm.mass.pos.x - 1 m) scale 1 m clip [-4, 0]; }
  success contact(pm, floor) and pm.mass.pos.x > 1 m for 0.2 s;
  timeout 5 s;
}
"""
    scene = build_model(lower(tmp_path, "floorless", text), spec_dir=tmp_path).scene
    kinds = {pair.kind for pair in scene.tables.pairs_between(None, "floor")}
    assert kinds == {"robot_floor"} and scene.tables.floor == "floor"
    assert [p.kind for p in scene.tables.contact_pairs if "puck" in p.sides and "floor" in p.sides] == ["object_floor"]
    data = mujoco.MjData(scene.model)
    for _ in range(100):
        mujoco.mj_step(scene.model, data)
    assert data.xpos[scene.tables.objects["puck"].body][2] == pytest.approx(0.1, abs=0.005)
