"""The viewer's scene: every geom of a compiled model as a meshcat node, posed at the default
keyframe (`mujoco.mj_forward` of the compiled model at `tables.keyframe_qpos`).

The tree, under meshcat's root `/meshcat`, is laid out so that a person can toggle each part:

    robot/<body>            a frame at the body's world pose (what a replay moves)
    robot/<body>/<geom>     one geom of the body, at its pose in the body's frame
    objects/<name>          each scene object's geom at its world pose (a replay moves free ones)
    world/<geom>            the world body's other geoms: the floor

The robot is drawn with the visual geoms of its own MJCF (for the G1 the STL meshes of
`scene_mjx.xml`) when that file loads with its mesh files: the compiled model has dropped them
(`discard_visual`), so they are read from the unstripped MJCF and hung on the compiled model's
body frames, which are the same bodies by name. When the mesh files are missing (a checkout
without the Menagerie assets) or the MJCF has no visual geom (the point mass), the compiled
model's collision geoms are drawn instead and `ViewerScene.robot_note` says why. Unnamed geoms
are called `<body>_visual<k>` or `<body>_geom<k>`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from genhrl_dsl.viz.meshcat_import import import_meshcat
from genhrl_dsl.viz.shapes import SHAPE_NAMES, geom_material, geom_shape

if TYPE_CHECKING:
    import mujoco
    from meshcat.geometry import Geometry, MeshPhongMaterial

    from genhrl_dsl.compile import CompiledScene

ROBOT, OBJECTS, WORLD = "robot", "objects", "world"
MESHCAT_ROOT = "meshcat"
"""meshcat's own root node; the viewer's paths are relative to it."""

FLOOR_MARGIN = 3.0
"""How far (m) an infinite floor reaches past the scene's other geoms."""

VIEW_DIRECTION = (-0.25, -1.0, 0.5)
"""From the scene's centre towards the camera: from behind the start, on the robot's right, above."""
VIEW_DISTANCE = 0.75
"""Camera distance from the scene's centre, in multiples of the scene's largest extent."""
MIN_VIEW_EXTENT = 2.0
"""The smallest extent (m) the camera frames, so a lone robot is not seen from 10 cm."""

Pose = tuple[np.ndarray, np.ndarray]
"""A world position and a unit quaternion (w, x, y, z), as MuJoCo writes them."""


@dataclass(frozen=True)
class SceneNode:
    path: str
    """Relative to `/meshcat`, e.g. `robot/pelvis/pelvis_collision`."""
    transform: np.ndarray
    """4 x 4, in the parent node's frame (the world for top-level groups)."""
    shape: Geometry | None = None
    """None for a frame that only carries children (a robot body)."""
    material: MeshPhongMaterial | None = None


@dataclass(frozen=True)
class ViewerScene:
    nodes: tuple[SceneNode, ...]
    body_nodes: dict[str, int]
    """Robot body frame path -> body id in the compiled model; posed by `xpos`, `xquat`."""
    free_objects: dict[str, int]
    """Free object path -> its geom id in the compiled model; posed by `geom_xpos`, `geom_xmat`."""
    root_body: int
    robot_geoms: Literal["visual", "collision"]
    robot_note: str
    """Why the robot is drawn with collision geoms; empty when its visual geoms are drawn."""
    bounds: tuple[np.ndarray, np.ndarray]
    """World AABB (low, high corners) of every geom but planes, at the keyframe."""
    skipped: tuple[str, ...] = field(default=())
    """Geoms the viewer cannot draw (height fields, SDFs), as `name (kind)`."""


def build_viewer_scene(compiled: CompiledScene, robot_mjcf: Path | None) -> ViewerScene:
    """The scene of `compiled` at its default keyframe; the robot's visual geoms come from
    `robot_mjcf` (None: draw its collision geoms)."""
    import mujoco

    model = compiled.model
    data = mujoco.MjData(model)
    data.qpos[:] = compiled.tables.keyframe_qpos
    mujoco.mj_forward(model, data)
    bounds = _bounds(model, data)
    visuals, visual_geoms, note = _robot_visuals(robot_mjcf, frozenset(compiled.tables.bodies))
    skipped: list[str] = []
    if visuals is not None:
        robot, body_nodes = _robot_nodes(visuals, visual_geoms, "visual", compiled, data, skipped)
    else:
        robot, body_nodes = _robot_nodes(model, compiled.tables.robot_geoms, "geom", compiled, data, skipped)
    object_paths = {f"{OBJECTS}/{_segment(name)}": slots for name, slots in compiled.tables.objects.items()}
    objects = [
        node
        for path, slots in object_paths.items()
        for node in _shape_node(model, slots.geom, path, _world(data, slots.geom), 0.0, skipped)
    ]
    return ViewerScene(
        nodes=(*robot, *objects, *_world_nodes(compiled, data, bounds, skipped)),
        body_nodes=body_nodes,
        free_objects={path: slots.geom for path, slots in object_paths.items() if slots.movable},
        root_body=compiled.tables.bodies[compiled.tables.root_body],
        robot_geoms="visual" if visuals is not None else "collision",
        robot_note=note,
        bounds=bounds,
        skipped=tuple(skipped),
    )


