"""Frozen-skill controllers and the option env, on the two-level point-mass reach (examples/03).

Hand-written pure policies stand in for trained ones: a primitive sets its position target on
its post (read from its own observation), a composite picks reach_b once the mass is near post
A. Where a child ends is checked against a closed form on the mass's trajectory (within 0.25 m
of the post for 26 consecutive control-step samples: a 0.5 s dwell at 0.02 s), and rewards
against the parent env stepped directly with the same actions.
"""

from __future__ import annotations

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from genhrl_dsl.check import check_path
from genhrl_dsl.env import SkillEnv, build_task, physics
from genhrl_dsl.train.options import (
    OptionEnv,
    composite_controller,
    option_env,
    primitive_controller,
    skill_controller,
)

SPEC = Path(__file__).resolve().parents[1] / "examples" / "03_two_level_reach.genhrl"
SKILLS = ("reach_a", "reach_b", "reach_a_then_b")
POSTS = {"post_a": np.array([1.2, 1.2]), "post_b": np.array([-0.6, 1.4])}
REACHED, DWELL_STEPS = 0.25, 25
CHILD_TIMEOUT, PARENT_TIMEOUT = 150, 600
KEY = jax.random.PRNGKey(3)


def make_envs() -> dict[str, SkillEnv]:
    result = check_path(SPEC, passes=False)
    assert result.program is not None, [d.message for d in result.diagnostics]
    build = build_task(result.program)
    return {name: SkillEnv(build, name) for name in SKILLS}


def reach_policy(env: SkillEnv, post: str):
    """Position target on the post: the mass's position (joint_pos; the keyframe is the origin)
    plus the post's position relative to the mass, both read from the skill's observation."""
    joints, target = env.layout.state.entry("joint_pos"), env.layout.state.entry(f"{post}.pos")

    def act(obs):
        state = obs["state"]
        position = state[joints.offset:joints.offset + 2] + state[target.offset:target.offset + 2]
        return position / env.action_scale

    return act


def stay_policy(env: SkillEnv):
    """Position target where the mass is."""
    joints = env.layout.state.entry("joint_pos")
    return lambda obs: obs["state"][joints.offset:joints.offset + 2] / env.action_scale


def pick_by_position(obs):
    """reach_b once the mass is within 0.3 m of post A, reach_a before."""
    return jnp.where(jnp.linalg.norm(obs["state"][0:2] - POSTS["post_a"]) < 0.3, 1, 0).astype(jnp.int32)


def make_acts(envs: dict[str, SkillEnv]) -> dict:
    return {
        "reach_a": reach_policy(envs["reach_a"], "post_a"),
        "reach_b": reach_policy(envs["reach_b"], "post_b"),
        "reach_a_then_b": pick_by_position,
    }


def first_dwell_completion(qpos: np.ndarray, post: str, after: int = 0) -> int:
    """The control step (1-based) at which the mass has been within REACHED of the post for
    DWELL_STEPS + 1 consecutive samples, counting samples after step `after`; 0 if never."""
    near = np.linalg.norm(qpos[:, :2] - POSTS[post], axis=1) < REACHED
    run = 0
    for step in range(after + 1, len(qpos) + 1):
        run = run + 1 if near[step - 1] else 0
        if run > DWELL_STEPS:
            return step
    return 0


@pytest.fixture(scope="module")
def envs():
    envs = make_envs()
    assert envs["reach_a"].success_dwell_steps == DWELL_STEPS
    assert envs["reach_a"].skill.timeout_steps == CHILD_TIMEOUT
    assert envs["reach_a_then_b"].skill.timeout_steps == PARENT_TIMEOUT
    return envs


@pytest.fixture(scope="module")
def option(envs):
    """Children: reach_a (limit 300), stay (limit 40: stops at the limit), stay (limit 300: stops at
    the child's own 150-step timeout)."""
    parent = envs["reach_a_then_b"]
    stay = stay_policy(envs["reach_a"])
    children = (
        primitive_controller(envs["reach_a"], reach_policy(envs["reach_a"], "post_a")),
        primitive_controller(envs["reach_a"], stay),
        primitive_controller(envs["reach_a"], stay),
    )
    env = OptionEnv(parent, children, (300, 40, 300))
    return env, jax.jit(env.reset), jax.jit(env.step)


