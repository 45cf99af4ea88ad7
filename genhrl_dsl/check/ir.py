"""The resolved intermediate representation: the contract between the checker and the back end.

Everything is explicit here: SI units, every name resolved to a robot body, site or joint, a scene
object or a skill, defaults filled in, durations also given in control steps, geometry of static
objects folded into constants. `genhrlc compile --emit ir` writes a `Program` as JSON and
`program_json_schema()` describes it. Expression nodes keep the span of the source they came from,
so a compiled term or a NaN can point back at its spec line.
"""

# Annotations are evaluated eagerly (no `from __future__ import annotations`): as strings, pydantic
# would compile each one when the classes are made, a noticeable part of `genhrlc check`'s start-up.
from typing import Annotated, Literal, Union

from pydantic import ConfigDict, Field

from genhrl_dsl.check.types import ValueType
from genhrl_dsl.diagnostics import Span
from genhrl_dsl.diagnostics.model import ValueModel

IR_VERSION = 1


class IRNode(ValueModel):
    # The checker builds nodes with `trusted`, so `genhrlc check` never builds a validator of the
    # IR (`defer_build`: one is built when a program is validated or written as JSON).
    model_config = ConfigDict(frozen=True, extra="forbid", defer_build=True)


class ExprNode(IRNode):
    type: ValueType
    span: Span | None = None


# ---------------------------------------------------------------- expressions

StateQuantity = Literal[
    "body_pos",  # world position of a robot body (m)
    "body_vel",  # world linear velocity of a robot body (m/s)
    "body_angvel",  # world angular velocity of a robot body (rad/s)
    "body_up",  # the body's z axis in world coordinates (unit vector)
    "body_forward",  # the body's x axis in world coordinates (unit vector)
    "site_pos",
    "site_vel",
    "object_pos",  # world position of a free object's centre (m)
    "object_vel",
    "object_angvel",
    "object_up",
    "joint_pos",  # one joint's position (rad or m)
    "joint_vel",
    "robot_action",  # the policy's action, nu entries in [-1, 1]
    "robot_joint_pos",  # actuated joint positions (rad)
    "robot_joint_vel",
    "robot_com",  # centre of mass of the robot (m)
    "robot_com_vel",
]


class Const(ExprNode):
    node: Literal["const"] = "const"
    value: float | tuple[float, ...] | bool
    literal: bool = False
    """True when written as a number in the spec (not folded from scene geometry)."""


class State(ExprNode):
    node: Literal["state"] = "state"
    quantity: StateQuantity
    target: str | None = None
    """Body, site, joint or object name; None for whole-robot quantities."""


class Component(ExprNode):
    node: Literal["component"] = "component"
    operand: "Expr"
    index: int


class MakeVector(ExprNode):
    node: Literal["make_vector"] = "make_vector"
    elements: tuple["Expr", ...]


class Unary(ExprNode):
    node: Literal["unary"] = "unary"
    op: Literal["neg", "not"]
    operand: "Expr"


class Binary(ExprNode):
    node: Literal["binary"] = "binary"
    op: Literal["add", "sub", "mul", "div", "pow", "and", "or"]
    left: "Expr"
    right: "Expr"


class Compare(ExprNode):
    node: Literal["compare"] = "compare"
    op: Literal["lt", "le", "gt", "ge", "eq", "ne"]
    left: "Expr"
    right: "Expr"


BuiltinOp = Literal[
    "abs", "sqrt", "exp", "tanh", "sq", "min", "max", "clip", "norm", "norm_xy", "dist",
    "dist_xy", "sum_sq", "dot", "tilt", "indicator",
]


class Call(ExprNode):
    """A builtin; `indicator` (1.0 while its boolean argument holds, else 0.0) is internal only."""

    node: Literal["call"] = "call"
    op: BuiltinOp
    args: tuple["Expr", ...]


