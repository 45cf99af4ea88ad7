"""Frozen skills as controllers, and the option env a parent skill is trained in.

A frozen policy is a pure `act(obs) -> action` for one env (`genhrl_dsl.train.networks.policy_fn`):
a primitive skill's action is joints (nu,) in [-1, 1], a composite skill's is a child index
(int32). A `Controller` runs one frozen skill a control step at a time and runs no physics
itself: the caller advances physics once per control step and every skill that judges that step
(a parent, the child it runs, that child's own active child) reads the same settled data through
`SkillEnv.transition`, so a deep hierarchy costs one physics step per control step.

    cstate = controller.begin(data, rng)                       # fresh counters at `data`
    action = controller.act(cstate, data)                      # the joint action (unclipped)
    cstate, ended, succeeded = controller.advance(cstate, data, clipped_action)   # `data` after physics

A primitive's state holds its skill's `SkillEnv` info (counters, last action) and observation;
it ends when its skill's episode would (success, failure, fall, nan or its timeout). A composite
holds its own info and observation, the active child's index, how many control steps that child
has run, and every child's state (one fixed pytree; `jax.lax.switch` runs the active child).
When the active child ends (its success, its failure, or `max_steps` of the child) the
composite's policy picks the next child from the composite's own observation and that child
begins afresh at the current data; the composite ends when its own skill's episode would (a
child's failure is not the composite's). Every controller state has `.info`, its own skill's
`SkillEnv` info (`info["truncation"] > 0`: it ended by its own timeout alone).

`OptionEnv` is the env of a composite skill's policy: its action is a child index and one step
runs that child (in `jax.lax.while_loop`, one control step at a time; jit- and vmap-safe, under
vmap the finished envs are masked) until the child ends, the child has run its `max_steps`, or
the parent's own episode ends. The step's reward is the sum of the parent's per-control-step
rewards, its obs, done and metrics are the parent's after the last control step, and
`info["control_steps"]` (int32) counts the control steps simulated (0 after `reset`). Every
other info key is the parent's, so brax's wrappers work on it unchanged.

    env = option_env(envs, acts, "reach_a_then_b")   # children built from the program, frozen
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Callable, Mapping, NamedTuple, Protocol, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message="JAXopt is no longer maintained", category=DeprecationWarning)
    from brax.envs.base import Env, State

from genhrl_dsl.compile.mjx_quiet import mjx
from genhrl_dsl.env import physics
from genhrl_dsl.env.skill_env import SkillEnv, TaskBuild

Observation = dict[str, jax.Array]
Act = Callable[[Observation], jax.Array]
"""A frozen policy for one env: joints (nu,) in [-1, 1] for a primitive, a child index for a composite."""


@struct.dataclass
class PrimitiveState:
    info: dict[str, jax.Array]
    """The skill's `SkillEnv` info: elapsed steps, dwell counters, last action."""
    obs: Observation
    """The skill's observation of the data it last began or advanced at (what `act` reads)."""


@struct.dataclass
class CompositeState:
    info: dict[str, jax.Array]
    """The composite skill's own `SkillEnv` info."""
    obs: Observation
    """The composite's own observation, which its policy picks children from."""
    active: jax.Array
    """() int32: the index of the running child."""
    child_steps: jax.Array
    """() int32: control steps the running child has run."""
    children: tuple[Any, ...]
    """Every child's controller state; only the running child's is current."""
    rng: jax.Array
    """Keys for the children that begin later."""


class Controller(Protocol):
    """A frozen skill, run one control step at a time (see the module docstring)."""

    env: SkillEnv

    def begin(self, data: mjx.Data, rng: jax.Array) -> Any: ...

    def act(self, cstate: Any, data: mjx.Data) -> jax.Array: ...

    def advance(self, cstate: Any, data: mjx.Data, action: jax.Array) -> tuple[Any, jax.Array, jax.Array]: ...


@dataclass(frozen=True)
class PrimitiveController:
    env: SkillEnv
    policy: Act

    def begin(self, data: mjx.Data, rng: jax.Array) -> PrimitiveState:
        state = self.env.begin(data, rng)
        return PrimitiveState(info=state.info, obs=state.obs)

    def act(self, cstate: PrimitiveState, data: mjx.Data) -> jax.Array:
        """The skill's joint action at `data` (its observation is cached in `cstate`)."""
        return jnp.asarray(self.policy(cstate.obs), jnp.float32)

    def advance(self, cstate: PrimitiveState, data: mjx.Data, action: jax.Array) -> tuple[PrimitiveState, jax.Array, jax.Array]:
        state = self.env.transition(cstate.info, data, action)
        return PrimitiveState(info=state.info, obs=state.obs), state.done > 0, state.metrics["success"] > 0


