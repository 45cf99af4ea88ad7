"""The PPO trainer on the point mass: it learns a reach skill, banks only successful end states,
is deterministic for a seed, and gives the same result on 1 and 4 (host) devices.

The learning run (reach_a of examples/03, the point-mass preset) is a module fixture shared by
the tests that need a trained or compiled trainer; the multi-device comparison runs in a
subprocess, since the host device count is fixed when JAX starts.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from genhrl_dsl.check import check_path
from genhrl_dsl.env import SkillEnv, StateBank, build_task
from genhrl_dsl.train.config import PPOConfig, preset
from genhrl_dsl.train.networks import PolicySpec, policy_fn
from genhrl_dsl.train.ppo import Trainer

REPO = Path(__file__).resolve().parents[1]
SPEC = REPO / "examples" / "03_two_level_reach.genhrl"
POST_A = np.array([1.2, 1.2])  # post_a's axis in examples/03; the mass's qpos is its world x, y
SUCCESS_RADIUS = 0.25  # reach_a: dist_xy(pm, post_a) < 0.25 m for 0.5 s
MAX_UPDATES = 40
EVAL_EVERY = 5
EVAL_EPISODES = 64
BANK_CAPACITY = 20_000


def make_reach_env() -> SkillEnv:
    result = check_path(SPEC, passes=False)
    assert result.program is not None, [d.message for d in result.diagnostics]
    return SkillEnv(build_task(result.program, spec_dir=SPEC.parent), "reach_a")


def joint_spec(env: SkillEnv, config: PPOConfig) -> PolicySpec:
    return PolicySpec(
        action_kind="joints",
        action_size=env.action_size,
        observation_size={key: shape[0] for key, shape in env.observation_size.items()},
        policy_hidden=config.policy_hidden,
        value_hidden=config.value_hidden,
        normalize_observations=config.normalize_observations,
    )


def evaluate(env: SkillEnv, act, episodes: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Each of `episodes` envs runs the deterministic policy until its first ending: (ended, succeeded)."""

    @jax.jit
    def run(keys):
        def step(carry, _):
            states, finished, succeeded = carry
            states = jax.vmap(env.step)(states, jax.vmap(act)(states.obs))
            ended = states.done > 0
            succeeded = succeeded | (~finished & ended & (states.metrics["success"] > 0))
            return (states, finished | ended, succeeded), None

        start = jax.vmap(env.reset)(keys)
        none = jnp.zeros((episodes,), bool)
        (_, finished, succeeded), _ = jax.lax.scan(step, (start, none, none), length=env.skill.timeout_steps)
        return finished, succeeded

    finished, succeeded = run(jax.random.split(jax.random.PRNGKey(seed), episodes))
    return np.asarray(finished), np.asarray(succeeded)


@pytest.fixture(scope="module")
def trained():
    """reach_a trained until the deterministic policy succeeds in 90 % of the evaluation episodes
    (checked every EVAL_EVERY updates) or MAX_UPDATES ran."""
    env = make_reach_env()
    config = preset("point_mass")
    spec = joint_spec(env, config)
    start = time.perf_counter()
    trainer = Trainer(env, spec, config, devices=1)
    carry = trainer.init(0)
    bank = StateBank.empty(BANK_CAPACITY, env.tables.nq, env.tables.nv)
    history = []
    while len(history) < MAX_UPDATES:
        carry, bank, metrics = trainer.update(carry, bank)
        history.append({name: float(value) for name, value in metrics.items()})
        if len(history) % EVAL_EVERY == 0:
            finished, succeeded = evaluate(env, policy_fn(spec, trainer.policy_params(carry)), EVAL_EPISODES, seed=len(history))
            if succeeded.mean() >= 0.9:
                break
    print(
        f"\nreach_a: {len(history)} updates, {sum(h['env_steps'] for h in history):.0f} env steps, "
        f"{time.perf_counter() - start:.1f} s (compilation included); deterministic success {succeeded.mean():.2f}; "
        f"last update's success_rate {history[-1]['success_rate']:.2f}; bank {int(bank.count)}"
    )
    return SimpleNamespace(env=env, spec=spec, config=config, trainer=trainer, carry=carry, bank=bank,
                           history=history, finished=finished, succeeded=succeeded)


def test_reach_skill_learns(trained):
    assert trained.finished.all()
    assert trained.succeeded.mean() >= 0.9, f"deterministic success rate {trained.succeeded.mean():.2f}"
    late = trained.history[-EVAL_EVERY:]  # the stochastic policy while training
    assert sum(h["successes"] for h in late) / max(sum(h["episodes"] for h in late), 1) >= 0.8


def test_bank_holds_only_successful_end_states(trained):
    qpos, qvel = trained.bank.filled()
    successes = sum(h["successes"] for h in trained.history)
    assert len(qpos) == min(successes, BANK_CAPACITY) > 0
    distance = np.hypot(qpos[:, 0] - POST_A[0], qpos[:, 1] - POST_A[1])
    assert distance.max() < SUCCESS_RADIUS, f"a banked state is {distance.max():.3f} m from post_a"
    assert np.isfinite(qvel).all()


