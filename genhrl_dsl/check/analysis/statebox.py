"""The reachable state box: a bound on every state variable the robot and the scene can reach.

The semantic checks ask "can this ever happen?" over this box, so it must contain every state
the simulator can be in, while staying tight enough that "the pelvis above 2.5 m" is provably
out of reach. It is built from the robot binding, its MJCF tables and the scene:

- arena (x, y): the hull of every scene object's footprint and the robot's start position,
  padded by `ARENA_PADDING` metres on each side;
- robot bodies and sites: x, y in the arena; z from min(0, keyframe z) up to the keyframe z
  of that body + the binding's `jump_height` + the highest top surface of any object (the
  robot may stand on any of them, static or free); `com` like the root body;
- linear velocities within +-`max_body_speed`, angular ones within +-`max_angular_speed`
  (free objects get twice both: a kicked light object outruns the foot); joint velocities
  within +-`max_angular_speed`;
- `up` and `forward` unit vectors: components in [-1, 1];
- joint positions within their MJCF range (unlimited joints: +-pi); actions in [-1, 1];
- free objects: x, y in the arena, z in [0, arena height], where the arena height is the
  highest point any robot body can reach or the highest object top, whichever is higher;
- contacts: unknown (0 or 1).

`fallen_box` is the box restricted to a fallen robot: the root body strictly below the
binding's fall height, and every other body, site and the centre of mass no higher above the
root than the length of the kinematic chain between them (the sum of the keyframe distances
between consecutive bodies), which holds in any pose; the centre of mass no higher than the
mass-weighted mean of those lengths.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

from genhrl_dsl.check import ir
from genhrl_dsl.check.analysis.interval import UNIT, Interval
from genhrl_dsl.check.analysis.variables import Var
from genhrl_dsl.check.geometry import ObjectGeometry
from genhrl_dsl.robots.binding import RobotBinding
from genhrl_dsl.robots.tables import RobotTables

ARENA_PADDING = 3.0
"""Metres the arena extends beyond the objects and the robot's start (room to walk around)."""

OBJECT_SPEED_FACTOR = 2.0
FALL_MARGIN = 1e-6
"""Fallen means strictly below the fall height: `z < fall_height` holds throughout."""
UNLIMITED_JOINT = Interval(-math.pi, math.pi)
CONTACT = Interval(0.0, 1.0)


