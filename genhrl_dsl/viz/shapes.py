"""MuJoCo geoms as meshcat geometry and materials, each in the geom's own frame.

A node that carries one of these shapes gets the geom's pose as its transform, so the shape
must sit in the geom frame exactly as MuJoCo places it: boxes, spheres and ellipsoids map to
meshcat's primitives; capsules and cylinders (MuJoCo's lie along z, three.js's cylinder along
y) become trimesh meshes along z; a mesh geom uses the compiled model's own vertices, which
MuJoCo has already scaled and re-centred on the geom frame; a plane becomes a square quad,
`half_size` wide when the MJCF leaves it infinite (size 0).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from genhrl_dsl.viz.meshcat_import import import_meshcat

if TYPE_CHECKING:
    import mujoco
    from meshcat.geometry import Geometry, MeshPhongMaterial

ROUND_SEGMENTS = 24
"""Segments around a capsule or cylinder: smooth at viewer distances, small in the page."""

SHAPE_NAMES = {
    0: "plane", 1: "hfield", 2: "sphere", 3: "capsule", 4: "ellipsoid", 5: "cylinder", 6: "box", 7: "mesh", 8: "sdf",
}
"""MuJoCo's `mjtGeom` values, for messages about geoms the viewer cannot draw."""


def geom_shape(model: mujoco.MjModel, geom: int, plane_half_size: float) -> Geometry | None:
    """The meshcat geometry of `geom` in its own frame; None for a height field or an SDF."""
    import trimesh

    geometry = import_meshcat().geometry
    kind = SHAPE_NAMES.get(int(model.geom_type[geom]))
    size = model.geom_size[geom]
    if kind == "box":
        return geometry.Box([2 * size[0], 2 * size[1], 2 * size[2]])
    if kind == "sphere":
        return geometry.Sphere(float(size[0]))
    if kind == "ellipsoid":
        return geometry.Ellipsoid([float(size[0]), float(size[1]), float(size[2])])
    if kind == "capsule":
        mesh = trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[ROUND_SEGMENTS, ROUND_SEGMENTS])
        return geometry.TriangularMeshGeometry(mesh.vertices, mesh.faces)
    if kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=ROUND_SEGMENTS)
        return geometry.TriangularMeshGeometry(mesh.vertices, mesh.faces)
    if kind == "mesh":
        mesh = int(model.geom_dataid[geom])
        first_vertex, first_face = model.mesh_vertadr[mesh], model.mesh_faceadr[mesh]
        vertices = model.mesh_vert[first_vertex : first_vertex + model.mesh_vertnum[mesh]]
        faces = model.mesh_face[first_face : first_face + model.mesh_facenum[mesh]]
        return geometry.TriangularMeshGeometry(vertices, faces)
    if kind == "plane":
        half_x = size[0] if size[0] > 0 else plane_half_size
        half_y = size[1] if size[1] > 0 else plane_half_size
        corners = np.array([[-half_x, -half_y, 0], [half_x, -half_y, 0], [half_x, half_y, 0], [-half_x, half_y, 0]])
        return geometry.TriangularMeshGeometry(corners, np.array([[0, 1, 2], [0, 2, 3]]))
    return None


def geom_material(model: mujoco.MjModel, geom: int) -> MeshPhongMaterial:
    """A Phong material of the geom's colour: its material's rgba when it has one (the G1's
    meshes: silver and black), else its own rgba; alpha below 1 makes it translucent."""
    material = int(model.geom_matid[geom])
    rgba = model.mat_rgba[material] if material >= 0 else model.geom_rgba[geom]
    return import_meshcat().geometry.MeshPhongMaterial(color=hex_colour(rgba[:3]), opacity=float(rgba[3]))


def colour_material(rgb: tuple[float, float, float]) -> MeshPhongMaterial:
    return import_meshcat().geometry.MeshPhongMaterial(color=hex_colour(rgb))


def hex_colour(rgb) -> int:
    """0xRRGGBB of an rgb triple in [0, 1], as three.js takes colours."""
    red, green, blue = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgb)
    return (red << 16) | (green << 8) | blue
