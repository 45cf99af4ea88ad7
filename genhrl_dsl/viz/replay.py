"""Rollouts: the file an episode is saved in, and its replay as a meshcat animation.

A rollout file is a NumPy `.npz` archive, read without pickles, holding:

    qpos      float [T, nq]  the compiled scene's qpos at each control step (the robot's joints,
                             then each free object's 7 entries, as `SceneTables` lays them out)
    ctrl_dt   float scalar   seconds between two rows
    skill     str [T]        optional: the skill acting at each step
    joints    str [njnt]     optional: the model's joint names in qpos order; `save_rollout`
                             records them when given the model, so that a file from another
                             scene is refused even when its rows happen to have the same width
    format    int            optional: ROLLOUT_FORMAT

A file written by hand with `np.savez(path, qpos=..., ctrl_dt=...)` is a valid rollout. Reading
checks every field and raises `RolloutError` with one line that names the file and the problem.
The replay poses the robot's body frames and the free objects with `mj_kinematics` at every row,
one animation frame per control step, and shows a marker above the robot for the acting skill.
"""

from __future__ import annotations

import io
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from genhrl_dsl.atomic import write_atomic
from genhrl_dsl.compile.scene import PALETTE
from genhrl_dsl.viz.meshcat_import import import_meshcat
from genhrl_dsl.viz.meshcat_scene import ViewerScene, meshcat_path, node_poses, pose_matrix
from genhrl_dsl.viz.shapes import colour_material

if TYPE_CHECKING:
    import mujoco

ROLLOUT_FORMAT = 1
FIELDS = ("qpos", "ctrl_dt", "skill", "joints", "format")
MAX_ARRAY_BYTES = 512 * 2**20
"""Largest array a rollout may unpack to (a zip can inflate far past its size on disk); 2 hours
of G1 qpos at 50 Hz is about 330 MB."""

SKILLS = "skills"
SKILL_MARKER_RADIUS = 0.08
SKILL_MARKER_HEIGHT = 0.9
"""Marker height (m) above the robot's root body: over the G1's head when it stands."""


class RolloutError(ValueError):
    """A rollout file that cannot be read or does not fit the scene; the message is one line."""


@dataclass(frozen=True)
class Rollout:
    qpos: np.ndarray
    """float64 [T, nq]."""
    ctrl_dt: float
    skill: tuple[str, ...] | None = None
    joints: tuple[str, ...] | None = None

    @property
    def steps(self) -> int:
        return self.qpos.shape[0]


def qpos_joint_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """The model's joint names in qpos order (unnamed joints are `joint<id>`)."""
    order = sorted(range(model.njnt), key=lambda joint: model.jnt_qposadr[joint])
    return tuple(model.joint(joint).name or f"joint{joint}" for joint in order)


def save_rollout(
    path: Path,
    qpos,
    ctrl_dt: float,
    *,
    skill: Sequence[str] | None = None,
    model: mujoco.MjModel | None = None,
    overwrite: bool = False,
) -> Rollout:
    """Validate and write a rollout atomically; with `model`, check it against the model and
    record the model's joint names. An existing file is replaced only with `overwrite`."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    fields = {"qpos": np.asarray(qpos), "ctrl_dt": np.asarray(ctrl_dt)}
    if skill is not None:
        fields["skill"] = np.asarray(list(skill), dtype=str)
    if model is not None:
        fields["joints"] = np.asarray(qpos_joint_names(model), dtype=str)
    rollout = _parse(fields, str(path))
    if model is not None:
        check_fits(rollout, model, str(path))
    buffer = io.BytesIO()
    np.savez_compressed(buffer, format=np.int64(ROLLOUT_FORMAT), **fields)
    write_atomic(path, buffer.getvalue())
    return rollout


def load_rollout(
    path: Path, *, model: mujoco.MjModel | None = None, skills: Sequence[str] | None = None,
) -> Rollout:
    """Read and validate a rollout; with `model`, check that it was recorded on that model's
    scene, and with `skills`, that it names only those skills."""
    path = Path(path)
    fields = _read_fields(path)
    rollout = _parse(fields, str(path))
    if model is not None:
        check_fits(rollout, model, str(path))
    if skills is not None and rollout.skill is not None:
        unknown = sorted(set(rollout.skill) - set(skills))
        if unknown:
            raise RolloutError(
                f"{path} names skill `{unknown[0]}`, which the spec does not define; it was recorded for another spec"
            )
    return rollout


def check_fits(rollout: Rollout, model: mujoco.MjModel, source: str) -> None:
    """Raise RolloutError unless the rollout's rows are qpos of `model`."""
    width = rollout.qpos.shape[1]
    if width != model.nq:
        raise RolloutError(
            f"{source} has qpos rows of {width} values but the scene's model has nq = {model.nq}: "
            "it was recorded on another scene or robot"
        )
    expected = qpos_joint_names(model)
    if rollout.joints is not None and rollout.joints != expected:
        shorter = min(len(rollout.joints), len(expected))
        index = next((i for i in range(shorter) if rollout.joints[i] != expected[i]), shorter)
        found = f"`{rollout.joints[index]}`" if index < len(rollout.joints) else "missing"
        wanted = f"`{expected[index]}`" if index < len(expected) else "none"
        raise RolloutError(
            f"{source} was recorded on another model: its joint {index} is {found}, where this scene's is {wanted}"
        )