@pytest.fixture(scope="module")
def direct(envs):
    """The parent and reach_a stepped directly (each its own `SkillEnv.step`) with reach_a's actions."""
    parent, child = envs["reach_a_then_b"], envs["reach_a"]
    act = reach_policy(child, "post_a")

    @jax.jit
    def run(key):
        start = parent.reset(key)
        begun = child.begin(start.pipeline_state, key)

        def control_step(carry, _):
            parent_state, child_state = carry
            action = jnp.clip(act(child_state.obs), -1.0, 1.0)
            parent_state, child_state = parent.step(parent_state, action), child.step(child_state, action)
            return (parent_state, child_state), dict(
                reward=parent_state.reward, qpos=parent_state.pipeline_state.qpos, obs=parent_state.obs["state"],
                child_done=child_state.done,
            )

        return jax.lax.scan(control_step, (start, begun), None, length=CHILD_TIMEOUT)[1]

    return {name: np.asarray(value) for name, value in run(KEY).items()}


def test_option_runs_the_child_until_its_dwell_completes(option, direct):
    env, reset, step = option
    state = reset(KEY)
    after = step(state, jnp.int32(0))
    steps = first_dwell_completion(direct["qpos"], "post_a")
    assert 0 < steps < CHILD_TIMEOUT
    assert int(after.info["control_steps"]) == steps
    assert int(np.argmax(direct["child_done"] > 0)) + 1 == steps
    assert float(after.reward) == pytest.approx(direct["reward"][:steps].sum(), rel=1e-5, abs=1e-6)
    np.testing.assert_allclose(np.asarray(after.pipeline_state.qpos), direct["qpos"][steps - 1], atol=1e-6)
    np.testing.assert_allclose(np.asarray(after.obs["state"]), direct["obs"][steps - 1], atol=1e-6)
    assert float(after.done) == 0.0 and int(after.info["elapsed_steps"]) == steps


def test_option_stops_at_the_child_limit_or_timeout(option):
    env, reset, step = option
    state = reset(KEY)
    assert int(state.info["control_steps"]) == 0
    limited = step(state, jnp.int32(1))
    assert int(limited.info["control_steps"]) == 40 and float(limited.done) == 0.0
    timed_out = step(limited, jnp.int32(2))
    assert int(timed_out.info["control_steps"]) == CHILD_TIMEOUT
    assert int(timed_out.info["elapsed_steps"]) == 40 + CHILD_TIMEOUT and float(timed_out.done) == 0.0


def test_parent_ending_stops_the_option(option):
    env, reset, step = option
    state = reset(KEY)
    late = state.replace(info={**state.info, "elapsed_steps": jnp.int32(PARENT_TIMEOUT - 10)})
    after = step(late, jnp.int32(2))
    assert int(after.info["control_steps"]) == 10
    assert float(after.done) == 1.0 and float(after.metrics["timeout"]) == 1.0 and float(after.info["truncation"]) == 1.0


def test_option_env_info_keeps_its_structure(option):
    env, reset, step = option
    state = reset(KEY)
    after = step(state, jnp.int32(1))
    assert env.action_size == 3 and env.observation_size == env.parent.observation_size
    assert set(state.info) == {"elapsed_steps", "success_dwell", "failure_dwell", "last_action", "rng", "truncation", "ended", "control_steps"}
    for before, now in ((state.info, after.info), (state.metrics, after.metrics)):
        assert jax.tree.structure(before) == jax.tree.structure(now)
        assert [leaf.dtype for leaf in jax.tree.leaves(before)] == [leaf.dtype for leaf in jax.tree.leaves(now)]


