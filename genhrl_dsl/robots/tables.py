"""The body, site and joint tables of a robot's MJCF, which the static checker resolves names in.

The checker must know which bodies, sites and joints a robot has, where they sit in the default
pose and how joints are limited, but it must start in well under 0.3 s and never import JAX.
Compiling the G1 with MuJoCo takes longer than that (the import alone costs ~0.2 s), so the tables
are computed once with plain `mujoco` and cached as JSON, keyed by the bytes of the MJCF files and
the binding; a cache hit reads JSON only and never imports `mujoco`.

Collision-geom rule (MuJoCo's own notion of a visual geom, inverted): a geom can collide when its
`contype` or `conaffinity` is non-zero, or when an explicit `<pair>` names it. The G1 sets both to
zero on every geom and lists pairs, so its collision geoms are exactly the paired capsules, spheres
and boxes; its density-0 mesh geoms are visual. The model is compiled with `discardvisual`, which
drops visual geoms and their meshes before any mesh file is read (unless one carries mass the
body's inertia is inferred from), so the tables build without the STL files.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Literal

from pydantic import ConfigDict

from genhrl_dsl.atomic import write_atomic
from genhrl_dsl.diagnostics.model import ValueModel
from genhrl_dsl.robots.binding import MemberKind, RobotBinding
from genhrl_dsl.robots.resolve import RobotResolutionError, read_mjcf, resolve_mjcf

if TYPE_CHECKING:
    import mujoco

SCHEMA = 1
"""Bump when what the tables hold or how it is computed changes; it is part of the cache key."""
METADATA_HEAD = 4096
"""Characters of a package's METADATA read for its `Version:` header (headers come first)."""

Vec3 = tuple[float, float, float]
_FROZEN = ConfigDict(frozen=True, extra="forbid", defer_build=True)


class BodyInfo(ValueModel):
    model_config = _FROZEN
    parent: str | None
    """None for a body attached to the world."""
    collision_geoms: tuple[str, ...]
    """Geoms that can collide; unnamed ones are called `<body>_geom<k>`, k counting these."""
    keyframe_pos: Vec3
    """World position of the body frame at the default keyframe."""
    mass: float


class SiteInfo(ValueModel):
    model_config = _FROZEN
    body: str
    keyframe_pos: Vec3


class JointInfo(ValueModel):
    model_config = _FROZEN
    kind: Literal["free", "ball", "slide", "hinge"]
    body: str
    range: tuple[float, float] | None
    """Limits in SI units (rad or m); None when the joint is unlimited."""
    qpos_index: int
    dof_index: int


class RobotTables(ValueModel):
    """What the checker needs to know about one robot's MJCF, in SI units, at its default pose."""

    model_config = _FROZEN
    robot_id: str
    mjcf_path: str
    source_sha256: str
    """SHA-256 over the bytes of the MJCF and every file it includes."""
    timestep: float
    root_body: str
    bodies: dict[str, BodyInfo]
    sites: dict[str, SiteInfo]
    joints: dict[str, JointInfo]
    actuators: tuple[str, ...]
    actuator_joints: tuple[str | None, ...]
    """The joint each actuator drives; None for tendon or site transmissions."""
    keyframes: tuple[str, ...]
    default_keyframe: str | None
    """The keyframe the positions are taken at; None: qpos0."""
    root_keyframe_pos: Vec3
    standing_height: float
    """Root body height at the default keyframe."""
    total_mass: float
    contact_pairs: tuple[tuple[str, str], ...]
    """The explicit `<pair>`s as the MJCF writes them (MuJoCo reorders them when compiling)."""
    world_geoms: tuple[str, ...]
    """Collision geoms fixed to the world, such as the floor."""
    aliases: dict[str, tuple[MemberKind, str]]

    @property
    def nu(self) -> int:
        return len(self.actuators)


def load_tables(
    binding: RobotBinding, spec_dir: Path | None = None, root: Path | None = None
) -> RobotTables:
    """The tables of `binding`'s MJCF, from the cache when its files and the binding are unchanged.

    The cache lives in `$GENHRL_CACHE_DIR/robots`, else `${XDG_CACHE_HOME:-~/.cache}/genhrl/robots`;
    an unreadable or corrupt entry is recomputed, and an unwritable cache only costs the speed.
    """
    path = resolve_mjcf(binding, spec_dir, root)
    _, files = read_mjcf(path)
    source = hashlib.sha256()
    for file in files:
        data = file.read_bytes()
        source.update(b"%d:" % len(data) + data)
    source_sha = source.hexdigest()
    binding_json = json.dumps(dict(binding), separators=(",", ":"))  # = binding.model_dump_json()
    key = hashlib.sha256(f"{SCHEMA}\n{binding_json}\n{source_sha}".encode())
    safe_id = re.sub(r"[^A-Za-z0-9_.-]", "_", binding.id)
    cache_file = _cache_dir() / f"{safe_id}-{key.hexdigest()[:16]}-{_mujoco_version()}.json"
    try:
        cached = _read_cached(json.loads(cache_file.read_bytes()), str(path))
        if cached.source_sha256 == source_sha and cached.robot_id == binding.id:
            return cached
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        pass
    tables = compute_tables(binding, path, source_sha)
    try:
        write_atomic(cache_file, tables.model_dump_json(indent=1))
    except OSError:
        pass  # an unwritable cache only costs the next run the compile
    return tables


