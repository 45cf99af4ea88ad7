"""Zero-shot composition: frozen skills run one after another, or the task policy, on the obstacles.

The obstacles are the children of the root skill (the standard course: its level-1 skills;
examples/03: reach_a, reach_b). Every control step of an episode is judged by each obstacle's
own success predicate with its own dwell counters (`SkillEnv.transition` of the obstacle's env,
counters started at the episode's start and never restarted, so an obstacle's timeout does not
interrupt its clock), recording whether and at which control step it first fired. Completing
obstacles 1..k means all of them fired, in order (first-fired steps non-decreasing).

    rollouts = run_sequence(envs, acts, episodes=64, seed=0)   # the obstacles' own skills in order
    rollouts = run_policy(envs, acts, episodes=64, seed=0)     # the root's task policy drives
    rollouts = run_flat(envs, flat_act, episodes=64, seed=0)   # the flat baseline drives
    cumulative_completion(rollouts.fired, rollouts.first_step)  # == rollouts.completion()

`envs` maps every skill involved to its `SkillEnv` (all of one `TaskBuild`), `acts` maps skills
to their frozen policies (`genhrl_dsl.train.networks.policy_fn`); composite skills run with
their children through `genhrl_dsl.train.options.skill_controller`.

`run_sequence` starts each episode at `envs[sequence[0]].reset` (pass envs without banks for the
default pose with noise) and runs the sequence's skills one after another, each from where the
previous one ended, until it ends (its success, failure or timeout, i.e. at most its
`timeout_steps`). A failure (a spec failure, a fall or a diverged state) ends the episode; a
timeout hands over to the next skill; the episode also ends when the last skill ends or after
`max_steps` control steps in all (default: the sequence's timeouts summed). `run_policy` is the
same with the root skill's own composite controller as the only skill (`max_steps` default: the
root's timeout). Both are pure, jitted and vmapped over episodes; episode `i` starts from key
`jax.random.split(PRNGKey(seed), episodes)[i]`, and the replay (`record=True`) is episode 0's
qpos at every control step from its start (run again, unbatched, with the same key).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, NamedTuple, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from genhrl_dsl.check import ir
from genhrl_dsl.compile.mjx_quiet import mjx
from genhrl_dsl.env import physics
from genhrl_dsl.env.skill_env import SkillEnv
from genhrl_dsl.train.options import Act, Controller, primitive_controller, skill_controller, switch_act, switch_advance, switch_begin


@dataclass(frozen=True)
class Rollouts:
    """What a composition run measured, as numpy arrays over episodes."""

    obstacles: tuple[str, ...]
    fired: np.ndarray
    """(episodes, obstacles) bool: the obstacle's success fired during the episode."""
    first_step: np.ndarray
    """(episodes, obstacles) int32: the control step (1 = the first) at which it first fired; -1 if never."""
    steps: np.ndarray
    """(episodes,) int32: control steps the episode ran."""
    succeeded: np.ndarray
    """(episodes,) bool: the last skill of the sequence (the root, for `run_policy`) ended in success."""
    ctrl_dt: float
    replay: np.ndarray | None = None
    """(steps[0] + 1, nq) float32: episode 0's qpos at its start and after every control step."""

    def completion(self) -> np.ndarray:
        return cumulative_completion(self.fired, self.first_step)

    def completion_of(self, episodes: slice) -> np.ndarray:
        """The cumulative completion of a block of the episodes (one evaluation seed)."""
        return cumulative_completion(self.fired[episodes], self.first_step[episodes])


def root_of(program: ir.Program) -> str:
    """The task's root skill: the program's only root."""
    if len(program.roots) != 1:
        raise ValueError(f"the program has {len(program.roots)} root skills ({', '.join(program.roots)}); name one")
    return program.roots[0]


def obstacles_of(program: ir.Program, root: str | None = None) -> tuple[str, ...]:
    """The obstacles of a task: the root skill's children (the root itself when it has none)."""
    skill = program.skill(root or root_of(program))
    return skill.children or (skill.name,)


