"""Ids and addresses of a compiled scene, as plain data for the JAX expression compiler and env.

Everything a compiled term or the env indexes `mjx.Data` with is looked up once here, while
the model is built, so traced code only ever uses Python integers (static indices):
`data.xpos[tables.bodies["pelvis"]]`, `data.qpos[tables.objects["ball"].qpos : ... + 7]`,
`data._impl.contact.dist[list(tables.contact_slots("left_ankle_roll_link", "floor"))] < 0`.
These tables are the only index of a compiled model: `genhrl_dsl.compile.state.gather` and the
expression compiler read them, and the contact slots come from `contacts.contact_layout`.
`check_members` reports what the IR reads but the model lacks (GH803).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Iterator

from pydantic import BaseModel, ConfigDict

from genhrl_dsl.check import ir
from genhrl_dsl.check.traversal import walk
from genhrl_dsl.compile import codes
from genhrl_dsl.compile.contacts import ContactPair
from genhrl_dsl.diagnostics import Diagnostic

if TYPE_CHECKING:
    import mujoco

_FROZEN = ConfigDict(frozen=True, extra="forbid")


class JointSlots(BaseModel):
    model_config = _FROZEN
    id: int
    kind: str
    """free, ball, slide or hinge."""
    qpos: int
    qvel: int


class ObjectSlots(BaseModel):
    model_config = _FROZEN
    body: int
    geom: int
    movable: bool
    qpos: int | None
    """First of the free joint's 7 qpos entries (position, then quaternion w x y z); None if static."""
    qvel: int | None
    """First of its 6 qvel entries (linear velocity in the world frame, then angular velocity)."""


class SceneTables(BaseModel):
    """Lookup tables of one compiled scene; all ids are MuJoCo's, all addresses index qpos/qvel."""

    model_config = _FROZEN
    nq: int
    nv: int
    nu: int
    timestep: float
    substeps: int
    """Physics steps per control step."""
    ctrl_dt: float
    root_body: str
    root_joint: str | None
    """The root body's free joint, if the robot floats."""
    bodies: dict[str, int]
    """Robot bodies."""
    root_subtree: tuple[int, ...]
    """The root body and its descendants: the bodies whose centre of mass is the robot's."""
    root_subtree_mass: tuple[float, ...]
    body_rootid: tuple[int, ...]
    """Every body's root (its ancestor attached to the world), indexed by body id: MJX's `cvel`
    gives linear velocities at the root's subtree centre of mass."""
    site_bodyid: tuple[int, ...]
    sites: dict[str, int]
    joints: dict[str, JointSlots]
    """Robot joints (the objects' free joints are in `objects`)."""
    actuator_joints: tuple[str, ...]
    """The joint each actuator drives, in actuator order (the action's order)."""
    feet: tuple[str, ...]
    """Bodies of the binding's `*_foot` aliases (the G1's ankle roll links), for contact flags."""
    robot_geoms: dict[str, tuple[int, ...]]
    """Collision geoms of each robot body that has any."""
    objects: dict[str, ObjectSlots]
    floor_geom: int
    floor: str
    contact_pairs: tuple[ContactPair, ...]
    ncon: int
    """Length of MJX's contact array."""
    keyframe: str | None
    keyframe_qpos: tuple[float, ...]
    """The default pose, objects included (the model's qpos0 when there is no keyframe)."""
    keyframe_ctrl: tuple[float, ...]

    def actuator_qpos(self) -> tuple[int, ...]:
        return tuple(self.joints[name].qpos for name in self.actuator_joints)

    def actuator_qvel(self) -> tuple[int, ...]:
        return tuple(self.joints[name].qvel for name in self.actuator_joints)

    def pairs_between(self, robot_body: str | None, other: str) -> tuple[ContactPair, ...]:
        """The pairs through which `robot_body` (None: any robot body) can touch `other`, an
        object or "floor"."""
        robot = set(self.bodies) if robot_body is None else {robot_body}
        return tuple(
            pair for pair in self.contact_pairs
            if (pair.sides[0] == other and pair.sides[1] in robot) or (pair.sides[1] == other and pair.sides[0] in robot)
        )

    def contact_slots(self, robot_body: str | None, other: str) -> tuple[int, ...]:
        """Indices into `data._impl.contact` of every contact between `robot_body` and `other`."""
        return tuple(
            slot
            for pair in self.pairs_between(robot_body, other)
            for slot in range(pair.first_contact, pair.first_contact + pair.contacts)
        )