def _read_cached(data: dict, mjcf_path: str) -> RobotTables:
    """The tables from the JSON `model_dump_json` wrote, rebuilt with `trusted` (validating it
    would build pydantic's validators, a tenth of a check). A file that is not such JSON fails
    here with a KeyError, TypeError or AttributeError (and is recomputed)."""
    bodies = {
        name: BodyInfo.trusted(
            parent=body["parent"],
            collision_geoms=tuple(body["collision_geoms"]),
            keyframe_pos=tuple(body["keyframe_pos"]),
            mass=body["mass"],
        )
        for name, body in data["bodies"].items()
    }
    sites = {
        name: SiteInfo.trusted(body=site["body"], keyframe_pos=tuple(site["keyframe_pos"]))
        for name, site in data["sites"].items()
    }
    joints = {
        name: JointInfo.trusted(
            kind=joint["kind"],
            body=joint["body"],
            range=tuple(joint["range"]) if joint["range"] is not None else None,
            qpos_index=joint["qpos_index"],
            dof_index=joint["dof_index"],
        )
        for name, joint in data["joints"].items()
    }
    return RobotTables.trusted(
        robot_id=data["robot_id"],
        mjcf_path=mjcf_path,
        source_sha256=data["source_sha256"],
        timestep=data["timestep"],
        root_body=data["root_body"],
        bodies=bodies,
        sites=sites,
        joints=joints,
        actuators=tuple(data["actuators"]),
        actuator_joints=tuple(data["actuator_joints"]),
        keyframes=tuple(data["keyframes"]),
        default_keyframe=data["default_keyframe"],
        root_keyframe_pos=tuple(data["root_keyframe_pos"]),
        standing_height=data["standing_height"],
        total_mass=data["total_mass"],
        contact_pairs=tuple(tuple(pair) for pair in data["contact_pairs"]),
        world_geoms=tuple(data["world_geoms"]),
        aliases={name: tuple(target) for name, target in data["aliases"].items()},
    )


def compute_tables(binding: RobotBinding, path: Path, source_sha256: str) -> RobotTables:
    """Compile the MJCF with plain `mujoco`, pose it at the default keyframe and read the tables."""
    import mujoco  # here only: a cache hit must not pay for this import

    try:
        spec = mujoco.MjSpec.from_file(str(path))
        spec.compiler.discardvisual = True
        model = spec.compile()
    except ValueError as e:
        raise RobotResolutionError(f"cannot compile {path}: {' '.join(str(e).split())}") from None
    data = mujoco.MjData(model)
    keyframes = tuple(model.key(k).name for k in range(model.nkey))
    default_key = binding.default_keyframe or (keyframes[0] if keyframes else None)
    if default_key is not None:
        if default_key not in keyframes:
            raise RobotResolutionError(
                f"robot {binding.id}: no keyframe {default_key!r} in {path.name}; "
                f"it has {', '.join(keyframes) or 'none'}"
            )
        mujoco.mj_resetDataKeyframe(model, data, keyframes.index(default_key))
    mujoco.mj_kinematics(model, data)

    body_names = [_name(model.body, "body", b) for b in range(model.nbody)]
    geoms = _collision_geoms(model, body_names)
    bodies = {
        body_names[b]: BodyInfo(
            parent=body_names[model.body_parentid[b]] if model.body_parentid[b] else None,
            collision_geoms=tuple(geoms.get(b, ())),
            keyframe_pos=tuple(map(float, data.xpos[b])),
            mass=float(model.body_mass[b]),
        )
        for b in range(1, model.nbody)
    }
    sites = {
        _name(model.site, "site", s): SiteInfo(
            body=body_names[model.site_bodyid[s]], keyframe_pos=tuple(map(float, data.site_xpos[s]))
        )
        for s in range(model.nsite)
    }
    joint_names = [_name(model.joint, "joint", j) for j in range(model.njnt)]
    joints = {
        joint_names[j]: JointInfo(
            kind=("free", "ball", "slide", "hinge")[model.jnt_type[j]],
            body=body_names[model.jnt_bodyid[j]],
            range=tuple(map(float, model.jnt_range[j])) if model.jnt_limited[j] else None,
            qpos_index=int(model.jnt_qposadr[j]),
            dof_index=int(model.jnt_dofadr[j]),
        )
        for j in range(model.njnt)
    }
    actuator_joints = tuple(
        joint_names[model.actuator_trnid[a, 0]]
        if model.actuator_trntype[a] == int(mujoco.mjtTrn.mjTRN_JOINT)
        else None
        for a in range(model.nu)
    )
    if binding.root_body not in bodies:
        raise RobotResolutionError(f"robot {binding.id}: no root body {binding.root_body!r}")
    root_pos = bodies[binding.root_body].keyframe_pos
    tables = RobotTables(
        robot_id=binding.id,
        mjcf_path=str(path),
        source_sha256=source_sha256,
        timestep=float(model.opt.timestep),
        root_body=binding.root_body,
        bodies=bodies,
        sites=sites,
        joints=joints,
        actuators=tuple(_name(model.actuator, "actuator", a) for a in range(model.nu)),
        actuator_joints=actuator_joints,
        keyframes=keyframes,
        default_keyframe=default_key,
        root_keyframe_pos=root_pos,
        standing_height=root_pos[2],
        total_mass=float(model.body_mass.sum()),
        contact_pairs=tuple((pair.geomname1, pair.geomname2) for pair in spec.pairs),
        world_geoms=tuple(geoms.get(0, ())),
        aliases=binding.aliases,
    )
    _check_binding(binding, tables)
    return tables


