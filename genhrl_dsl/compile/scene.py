"""The scene compiler: an IR program becomes one MuJoCo model holding the robot and the task's
objects, ready for `mjx.put_model`.

    build = build_model(program)
    build.diagnostics        # GH8xx; never raises for a spec's mistake
    build.scene.model        # mujoco.MjModel; build.scene.xml is its self-contained MJCF
    build.scene.tables       # ids and addresses the expression compiler and the env index with

The robot's MJCF (for the G1 `scene_mjx.xml`, which includes `g1_mjx.xml` and adds the floor,
the keyframes and the feet-floor pairs) is loaded with `mujoco.MjSpec` and stripped of its
visual elements (`discard_visual`: meshes, materials, textures and non-colliding geoms), so the
model compiles without the mesh files and `scene.xml` references no file at all. Each object
becomes a body named as in the spec with one geom of the same name (box half sizes = size / 2,
sphere [r], cylinder and capsule [r, length / 2]) at its declared pose; a free object gets a
free joint `<name>_free` and its mass, a static one or a marker is welded to the world. Every
object geom has contype = conaffinity = 0 and collides only through the pairs of
`genhrl_dsl.compile.contacts`; a marker gets none, so it is drawn but never collides. Keyframes
get the objects' declared poses appended, so resetting to a keyframe puts every object where
the spec says.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from genhrl_dsl.check import ir
from genhrl_dsl.compile import codes
from genhrl_dsl.compile.contacts import (
    CONDIM,
    MAX_CONTACT_SLOTS,
    ContactPair,
    SHAPE_TYPES,
    GeomRef,
    contact_layout,
    describe_pairs,
    plan_pairs,
    uses_dynamic_contacts,
)
from genhrl_dsl.compile.lookup import SceneTables, check_members, read_tables
from genhrl_dsl.diagnostics import Diagnostic
from genhrl_dsl.robots import RobotResolutionError, get_binding, resolve_mjcf

if TYPE_CHECKING:
    import mujoco

PALETTE = (
    (0.85, 0.33, 0.10), (0.00, 0.45, 0.74), (0.93, 0.69, 0.13), (0.49, 0.18, 0.56),
    (0.47, 0.67, 0.19), (0.30, 0.75, 0.93), (0.64, 0.08, 0.18), (0.95, 0.50, 0.70),
)
"""Object colours for viewers, in scene order (MATLAB's line colours, then pink)."""

MARKER_ALPHA = 0.5
"""Opacity of a marker's geom: see-through, so a viewer shows it as something to pass through."""

FLOOR_NAME = "floor"
"""Name of the floor the scene adds when the robot's binding has none."""

TORSIONAL_FRICTION = 0.005
ROLLING_FRICTION = 0.0001
"""MuJoCo's defaults; condim 3 contacts ignore both, they only matter if a pair is raised to 6."""


@dataclass(frozen=True)
class CompiledScene:
    model: mujoco.MjModel
    xml: str
    """`spec.to_xml()` of the model: self-contained, loads from any folder."""
    tables: SceneTables


@dataclass(frozen=True)
class SceneBuild:
    scene: CompiledScene | None
    """None when any diagnostic is an error."""
    diagnostics: tuple[Diagnostic, ...]


def build_model(
    program: ir.Program, *, spec_dir: Path | None = None, contact_scope: frozenset[str] | None = None
) -> SceneBuild:
    """Compile `program`'s robot and scene into one MuJoCo model (see the module docstring); with
    `contact_scope`, the robot is paired only with those objects (`lookup.skill_scope`)."""
    import mujoco

    try:
        spec = mujoco.MjSpec.from_file(str(robot_mjcf(program.robot, spec_dir)))
        spec.discard_visual()
    except (RobotResolutionError, ValueError) as error:
        return _failed(codes.MODEL_REJECTED.at(None, f"cannot load the robot's MJCF: {_one_line(error)}"))
    robot_bodies = frozenset(body.name for body in spec.bodies if body.name != spec.worldbody.name)
    if program.robot.root_body not in robot_bodies:
        return _failed(codes.MISSING_MODEL_MEMBER.at(
            None, f"the robot's MJCF has no root body `{program.robot.root_body}`; check the spec again",
        ))
    robot_geoms = _robot_collision_geoms(spec)
    floor = _floor(spec, program.robot)
    diagnostics = _name_clashes(spec, program.scene.objects)
    if diagnostics:
        return _failed(*diagnostics)

    for index, obj in enumerate(program.scene.objects):
        _add_object(spec, obj, PALETTE[index % len(PALETTE)])
    pairs, unsupported = plan_pairs(program.scene.objects, robot_geoms, floor, contact_scope)
    if unsupported:
        return _failed(*unsupported)
    solref = (2 * spec.option.timestep, 1.0)
    for pair in pairs:
        spec.add_pair(
            name=pair.name, geomname1=pair.geom1, geomname2=pair.geom2, condim=CONDIM,
            friction=[pair.friction, pair.friction, TORSIONAL_FRICTION, ROLLING_FRICTION, ROLLING_FRICTION],
            solref=list(solref),
        )
    _append_object_poses(spec, program.scene.objects)

    try:
        model = spec.compile()
    except ValueError as error:
        return _failed(_rejection(error, program.scene.objects))
    rejection = _mjx_rejection(model)
    if rejection is not None:
        return _failed(rejection)
    object_names = frozenset(obj.name for obj in program.scene.objects)
    contacts = describe_pairs(model, contact_layout(model), object_names, floor.name)
    budget = _over_budget(contacts, program.scene.objects)
    if budget:
        return _failed(budget)
    tables = read_tables(model, program, contacts, robot_bodies, floor.name)
    missing = check_members(program, tables, contact_scope)
    if missing:
        return _failed(*missing)
    return SceneBuild(scene=CompiledScene(model=model, xml=spec.to_xml(), tables=tables), diagnostics=())


def _mjx_rejection(model: mujoco.MjModel) -> Diagnostic | None:
    """Why MJX cannot use the model for a skill env, if it cannot.

    `put_model` (about 50 ms for the G1, on the CPU so no accelerator memory is touched) raises
    NotImplementedError for whatever MJX lacks; the env needs every actuator to drive a joint
    (targets are joint positions) and a contact layout that does not depend on the state.
    """
    import jax
    import mujoco
    from genhrl_dsl.compile.mjx_quiet import mjx

    try:
        mjx.put_model(model, device=jax.devices("cpu")[0])
    except NotImplementedError as error:
        return codes.MODEL_REJECTED.at(None, f"MJX cannot load the scene: {_one_line(error)}")
    if uses_dynamic_contacts(model):
        return codes.MODEL_REJECTED.at(
            None, "the robot's MJCF sets max_geom_pairs or max_contact_points, which make MJX's "
            "contact layout depend on the state; remove those <numeric>s",
        )
    for actuator in range(model.nu):
        if model.actuator_trntype[actuator] != mujoco.mjtTrn.mjTRN_JOINT:
            return codes.MODEL_REJECTED.at(
                None, f"actuator `{model.actuator(actuator).name}` does not drive a joint; skill envs "
                "set joint position targets, so every actuator must have a joint transmission",
            )
    return None


def robot_mjcf(robot: ir.Robot, spec_dir: Path | None) -> Path:
    """The robot's MJCF on this machine: a built-in binding is resolved afresh (the IR's absolute
    path may come from another machine); a project MJCF is the IR's path, relative to `spec_dir`
    when it is not absolute."""
    binding = get_binding(robot.binding)
    if binding is not None:
        return resolve_mjcf(binding, spec_dir)
    path = Path(robot.mjcf_path)
    if not path.is_absolute():
        path = (spec_dir or Path.cwd()) / path
    if not path.is_file():
        raise RobotResolutionError(f"robot MJCF file {path} does not exist")
    return path


def _robot_collision_geoms(spec: mujoco.MjSpec) -> tuple[GeomRef, ...]:
    """The robot's geoms that can collide (the rule of `genhrl_dsl.robots.tables`); unnamed ones
    are named `<body>_geom<k>` as the robot tables call them, so that pairs can refer to them."""
    paired = {name for pair in spec.pairs for name in (pair.geomname1, pair.geomname2)}
    found: list[GeomRef] = []
    counts: dict[str, int] = {}
    for geom in spec.geoms:
        body = geom.parent.name
        if body == spec.worldbody.name or not (geom.contype or geom.conaffinity or geom.name in paired):
            continue
        if not geom.name:
            geom.name = f"{body}_geom{counts.get(body, 0)}"
        counts[body] = counts.get(body, 0) + 1
        found.append(GeomRef(geom.name, body, int(geom.type)))
    return tuple(found)


def _floor(spec: mujoco.MjSpec, robot: ir.Robot) -> GeomRef:
    """The binding's floor geom, the first plane under `<worldbody>` of a project MJCF, or else a
    new plane that collides by contype/conaffinity like MJCF's default geom, so a robot relying on
    those bits stands on it (the objects are paired with it explicitly, as with any floor)."""
    import mujoco

    binding = get_binding(robot.binding)
    wanted = binding.floor_geom if binding is not None else None
    for geom in spec.worldbody.geoms:
        is_plane = geom.type == mujoco.mjtGeom.mjGEOM_PLANE
        if geom.name and (geom.name == wanted or (binding is None and is_plane)):
            return GeomRef(geom.name, spec.worldbody.name, int(geom.type))
    spec.worldbody.add_geom(name=FLOOR_NAME, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], contype=1, conaffinity=1)
    return GeomRef(FLOOR_NAME, spec.worldbody.name, int(mujoco.mjtGeom.mjGEOM_PLANE))