def skill_segments(rollout: Rollout) -> list[tuple[str, int, int]]:
    """(skill, first step, last step) of each run of steps with the same skill, in order."""
    if rollout.skill is None:
        return []
    segments: list[tuple[str, int, int]] = []
    for step, name in enumerate(rollout.skill):
        if segments and segments[-1][0] == name:
            segments[-1] = (name, segments[-1][1], step)
        else:
            segments.append((name, step, step))
    return segments


def replay_commands(scene: ViewerScene, model: mujoco.MjModel, rollout: Rollout) -> list:
    """Meshcat commands that add the skill markers and animate the scene along the rollout:
    one frame per row at 1 / ctrl_dt frames per second."""
    meshcat = import_meshcat()
    positions, rotations, roots = _trajectories(scene, model, rollout)
    fps = 1.0 / rollout.ctrl_dt
    clips = {
        meshcat_path(path): _clip(fps, position=("vector3", positions[path]), quaternion=("quaternion", rotations[path]))
        for path in positions
    }
    commands: list = []
    above = [[x, y, z + SKILL_MARKER_HEIGHT] for x, y, z in roots]
    for index, name in enumerate(dict.fromkeys(rollout.skill or ())):
        path = meshcat_path(f"{SKILLS}/{name}")
        acting = [step_skill == name for step_skill in rollout.skill]
        marker = meshcat.geometry.Sphere(SKILL_MARKER_RADIUS)
        commands.append(meshcat.commands.SetObject(marker, colour_material(PALETTE[index % len(PALETTE)]), path))
        commands.append(meshcat.commands.SetTransform(pose_matrix(above[0], (1.0, 0.0, 0.0, 0.0)), path))
        commands.append(meshcat.commands.SetProperty("visible", acting[0], path))
        clips[path] = _clip(fps, position=("vector3", above), visible=("bool", acting))
    everything = meshcat.animation.Animation(clips, default_framerate=fps)
    commands.append(meshcat.commands.SetAnimation(everything, play=True, repetitions=1))
    return commands


def _trajectories(scene: ViewerScene, model: mujoco.MjModel, rollout: Rollout) -> tuple[dict, dict, list]:
    """Per moving node, its positions and (x, y, z, w) quaternions (three.js's order) at every
    row; and the root body's position at every row."""
    import mujoco

    data = mujoco.MjData(model)
    positions: dict[str, list] = {}
    rotations: dict[str, list] = {}
    roots: list = []
    for row in rollout.qpos:
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        for path, (position, (w, x, y, z)) in node_poses(scene, data).items():
            positions.setdefault(path, []).append(position.tolist())
            rotations.setdefault(path, []).append([float(x), float(y), float(z), float(w)])
        roots.append(data.xpos[scene.root_body].tolist())
    return positions, rotations, roots


