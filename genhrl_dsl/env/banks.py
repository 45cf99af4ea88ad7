"""Initiation-state banks: the device-resident physical states a skill's episodes start from.

A skill that starts `after` another starts where that one succeeded: the trainer collects the
previous skill's successful end states into a `StateBank` and the next skill's env resets to a
uniformly sampled entry. An entry is a whole physical state, the robot's and the objects'
coordinates together: `qpos` (nq) and `qvel` (nv) in the compiled model's layout (the robot's
joints first, then each free object's 7 + 6). Resetting to an entry adds no noise.

The bank is a fixed-capacity ring (`flax.struct` pytree, so it can live inside jitted training
state): `add` writes the kept rows of a batch after the newest entries, overwriting the oldest
once full; `sample` draws uniformly from the filled entries. `save`/`load` write and read
`.npz` files atomically.
"""

from __future__ import annotations

import io
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from genhrl_dsl.atomic import write_atomic


@struct.dataclass
class StateBank:
    qpos: jax.Array  # (capacity, nq)
    qvel: jax.Array  # (capacity, nv)
    count: jax.Array  # () int32, filled entries
    cursor: jax.Array  # () int32, where the next entry goes

    @classmethod
    def empty(cls, capacity: int, nq: int, nv: int) -> StateBank:
        if capacity < 1:
            raise ValueError("a state bank needs room for at least one state")
        return cls(
            qpos=jnp.zeros((capacity, nq), jnp.float32),
            qvel=jnp.zeros((capacity, nv), jnp.float32),
            count=jnp.zeros((), jnp.int32),
            cursor=jnp.zeros((), jnp.int32),
        )

    @classmethod
    def from_arrays(cls, qpos, qvel) -> StateBank:
        """A full bank holding exactly these states (rows)."""
        qpos, qvel = np.asarray(qpos, np.float32), np.asarray(qvel, np.float32)
        if qpos.ndim != 2 or qvel.ndim != 2 or len(qpos) != len(qvel) or len(qpos) == 0:
            raise ValueError(f"a bank needs matching (n, nq) and (n, nv) arrays, n >= 1; got {qpos.shape} and {qvel.shape}")
        if not (np.isfinite(qpos).all() and np.isfinite(qvel).all()):
            raise ValueError("a bank's states must be finite")
        size = jnp.asarray(len(qpos), jnp.int32)
        return cls(qpos=jnp.asarray(qpos), qvel=jnp.asarray(qvel), count=size, cursor=jnp.zeros((), jnp.int32))

    @property
    def capacity(self) -> int:
        return self.qpos.shape[0]

    def sample(self, rng: jax.Array) -> tuple[jax.Array, jax.Array]:
        """One entry (qpos, qvel), uniformly among the filled ones (entry 0 of an empty bank)."""
        index = jax.random.randint(rng, (), 0, jnp.maximum(self.count, 1))
        return self.qpos[index], self.qvel[index]

    def add(self, qpos: jax.Array, qvel: jax.Array, keep: jax.Array) -> StateBank:
        """The bank with the rows of a batch where `keep` holds appended, in batch order.

        Pure and jittable. When one batch keeps more rows than the capacity, which of them
        survive is unspecified (their writes land on the same slots).
        """
        keep = jnp.asarray(keep, bool)
        rank = jnp.cumsum(keep) - 1
        slots = jnp.where(keep, (self.cursor + rank) % self.capacity, self.capacity)
        kept = jnp.sum(keep, dtype=jnp.int32)
        return self.replace(
            qpos=self.qpos.at[slots].set(qpos.astype(self.qpos.dtype), mode="drop"),
            qvel=self.qvel.at[slots].set(qvel.astype(self.qvel.dtype), mode="drop"),
            count=jnp.minimum(self.count + kept, self.capacity).astype(jnp.int32),
            cursor=((self.cursor + kept) % self.capacity).astype(jnp.int32),
        )

    def filled(self) -> tuple[np.ndarray, np.ndarray]:
        """The filled entries on the host, oldest first."""
        count, cursor = int(self.count), int(self.cursor)
        order = (np.arange(count) + (cursor - count)) % self.capacity
        return np.asarray(self.qpos)[order], np.asarray(self.qvel)[order]

    def save(self, path: Path) -> None:
        qpos, qvel = self.filled()
        buffer = io.BytesIO()
        np.savez(buffer, qpos=qpos, qvel=qvel, capacity=np.int64(self.capacity))
        write_atomic(Path(path), buffer.getvalue())

    @classmethod
    def load(cls, path: Path) -> StateBank:
        with np.load(Path(path), allow_pickle=False) as stored:
            qpos, qvel, capacity = stored["qpos"], stored["qvel"], int(stored["capacity"])
        bank = cls.empty(capacity, qpos.shape[1], qvel.shape[1])
        return bank.add(jnp.asarray(qpos), jnp.asarray(qvel), jnp.ones(len(qpos), bool))