def _name_clashes(spec: mujoco.MjSpec, objects: tuple[ir.SceneObject, ...]) -> list[Diagnostic]:
    bodies = {body.name for body in spec.bodies}
    geoms = {geom.name for geom in spec.geoms if geom.name}
    joints = {joint.name for joint in spec.joints if joint.name}
    found = []
    for obj in objects:
        wanted = (("body", obj.name, bodies), ("geom", obj.name, geoms), ("joint", f"{obj.name}_free", joints))
        taken = [f"{kind} `{name}`" for kind, name, names in wanted if name in names]
        if taken:
            found.append(codes.NAME_CLASH.at(
                obj.span, f"object `{obj.name}` would clash with the robot model's {' and '.join(taken)}",
                help=f"rename the object, e.g. `{obj.name}_object`",
            ))
    return found


def _add_object(spec: mujoco.MjSpec, obj: ir.SceneObject, colour: tuple[float, float, float]) -> None:
    import mujoco

    body = spec.worldbody.add_body(name=obj.name, pos=list(obj.pos), quat=list(obj.quat))
    geom = body.add_geom(
        name=obj.name,
        type=mujoco.mjtGeom(SHAPE_TYPES[obj.shape]),
        size=list(geom_size(obj)),
        rgba=[*colour, MARKER_ALPHA if obj.marker else 1.0 if obj.movable else 0.85],
        contype=0,
        conaffinity=0,
        condim=CONDIM,
        friction=[obj.friction, TORSIONAL_FRICTION, ROLLING_FRICTION],
    )
    if obj.movable:
        body.add_freejoint(name=f"{obj.name}_free")
        if obj.mass is not None:
            geom.mass = obj.mass