def _robot_nodes(
    source: mujoco.MjModel,
    geoms_by_body: dict[str, tuple[int, ...]],
    kind: str,
    compiled: CompiledScene,
    data: mujoco.MjData,
    skipped: list[str],
) -> tuple[list[SceneNode], dict[str, int]]:
    """A frame per robot body at the compiled model's body pose, holding the body's geoms of
    `source` (the compiled model, or the robot's unstripped MJCF) at their local poses."""
    import mujoco

    nodes: list[SceneNode] = []
    body_nodes: dict[str, int] = {}
    for body_name, geoms in geoms_by_body.items():
        body = compiled.tables.bodies[body_name]
        body_path = f"{ROBOT}/{_segment(body_name)}"
        body_nodes[body_path] = body
        nodes.append(SceneNode(body_path, pose_matrix(data.xpos[body], data.xquat[body])))
        for index, geom in enumerate(geoms):
            label = mujoco.mj_id2name(source, mujoco.mjtObj.mjOBJ_GEOM, geom) or f"{body_name}_{kind}{index}"
            local = pose_matrix(source.geom_pos[geom], source.geom_quat[geom])
            nodes.extend(_shape_node(source, geom, f"{body_path}/{_segment(label)}", local, 0.0, skipped))
    return nodes, body_nodes


def _world_nodes(
    compiled: CompiledScene, data: mujoco.MjData, bounds: tuple[np.ndarray, np.ndarray], skipped: list[str],
) -> list[SceneNode]:
    """The world body's geoms but the objects' (the floor); an infinite plane reaches
    `FLOOR_MARGIN` past every other geom."""
    import mujoco

    model = compiled.model
    objects = {slots.geom for slots in compiled.tables.objects.values()}
    nodes: list[SceneNode] = []
    for geom in range(model.ngeom):
        if model.geom_bodyid[geom] != 0 or geom in objects:
            continue
        label = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or f"world_geom{geom}"
        reach = float(np.max(np.abs(np.stack(bounds)[:, :2] - data.geom_xpos[geom][:2]))) + FLOOR_MARGIN
        nodes.extend(_shape_node(model, geom, f"{WORLD}/{_segment(label)}", _world(data, geom), reach, skipped))
    return nodes


def node_poses(scene: ViewerScene, data: mujoco.MjData) -> dict[str, Pose]:
    """World poses of the nodes that move with qpos (robot body frames, free objects), read
    from `data` after `mj_kinematics` or `mj_forward`."""
    import mujoco

    poses: dict[str, Pose] = {
        path: (data.xpos[body].copy(), data.xquat[body].copy()) for path, body in scene.body_nodes.items()
    }
    for path, geom in scene.free_objects.items():
        quaternion = np.empty(4)
        mujoco.mju_mat2Quat(quaternion, data.geom_xmat[geom])
        poses[path] = (data.geom_xpos[geom].copy(), quaternion)
    return poses


