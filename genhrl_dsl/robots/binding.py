"""Robot bindings: what a spec's `robot` declaration means, as plain data.

A binding says which MJCF to load and the handful of numbers about the robot that its XML does
not state but every later stage needs: how actions map to position targets, when the robot has
fallen, how fast and how high any body can possibly move (bounds for the checker's interval
analysis) and friendly names for the bodies and sites specs talk about. The G1's numbers follow
MuJoCo Playground where it has one (action scale, keyframe) and the model's keyframe otherwise.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import ConfigDict, Field

from genhrl_dsl.diagnostics.model import ValueModel
from genhrl_dsl.robots.resolve import (
    RobotResolutionError,
    first_root_body,
    read_mjcf,
    resolve_project_mjcf,
)

MemberKind = Literal["body", "site", "joint"]
"""The kinds of robot member a spec may name."""


class RobotBinding(ValueModel):
    """One robot: where its MJCF comes from, plus the facts about it that the XML leaves out.

    Exactly one source applies: `menagerie_name` (a MuJoCo Menagerie model; `xml_file` is the
    file inside the model folder), `bundled_asset` (a file under `genhrl_dsl/robots/assets`), or
    neither, for a project MJCF whose `xml_file` is relative to the spec that names it. This
    module builds its bindings with `trusted` (their values are typed here, and a check must not
    pay for building a validator); a binding made elsewhere is validated.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", defer_build=True)

    id: str
    spec_name: str = "robot"
    """What specs call the robot (`robot g1 : unitree_g1`); `genhrlc generate` writes it."""
    menagerie_name: str | None = None
    xml_file: str
    bundled_asset: str | None = None
    root_body: str
    default_keyframe: str | None = None
    """Keyframe for the default pose and initial state; None: the model's first one, else qpos0."""
    action_scale: float = Field(gt=0)
    """Position target = keyframe pose + action_scale * action (rad for hinges, m for slides)."""
    fall_height: float
    """Root body height (m) below which the robot has fallen; <= 0 disables fall checks."""
    jump_height: float = Field(ge=0)
    """How far (m) above its keyframe height any body can get by jumping."""
    max_body_speed: float = Field(gt=0)
    """Bound (m/s) on any body's linear speed, for interval analysis."""
    max_angular_speed: float = Field(ge=0)
    """Bound (rad/s) on any body's angular speed, for interval analysis; 0 if it cannot turn."""
    body_radius: float = Field(gt=0)
    """Rough radius (m) of the robot's bodies, for clearance checks."""
    floor_geom: str | None = None
    """The MJCF's floor geom, which the scene pairs objects with; None: the scene adds a floor."""
    aliases: dict[str, tuple[MemberKind, str]] = Field(default_factory=dict)
    """Friendly member names offered to spec authors; some coincide with MJCF names on purpose."""

    @property
    def can_fall(self) -> bool:
        """Whether fall checks apply (a planar point mass, say, cannot fall)."""
        return self.fall_height > 0


_G1_ALIASES: dict[str, tuple[MemberKind, str]] = {
    "torso": ("body", "torso_link"),
    "left_foot": ("site", "left_foot"),
    "right_foot": ("site", "right_foot"),
    "left_hand": ("site", "left_palm"),
    "right_hand": ("site", "right_palm"),
    "left_knee": ("body", "left_knee_link"),
    "right_knee": ("body", "right_knee_link"),
}

BINDINGS: dict[str, RobotBinding] = {
    # scene_mjx.xml, not g1_mjx.xml: it includes g1_mjx.xml and adds what the G1 needs to stand,
    # the floor, the feet/limb-floor contact pairs and the keyframes `home` and `knees_bent`
    # (g1_mjx.xml alone has no keyframe). Playground's G1 joystick task starts from knees_bent
    # (pelvis at 0.755 m) with action_scale 0.5. fall_height 0.35 m is ~0.46 x that height: a
    # crouch or a landing stays above it, sitting or lying on the floor does not.
    "unitree_g1": RobotBinding.trusted(
        id="unitree_g1",
        spec_name="g1",
        menagerie_name="unitree_g1",
        xml_file="scene_mjx.xml",
        root_body="pelvis",
        default_keyframe="knees_bent",
        action_scale=0.5,
        fall_height=0.35,
        jump_height=0.5,
        max_body_speed=6.0,
        max_angular_speed=20.0,
        body_radius=0.1,
        floor_geom="floor",
        aliases=dict(_G1_ALIASES),
    ),
    # The planar point mass of assets/point_mass.xml (see the comment there for its numbers):
    # it has no vertical or rotational freedom, hence no falls, no jumps and no turning.
    "point_mass": RobotBinding.trusted(
        id="point_mass",
        spec_name="pm",
        bundled_asset="point_mass.xml",
        xml_file="point_mass.xml",
        root_body="mass",
        default_keyframe="home",
        action_scale=2.0,
        fall_height=0.0,
        jump_height=0.0,
        max_body_speed=8.5,
        max_angular_speed=0.0,
        body_radius=0.1,
        floor_geom="floor",
    ),
}


def get_binding(robot_id: str) -> RobotBinding | None:
    """The built-in binding called `robot_id`, or None (the checker then suggests a known id)."""
    return BINDINGS.get(robot_id)


def binding_for_mjcf(
    xml_file: str, spec_dir: Path | None = None, root: Path | None = None
) -> RobotBinding:
    """A binding for a project MJCF (`robot r : mjcf "path.xml"`), relative to `spec_dir`.

    Only the XML is read (no MuJoCo), so this is cheap enough for every checker run. The root body
    is the first body under `<worldbody>`; the floor is a named `type="plane"` geom directly under
    `<worldbody>`, if any. The other numbers are unknown for an arbitrary robot, so they are chosen
    not to raise false alarms: loose motion bounds, and fall checks off until a binding says more.
    """
    path = resolve_project_mjcf(xml_file, spec_dir, root)
    tree, _ = read_mjcf(path)
    root_body = first_root_body(tree)
    if not root_body:
        raise RobotResolutionError(
            f"{xml_file}: the first <body> under <worldbody> must exist and have a name"
        )
    floors = [
        geom.get("name", "")
        for worldbody in tree.iter("worldbody")
        for geom in worldbody.findall("geom")
        if geom.get("type") == "plane" and geom.get("name")
    ]
    return RobotBinding.trusted(
        id=Path(xml_file).stem,
        xml_file=xml_file,
        root_body=root_body,
        action_scale=0.5,
        fall_height=0.0,
        jump_height=1.0,
        max_body_speed=10.0,
        max_angular_speed=30.0,
        body_radius=0.1,
        floor_geom=floors[0] if floors else None,
    )