@dataclass(frozen=True)
class CompositeController:
    env: SkillEnv
    policy: Act
    children: tuple[Controller, ...]
    max_steps: tuple[int, ...]

    def begin(self, data: mjx.Data, rng: jax.Array) -> CompositeState:
        rng, own_key, *child_keys = jax.random.split(rng, 2 + len(self.children))
        own = self.env.begin(data, own_key)
        return CompositeState(
            info=own.info,
            obs=own.obs,
            active=self._pick(own.obs),
            child_steps=jnp.zeros((), jnp.int32),
            children=tuple(child.begin(data, key) for child, key in zip(self.children, child_keys)),
            rng=rng,
        )

    def act(self, cstate: CompositeState, data: mjx.Data) -> jax.Array:
        return switch_act(self.children, cstate.active, cstate.children, data)

    def advance(self, cstate: CompositeState, data: mjx.Data, action: jax.Array) -> tuple[CompositeState, jax.Array, jax.Array]:
        own = self.env.transition(cstate.info, data, action)
        children, child_ended, _ = switch_advance(self.children, cstate.active, cstate.children, data, action)
        child_steps = cstate.child_steps + 1
        child_ended = child_ended | (child_steps >= jnp.asarray(self.max_steps, jnp.int32)[cstate.active])
        rng, key = jax.random.split(cstate.rng)
        following = self._pick(own.obs)
        children = jax.lax.cond(
            child_ended,
            lambda: switch_begin(self.children, following, children, data, key),
            lambda: children,
        )
        cstate = CompositeState(
            info=own.info,
            obs=own.obs,
            active=jnp.where(child_ended, following, cstate.active),
            child_steps=jnp.where(child_ended, 0, child_steps).astype(jnp.int32),
            children=children,
            rng=rng,
        )
        return cstate, own.done > 0, own.metrics["success"] > 0

    def _pick(self, obs: Observation) -> jax.Array:
        return child_index(self.policy(obs), len(self.children))


def primitive_controller(env: SkillEnv, act: Act) -> PrimitiveController:
    return PrimitiveController(env=env, policy=act)


def composite_controller(env: SkillEnv, act: Act, children: tuple[Controller, ...], max_steps: tuple[int, ...]) -> CompositeController:
    _check_children(children, max_steps, env.build)
    return CompositeController(env=env, policy=act, children=tuple(children), max_steps=tuple(int(n) for n in max_steps))


def skill_controller(envs: Mapping[str, SkillEnv], acts: Mapping[str, Act], name: str) -> Controller:
    """The controller of skill `name` and, for a composite, of all its descendants, each child
    limited to its skill's `timeout_steps`. `envs` holds a `SkillEnv` of every skill involved
    (one `TaskBuild`), `acts` their frozen policies."""
    env = envs[name]
    if env.skill.is_primitive:
        return primitive_controller(env, acts[name])
    children = tuple(skill_controller(envs, acts, child) for child in env.skill.children)
    return composite_controller(env, acts[name], children, tuple(c.env.skill.timeout_steps for c in children))


def option_env(envs: Mapping[str, SkillEnv], acts: Mapping[str, Act], name: str) -> OptionEnv:
    """The option env of composite skill `name`: its children frozen with their `acts`."""
    parent = envs[name]
    if parent.skill.is_primitive:
        raise ValueError(f"skill `{name}` has no children to choose from")
    children = tuple(skill_controller(envs, acts, child) for child in parent.skill.children)
    return OptionEnv(parent, children, tuple(c.env.skill.timeout_steps for c in children))


def child_index(choice: jax.Array, children: int) -> jax.Array:
    """A policy's child choice as a valid () int32 index."""
    return jnp.clip(jnp.asarray(choice).reshape(()).astype(jnp.int32), 0, children - 1)


# ------------------------------------------------------------ running one of several controllers


def switch_act(controllers: Sequence[Controller], index: jax.Array, cstates: tuple, data: mjx.Data) -> jax.Array:
    """The joint action of `controllers[index]`."""
    branches = [lambda states, k=k: controllers[k].act(states[k], data) for k in range(len(controllers))]
    return jax.lax.switch(index, branches, cstates)


