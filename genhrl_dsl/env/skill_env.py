"""The brax-compatible environment of one skill, compiled from a checked spec.

    env = make_env(program, "reach")              # or SkillEnv(build_task(program), "reach")
    state = env.reset(jax.random.PRNGKey(0))      # jitted; vmap it for a batch
    state = env.step(state, action)               # pure: jit/vmap/scan it

`reset` starts from the default pose (keyframe qpos with uniform noise of the robot's
`keyframe_noise` on every hinge and slide joint of the robot, zero velocity, objects where the
spec puts them) or, with a bank, from a uniformly sampled bank entry without noise. `step`
sets position targets `keyframe ctrl + action_scale * clip(action, -1, 1)`, runs `substeps`
physics steps (`genhrl_dsl.env.physics`, which leaves every field consistent with the new
qpos/qvel), gathers `TermInputs` once, and evaluates the skill's compiled terms, success and
failures and the common failures (`genhrl_dsl.env.failures` states the dwell semantics and the
precedence rules).

`State` is brax's: `pipeline_state` (mjx.Data), `obs` (`state`, `privileged_state` as the
manifest lays them out), `reward` (sum of the terms: each `sign * weight * clip(value / scale)
* ctrl_dt`, 0 when gated off), `done` (1.0 on success, failure or timeout), `metrics` and
`info`. All episode state lives in `info`:

- `elapsed_steps` (int32): control steps since reset;
- `success_dwell` (int32), `failure_dwell` (int32, one per spec failure): the dwell counters;
- `last_action` (nu,): the clipped action of the last step (zeros at reset);
- `rng`: the reset key's successor, for a trainer's own resets;
- `truncation` (float): 1.0 when the episode ended by timeout alone (bootstrap the value there);
- `ended` (float): 1.0 after the step that ended the episode. brax's `AutoResetWrapper`
  zeroes `done` and swaps in the first state but not `info`, so the next step reads `ended` to
  restart the counters. (Do not also wrap in brax's `EpisodeWrapper` with `timeout_steps`: it
  overwrites `truncation` with 0 wherever `done` is already set.)

`metrics`: `reward/<term>` per term, `success`, `failure` (a spec failure, `fell` or `nan`),
`failure/<name>` per spec failure, `fell`, `nan`, `timeout`; all float32, 0 at reset. A non-finite physics
state zeroes the observation, the reward and every reward metric and ends the episode with
`nan`; the diverged `pipeline_state` is kept for inspection (a reset replaces it).

For a skill with children the env is the same: the actions are joint targets (its frozen
children produce them) and the reward is the skill's own terms; choosing children belongs to
the trainer's option layer.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from genhrl_dsl.compile.mjx_quiet import mjx

with warnings.catch_warnings():
    # brax.envs imports its generalized pipeline, which imports the unmaintained jaxopt.
    warnings.filterwarnings("ignore", message="JAXopt is no longer maintained", category=DeprecationWarning)
    from brax.envs.base import Env, State

from genhrl_dsl.check import ir
from genhrl_dsl.compile import CompiledScene, Manifest, build_model, make_manifest
from genhrl_dsl.compile.lookup import SceneTables, skill_scope
from genhrl_dsl.compile.state import TermInputs, gather
from genhrl_dsl.compile.terms import CompiledFunction, compile_predicate, compile_term
from genhrl_dsl.diagnostics import Diagnostic
from genhrl_dsl.env import physics
from genhrl_dsl.env.banks import StateBank
from genhrl_dsl.env.failures import CommonFailures, Ending, advance_dwell, dwell_fired, scrub
from genhrl_dsl.env.observations import make_observer, observation_sizes


@dataclass(frozen=True)
class TaskBuild:
    """What every skill env of one spec shares: the checked program, its scene, its manifest."""

    program: ir.Program
    scene: CompiledScene
    manifest: Manifest


class SceneNotRealisable(Exception):
    """The scene compiler stopped with diagnostics (GH8xx); they carry the spec locations."""

    def __init__(self, diagnostics: tuple[Diagnostic, ...]) -> None:
        super().__init__("; ".join(d.message for d in diagnostics))
        self.diagnostics = diagnostics


def build_task(program: ir.Program, *, spec_dir: Path | None = None, skill: str | None = None) -> TaskBuild:
    """Compile the program's scene and manifest once, for the envs that share them: every skill's
    (all contact pairs), or with `skill` those of `skill`'s contact scope (`skill_scope`: the
    robot meets only the objects it and its descendants observe or read)."""
    scope = skill_scope(program, skill) if skill is not None else None
    build = build_model(program, spec_dir=spec_dir, contact_scope=scope)
    if build.scene is None:
        raise SceneNotRealisable(build.diagnostics)
    return TaskBuild(program=program, scene=build.scene, manifest=make_manifest(program, build.scene.tables))


def make_env(program: ir.Program, skill: str, *, bank: StateBank | None = None, spec_dir: Path | None = None) -> SkillEnv:
    """The env of one skill, compiling what it needs; raises `SceneNotRealisable`."""
    return SkillEnv(build_task(program, spec_dir=spec_dir), skill, bank=bank)


class SkillEnv(Env):
    """One skill's environment (see the module docstring). Holds constants only."""

    def __init__(self, build: TaskBuild, skill_name: str, *, bank: StateBank | None = None) -> None:
        program, tables = build.program, build.scene.tables
        self.build = build
        self.skill = program.skill(skill_name)
        self.layout = build.manifest.skill(skill_name)
        self.tables = tables
        self.model = mjx.put_model(build.scene.model)
        physics.integrator_of(self.model)
        self.bank = _checked_bank(bank, tables.nq, tables.nv)
        self.ctrl_dt = program.robot.ctrl_dt
        self.substeps = tables.substeps
        self.action_scale = program.robot.action_scale
        self.default_qpos = jnp.asarray(tables.keyframe_qpos, jnp.float32)
        self.default_ctrl = jnp.asarray(tables.keyframe_ctrl, jnp.float32)
        self.noise = jnp.asarray(_noise_scale(program.robot, tables), jnp.float32)
        self.terms: tuple[CompiledFunction, ...] = tuple(compile_term(t, tables, self.ctrl_dt) for t in self.skill.terms)
        self.success = compile_predicate(self.skill.success, tables) if self.skill.success is not None else None
        self.failures = tuple(compile_predicate(f, tables) for f in self.skill.failures)
        self.success_dwell_steps = self.skill.success.dwell_steps if self.skill.success is not None else 0
        self.failure_dwell_steps = np.asarray([f.dwell_steps for f in self.skill.failures], np.int32)
        self.common = CommonFailures.for_skill(program.robot, self.skill, tables)
        self.observe = make_observer(program, self.layout, tables)
        self._reset = jax.jit(self._start)

    # ------------------------------------------------------------ brax's Env interface

    @property
    def observation_size(self) -> dict[str, tuple[int]]:
        return observation_sizes(self.layout)

    @property
    def action_size(self) -> int:
        return self.tables.nu

    @property
    def backend(self) -> str:
        return "mjx"

    @property
    def reward_range(self) -> tuple[float, float] | None:
        """Bounds of one step's reward (the checker's per-second bounds times `ctrl_dt`), or None."""
        bounds = self.skill.reward_range
        return None if bounds is None else (bounds[0] * self.ctrl_dt, bounds[1] * self.ctrl_dt)

    @property
    def dt(self) -> float:
        return self.ctrl_dt

    def reset(self, rng: jax.Array) -> State:
        return self._reset(rng)

    def step(self, state: State, action: jax.Array) -> State:
        action = jnp.clip(jnp.asarray(action, jnp.float32), -1.0, 1.0)
        data = physics.control_step(self.model, state.pipeline_state, self.joint_targets(action), self.substeps)
        return self.transition(state.info, data, action)

    # ------------------------------------------------------------ pieces of a step

    def joint_targets(self, action: jax.Array) -> jax.Array:
        """Position targets of a clipped action: the keyframe's controls plus the scaled action."""
        return self.default_ctrl + self.action_scale * action

    def transition(self, info: dict[str, jax.Array], data: mjx.Data, action: jax.Array) -> State:
        """The state after a control step that reached the settled `data` under the clipped
        `action`: this skill's observation, reward, dwell counters and ending. No physics runs
        here, so a trainer can advance physics once and judge it by several skills (a parent
        and the child it is running)."""
        restart = info["ended"] > 0  # the previous step ended the episode: count afresh
        inputs = gather(self.tables, data, action)
        diverged = self.common.diverged(data.qpos, data.qvel)
        steps = jnp.where(restart, 0, info["elapsed_steps"]) + 1
        success_dwell = advance_dwell(jnp.where(restart, 0, info["success_dwell"]), self._success_holds(inputs))
        failure_dwell = advance_dwell(jnp.where(restart, 0, info["failure_dwell"]), self._failures_hold(inputs))
        ending = self.common.ending(
            success=dwell_fired(success_dwell, self.success_dwell_steps),
            failures=dwell_fired(failure_dwell, self.failure_dwell_steps),
            inputs=inputs, diverged=diverged, steps=steps,
        )
        rewards = scrub([term(inputs).astype(jnp.float32) for term in self.terms], diverged)
        done = ending.done.astype(jnp.float32)
        return State(
            pipeline_state=data,
            obs=scrub(self.observe(inputs, action), diverged),
            reward=sum(rewards, jnp.zeros((), jnp.float32)),
            done=done,
            metrics=self._metrics(rewards, ending),
            info={
                **info,
                "elapsed_steps": steps.astype(jnp.int32),
                "success_dwell": success_dwell,
                "failure_dwell": failure_dwell,
                "last_action": action,
                "truncation": ending.timeout.astype(jnp.float32),
                "ended": done,
            },
        )

    def _metrics(self, rewards: list[jax.Array], ending: Ending) -> dict[str, jax.Array]:
        metrics = {f"reward/{term.name}": reward for term, reward in zip(self.skill.terms, rewards)}
        metrics |= {"success": ending.success, "failure": ending.failed}
        metrics |= {f"failure/{f.name}": ending.failures[k] for k, f in enumerate(self.skill.failures)}
        metrics |= {"fell": ending.fell, "nan": ending.nan, "timeout": ending.timeout}
        return {name: jnp.asarray(value, jnp.float32) for name, value in metrics.items()}

    # ------------------------------------------------------------ episode start

    def initial_qpos_qvel(self, rng: jax.Array) -> tuple[jax.Array, jax.Array]:
        """A start state: a bank entry, or the default pose with joint noise."""
        if self.bank is not None:
            return self.bank.sample(rng)
        noise = jax.random.uniform(rng, self.default_qpos.shape, jnp.float32, -1.0, 1.0) * self.noise
        return self.default_qpos + noise, jnp.zeros((self.tables.nv,), jnp.float32)

    def start_from(self, qpos: jax.Array, qvel: jax.Array, rng: jax.Array) -> State:
        """A fresh episode at the physical state (qpos, qvel); counters at zero."""
        data = mjx.make_data(self.model).replace(qpos=qpos, qvel=qvel, ctrl=self.default_ctrl)
        return self.begin(physics.settle(self.model, data), rng)

    def begin(self, data: mjx.Data, rng: jax.Array) -> State:
        """A fresh episode of this skill at the settled `data`, as it is (mid-motion when a parent
        hands over to this skill): counters and last action at zero, no physics."""
        action = jnp.zeros((self.tables.nu,), jnp.float32)
        inputs = gather(self.tables, data, action)
        diverged = self.common.diverged(data.qpos, data.qvel)
        zero = jnp.zeros((), jnp.float32)
        return State(
            pipeline_state=data,
            obs=scrub(self.observe(inputs, action), diverged),
            reward=zero,
            done=zero,
            metrics=self._metrics([zero] * len(self.terms), Ending.none(len(self.failures))),
            info={
                "elapsed_steps": jnp.zeros((), jnp.int32),
                "success_dwell": jnp.zeros((), jnp.int32),
                "failure_dwell": jnp.zeros((len(self.failures),), jnp.int32),
                "last_action": action,
                "rng": rng,
                "truncation": zero,
                "ended": zero,
            },
        )

    def _start(self, rng: jax.Array) -> State:
        rng, start = jax.random.split(rng)
        qpos, qvel = self.initial_qpos_qvel(start)
        return self.start_from(qpos, qvel, rng)

    def _success_holds(self, inputs: TermInputs) -> jax.Array:
        if self.success is None:
            return jnp.zeros((), bool)
        return self.success(inputs)

    def _failures_hold(self, inputs: TermInputs) -> jax.Array:
        return jnp.stack([f(inputs) for f in self.failures]) if self.failures else jnp.zeros((0,), bool)


def _noise_scale(robot: ir.Robot, tables: SceneTables) -> np.ndarray:
    """Per-qpos noise amplitude: `keyframe_noise` (rad, or m for a slide) on the robot's hinge and
    slide joints, 0 elsewhere (the root's free joint, ball joints, the objects)."""
    scale = np.zeros(tables.nq, np.float32)
    for joint in tables.joints.values():
        if joint.kind in ("hinge", "slide"):
            scale[joint.qpos] = robot.keyframe_noise
    return scale


def _checked_bank(bank: StateBank | None, nq: int, nv: int) -> StateBank | None:
    if bank is None:
        return None
    if bank.qpos.shape[1:] != (nq,) or bank.qvel.shape[1:] != (nv,):
        raise ValueError(
            f"the bank holds states of shape {bank.qpos.shape[1:]} / {bank.qvel.shape[1:]}, "
            f"the model needs ({nq},) / ({nv},)"
        )
    if int(bank.count) < 1:
        raise ValueError("the bank is empty")
    return bank