def read_tables(
    model: mujoco.MjModel,
    program: ir.Program,
    contacts: tuple[ContactPair, ...],
    robot_bodies: frozenset[str],
    floor: str,
) -> SceneTables:
    import mujoco

    def named(kind: mujoco.mjtObj, count: int) -> Iterator[tuple[int, str]]:
        for index in range(count):
            name = mujoco.mj_id2name(model, kind, index)
            if name:
                yield index, name

    bodies = {name: b for b, name in named(mujoco.mjtObj.mjOBJ_BODY, model.nbody) if name in robot_bodies}
    objects = {obj.name: _object_slots(model, obj) for obj in program.scene.objects}
    object_joints = {f"{name}_free" for name, slots in objects.items() if slots.movable}
    joints = {
        name: JointSlots(
            id=j, kind=("free", "ball", "slide", "hinge")[model.jnt_type[j]],
            qpos=int(model.jnt_qposadr[j]), qvel=int(model.jnt_dofadr[j]),
        )
        for j, name in named(mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
        if name not in object_joints
    }
    root_id = bodies[program.robot.root_body]
    subtree = tuple(b for b in range(model.nbody) if _descends(model, b, root_id))
    root_joint = next((n for n, s in joints.items() if s.kind == "free" and model.jnt_bodyid[s.id] == root_id), None)
    paired = {int(g) for g in (*model.pair_geom1, *model.pair_geom2)}
    robot_geoms: dict[str, list[int]] = {}
    for g in range(model.ngeom):
        body = model.body(int(model.geom_bodyid[g])).name
        if body in bodies and (model.geom_contype[g] or model.geom_conaffinity[g] or g in paired):
            robot_geoms.setdefault(body, []).append(g)
    qpos, ctrl = _default_pose(model, program.robot.keyframe)
    return SceneTables(
        nq=model.nq, nv=model.nv, nu=model.nu,
        timestep=float(model.opt.timestep),
        substeps=program.robot.substeps,
        ctrl_dt=program.robot.ctrl_dt,
        root_body=program.robot.root_body,
        root_joint=root_joint,
        bodies=bodies,
        root_subtree=subtree,
        root_subtree_mass=tuple(float(model.body_mass[b]) for b in subtree),
        body_rootid=tuple(int(r) for r in model.body_rootid),
        site_bodyid=tuple(int(b) for b in model.site_bodyid),
        sites={name: s for s, name in named(mujoco.mjtObj.mjOBJ_SITE, model.nsite)},
        joints=joints,
        actuator_joints=tuple(
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.actuator_trnid[a, 0])) for a in range(model.nu)
        ),
        feet=_feet(model, program.robot),
        robot_geoms={body: tuple(ids) for body, ids in robot_geoms.items()},
        objects=objects,
        floor_geom=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, floor),
        floor=floor,
        contact_pairs=contacts,
        ncon=sum(pair.contacts for pair in contacts),
        keyframe=program.robot.keyframe,
        keyframe_qpos=qpos,
        keyframe_ctrl=ctrl,
    )


def _descends(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body not in (ancestor, 0):
        body = int(model.body_parentid[body])
    return body == ancestor


def _object_slots(model: mujoco.MjModel, obj: ir.SceneObject) -> ObjectSlots:
    import mujoco

    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, obj.name)
    joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{obj.name}_free") if obj.movable else -1
    return ObjectSlots(
        body=body,
        geom=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, obj.name),
        movable=obj.movable,
        qpos=int(model.jnt_qposadr[joint]) if joint >= 0 else None,
        qvel=int(model.jnt_dofadr[joint]) if joint >= 0 else None,
    )


def _default_pose(model: mujoco.MjModel, keyframe: str | None) -> tuple[tuple[float, ...], tuple[float, ...]]:
    import mujoco

    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, keyframe) if keyframe else -1
    if key < 0:
        return tuple(map(float, model.qpos0)), (0.0,) * model.nu
    return tuple(map(float, model.key_qpos[key])), tuple(map(float, model.key_ctrl[key]))


def _feet(model: mujoco.MjModel, robot: ir.Robot) -> tuple[str, ...]:
    """The bodies the binding's `*_foot` aliases name or sit on, in alias order."""
    import mujoco

    feet = []
    for alias, (kind, target) in robot.aliases.items():
        if not alias.endswith("_foot"):
            continue
        if kind == "site":
            site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, target)
            target = model.body(int(model.site_bodyid[site])).name if site >= 0 else ""
        if target and target not in feet:
            feet.append(target)
    return tuple(feet)


_MEMBER_KIND = {"body": "bodies", "site": "sites", "joint": "joints"}


def skill_scope(program: ir.Program, skill_name: str) -> frozenset[str]:
    """The objects the robot collides with in `skill_name`'s env (`contacts` explains why): those
    it observes or whose state or contacts it reads, and its descendants'."""
    skill = program.skill(skill_name)
    scope = set(skill.observe)
    for node in _nodes(skill):
        if isinstance(node, ir.State) and node.quantity.startswith("object_"):
            scope.add(node.target)
        elif isinstance(node, ir.Contact) and node.other != "floor":
            scope.add(node.other)
    for child in skill.children:
        scope |= skill_scope(program, child)
    return frozenset(scope)


def check_members(program: ir.Program, tables: SceneTables, scope: frozenset[str] | None = None) -> list[Diagnostic]:
    """A GH803 for each robot member or contact a skill reads that the compiled model lacks; with
    a contact `scope`, only the skills whose own scope lies within it are built on this model."""
    found: list[Diagnostic] = []
    for skill in program.skills:
        if scope is not None and not skill_scope(program, skill.name) <= scope:
            continue
        for node in _nodes(skill):
            if isinstance(node, ir.State) and node.target is not None:
                kind = node.quantity.split("_")[0]
                table = getattr(tables, _MEMBER_KIND[kind], None) if kind in _MEMBER_KIND else None
                if table is not None and node.target not in table:
                    found.append(codes.MISSING_MODEL_MEMBER.at(
                        node.span, f"the compiled robot model has no {kind} `{node.target}`",
                        help="check the spec again: the robot's MJCF changed since the IR was written",
                    ))
            elif isinstance(node, ir.Contact) and not tables.pairs_between(node.robot_body, node.other):
                part = f"body `{node.robot_body}`" if node.robot_body else "the robot"
                found.append(codes.MISSING_MODEL_MEMBER.at(
                    node.span, f"no contact pair joins {part} and `{node.other}`, so this contact is never true",
                    help="use a body whose collision geoms are paired with it (for the floor: the feet)",
                ))
    return found


def _nodes(skill: ir.Skill) -> Iterator[ir.ExprNode]:
    roots = [term.value for term in skill.terms] + [term.when for term in skill.terms if term.when is not None]
    roots += [skill.success.expr] if skill.success is not None else []
    roots += [failure.expr for failure in skill.failures]
    for root in roots:
        yield from walk(root)
