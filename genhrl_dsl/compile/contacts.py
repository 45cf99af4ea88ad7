"""Contact pairs of a scene: which ones it adds, whether MJX can collide them, and where MJX puts
each pair's contacts.

Which pairs. Robot MJCFs such as the G1's switch collisions off (contype = conaffinity = 0) and
list explicit `<pair>`s, so object geoms are contype = conaffinity = 0 too and the scene lists
pairs: every robot collision geom with every object, every free object with the floor, and
every two objects of which at least one is free. Two static objects, or a static object and the
floor, are never paired: both sides are welded to the world, so the contact could move nothing
(MuJoCo would give it a zero Jacobian) and would only cost slots. A marker is in no pair at all:
it never collides, so it costs the contact solver nothing.

Contact scope (`genhrlc train --contact-scope observed`). A skill's env may pair the robot with
only some objects (`lookup.skill_scope`): those it observes or whose state or contacts its terms
and predicates read, and those of its descendants, whose frozen policies run inside its physics.
MJX's JAX implementation solves every slot of every pair, touching or not, so the step time grows
with the pairs: the standard course's WalkToLowWall has 154 contact slots of the scene's 320.
Objects keep their pairs with the floor and with each other, so nothing falls through the floor;
the robot passes through an object out of scope, which is why it is opt-in: an obstacle that a
skill neither sees nor reads may still be in its way (examples/03's wall is, for reach_b).
`genhrlc compile`'s scene.xml and `genhrlc eval` use every pair.

MJX support. MJX 3.17's collision table (`_COLLISION_FUNC` in
`mujoco/mjx/_src/collision_driver.py`) pairs planes, spheres, capsules and boxes with each
other and cylinders with planes, spheres, capsules and cylinders; it has no cylinder-box
function, and `put_model` raises NotImplementedError for such a pair. A robot geom MJX cannot
pair with an object is left out when another collision geom of its body can (the G1's foot box
meets a cylinder through the three foot capsules its sole stands on); otherwise, and for two
objects, it is GH801.

Contact parameters. condim 3 (normal force and sliding friction, MJX's pyramidal cone); the
sliding friction of a pair is the smallest spec friction among its objects, robot geoms and the
floor having none of their own in a spec; solref [2 * timestep, 1], the stiffest critically
damped contact MuJoCo integrates stably and what the G1's own feet-floor pairs use (0.008 s).

Contact layout. The JAX implementation of MJX has no `nconmax`/`njmax`: `make_condim` gives
every pair a fixed number of slots, the `ncon` of its collision function (sphere-box 1,
capsule-box 2, plane-box 4, box-box 4, ...), whether or not the shapes touch, so penetration can
never overflow the buffer; what grows with the pairs is memory and step time, which GH802
bounds. `data._impl.contact` is ordered by condim (ascending), then by collision group (geom
types, mesh ids, condim) in the order groups first appear in `geom_pairs` (explicit pairs in
model order, then contype/conaffinity pairs), then pair by pair, each pair's slots consecutive.
`contact_layout` rebuilds that order from MJX's own grouping and checks it against
`make_condim`; the tests check it against `data._impl.contact.geom` after a real `mjx.step`.
A slot is a touching contact when its `dist` is below zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from pydantic import BaseModel, ConfigDict

from genhrl_dsl.check import ir
from genhrl_dsl.compile import codes
from genhrl_dsl.diagnostics import Diagnostic, Label

if TYPE_CHECKING:
    import mujoco

MAX_CONTACT_SLOTS = 2048
"""Contact slots a scene may have in all. Each condim-3 slot is 4 constraint rows of one
Jacobian row per degree of freedom, so the G1 with 2048 slots holds 8192 x ~60 floats per
environment (~2 MB in float32), 8 GB for 4096 environments: past it, training batches stop
fitting on one accelerator. The standard obstacle course needs 320."""

CONDIM = 3
SHAPE_TYPES = {"sphere": 2, "capsule": 3, "cylinder": 5, "box": 6}
"""`mujoco.mjtGeom` values of the spec's shapes (plane 0, hfield 1, ellipsoid 4, mesh 7)."""

PairKind = Literal["robot_self", "robot_floor", "robot_object", "object_floor", "object_object"]