def test_metrics_count_the_unroll(trained):
    config = trained.config
    for metrics in trained.history:
        assert metrics["env_steps"] == config.num_envs * config.unroll_length  # one control step a SkillEnv step
        assert metrics["episodes"] == metrics["successes"] + metrics["failure"] + metrics["timeout"]
        assert metrics["success_rate"] == pytest.approx(metrics["successes"] / metrics["episodes"] if metrics["episodes"] else 0.0)
        assert all(np.isfinite(value) for value in metrics.values())
    assert {"loss/total", "loss/policy", "loss/value", "loss/entropy", "kl_mean", "reward/approach", "reward/effort"} <= set(metrics)


def params_of(carry) -> list[np.ndarray]:
    return [np.asarray(leaf) for leaf in jax.tree.leaves(carry.train)]


def test_same_seed_same_params_and_resume(trained):
    trainer, env = trained.trainer, trained.env
    runs = []
    for _ in range(2):
        carry = trainer.init(7)
        bank = StateBank.empty(BANK_CAPACITY, env.tables.nq, env.tables.nv)  # the compiled shape
        for _ in range(2):
            carry, bank, _ = trainer.update(carry, bank)
        runs.append(carry)
    for first, second in zip(params_of(runs[0]), params_of(runs[1]), strict=True):
        np.testing.assert_array_equal(first, second)
    other = trainer.init(8)
    assert not np.array_equal(np.asarray(other.keys), np.asarray(trainer.init(7).keys))
    resumed = trainer.init(7, resume=runs[0].train)
    assert int(resumed.train.updates) == 2
    for first, second in zip(params_of(resumed), params_of(runs[0]), strict=True):
        np.testing.assert_array_equal(first, second)
    assert (np.asarray(resumed.envs.info["elapsed_steps"]) == 0).all()


def test_bad_device_counts_are_refused(trained):
    with pytest.raises(ValueError, match="local device"):
        Trainer(trained.env, trained.spec, trained.config, devices=len(jax.local_devices()) + 1)
    with pytest.raises(ValueError, match="num_minibatches"):
        Trainer(trained.env, trained.spec, trained.config.model_copy(update={"num_envs": 12}), devices=1)


MULTI_DEVICE = textwrap.dedent(
    """
    import json, sys
    import jax, numpy as np
    sys.path.insert(0, {tests!r})
    from test_ppo import make_reach_env, joint_spec
    from genhrl_dsl.env import StateBank
    from genhrl_dsl.train.config import preset
    from genhrl_dsl.train.ppo import Trainer

    assert len(jax.local_devices()) == 4
    env = make_reach_env()
    config = preset("point_mass").model_copy(update=dict(
        num_envs=8, unroll_length=6, num_minibatches=2, updates_per_batch=2,
        normalize_observations=True, policy_hidden=(16, 16), value_hidden=(16, 16)))
    spec = joint_spec(env, config)
    result = {{}}
    trainer = Trainer(env, spec, config, devices={devices})
    carry = trainer.init(3)
    bank = StateBank.empty(16, env.tables.nq, env.tables.nv)
    result["env_steps"] = []
    for _ in range(2):
        carry, bank, metrics = trainer.update(carry, bank)
        result["env_steps"].append(int(metrics["env_steps"]))
    result["params"] = [np.asarray(leaf).ravel().tolist() for leaf in jax.tree.leaves(carry.train)]
    result["loss"] = float(metrics["loss/total"])
    result["sharded"] = len(carry.envs.obs["state"].sharding.device_set)
    try:
        Trainer(env, spec, config.model_copy(update=dict(num_envs=6)), devices=4)
    except ValueError as error:
        result["error"] = str(error)
    print("RESULT" + json.dumps(result))
    """
)


def test_four_devices_match_one():
    """Two subprocesses (run side by side) with 4 host devices train on 1 and on 4 of them."""
    environment = os.environ | {"XLA_FLAGS": "--xla_force_host_platform_device_count=4", "JAX_PLATFORMS": "cpu"}
    tests = str(Path(__file__).parent)
    runs = {
        devices: subprocess.Popen(
            [sys.executable, "-c", MULTI_DEVICE.format(tests=tests, devices=devices)],
            env=environment, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        for devices in (1, 4)
    }
    results = {}
    for devices, process in runs.items():
        stdout, stderr = process.communicate(timeout=600)
        assert process.returncode == 0, stderr[-4000:]
        results[devices] = json.loads(stdout.split("RESULT", 1)[1])
    one, four = results[1], results[4]
    assert (one["sharded"], four["sharded"]) == (1, 4)
    assert one["env_steps"] == four["env_steps"] == [8 * 6, 8 * 6]
    for a, b in zip(one["params"], four["params"], strict=True):
        np.testing.assert_allclose(b, a, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(four["loss"], one["loss"], rtol=1e-4)
    assert "divisible by the number of devices (4)" in four["error"]
