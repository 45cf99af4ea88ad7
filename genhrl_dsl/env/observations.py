"""Observations laid out exactly as a skill's manifest says (`genhrl_dsl.compile.manifest`).

`make_observer` reads the manifest's entries once and returns a pure function of one
environment's `TermInputs` and last action that concatenates the entries in manifest order, so
the env cannot drift from the layout a trainer or a viewer reads. Frames, as the manifest
defines them:

- `root`: the root body's frame (`xmat`), for gravity and the root's own velocities;
- `heading`: the root body's yaw-only frame, origin at the root body, z up, x along the root's
  forward axis projected on the ground; object positions are relative to the root body, object
  velocities are the objects' own (world) velocities expressed in these axes;
- `joint`: actuated joint positions relative to the default pose, their velocities, actions;
- `world`: the root height and the feet's floor-contact flags; `object`: an object's full size.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from genhrl_dsl.check import ir
from genhrl_dsl.compile.lookup import SceneTables
from genhrl_dsl.compile.manifest import ObservationLayout, SkillManifest
from genhrl_dsl.compile.state import TermInputs

Observation = dict[str, jax.Array]
Observer = Callable[[TermInputs, jax.Array], Observation]


class Frames(NamedTuple):
    root_pos: jax.Array  # (3,) world position of the root body
    root_rot: jax.Array  # (3, 3) root body axes as columns
    heading_rot: jax.Array  # (3, 3) heading axes as columns


def heading_rotation(root_rot: jax.Array) -> jax.Array:
    """The yaw-only rotation whose x axis is the root's forward axis projected on the ground."""
    yaw = jnp.arctan2(root_rot[1, 0], root_rot[0, 0])
    cos, sin = jnp.cos(yaw), jnp.sin(yaw)
    zero, one = jnp.zeros_like(yaw), jnp.ones_like(yaw)
    return jnp.stack([
        jnp.stack([cos, -sin, zero]),
        jnp.stack([sin, cos, zero]),
        jnp.stack([zero, zero, one]),
    ])


Feature = Callable[[TermInputs, jax.Array, Frames], jax.Array]


class _Features:
    """The value of each manifest entry name, as a function of the inputs, action and frames."""

    def __init__(self, program: ir.Program, tables: SceneTables) -> None:
        self.program, self.tables = program, tables
        self.root = tables.bodies[tables.root_body]
        self.actuated_qpos = np.asarray(tables.actuator_qpos(), dtype=np.int32)
        self.actuated_qvel = np.asarray(tables.actuator_qvel(), dtype=np.int32)
        self.default_joint_pos = np.asarray(tables.keyframe_qpos, dtype=np.float32)[self.actuated_qpos]

    def robot(self, name: str) -> Feature | None:
        root, gravity = self.root, np.array([0.0, 0.0, -1.0], dtype=np.float32)
        qpos, qvel, default = self.actuated_qpos, self.actuated_qvel, self.default_joint_pos
        features: dict[str, Feature] = {
            "joint_pos": lambda x, a, f: x.qpos[qpos] - default,
            "joint_vel": lambda x, a, f: x.qvel[qvel],
            "gravity": lambda x, a, f: f.root_rot.T @ gravity,
            "root_angvel": lambda x, a, f: f.root_rot.T @ x.body_angvel[root],
            "root_linvel": lambda x, a, f: f.root_rot.T @ x.body_vel[root],
            "root_height": lambda x, a, f: f.root_pos[2:3],
            "last_action": lambda x, a, f: a,
        }
        return features.get(name)

    def of(self, subject: str, attribute: str) -> Feature | None:
        if attribute == "contact":
            slots = np.asarray(self.tables.contact_slots(subject, "floor"), dtype=np.int32)
            return lambda x, a, f: jnp.any(x.contact_dist[slots] < 0.0, keepdims=True).astype(x.qpos.dtype)
        if subject not in self.tables.objects:
            return None
        body = self.tables.objects[subject].body
        size = np.asarray(self.program.object(subject).size, dtype=np.float32)
        features: dict[str, Feature] = {
            "pos": lambda x, a, f: f.heading_rot.T @ (x.body_pos[body] - f.root_pos),
            "vel": lambda x, a, f: f.heading_rot.T @ x.body_vel[body],
            "angvel": lambda x, a, f: f.heading_rot.T @ x.body_angvel[body],
            "size": lambda x, a, f: jnp.asarray(size),
        }
        return features.get(attribute)

    def entry(self, name: str) -> Feature:
        subject, dot, attribute = name.rpartition(".")
        feature = self.of(subject, attribute) if dot else self.robot(name)
        if feature is None:
            raise ValueError(f"the manifest asks for an observation `{name}` the env does not know")
        return feature


def _assemble(layout: ObservationLayout, features: _Features) -> Callable[[TermInputs, jax.Array, Frames], jax.Array]:
    parts = [(entry.name, entry.size, features.entry(entry.name)) for entry in layout.entries]

    def observe(inputs: TermInputs, action: jax.Array, frames: Frames) -> jax.Array:
        values = []
        for name, size, feature in parts:
            value = jnp.ravel(feature(inputs, action, frames)).astype(jnp.float32)
            if value.shape != (size,):
                raise ValueError(f"observation `{name}` has {value.shape[0]} values, the manifest says {size}")
            values.append(value)
        return jnp.concatenate(values) if values else jnp.zeros((0,), jnp.float32)

    return observe


def make_observer(program: ir.Program, skill: SkillManifest, tables: SceneTables) -> Observer:
    """The skill's observation function: `state` and `privileged_state`, float32 vectors."""
    features = _Features(program, tables)
    policy = _assemble(skill.state, features)
    critic = _assemble(skill.privileged_state, features)
    root = features.root

    def observe(inputs: TermInputs, action: jax.Array) -> Observation:
        root_rot = inputs.body_rot[root]
        frames = Frames(root_pos=inputs.body_pos[root], root_rot=root_rot, heading_rot=heading_rotation(root_rot))
        return {"state": policy(inputs, action, frames), "privileged_state": critic(inputs, action, frames)}

    return observe


def observation_sizes(skill: SkillManifest) -> dict[str, tuple[int]]:
    """brax's `observation_size` for a dict observation: each key's shape."""
    return {"state": (skill.state.size,), "privileged_state": (skill.privileged_state.size,)}