def _collision_geoms(model: mujoco.MjModel, body_names: list[str]) -> dict[int, list[str]]:
    """Names of the geoms that can collide (the module docstring's rule), grouped by body id."""
    paired = {int(g) for g in (*model.pair_geom1, *model.pair_geom2)}
    by_body: dict[int, list[str]] = {}
    for g in range(model.ngeom):
        if model.geom_contype[g] or model.geom_conaffinity[g] or g in paired:
            b = int(model.geom_bodyid[g])
            names = by_body.setdefault(b, [])
            names.append(model.geom(g).name or f"{body_names[b]}_geom{len(names)}")
    return by_body


def _check_binding(binding: RobotBinding, tables: RobotTables) -> None:
    """Fail early when a binding names members its MJCF lacks: every later stage relies on them."""
    members = {"body": tables.bodies, "site": tables.sites, "joint": tables.joints}
    for alias, (kind, target) in binding.aliases.items():
        if target not in members[kind]:
            raise RobotResolutionError(
                f"robot {binding.id}: alias {alias!r} names {kind} {target!r}, which the MJCF lacks"
            )
    if binding.floor_geom is not None and binding.floor_geom not in tables.world_geoms:
        raise RobotResolutionError(
            f"robot {binding.id}: floor geom {binding.floor_geom!r} is not a world collision geom"
        )


def find_name(tables: RobotTables, name: str) -> tuple[MemberKind, str] | None:
    """What a spec's robot member `name` refers to, as (kind, MJCF name), or None.

    Aliases come first, so a binding can give a friendly name precedence over an MJCF name that
    happens to match; then bodies, sites and joints, in that order, because specs mostly talk
    about where bodies are, and a site or joint sharing a body's name is almost always on it.
    """
    if name in tables.aliases:
        return tables.aliases[name]
    for kind, table in (("body", tables.bodies), ("site", tables.sites), ("joint", tables.joints)):
        if name in table:
            return kind, name
    return None


def suggest(tables: RobotTables, name: str, extra: Iterable[str] = ()) -> list[str]:
    """Up to three known member names close to `name`, best first, for did-you-mean hints.

    MJCF names are long (`left_ankle_roll_link`), and people type their start (`left_ankle`), so
    a name that starts with what was typed ranks above a short name that merely looks alike.
    """
    import difflib  # here only: a clean check never suggests a name

    known = list(dict.fromkeys([*extra, *tables.aliases, *tables.bodies, *tables.sites, *tables.joints]))

    def score(candidate: str) -> float:
        ratio = difflib.SequenceMatcher(None, name, candidate).ratio()
        return max(ratio, 0.9) if candidate.startswith(name) and len(name) >= 3 else ratio

    ranked = sorted(((score(c), order, c) for order, c in enumerate(known)), key=lambda item: (-item[0], item[1]))
    return [candidate for value, _, candidate in ranked[:3] if value >= 0.6]


def _name(view, prefix: str, index: int) -> str:
    """The name of element `index` of a model view (`model.body`, ...), or `<prefix><index>`."""
    return view(index).name or f"{prefix}{index}"


def _cache_dir() -> Path:
    if root := os.environ.get("GENHRL_CACHE_DIR"):
        return Path(root) / "robots"
    xdg = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(xdg) / "genhrl" / "robots"


def _mujoco_version() -> str:
    """The installed MuJoCo's version, read without importing it: tables may differ by version.

    Read from the `Version:` header of the METADATA in the `mujoco-*.dist-info` folder beside
    the package: `importlib.metadata.version` costs a check ~15 ms, importing `importlib.metadata`
    and running the email parser over the whole file (mujoco's is 230 kB: its README)."""
    spec = importlib.util.find_spec("mujoco")
    if spec is None or not spec.submodule_search_locations:
        return "none"
    site = os.path.dirname(next(iter(spec.submodule_search_locations)))
    for folder in sorted(os.listdir(site)):
        if folder.startswith("mujoco-") and folder.endswith(".dist-info"):
            try:
                with open(os.path.join(site, folder, "METADATA"), encoding="utf-8") as handle:
                    headers = handle.read(METADATA_HEAD)
            except OSError:
                continue
            found = re.search(r"^Version:[ \t]*(\S+)", headers, flags=re.M)
            if found is not None:
                return found.group(1)
    return "none"