def scene_commands(scene: ViewerScene) -> list:
    """The meshcat commands that draw `scene`: meshcat's grid hidden (it would flicker through
    the floor) and the view first, so that a live viewer, which replays its scene tree in the
    order nodes were made, gets them before the meshes; then each node's object and transform.

    meshcat's camera orbits three.js's origin and cannot be retargeted (0.3.2 has no camera
    target command), so the view moves the world instead: `/meshcat` and meshcat's `/Axes` are
    shifted by minus the scene's centre and the camera looks at that centre from
    `VIEW_DIRECTION`. Every node below `/meshcat` keeps MuJoCo's world coordinates.
    """
    meshcat = import_meshcat()
    commands: list = []
    low, high = scene.bounds
    extent = max(float(np.max(high - low)), MIN_VIEW_EXTENT)
    offset = np.asarray(VIEW_DIRECTION) / np.linalg.norm(VIEW_DIRECTION) * VIEW_DISTANCE * extent
    shift = _matrix(-(low + high) / 2, np.eye(3))
    root = meshcat.path.Path()
    commands.append(meshcat.commands.SetProperty("visible", False, root.append("Grid")))
    # The camera hangs under a frame rotated +90 deg about x (three.js is y-up), where the world
    # offset (a, b, c) reads (a, c, -b).
    camera = [float(offset[0]), float(offset[2]), float(-offset[1])]
    commands.append(meshcat.commands.SetProperty("position", camera, root.append("Cameras/default/rotated/<object>")))
    commands.append(meshcat.commands.SetTransform(shift, root.append("Axes")))
    commands.append(meshcat.commands.SetTransform(shift, root.append(MESHCAT_ROOT)))
    for node in scene.nodes:
        path = meshcat_path(node.path)
        if node.shape is not None:
            commands.append(meshcat.commands.SetObject(node.shape, node.material, path))
        commands.append(meshcat.commands.SetTransform(node.transform, path))
    return commands


def meshcat_path(relative: str):
    """The meshcat `Path` of a viewer path such as `objects/low_wall`."""
    return import_meshcat().path.Path((MESHCAT_ROOT, *relative.split("/")))


def pose_matrix(position, quaternion) -> np.ndarray:
    """The 4 x 4 transform of a position and a (w, x, y, z) quaternion."""
    import mujoco

    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(quaternion, dtype=float))
    return _matrix(position, rotation.reshape(3, 3))


def _world(data: mujoco.MjData, geom: int) -> np.ndarray:
    """A geom's world transform."""
    return _matrix(data.geom_xpos[geom], data.geom_xmat[geom].reshape(3, 3))


def _matrix(position, rotation: np.ndarray) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = position
    return transform


def _shape_node(
    model: mujoco.MjModel, geom: int, path: str, transform: np.ndarray, plane_half_size: float, skipped: list[str],
) -> list[SceneNode]:
    shape = geom_shape(model, geom, plane_half_size)
    if shape is None:
        skipped.append(f"{path} ({SHAPE_NAMES.get(int(model.geom_type[geom]), 'unknown')})")
        return []
    return [SceneNode(path, transform, shape, geom_material(model, geom))]


def _robot_visuals(
    robot_mjcf: Path | None, robot_bodies: frozenset[str],
) -> tuple[mujoco.MjModel | None, dict[str, tuple[int, ...]], str]:
    """The robot's unstripped model and its visual geoms by body name, or None, {} and why the
    collision geoms are drawn instead."""
    import mujoco

    if robot_mjcf is None:
        return None, {}, "no robot MJCF was given; showing the robot's collision geoms"
    try:
        model = mujoco.MjModel.from_xml_path(str(robot_mjcf))
    except ValueError as error:
        reason = " ".join(str(error).split())
        return None, {}, f"the robot's meshes did not load ({reason}); showing its collision geoms"
    geoms = _visual_geoms(model, robot_bodies)
    if not geoms:
        return None, {}, f"{robot_mjcf.name} has no visual geoms; showing the robot's collision geoms"
    return model, geoms, ""


def _visual_geoms(model: mujoco.MjModel, robot_bodies: frozenset[str]) -> dict[str, tuple[int, ...]]:
    """The robot geoms that cannot collide, in MJCF order: what `discard_visual` strips (the
    converse of the collision rule of `genhrl_dsl.robots.tables`)."""
    paired = {int(g) for g in (*model.pair_geom1, *model.pair_geom2)}
    found: dict[str, list[int]] = {}
    for geom in range(model.ngeom):
        body = model.body(int(model.geom_bodyid[geom])).name
        collides = model.geom_contype[geom] or model.geom_conaffinity[geom] or geom in paired
        if body in robot_bodies and not collides:
            found.setdefault(body, []).append(geom)
    return {body: tuple(geoms) for body, geoms in found.items()}


def _bounds(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    import mujoco

    solid = [g for g in range(model.ngeom) if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE]
    if not solid:
        return np.zeros(3), np.zeros(3)
    radius = model.geom_rbound[solid][:, None]
    centres = data.geom_xpos[solid]
    return (centres - radius).min(axis=0), (centres + radius).max(axis=0)


def _segment(name: str) -> str:
    """A name as one meshcat path segment (meshcat splits paths at `/`)."""
    return name.replace("/", "_")