def _clip(fps: float, **tracks):
    """A meshcat animation clip, one track per keyword: name=(three.js type, a value per frame)."""
    animation = import_meshcat().animation
    made = {
        name: animation.AnimationTrack(name, jstype, list(range(len(values))), values)
        for name, (jstype, values) in tracks.items()
    }
    return animation.AnimationClip(tracks=made, fps=fps)


def _read_fields(path: Path) -> dict[str, np.ndarray]:
    try:
        archive = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise RolloutError(f"rollout file {path} does not exist") from None
    except OSError as error:
        raise RolloutError(f"cannot read rollout file {path}: {error.strerror or error}") from None
    except (ValueError, EOFError, zipfile.BadZipFile):
        raise RolloutError(f"{path} is not a rollout: expected a .npz archive written by numpy") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise RolloutError(f"{path} is a single .npy array, not a rollout (.npz with qpos and ctrl_dt)")
    with archive:
        unknown = sorted(set(archive.files) - set(FIELDS))
        if unknown:
            raise RolloutError(f"{path} has an unknown field `{unknown[0]}`; a rollout holds {', '.join(FIELDS)}")
        fields = {}
        for name in archive.files:
            if archive.zip.getinfo(f"{name}.npy").file_size > MAX_ARRAY_BYTES:
                raise RolloutError(f"{path}: field `{name}` is larger than {MAX_ARRAY_BYTES // 2**20} MiB")
            try:
                fields[name] = archive[name]
            except (ValueError, OSError, EOFError, zipfile.BadZipFile) as error:
                raise RolloutError(f"{path}: field `{name}` cannot be read ({' '.join(str(error).split())})") from None
    return fields


def _parse(fields: dict[str, np.ndarray], source: str) -> Rollout:
    """A Rollout of raw arrays, or a RolloutError naming the first field that is wrong."""
    for required in ("qpos", "ctrl_dt"):
        if required not in fields:
            raise RolloutError(f"{source} has no `{required}` field")
    version = fields.get("format")
    if version is not None and not (version.shape == () and version.dtype.kind in "iu" and int(version) == ROLLOUT_FORMAT):
        raise RolloutError(
            f"{source} is a rollout of format {version.tolist()!r}; this genhrlc reads format {ROLLOUT_FORMAT}"
        )
    qpos = fields["qpos"]
    if qpos.dtype.kind not in "fiu" or qpos.ndim != 2 or qpos.shape[0] == 0:
        raise RolloutError(
            f"{source}: `qpos` must be a non-empty [steps, nq] array of numbers, not {qpos.dtype} {list(qpos.shape)}"
        )
    if not np.isfinite(qpos).all():
        step = int(np.argwhere(~np.isfinite(qpos))[0, 0])
        raise RolloutError(f"{source}: `qpos` is not finite at step {step}")
    ctrl_dt = fields["ctrl_dt"]
    numeric = ctrl_dt.dtype.kind in "fiu" and ctrl_dt.size == 1 and bool(np.isfinite(ctrl_dt).all())
    if not numeric or float(ctrl_dt.reshape(())) <= 0:
        raise RolloutError(f"{source}: `ctrl_dt` must be one positive number of seconds, not {ctrl_dt.tolist()!r}")
    return Rollout(
        qpos=qpos.astype(np.float64),
        ctrl_dt=float(ctrl_dt.reshape(())),
        skill=_names(fields, "skill", source, qpos.shape[0]),
        joints=_names(fields, "joints", source, None),
    )


def _names(fields: dict[str, np.ndarray], name: str, source: str, length: int | None) -> tuple[str, ...] | None:
    if name not in fields:
        return None
    values = fields[name]
    if values.dtype.kind != "U" or values.ndim != 1 or (length is not None and values.shape[0] != length):
        wanted = f"{length} strings, one per step" if length is not None else "a list of strings"
        raise RolloutError(f"{source}: `{name}` must be {wanted}, not {values.dtype} {list(values.shape)}")
    if any(not value for value in values):
        raise RolloutError(f"{source}: `{name}` has an empty name")
    return tuple(str(value) for value in values)