def switch_advance(
    controllers: Sequence[Controller], index: jax.Array, cstates: tuple, data: mjx.Data, action: jax.Array
) -> tuple[tuple, jax.Array, jax.Array]:
    """`controllers[index]` advanced (the others' states as they were), and its (ended, succeeded)."""
    def branch(k: int):
        def advance(states: tuple) -> tuple[tuple, jax.Array, jax.Array]:
            state, ended, succeeded = controllers[k].advance(states[k], data, action)
            return states[:k] + (state,) + states[k + 1:], ended, succeeded
        return advance

    return jax.lax.switch(index, [branch(k) for k in range(len(controllers))], cstates)


def switch_begin(controllers: Sequence[Controller], index: jax.Array, cstates: tuple, data: mjx.Data, rng: jax.Array) -> tuple:
    """`controllers[index]` begun afresh at `data` (the others' states as they were)."""
    def branch(k: int):
        return lambda states: states[:k] + (controllers[k].begin(data, rng),) + states[k + 1:]

    return jax.lax.switch(index, [branch(k) for k in range(len(controllers))], cstates)


# ------------------------------------------------------------ the option env


class _Option(NamedTuple):
    """The while loop's carry: the parent's state after the last control step (its reward is the
    running sum), the children's states, the control steps run, whether the child ended."""

    parent: State
    children: tuple
    steps: jax.Array
    child_ended: jax.Array


class OptionEnv(Env):
    """A composite skill's env whose actions are child indices (see the module docstring)."""

    def __init__(self, parent: SkillEnv, children: tuple[Controller, ...], max_steps: tuple[int, ...]) -> None:
        _check_children(children, max_steps, parent.build)
        self.parent = parent
        self.children = tuple(children)
        self.max_steps = np.asarray(max_steps, np.int32)

    @property
    def observation_size(self) -> dict[str, tuple[int]]:
        return self.parent.observation_size

    @property
    def action_size(self) -> int:
        return len(self.children)

    @property
    def backend(self) -> str:
        return self.parent.backend

    @property
    def dt(self) -> float:
        """One control step; an option lasts `info["control_steps"]` of them."""
        return self.parent.dt

    @property
    def reward_range(self) -> tuple[float, float] | None:
        """Bounds of one option's reward: the parent's per-step bounds summed over 1 to the
        longest child's `max_steps` control steps."""
        bounds = self.parent.reward_range
        if bounds is None:
            return None
        longest = int(self.max_steps.max())
        return min(bounds[0], bounds[0] * longest), max(bounds[1], bounds[1] * longest)

    def reset(self, rng: jax.Array) -> State:
        state = self.parent.reset(rng)
        return state.replace(info={**state.info, "control_steps": jnp.zeros((), jnp.int32)})

    def step(self, state: State, action: jax.Array) -> State:
        parent, children = self.parent, self.children
        child = child_index(action, len(children))
        limit = jnp.asarray(self.max_steps)[child]
        keys = jax.random.split(jax.random.fold_in(state.info["rng"], state.info["elapsed_steps"]), len(children))
        zero = jnp.zeros((), jnp.float32)
        start = _Option(
            parent=state.replace(reward=zero, done=zero),
            children=tuple(c.begin(state.pipeline_state, key) for c, key in zip(children, keys)),
            steps=jnp.zeros((), jnp.int32),
            child_ended=jnp.zeros((), bool),
        )

        def running(option: _Option) -> jax.Array:
            return ~option.child_ended & (option.parent.done == 0) & (option.steps < limit)

        def control_step(option: _Option) -> _Option:
            data = option.parent.pipeline_state
            action = jnp.clip(switch_act(children, child, option.children, data), -1.0, 1.0)
            data = physics.control_step(parent.model, data, parent.joint_targets(action), parent.substeps)
            after = parent.transition(option.parent.info, data, action)
            child_states, child_ended, _ = switch_advance(children, child, option.children, data, action)
            return _Option(
                parent=after.replace(reward=option.parent.reward + after.reward),
                children=child_states,
                steps=option.steps + 1,
                child_ended=child_ended,
            )

        end = jax.lax.while_loop(running, control_step, start)
        return end.parent.replace(info={**end.parent.info, "control_steps": end.steps})


def _check_children(children: Sequence[Controller], max_steps: Sequence[int], build: TaskBuild) -> None:
    if not children:
        raise ValueError("a composite needs at least one child")
    if len(children) != len(max_steps):
        raise ValueError(f"{len(children)} children but {len(max_steps)} step limits")
    if any(int(n) < 1 for n in max_steps):
        raise ValueError("every child needs a step limit of at least 1")
    if any(child.env.build is not build for child in children):
        raise ValueError("a skill and its children must come from one TaskBuild (they share the physics data)")