@dataclass(frozen=True)
class GeomRef:
    """A collision geom of the model being built, before it is compiled."""

    name: str
    body: str
    type: int


@dataclass(frozen=True)
class PlannedPair:
    name: str
    geom1: str
    geom2: str
    friction: float


class ContactPair(BaseModel):
    """One pair of geoms that MJX collides, and where its contacts are in `data._impl.contact`."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    name: str
    """The `<pair>`'s name, or `geom1-geom2` for a contype/conaffinity contact."""
    kind: PairKind
    geoms: tuple[str, str]
    """Geom names in MJX's order (the first geom's type is the lower `mjtGeom`)."""
    geom_ids: tuple[int, int]
    bodies: tuple[str, str]
    """Body names of the two geoms; scene objects' bodies are named as the objects."""
    sides: tuple[str, str]
    """What each geom belongs to as the IR names it: a robot body, an object, or "floor"."""
    pair_index: int | None
    """Row of `model.pair_*`; None for a contact from contype/conaffinity."""
    first_contact: int
    contacts: int
    """The pair's slots are `first_contact, ..., first_contact + contacts - 1`."""
    condim: int


def mjx_collides(type1: int, type2: int) -> bool:
    """Whether MJX has a collision function for two `mjtGeom` types."""
    from genhrl_dsl.compile.mjx_quiet import mjx  # noqa: F401  (imports mjx quietly first)
    from mujoco.mjx._src import collision_driver

    return collision_driver.has_collision_fn(*sorted((type1, type2)))


def plan_pairs(
    objects: tuple[ir.SceneObject, ...],
    robot_geoms: tuple[GeomRef, ...],
    floor: GeomRef,
    robot_objects: frozenset[str] | None = None,
) -> tuple[list[PlannedPair], list[Diagnostic]]:
    """The pairs the scene adds (see the module docstring), and a GH801 for each it cannot add;
    the robot meets only `robot_objects` when given (a skill's scope)."""
    pairs: list[PlannedPair] = []
    diagnostics: list[Diagnostic] = []
    by_body: dict[str, list[GeomRef]] = {}
    for geom in robot_geoms:
        by_body.setdefault(geom.body, []).append(geom)
    objects = tuple(obj for obj in objects if not obj.marker)
    for obj in objects:
        kind = SHAPE_TYPES[obj.shape]
        meets_robot = robot_objects is None or obj.name in robot_objects
        for body, geoms in by_body.items() if meets_robot else ():
            usable = [g for g in geoms if mjx_collides(g.type, kind)]
            if not usable:
                diagnostics.append(codes.UNSUPPORTED_COLLISION.at(
                    obj.span,
                    f"MJX cannot collide {obj.shape} `{obj.name}` with any collision geom of robot body "
                    f"`{body}` ({', '.join(g.name for g in geoms)})",
                    help="use a box, sphere or capsule for this object",
                ))
            pairs += [PlannedPair(f"{g.name}-{obj.name}", g.name, obj.name, obj.friction) for g in usable]
        if obj.movable:
            pairs.append(PlannedPair(f"{obj.name}-{floor.name}", obj.name, floor.name, obj.friction))
    for index, first in enumerate(objects):
        for second in objects[index + 1:]:
            if not (first.movable or second.movable):
                continue
            if not mjx_collides(SHAPE_TYPES[first.shape], SHAPE_TYPES[second.shape]):
                diagnostics.append(_unsupported_objects(first, second))
                continue
            friction = min(first.friction, second.friction)
            pairs.append(PlannedPair(f"{first.name}-{second.name}", first.name, second.name, friction))
    return pairs, diagnostics


def _unsupported_objects(first: ir.SceneObject, second: ir.SceneObject) -> Diagnostic:
    """GH801 at the cylinder of the two (the shape MJX lacks functions for), the other labelled."""
    culprit, other = (second, first) if second.shape == "cylinder" and first.shape != "cylinder" else (first, second)
    return codes.UNSUPPORTED_COLLISION.at(
        culprit.span,
        f"MJX cannot collide {culprit.shape} `{culprit.name}` with {other.shape} `{other.name}`",
        labels=(Label(span=other.span, message=f"`{other.name}` is declared here"),) if other.span else (),
        help="make the cylinder a capsule, or the other object a sphere or capsule",
    )


