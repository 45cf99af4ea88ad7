"""How an episode ends: dwell-timed predicates, the failures every skill shares, and precedence.

Dwell. A predicate with `dwell_steps` N fires at the first control step t at which its
expression held after each of the N + 1 control steps t - N, ..., t: continuously for N control
steps, N * ctrl_dt seconds, as sampled at control-step boundaries (N = 0: at once). The counter
in `State.info` is the number of consecutive samples that held; the state at reset is not a
sample, so the clock starts with the episode's first step. Held from step k on, a predicate
fires at step k + N; one sample that fails restarts the count.

The common failures (GenHRL wraps every skill in them): the robot fell (its root body below
the binding's `fall_height`, for robots that can fall), the physics diverged (a NaN or an
infinity anywhere in qpos or qvel), and the timeout (`timeout_steps` control steps).

Precedence, when several fire at one step: a non-finite state ends the episode as `nan` alone
(every predicate read garbage); otherwise every failure that fired is reported (the spec's
failures and `fell`), and any failure cancels a success of the same step (reaching the goal
while falling is a fall); a timeout is reported only when nothing else ended the episode, and
it is the only ending that is a truncation (the value of the last state should be bootstrapped).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp

from genhrl_dsl.check import ir
from genhrl_dsl.compile.lookup import SceneTables
from genhrl_dsl.compile.state import TermInputs


def advance_dwell(count: jax.Array, holds: jax.Array) -> jax.Array:
    """The consecutive-sample counter after one more sample."""
    return jnp.where(holds, count + 1, 0).astype(count.dtype)


def dwell_fired(count: jax.Array, dwell_steps: jax.Array | int) -> jax.Array:
    return count > dwell_steps


class Ending(NamedTuple):
    """Why an episode ended at this step (all False while it goes on); booleans."""

    success: jax.Array
    failures: jax.Array
    """One flag per spec failure, in the skill's order."""
    fell: jax.Array
    nan: jax.Array
    timeout: jax.Array

    @classmethod
    def none(cls, failures: int) -> Ending:
        """The ending of a step that ended nothing (what metrics read at reset)."""
        no = jnp.zeros((), bool)
        return cls(success=no, failures=jnp.zeros((failures,), bool), fell=no, nan=no, timeout=no)

    @property
    def failed(self) -> jax.Array:
        return jnp.any(self.failures) | self.fell | self.nan

    @property
    def done(self) -> jax.Array:
        return self.failed | self.success | self.timeout


@dataclass(frozen=True)
class CommonFailures:
    """The failures every skill shares, and the precedence rules of the module docstring."""

    root_body: int
    fall_height: float
    """Fell below this root height (m); <= 0: the robot cannot fall."""
    timeout_steps: int

    @classmethod
    def for_skill(cls, robot: ir.Robot, skill: ir.Skill, tables: SceneTables) -> CommonFailures:
        return cls(
            root_body=tables.bodies[tables.root_body],
            fall_height=robot.fall_height,
            timeout_steps=skill.timeout_steps,
        )

    @property
    def can_fall(self) -> bool:
        return self.fall_height > 0

    def fell(self, inputs: TermInputs) -> jax.Array:
        if not self.can_fall:
            return jnp.zeros((), dtype=bool)
        return inputs.body_pos[self.root_body, 2] < self.fall_height

    @staticmethod
    def diverged(qpos: jax.Array, qvel: jax.Array) -> jax.Array:
        return ~(jnp.all(jnp.isfinite(qpos)) & jnp.all(jnp.isfinite(qvel)))

    def ending(
        self, success: jax.Array, failures: jax.Array, inputs: TermInputs, diverged: jax.Array, steps: jax.Array
    ) -> Ending:
        """The episode's ending after a step, from the skill's own (dwell-timed) success and
        failure flags and the common failures, with the module's precedence applied."""
        sane = ~diverged
        failures = failures & sane
        fell = self.fell(inputs) & sane
        failed = jnp.any(failures) | fell | diverged
        success = success & ~failed
        timeout = (steps >= self.timeout_steps) & ~failed & ~success
        return Ending(success=success, failures=failures, fell=fell, nan=diverged, timeout=timeout)


def scrub(tree, diverged: jax.Array):
    """`tree` with every floating leaf zeroed when the physics diverged, so that no NaN reaches
    an observation, a reward or a metric."""
    def zero(leaf: jax.Array) -> jax.Array:
        if not jnp.issubdtype(leaf.dtype, jnp.floating):
            return leaf
        return jnp.where(diverged, jnp.zeros_like(leaf), leaf)

    return jax.tree_util.tree_map(zero, tree)
