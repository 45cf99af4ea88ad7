"""Rigid-body geometry of scene objects in pure Python (the checker must start fast: no numpy).

Orientation is given by `euler [rx, ry, rz]` as extrinsic rotations about the world x, then y,
then z axis. Faces (`top`, `front`, ...) are the centres of the sides of the object's world
axis-aligned bounding box at its declared pose: `front` faces -x (the robot approaches along +x),
`back` +x, `left` +y, `right` -y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from genhrl_dsl.check import ir

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


def quat_multiply(a: Quat, b: Quat) -> Quat:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def euler_to_quat(euler: Vec3) -> Quat:
    """Extrinsic x-y-z rotations (radians): q = qz * qy * qx."""
    rx, ry, rz = euler
    qx = (math.cos(rx / 2), math.sin(rx / 2), 0.0, 0.0)
    qy = (math.cos(ry / 2), 0.0, math.sin(ry / 2), 0.0)
    qz = (math.cos(rz / 2), 0.0, 0.0, math.sin(rz / 2))
    return quat_multiply(qz, quat_multiply(qy, qx))


def rotation_matrix(q: Quat) -> tuple[Vec3, Vec3, Vec3]:
    w, x, y, z = q
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )


def local_half_extents(obj: ir.SceneObject) -> Vec3:
    if obj.shape == "box":
        return (obj.size[0] / 2, obj.size[1] / 2, obj.size[2] / 2)
    radius = obj.radius or 0.0
    if obj.shape == "sphere":
        return (radius, radius, radius)
    half_length = (obj.length or 0.0) / 2
    if obj.shape == "capsule":
        return (radius, radius, half_length + radius)
    return (radius, radius, half_length)


@dataclass(frozen=True)
class ObjectGeometry:
    object: ir.SceneObject

    @property
    def rotation(self) -> tuple[Vec3, Vec3, Vec3]:
        return rotation_matrix(self.object.quat)

    @property
    def half_extents(self) -> Vec3:
        """Half sides of the world axis-aligned bounding box at the declared pose."""
        local = local_half_extents(self.object)
        rotation = self.rotation
        return tuple(sum(abs(rotation[i][j]) * local[j] for j in range(3)) for i in range(3))  # type: ignore[return-value]

    @property
    def up(self) -> Vec3:
        rotation = self.rotation
        return (rotation[0][2], rotation[1][2], rotation[2][2])

    def bounds(self) -> tuple[Vec3, Vec3]:
        half = self.half_extents
        pos = self.object.pos
        return (
            (pos[0] - half[0], pos[1] - half[1], pos[2] - half[2]),
            (pos[0] + half[0], pos[1] + half[1], pos[2] + half[2]),
        )

    def face_offset(self, face: str) -> Vec3:
        hx, hy, hz = self.half_extents
        return {
            "pos": (0.0, 0.0, 0.0),
            "top": (0.0, 0.0, hz),
            "bottom": (0.0, 0.0, -hz),
            "front": (-hx, 0.0, 0.0),
            "back": (hx, 0.0, 0.0),
            "left": (0.0, hy, 0.0),
            "right": (0.0, -hy, 0.0),
        }[face]