class Contact(ExprNode):
    """True while a robot part (or any robot geom) touches an object (or the floor)."""

    node: Literal["contact"] = "contact"
    robot_body: str | None
    """A body name; None means any collision geom of the robot."""
    other: str
    """An object name, or "floor"."""


Expr = Annotated[
    Union[Const, State, Component, MakeVector, Unary, Binary, Compare, Call, Contact],
    Field(discriminator="node"),
]


# ---------------------------------------------------------------- program


class Robot(IRNode):
    name: str
    binding: str
    mjcf_path: str
    source_sha256: str
    ctrl_dt: float
    physics_dt: float
    substeps: int
    keyframe: str | None
    keyframe_noise: float
    action_scale: float
    nu: int
    root_body: str
    fall_height: float
    aliases: dict[str, tuple[Literal["body", "site", "joint"], str]]


class SceneObject(IRNode):
    name: str
    shape: Literal["box", "sphere", "cylinder", "capsule"]
    size: tuple[float, float, float]
    """Full extents of the shape in its own frame (m): a box's sides, [2r, 2r, L] for cylinders."""
    radius: float | None
    length: float | None
    """Cylinder/capsule length of the straight part (m)."""
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    """Orientation (w, x, y, z) from `euler` (extrinsic x, y, z rotations)."""
    mass: float | None
    friction: float
    movable: bool
    marker: bool = False
    """Fixed in place like a static object, but never collides: it has no contact pairs at all,
    so the robot and other objects pass through it (a goal or waypoint to show, not an obstacle)."""
    span: Span | None = None


class Scene(IRNode):
    name: str
    objects: tuple[SceneObject, ...]


class TrainConfig(IRNode):
    envs: int
    max_steps: int | None
    target_successes: int | None
    seed: int


class Term(IRNode):
    """Contributes `sign * weight * clip(value / scale, clip) * ctrl_dt`, gated by `when`."""

    name: str
    kind: Literal["main", "shape", "penalty"]
    sign: Literal[1, -1]
    weight: float
    scale: float
    clip: tuple[float, float] | None
    when: Expr | None
    value: Expr
    derived_from_success: bool = False
    span: Span | None = None


class Predicate(IRNode):
    """True once `expr` has held for `dwell_steps` consecutive control steps (0: at once)."""

    name: str
    expr: Expr
    dwell: float
    dwell_steps: int
    span: Span | None = None


class Initiation(IRNode):
    kind: Literal["default", "after"]
    after: str | None = None


class Skill(IRNode):
    name: str
    level: int
    parent: str | None
    children: tuple[str, ...]
    init: Initiation
    observe: tuple[str, ...]
    """Scene objects whose features the policy observes."""
    terms: tuple[Term, ...]
    success: Predicate | None
    failures: tuple[Predicate, ...]
    timeout: float
    timeout_steps: int
    train: TrainConfig
    span: Span | None = None
    reward_range: tuple[float, float] | None = None
    """Bounds of the reward per second over the reachable states (the sum of the terms' bounds by
    the checker's interval analysis); None when a term is unbounded or the analysis did not run.
    The trainer values a success and a failure with it (`genhrl_dsl.train.ppo`)."""

    @property
    def is_primitive(self) -> bool:
        return not self.children


class Program(IRNode):
    ir_version: int = IR_VERSION
    language_version: str
    sources: tuple[str, ...]
    robot: Robot
    scene: Scene
    skills: tuple[Skill, ...]
    roots: tuple[str, ...]
    """Skills without a parent, in source order (the task-level policy chooses among them)."""
    training_order: tuple[str, ...]
    """Depth first: all children of a skill, then the skill, then its next sibling."""
    train: TrainConfig

    def skill(self, name: str) -> Skill:
        for skill in self.skills:
            if skill.name == name:
                return skill
        raise KeyError(name)

    def object(self, name: str) -> SceneObject:
        for obj in self.scene.objects:
            if obj.name == name:
                return obj
        raise KeyError(name)


def program_json_schema() -> dict:
    schema = Program.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "genhrl IR program"
    return schema