def geom_size(obj: ir.SceneObject) -> tuple[float, float, float]:
    """MuJoCo's `size` of an object's geom: half sides, [r], or [r, half length]."""
    if obj.shape == "box":
        return (obj.size[0] / 2, obj.size[1] / 2, obj.size[2] / 2)
    radius = obj.radius or 0.0
    if obj.shape == "sphere":
        return (radius, 0.0, 0.0)
    return (radius, (obj.length or 0.0) / 2, 0.0)


def _append_object_poses(spec: mujoco.MjSpec, objects: tuple[ir.SceneObject, ...]) -> None:
    """Give every keyframe the free objects' declared poses (and zero velocities when it lists
    velocities): free joints come after the robot's in qpos because the objects' bodies are
    added after the robot's."""
    free = [obj for obj in objects if obj.movable]
    poses = [value for obj in free for value in (*obj.pos, *obj.quat)]
    for key in spec.keys:
        if len(key.qpos):
            key.qpos = [*key.qpos, *poses]
        if len(key.qvel):
            key.qvel = [*key.qvel, *([0.0] * 6 * len(free))]


def _over_budget(contacts: tuple[ContactPair, ...], objects: tuple[ir.SceneObject, ...]) -> Diagnostic | None:
    """A GH802 at the first object whose pairs push the scene past `MAX_CONTACT_SLOTS`; a pair
    counts for the last object (in scene order) that it involves."""
    total = sum(pair.contacts for pair in contacts)
    if total <= MAX_CONTACT_SLOTS:
        return None
    order = {obj.name: index for index, obj in enumerate(objects)}
    per_object = [0] * len(objects)
    running = 0
    for pair in contacts:
        involved = [order[body] for body in pair.bodies if body in order]
        if involved:
            per_object[max(involved)] += pair.contacts
        else:
            running += pair.contacts
    culprit = objects[-1]
    for obj, slots in zip(objects, per_object):
        running += slots
        if running > MAX_CONTACT_SLOTS:
            culprit = obj
            break
    return codes.CONTACT_BUDGET.at(
        culprit.span,
        f"the scene needs {total} contact slots, more than the {MAX_CONTACT_SLOTS} an MJX step can afford; "
        f"the pairs of `{culprit.name}` cross the budget",
        help="use fewer objects, or merge static ones into one larger object",
    )


def _rejection(error: ValueError, objects: tuple[ir.SceneObject, ...]) -> Diagnostic:
    """MuJoCo's compile error at the object it names, else at the scene."""
    message = _one_line(error)
    named = [obj for obj in objects if re.search(rf"\b{re.escape(obj.name)}\b", message)]
    return codes.MODEL_REJECTED.at(named[0].span if named else None, f"MuJoCo rejects the scene: {message}")


def _one_line(error: Exception) -> str:
    return " ".join(str(error).split())


def _failed(*diagnostics: Diagnostic) -> SceneBuild:
    return SceneBuild(scene=None, diagnostics=tuple(diagnostics))
