"""Deterministic sample states of a box, and the start state a skill begins from.

Sampling draws each variable uniformly from its interval with a fixed `random.Random(seed)`, so a
check gives the same verdict on every run. Unit vectors (`up`, `forward`) are drawn as unit
vectors: z uniform in its interval, the azimuth uniform, then x and y clipped to their own
intervals (which only matters when a contraction has narrowed them). Contacts are drawn as 0 or 1
unless the box fixes them.

The start state is the robot at its keyframe with the objects at their declared poses:
- bodies and sites at their keyframe positions from the robot tables (taken at the binding's
  default keyframe); `com` is the mass-weighted mean of the body positions;
- orientations are not in the tables, so every `up` is +z and every `forward` +x (exact for the
  G1's pelvis at its keyframe, approximate for limbs); a free object's `up` is its declared one;
- velocities and actions are 0;
- joint angles are not in the tables either: 0 when the joint's range contains 0, else the
  middle of its range;
- a body touches the floor when its frame is within the binding's `body_radius` of z = 0, and
  an object when its frame lies inside the object's bounding box grown by that radius; the
  robot as a whole touches whatever any of its collision bodies touches.
"""

from __future__ import annotations

import math
import random
from collections import defaultdict

from genhrl_dsl.check.analysis.evaluate import States
from genhrl_dsl.check.analysis.interval import UNIT, Box, Interval
from genhrl_dsl.check.analysis.statebox import StateSpace
from genhrl_dsl.check.analysis.variables import UNIT_VECTORS, Var

SEED = 0


def sample(box: Box, count: int, seed: int = SEED) -> States:
    """`count` states drawn uniformly from `box` (only the variables of the box)."""
    rng = random.Random(seed)
    columns: dict[Var, list[float]] = {}
    groups: dict[tuple[str, str | None], list[Var]] = defaultdict(list)
    for var in sorted(box, key=Var.order):
        if var.quantity in UNIT_VECTORS:
            groups[(var.quantity, var.target)].append(var)
        elif var.quantity == "contact":
            columns[var] = _draw_contact(box[var], count, rng)
        else:
            columns[var] = _draw_uniform(box[var], count, rng)
    for (quantity, target), members in groups.items():
        columns.update(_draw_unit_vectors(quantity, target, members, box, count, rng))
    return States(count, columns)


def _draw_uniform(interval: Interval, count: int, rng: random.Random) -> list[float]:
    lo, hi = interval.lo, interval.hi
    if lo == hi:
        return [lo] * count
    width, draw = hi - lo, rng.random
    return [lo + width * draw() for _ in range(count)]


def _draw_contact(interval: Interval, count: int, rng: random.Random) -> list[float]:
    if interval.lo >= 0.5 or interval.hi < 0.5:
        return [1.0 if interval.lo >= 0.5 else 0.0] * count
    return [float(rng.random() < 0.5) for _ in range(count)]


def _draw_unit_vectors(quantity: str, target: str | None, members: list[Var], box: Box, count: int, rng: random.Random):
    x_axis, y_axis, z_axis = (box.get(Var(quantity, target, i), UNIT) for i in range(3))
    z_range = z_axis.intersect(UNIT) or UNIT
    z_lo, z_width, draw = z_range.lo, z_range.width, rng.random
    sqrt, cos, sin, turn = math.sqrt, math.cos, math.sin, 2 * math.pi
    vectors = []
    for _ in range(count):
        z = z_lo + z_width * draw()
        radius = sqrt(max(0.0, 1.0 - z * z))
        azimuth = turn * draw()
        x = min(max(radius * cos(azimuth), x_axis.lo), x_axis.hi)
        y = min(max(radius * sin(azimuth), y_axis.lo), y_axis.hi)
        vectors.append((x, y, z))
    return {var: [v[var.index] for v in vectors] for var in members}


# ---------------------------------------------------------------- the start state


def start_state(space: StateSpace, variables) -> States:
    """The keyframe start state (the module docstring's rules), for the given variables."""
    return States(1, {var: [start_value(space, var)] for var in variables})


def start_value(space: StateSpace, var: Var) -> float:
    quantity, tables = var.quantity, space.tables
    if quantity == "body_pos":
        return tables.bodies[var.target].keyframe_pos[var.index]
    if quantity == "site_pos":
        return tables.sites[var.target].keyframe_pos[var.index]
    if quantity == "robot_com":
        return _keyframe_com(space)[var.index]
    if quantity == "object_pos":
        return space.objects[var.target].object.pos[var.index]
    if quantity == "object_up":
        return space.objects[var.target].up[var.index]
    if quantity == "body_up":
        return (0.0, 0.0, 1.0)[var.index]
    if quantity == "body_forward":
        return (1.0, 0.0, 0.0)[var.index]
    if quantity == "joint_pos":
        return _rest_angle(space.joint_range(var.target))
    if quantity == "robot_joint_pos":
        return _rest_angle(space.joint_range(space.actuated_joints[var.index]))
    if quantity == "contact":
        return 1.0 if _touches_at_start(space, var.target, var.other) else 0.0
    return 0.0


def _rest_angle(limits: Interval) -> float:
    return 0.0 if limits.contains(0.0) else (limits.lo + limits.hi) / 2


def _keyframe_com(space: StateSpace) -> tuple[float, float, float]:
    bodies = space.tables.bodies.values()
    mass = sum(b.mass for b in bodies) or 1.0
    return tuple(sum(b.mass * b.keyframe_pos[i] for b in bodies) / mass for i in range(3))  # type: ignore[return-value]


def _touches_at_start(space: StateSpace, body: str | None, other: str) -> bool:
    tables = space.tables
    names = [body] if body is not None else [n for n, b in tables.bodies.items() if b.collision_geoms]
    reach = space.binding.body_radius
    for name in names:
        position = tables.bodies[name].keyframe_pos
        if other == "floor":
            if position[2] <= reach:
                return True
            continue
        low, high = space.objects[other].bounds()
        if all(low[i] - reach <= position[i] <= high[i] + reach for i in range(3)):
            return True
    return False