def run_sequence(
    envs: Mapping[str, SkillEnv],
    acts: Mapping[str, Act],
    *,
    sequence: Sequence[str] | None = None,
    obstacles: Sequence[str] | None = None,
    episodes: int,
    seed: int = 0,
    max_steps: int | None = None,
    record: bool = False,
) -> Rollouts:
    """The skills of `sequence` (default: the obstacles) run one after another, zero shot."""
    program = _program(envs)
    obstacles = tuple(obstacles or obstacles_of(program))
    sequence = tuple(sequence or obstacles)
    if not sequence:
        raise ValueError("the sequence needs at least one skill")
    controllers = tuple(skill_controller(envs, acts, name) for name in sequence)
    limit = max_steps if max_steps is not None else sum(program.skill(name).timeout_steps for name in sequence)
    return _run(envs[sequence[0]], controllers, tuple(envs[o] for o in obstacles), obstacles, episodes, seed, limit, record)


def run_policy(
    envs: Mapping[str, SkillEnv],
    acts: Mapping[str, Act],
    *,
    root: str | None = None,
    obstacles: Sequence[str] | None = None,
    episodes: int,
    seed: int = 0,
    max_steps: int | None = None,
    record: bool = False,
) -> Rollouts:
    """The root skill's task policy (`acts[root]`) drives, choosing among its frozen children."""
    root = root or root_of(_program(envs))
    return _run_root(envs, skill_controller(envs, acts, root), root, obstacles, episodes, seed, max_steps, record)


def run_flat(
    envs: Mapping[str, SkillEnv],
    act: Act,
    *,
    root: str | None = None,
    obstacles: Sequence[str] | None = None,
    episodes: int,
    seed: int = 0,
    max_steps: int | None = None,
    record: bool = False,
) -> Rollouts:
    """A flat policy over joint targets (`genhrlc train --flat`) drives the root skill's env."""
    root = root or root_of(_program(envs))
    return _run_root(envs, primitive_controller(envs[root], act), root, obstacles, episodes, seed, max_steps, record)


def _run_root(envs, controller: Controller, root: str, obstacles, episodes: int, seed: int, max_steps: int | None, record: bool) -> Rollouts:
    """One controller drives the root skill's episode (default limit: the root's timeout)."""
    program = _program(envs)
    obstacles = tuple(obstacles or obstacles_of(program, root))
    limit = max_steps if max_steps is not None else program.skill(root).timeout_steps
    return _run(envs[root], (controller,), tuple(envs[o] for o in obstacles), obstacles, episodes, seed, limit, record)


def cumulative_completion(fired: np.ndarray, first_step: np.ndarray) -> np.ndarray:
    """(obstacles,) float: entry k is the fraction of episodes in which obstacles 1..k+1 all
    fired in order (each first fired no earlier than the one before it)."""
    fired, first_step = np.asarray(fired, bool), np.asarray(first_step)
    in_order = np.ones_like(fired)
    in_order[:, 1:] = first_step[:, 1:] >= first_step[:, :-1]
    chained = np.logical_and.accumulate(fired & in_order, axis=1)
    return chained.mean(axis=0)


# ------------------------------------------------------------ the episode loop


class _Episode(NamedTuple):
    data: mjx.Data
    stage: jax.Array
    """() int32: the index of the running controller in the sequence."""
    controllers: tuple
    monitors: tuple
    """Each obstacle's `SkillEnv` info (its dwell counters)."""
    fired: jax.Array
    first_step: jax.Array
    steps: jax.Array
    done: jax.Array
    succeeded: jax.Array
    rng: jax.Array
    """The episode's key, for the controllers that begin later."""
    trajectory: jax.Array | None


def _run(
    start: SkillEnv,
    controllers: tuple[Controller, ...],
    monitors: tuple[SkillEnv, ...],
    obstacles: tuple[str, ...],
    episodes: int,
    seed: int,
    max_steps: int,
    record: bool,
) -> Rollouts:
    if episodes < 1 or max_steps < 1:
        raise ValueError("a composition run needs at least one episode of at least one step")
    keys = jax.random.split(jax.random.PRNGKey(seed), episodes)
    episode = _episode_fn(start, controllers, monitors, max_steps)
    batch = jax.jit(jax.vmap(lambda key: episode(key, record=False)))(keys)
    replay = None
    if record:
        single = jax.jit(lambda key: episode(key, record=True))(keys[0])
        replay = np.asarray(single.trajectory)[: int(single.steps) + 1]
    return Rollouts(
        obstacles=obstacles,
        fired=np.asarray(batch.fired),
        first_step=np.asarray(batch.first_step),
        steps=np.asarray(batch.steps),
        succeeded=np.asarray(batch.succeeded),
        ctrl_dt=float(start.ctrl_dt),
        replay=replay,
    )


