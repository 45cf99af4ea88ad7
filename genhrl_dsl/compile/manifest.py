"""The build manifest: what each skill's policy and critic observe, where, in which unit and frame,
and the reward terms, predicates and action of each skill, as typed data (`manifest.json`).

The env assembles observations in exactly this order, and a trainer, a viewer or a person reads
the layout from here instead of from env code. Frames:
- `root`: the robot's root body frame (pelvis for the G1);
- `heading`: the root body's yaw-only frame (origin at the root body, z up, x along the root's
  forward axis projected on the ground), so an object 1 m ahead is always [1, 0, ...];
- `world`, `object` (the object's own axes, for its size), `joint` (joint coordinates).

`state` is proprioception (actuated joint positions relative to the default pose, joint
velocities, gravity and angular velocity in the root frame, root height, the previous action)
plus, for each object the skill observes, its position and linear velocity in the heading
frame and its full size. `privileged_state` (the critic's) is `state` followed by the root's
linear velocity, the observed objects' angular velocities and one contact flag per foot.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict

from genhrl_dsl.check import ir
from genhrl_dsl.compile.lookup import SceneTables

MANIFEST_VERSION = 1

_FROZEN = ConfigDict(frozen=True, extra="forbid")

Frame = Literal["root", "heading", "world", "object", "joint"]


class ObservationEntry(BaseModel):
    model_config = _FROZEN
    name: str
    offset: int
    size: int
    unit: str
    frame: Frame


class ObservationLayout(BaseModel):
    model_config = _FROZEN
    size: int
    entries: tuple[ObservationEntry, ...]

    def entry(self, name: str) -> ObservationEntry:
        for entry in self.entries:
            if entry.name == name:
                return entry
        raise KeyError(name)


class TermEntry(BaseModel):
    """A reward term: contributes `sign * weight * clip(value / scale) * ctrl_dt` when not gated off."""

    model_config = _FROZEN
    name: str
    kind: Literal["main", "shape", "penalty"]
    weight: float
    sign: Literal[1, -1]
    scale: float
    clip: tuple[float, float] | None
    gated: bool
    """True when the term has a `when` condition."""
    derived_from_success: bool


class PredicateEntry(BaseModel):
    model_config = _FROZEN
    name: str
    dwell: float
    dwell_steps: int


class ActionSpace(BaseModel):
    model_config = _FROZEN
    kind: Literal["joint_targets", "child_index"]
    """Primitive skills output joint position targets; higher skills choose a child."""
    size: int
    """nu entries in [-1, 1], or the number of children."""
    scale: float | None
    """Target = default pose + scale * action (joint targets only)."""
    children: tuple[str, ...]


class SkillManifest(BaseModel):
    model_config = _FROZEN
    name: str
    level: int
    observe: tuple[str, ...]
    state: ObservationLayout
    privileged_state: ObservationLayout
    action: ActionSpace
    terms: tuple[TermEntry, ...]
    success: PredicateEntry | None
    failures: tuple[PredicateEntry, ...]
    timeout: float
    timeout_steps: int


class Manifest(BaseModel):
    model_config = _FROZEN
    manifest_version: int = MANIFEST_VERSION
    robot: str
    """The robot binding's id."""
    nu: int
    action_scale: float
    ctrl_dt: float
    physics_dt: float
    substeps: int
    keyframe: str | None
    feet: tuple[str, ...]
    """The bodies whose contact flags end `privileged_state`, in that order."""
    ncon: int
    """Length of MJX's (static) contact array for this scene."""
    skills: tuple[SkillManifest, ...]

    def skill(self, name: str) -> SkillManifest:
        for skill in self.skills:
            if skill.name == name:
                return skill
        raise KeyError(name)


def make_manifest(program: ir.Program, tables: SceneTables) -> Manifest:
    robot = program.robot
    return Manifest(
        robot=robot.binding,
        nu=robot.nu,
        action_scale=robot.action_scale,
        ctrl_dt=robot.ctrl_dt,
        physics_dt=robot.physics_dt,
        substeps=robot.substeps,
        keyframe=robot.keyframe,
        feet=tables.feet,
        ncon=tables.ncon,
        skills=tuple(_skill_manifest(program, skill, tables) for skill in program.skills),
    )


def observation_layouts(program: ir.Program, skill: ir.Skill, tables: SceneTables) -> tuple[ObservationLayout, ObservationLayout]:
    """The `state` and `privileged_state` layouts of `skill` (see the module docstring)."""
    nu = program.robot.nu
    position, velocity = _joint_units(tables)
    state: list[tuple[str, int, str, Frame]] = [
        ("joint_pos", nu, position, "joint"),
        ("joint_vel", nu, velocity, "joint"),
        ("gravity", 3, "1", "root"),
        ("root_angvel", 3, "rad/s", "root"),
        ("root_height", 1, "m", "world"),
        ("last_action", nu, "1", "joint"),
    ]
    for name in skill.observe:
        state += [(f"{name}.pos", 3, "m", "heading"), (f"{name}.vel", 3, "m/s", "heading"), (f"{name}.size", 3, "m", "object")]
    privileged = [*state, ("root_linvel", 3, "m/s", "root")]
    privileged += [(f"{name}.angvel", 3, "rad/s", "heading") for name in skill.observe]
    privileged += [(f"{foot}.contact", 1, "1", "world") for foot in tables.feet]
    return _layout(state), _layout(privileged)


def _skill_manifest(program: ir.Program, skill: ir.Skill, tables: SceneTables) -> SkillManifest:
    state, privileged = observation_layouts(program, skill, tables)
    action = (
        ActionSpace(kind="joint_targets", size=program.robot.nu, scale=program.robot.action_scale, children=())
        if skill.is_primitive
        else ActionSpace(kind="child_index", size=len(skill.children), scale=None, children=skill.children)
    )
    return SkillManifest(
        name=skill.name,
        level=skill.level,
        observe=skill.observe,
        state=state,
        privileged_state=privileged,
        action=action,
        terms=tuple(
            TermEntry(
                name=term.name, kind=term.kind, weight=term.weight, sign=term.sign, scale=term.scale,
                clip=term.clip, gated=term.when is not None, derived_from_success=term.derived_from_success,
            )
            for term in skill.terms
        ),
        success=_predicate(skill.success) if skill.success is not None else None,
        failures=tuple(_predicate(failure) for failure in skill.failures),
        timeout=skill.timeout,
        timeout_steps=skill.timeout_steps,
    )


def _layout(entries: list[tuple[str, int, str, Frame]]) -> ObservationLayout:
    built = []
    offset = 0
    for name, size, unit, frame in entries:
        built.append(ObservationEntry(name=name, offset=offset, size=size, unit=unit, frame=frame))
        offset += size
    return ObservationLayout(size=offset, entries=tuple(built))


def _joint_units(tables: SceneTables) -> tuple[str, str]:
    """Units of the actuated joints' positions and velocities: rad for hinges, m for slides."""
    kinds = {tables.joints[name].kind for name in tables.actuator_joints}
    if kinds <= {"hinge"}:
        return "rad", "rad/s"
    if kinds <= {"slide"}:
        return "m", "m/s"
    return "rad or m", "rad/s or m/s"


def _predicate(predicate: ir.Predicate) -> PredicateEntry:
    return PredicateEntry(name=predicate.name, dwell=predicate.dwell, dwell_steps=predicate.dwell_steps)