@dataclass(frozen=True)
class ContactSlots:
    geom1: int
    geom2: int
    pair_index: int
    first_contact: int
    contacts: int
    condim: int


def contact_layout(model: mujoco.MjModel) -> tuple[ContactSlots, ...]:
    """Where MJX puts each colliding pair's contacts (the module docstring gives the order).

    MJX keeps the grouping private, so this reads `_geom_groups` and the collision functions'
    `ncon` from it and checks the result against the public `make_condim`: if a later MJX orders
    contacts differently, compiling stops here instead of reading the wrong slots. The layout is
    static only without the numerics `uses_dynamic_contacts` looks for, which the scene compiler
    rejects (GH805); a model that disables contacts has no slots.
    """
    import mujoco
    from genhrl_dsl.compile.mjx_quiet import mjx  # noqa: F401  (imports mjx quietly first)
    from mujoco.mjx._src import collision_driver

    if model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT):
        return ()
    groups = collision_driver._geom_groups(model)
    slots: list[ContactSlots] = []
    offset = 0
    for condim in sorted({int(key.condim) for key in groups}):
        for key, members in groups.items():
            if int(key.condim) != condim:
                continue
            ncon = collision_driver._COLLISION_FUNC[key.types].ncon
            for geom1, geom2, pair_index in members:
                slots.append(ContactSlots(int(geom1), int(geom2), int(pair_index), offset, ncon, condim))
                offset += ncon
    dims = collision_driver.make_condim(model)
    expected = [slot.condim for slot in slots for _ in range(slot.contacts)]
    if list(map(int, dims)) != expected:
        raise RuntimeError(
            "MJX's contact layout differs from the one genhrl_dsl.compile.contacts computes: "
            "update contact_layout for this MJX version"
        )
    return tuple(slots)


def uses_dynamic_contacts(model: mujoco.MjModel) -> bool:
    """Whether the model asks MJX to keep only the nearest pairs or deepest contacts (top-k)."""
    import mujoco

    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_NUMERIC, i) for i in range(model.nnumeric)}
    return bool(names & {"max_geom_pairs", "max_contact_points"})


def describe_pairs(
    model: mujoco.MjModel, slots: tuple[ContactSlots, ...], objects: frozenset[str], floor: str
) -> tuple[ContactPair, ...]:
    """The slots as named pairs, each labelled by what it joins (robot, floor, objects)."""
    import mujoco

    def role(geom: int) -> str:
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
        if name == floor:
            return "floor"
        return "object" if _body_name(model, geom) in objects else "robot"

    described = []
    for slot in slots:
        geoms = (_geom_name(model, slot.geom1), _geom_name(model, slot.geom2))
        roles = sorted((role(slot.geom1), role(slot.geom2)), key=("robot", "object", "floor").index)
        kind = {
            ("robot", "robot"): "robot_self",
            ("robot", "floor"): "robot_floor",
            ("robot", "object"): "robot_object",
            ("object", "floor"): "object_floor",
            ("object", "object"): "object_object",
        }[tuple(roles)]
        described.append(ContactPair(
            name=(model.pair(slot.pair_index).name if slot.pair_index >= 0 else "") or "-".join(geoms),
            kind=kind,
            geoms=geoms,
            geom_ids=(slot.geom1, slot.geom2),
            bodies=(_body_name(model, slot.geom1), _body_name(model, slot.geom2)),
            sides=tuple("floor" if name == floor else _body_name(model, g) for name, g in zip(geoms, (slot.geom1, slot.geom2))),
            pair_index=slot.pair_index if slot.pair_index >= 0 else None,
            first_contact=slot.first_contact,
            contacts=slot.contacts,
            condim=slot.condim,
        ))
    return tuple(described)


def _geom_name(model: mujoco.MjModel, geom: int) -> str:
    return model.geom(geom).name or f"geom{geom}"


def _body_name(model: mujoco.MjModel, geom: int) -> str:
    body = int(model.geom_bodyid[geom])
    return model.body(body).name or f"body{body}"