@dataclass(frozen=True, eq=False)
class StateSpace:
    """The robot and scene a program describes, and the reachable bound of each variable."""

    program: ir.Program
    binding: RobotBinding
    tables: RobotTables
    laws: dict = field(default_factory=dict, repr=False)
    """Physical laws already built for this space (`coupling` fills it), keyed by what they tie."""

    @cached_property
    def objects(self) -> dict[str, ObjectGeometry]:
        return {obj.name: ObjectGeometry(obj) for obj in self.program.scene.objects}

    @cached_property
    def actuated_joints(self) -> tuple[str | None, ...]:
        return tuple(j for j in self.tables.actuator_joints if j is not None)

    @cached_property
    def arena(self) -> tuple[Interval, Interval]:
        start = self.tables.root_keyframe_pos
        xs, ys = [start[0]], [start[1]]
        for geometry in self.objects.values():
            low, high = geometry.bounds()
            xs += [low[0], high[0]]
            ys += [low[1], high[1]]
        return (
            Interval(min(xs) - ARENA_PADDING, max(xs) + ARENA_PADDING),
            Interval(min(ys) - ARENA_PADDING, max(ys) + ARENA_PADDING),
        )

    @cached_property
    def highest_top(self) -> float:
        """The highest top surface of any object at its declared pose (0: the floor)."""
        return max((g.bounds()[1][2] for g in self.objects.values()), default=0.0)

    @cached_property
    def arena_height(self) -> float:
        reach = max((b.keyframe_pos[2] for b in self.tables.bodies.values()), default=0.0)
        return max(reach + self.binding.jump_height + self.highest_top, self.highest_top)

    def robot_height(self, keyframe_z: float) -> Interval:
        return Interval(min(0.0, keyframe_z), keyframe_z + self.binding.jump_height + self.highest_top)

    def keyframe_z(self, var: Var) -> float:
        if var.quantity == "site_pos":
            return self.tables.sites[var.target].keyframe_pos[2]
        if var.quantity == "body_pos":
            return self.tables.bodies[var.target].keyframe_pos[2]
        return self.tables.standing_height

    def joint_range(self, joint: str | None) -> Interval:
        info = self.tables.joints.get(joint) if joint is not None else None
        if info is None or info.range is None:
            return UNLIMITED_JOINT
        return Interval(*info.range)

    def bound(self, var: Var) -> Interval:
        """The reachable interval of one state variable (the module docstring's rules)."""
        quantity = var.quantity
        speed, spin = self.binding.max_body_speed, self.binding.max_angular_speed
        if quantity in ("body_pos", "site_pos", "robot_com"):
            return self.arena[var.index] if var.index < 2 else self.robot_height(self.keyframe_z(var))
        if quantity == "object_pos":
            return self.arena[var.index] if var.index < 2 else Interval(0.0, self.arena_height)
        if quantity in ("body_vel", "site_vel", "robot_com_vel"):
            return Interval(-speed, speed)
        if quantity == "object_vel":
            return Interval(-OBJECT_SPEED_FACTOR * speed, OBJECT_SPEED_FACTOR * speed)
        if quantity == "object_angvel":
            return Interval(-OBJECT_SPEED_FACTOR * spin, OBJECT_SPEED_FACTOR * spin)
        if quantity in ("body_angvel", "joint_vel", "robot_joint_vel"):
            return Interval(-spin, spin)
        if quantity in ("body_up", "body_forward", "object_up", "robot_action"):
            return UNIT
        if quantity == "joint_pos":
            return self.joint_range(var.target)
        if quantity == "robot_joint_pos":
            return self.joint_range(self.actuated_joints[var.index])
        if quantity == "contact":
            return CONTACT
        raise ValueError(f"no bound for state quantity {quantity!r}")

    def box(self, variables) -> dict[Var, Interval]:
        return {var: self.bound(var) for var in variables}

    def root_height(self) -> Var:
        return Var("body_pos", self.program.robot.root_body, 2)

    def chain_length(self, var: Var) -> float:
        """How far a body, site or the centre of mass can be from the root body, in any pose
        (inf for a site fixed to the world rather than to a body of the robot)."""
        if var.quantity == "robot_com":
            bodies = self.tables.bodies
            mass = sum(b.mass for b in bodies.values()) or 1.0
            return sum(b.mass * self._body_chain(name) for name, b in bodies.items()) / mass
        if var.quantity == "site_pos":
            site = self.tables.sites[var.target]
            body = self.tables.bodies.get(site.body)
            if body is None:
                return math.inf
            return self._body_chain(site.body) + math.dist(site.keyframe_pos, body.keyframe_pos)
        return self._body_chain(var.target)

    def _body_chain(self, name: str) -> float:
        """Length of the chain from a body up to the root body (inf: not below the root)."""
        bodies, length = self.tables.bodies, 0.0
        while name != self.tables.root_body:
            parent = bodies[name].parent
            if parent is None:
                return math.inf
            length += math.dist(bodies[name].keyframe_pos, bodies[parent].keyframe_pos)
            name = parent
        return length

    def fallen_box(self, variables) -> dict[Var, Interval]:
        """The box restricted to a fallen robot (the module docstring's rule)."""
        box = self.box(variables)
        root = self.root_height()
        fallen = Interval(self.bound(root).lo, min(self.binding.fall_height - FALL_MARGIN, self.bound(root).hi))
        box[root] = fallen
        for var in list(box):
            if var.index == 2 and var.quantity in ("body_pos", "site_pos", "robot_com") and var != root:
                reach = box[var]
                box[var] = Interval(reach.lo, max(reach.lo, min(reach.hi, fallen.hi + self.chain_length(var))))
        return box


def space_for(program: ir.Program, binding: RobotBinding | None, tables: RobotTables | None) -> StateSpace | None:
    """The state space of a program, or None when the robot could not be resolved."""
    if binding is None or tables is None:
        return None
    return StateSpace(program, binding, tables)