def _episode_fn(start: SkillEnv, controllers: tuple[Controller, ...], monitors: tuple[SkillEnv, ...], max_steps: int):
    last = len(controllers) - 1
    model, substeps = start.model, start.substeps

    def control_step(episode: _Episode) -> _Episode:
        data = episode.data
        action = jnp.clip(switch_act(controllers, episode.stage, episode.controllers, data), -1.0, 1.0)
        data = physics.control_step(model, data, start.joint_targets(action), substeps)
        states, ended, succeeded = switch_advance(controllers, episode.stage, episode.controllers, data, action)
        timed_out = _timed_out(episode.stage, states)
        failed = ended & ~succeeded & ~timed_out
        hand_over = ended & ~failed & (episode.stage < last)
        following = jnp.minimum(episode.stage + 1, last)
        key = jax.random.fold_in(episode.rng, episode.steps)
        states = jax.lax.cond(hand_over, lambda: switch_begin(controllers, following, states, data, key), lambda: states)

        steps = episode.steps + 1
        judged = [env.transition({**info, "ended": jnp.zeros_like(info["ended"])}, data, action) for env, info in zip(monitors, episode.monitors)]
        hits = jnp.stack([state.metrics["success"] > 0 for state in judged])
        trajectory = None if episode.trajectory is None else episode.trajectory.at[steps].set(data.qpos)
        return _Episode(
            data=data,
            stage=jnp.where(hand_over, following, episode.stage),
            controllers=states,
            monitors=tuple(state.info for state in judged),
            fired=episode.fired | hits,
            first_step=jnp.where(hits & ~episode.fired, steps, episode.first_step),
            steps=steps,
            done=failed | (ended & (episode.stage == last)) | (steps >= max_steps),
            succeeded=ended & succeeded & (episode.stage == last),
            rng=episode.rng,
            trajectory=trajectory,
        )

    def episode(key: jax.Array, *, record: bool) -> _Episode:
        reset_key, controller_key, monitor_key, rng = jax.random.split(key, 4)
        data = start.reset(reset_key).pipeline_state
        controller_keys = jax.random.split(controller_key, len(controllers))
        monitor_keys = jax.random.split(monitor_key, len(monitors))
        trajectory = jnp.zeros((max_steps + 1,) + data.qpos.shape, data.qpos.dtype).at[0].set(data.qpos) if record else None
        first = _Episode(
            data=data,
            stage=jnp.zeros((), jnp.int32),
            controllers=tuple(c.begin(data, k) for c, k in zip(controllers, controller_keys)),
            monitors=tuple(env.begin(data, k).info for env, k in zip(monitors, monitor_keys)),
            fired=jnp.zeros((len(monitors),), bool),
            first_step=jnp.full((len(monitors),), -1, jnp.int32),
            steps=jnp.zeros((), jnp.int32),
            done=jnp.zeros((), bool),
            succeeded=jnp.zeros((), bool),
            rng=rng,
            trajectory=trajectory,
        )
        return jax.lax.while_loop(lambda e: ~e.done, control_step, first)

    return episode


def _timed_out(stage: jax.Array, states: tuple) -> jax.Array:
    """Whether the running controller's skill ended by its own timeout alone."""
    branches = [lambda s, k=k: s[k].info["truncation"] > 0 for k in range(len(states))]
    return jax.lax.switch(stage, branches, states)


def _program(envs: Mapping[str, SkillEnv]) -> ir.Program:
    builds = {id(env.build): env.build for env in envs.values()}
    if len(builds) != 1:
        raise ValueError("the skill envs must come from one TaskBuild")
    return next(iter(builds.values())).program