def test_option_env_under_jit_and_vmap_matches_single_envs(option):
    env, reset, step = option
    keys = jax.random.split(KEY, 8)
    choices = jnp.asarray([0, 1, 2, 0, 1, 2, 0, 1], jnp.int32)
    states = jax.jit(jax.vmap(env.reset))(keys)
    after = jax.jit(jax.vmap(env.step))(states, choices)
    assert after.obs["state"].shape == (8, env.observation_size["state"][0])
    assert after.reward.shape == after.done.shape == (8,)
    assert after.info["control_steps"].dtype == jnp.int32
    for leaf in jax.tree.leaves((after.obs, after.reward, after.metrics, after.pipeline_state.qpos)):
        assert np.isfinite(np.asarray(leaf)).all()
    for k in range(8):
        single = step(reset(keys[k]), choices[k])
        assert int(after.info["control_steps"][k]) == int(single.info["control_steps"])
        assert float(after.reward[k]) == pytest.approx(float(single.reward), rel=1e-5, abs=1e-6)
        np.testing.assert_allclose(np.asarray(after.pipeline_state.qpos[k]), np.asarray(single.pipeline_state.qpos), atol=1e-6)
    assert set(np.asarray(after.info["control_steps"])[[1, 2]].tolist()) == {40, CHILD_TIMEOUT}


# ---------------------------------------------------------------- composite controllers


def drive(controller, env: SkillEnv, steps: int, start=None):
    """Run a controller alone from `env.reset(KEY)` (or at rest at the qpos `start`): per control
    step the state after it."""

    @jax.jit
    def run(key):
        if start is None:
            data = env.reset(key).pipeline_state
        else:
            data = env.start_from(jnp.asarray(start, jnp.float32), jnp.zeros(env.tables.nv), key).pipeline_state

        def control_step(carry, _):
            data, cstate = carry
            action = jnp.clip(controller.act(cstate, data), -1.0, 1.0)
            data = physics.control_step(env.model, data, env.joint_targets(action), env.substeps)
            cstate, ended, succeeded = controller.advance(cstate, data, action)
            return (data, cstate), dict(active=cstate.active, child_steps=cstate.child_steps, ended=ended, succeeded=succeeded, qpos=data.qpos)

        return jax.lax.scan(control_step, (data, controller.begin(data, key)), None, length=steps)[1]

    return {name: np.asarray(value) for name, value in run(KEY).items()}


def test_composite_switches_child_when_the_active_one_succeeds(envs):
    acts = make_acts(envs)
    trace = drive(skill_controller(envs, acts, "reach_a_then_b"), envs["reach_a_then_b"], 300)
    reached_a = first_dwell_completion(trace["qpos"], "post_a")
    reached_b = first_dwell_completion(trace["qpos"], "post_b", after=reached_a)
    assert 0 < reached_a < reached_b
    np.testing.assert_array_equal(trace["active"][:reached_a - 1], 0)
    np.testing.assert_array_equal(trace["active"][reached_a - 1:reached_b - 1], 1)
    assert trace["active"][reached_b - 1] == 0  # reach_b ended far from post A: the policy picks reach_a
    assert trace["child_steps"][reached_a - 1] == 0 and trace["child_steps"][reached_a - 2] == reached_a - 1
    ended = np.flatnonzero(trace["ended"])
    assert ended[0] + 1 == reached_b and trace["succeeded"][ended[0]]


def test_composite_follows_its_policy_and_restarts_children_at_their_limit(envs):
    """Always reach_b (from post A, since the wall blocks B from the origin), limited to 10 steps:
    the child restarts every 10 steps (so its own 26-sample dwell never completes) while the
    composite's own success clock runs on and ends it."""
    acts = make_acts(envs)
    children = (skill_controller(envs, acts, "reach_a"), skill_controller(envs, acts, "reach_b"))
    parent = envs["reach_a_then_b"]
    trace = drive(composite_controller(parent, lambda obs: jnp.int32(1), children, (10, 10)), parent, 200, start=POSTS["post_a"])
    reached_b = first_dwell_completion(trace["qpos"], "post_b")
    assert DWELL_STEPS < reached_b
    np.testing.assert_array_equal(trace["active"], 1)
    np.testing.assert_array_equal(trace["child_steps"][:reached_b], np.arange(1, reached_b + 1) % 10)
    ended = np.flatnonzero(trace["ended"])
    assert ended[0] + 1 == reached_b and trace["succeeded"][ended[0]]


def test_option_env_takes_children_and_limits_from_the_program(envs):
    env = option_env(envs, make_acts(envs), "reach_a_then_b")
    assert env.action_size == 2 and tuple(env.max_steps) == (CHILD_TIMEOUT, CHILD_TIMEOUT)
    with pytest.raises(ValueError, match="no children"):
        option_env(envs, make_acts(envs), "reach_a")
