"""PPO on a skill env: one pure, jitted `update` per iteration, data parallel over devices.

brax 0.14.2's `ppo.train` calls `jax.device_put_replicated`, which jax 0.10 removed, so the loop
is our own (purejaxrl style) and reuses brax's pieces: its PPO networks, `compute_ppo_loss`
(GAE, clipped surrogate, value and entropy terms), running statistics, and optax.

One `Trainer.update(carry, bank)`:

1. resets one fresh start state per env (the reset pool) from that env's key;
2. unrolls `unroll_length` steps of all envs with the stochastic policy; an env whose episode
   ended continues from its pool state. A success or failure terminates (no bootstrap), a
   timeout truncates (`info["truncation"]`, masked the way brax's loss does); the step that
   succeeds or fails also earns its terminal value (`terminal_values`);
3. appends the physical states at which episodes succeeded (before the swap) to `bank`;
4. updates the observation statistics on the unroll, then runs `updates_per_batch` epochs of
   `num_minibatches` minibatches of whole env trajectories (a global permutation of the env
   axis per epoch) of `compute_ppo_loss` with clipped-gradient Adam.

Randomness and devices: every draw of an env (its resets, its actions) comes from that env's
own key (`Carry.keys`), derived from the seed and the env's index, and the policy is vmapped
over envs, so env i's trajectory does not depend on the batch size or the device count. The
env batch is sharded along a 1-D mesh `("envs",)` of N local devices (from `first_device`: the
seeds of `genhrlc train --seeds` train side by side on their own devices) and the unroll
runs inside `jax.shard_map` (purely local, no communication); parameters, optimiser state and
statistics are replicated, and the statistics, minibatches and losses are computed on the
global batch under `jit` (XLA inserts the all-reduces). N devices therefore give the result of
one device up to floating-point summation order. The SGD key is folded from env 0's key.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax
from brax.envs.base import Env, State
from brax.training import types as brax_types
from brax.training.acme import running_statistics
from brax.training.agents.ppo import losses as ppo_losses
from flax import struct
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from genhrl_dsl.env.banks import StateBank
from genhrl_dsl.train.config import PPOConfig
from genhrl_dsl.train.networks import PolicyParams, PolicySpec, init_params, make_networks

ENV_AXIS = "envs"
STD_MIN = 1e-2
"""The smallest observation std of the running statistics (brax: 1e-6): a feature that has not
varied yet (a contact flag, a resting object's velocity) is scaled by at most 1/STD_MIN once it does."""
_NETWORK_STREAM, _ENV_STREAM, _SGD_STREAM = 0, 1, 2
_ENDINGS = ("failure", "fell", "nan", "timeout")
"""Ending metrics counted per update (with every `failure/<name>`); `success` is `successes`."""


@struct.dataclass
class TrainState:
    params: ppo_losses.PPONetworkParams  # policy and value parameters
    opt_state: optax.OptState
    normalizer: running_statistics.RunningStatisticsState
    updates: jax.Array  # () int32, updates done


@struct.dataclass
class Carry:
    train: TrainState
    envs: State  # the batched env state, (num_envs, ...) leaves
    keys: jax.Array  # (num_envs, 2) per-env keys


@struct.dataclass
class _Endings:
    """What the unroll records per step and env for the bank and the metrics."""

    qpos: jax.Array
    qvel: jax.Array
    succeeded: jax.Array  # done and success, before the auto-reset
    done: jax.Array
    control_steps: jax.Array
    metrics: dict[str, jax.Array]


def terminal_values(env: Env, config: PPOConfig) -> tuple[float, float]:
    """The rewards added at the step that succeeds, and at the step that fails.

    A success or a failure ends the episode and its reward stream, so with rewards that are
    negative wherever the goal is not reached, falling at once beats walking to the goal; with
    positive rewards, hovering just outside the success region beats reaching it. Valuing the
    ending as an absorbing state that earns the skill's best per-step reward (success) or its worst
    (failure) forever, `r / (1 - discounting)` with the env's `reward_range` from the checker's
    interval bounds, makes a failure worth no more than any way of going on, and a success worth
    no less; a sign that already favours the right ending adds nothing (max(0, best), min(0, worst)).
    """
    bounds = getattr(env, "reward_range", None)
    if not config.terminal_values or bounds is None or config.discounting >= 1.0:
        return 0.0, 0.0
    horizon = 1.0 / (1.0 - config.discounting)
    return max(bounds[1], 0.0) * horizon, min(bounds[0], 0.0) * horizon


class Trainer:
    """PPO of one policy on one env (see the module docstring). Holds constants only."""

    def __init__(
        self, env: Env, spec: PolicySpec, config: PPOConfig, *, devices: int | None = None, first_device: int = 0,
    ) -> None:
        local = jax.local_devices()
        count = len(local) - first_device if devices is None else devices
        if not (1 <= count and 0 <= first_device and first_device + count <= len(local)):
            raise ValueError(
                f"cannot train on {count} devices from local device {first_device}: {len(local)} local device(s) available"
            )
        if config.num_envs % count:
            raise ValueError(f"num_envs ({config.num_envs}) must be divisible by the number of devices ({count})")
        if config.num_envs % config.num_minibatches:
            raise ValueError(
                f"num_envs ({config.num_envs}) must be divisible by num_minibatches ({config.num_minibatches}): "
                "a minibatch holds whole env trajectories"
            )
        self.env, self.spec, self.config = env, spec, config
        self.success_value, self.failure_value = terminal_values(env, config)
        self.networks = make_networks(spec)
        self.optimizer = optax.chain(optax.clip_by_global_norm(config.max_grad_norm), optax.adam(config.learning_rate))
        self.mesh = Mesh(np.asarray(local[first_device : first_device + count]), (ENV_AXIS,))
        self._replicated = NamedSharding(self.mesh, PartitionSpec())
        self._by_env = NamedSharding(self.mesh, PartitionSpec(ENV_AXIS))
        self._carry_sharding = Carry(train=self._replicated, envs=self._by_env, keys=self._by_env)
        self._reset = jax.jit(jax.vmap(env.reset), out_shardings=self._by_env)
        self._update = jax.jit(self._update_step, out_shardings=(self._carry_sharding, self._replicated, self._replicated))

    @property
    def devices(self) -> int:
        return self.mesh.devices.size

    # ------------------------------------------------------------ public interface

    def init(self, seed: int, resume: TrainState | None = None) -> Carry:
        """A fresh start from `seed`, or `resume`'s training state with envs freshly reset."""
        root = jax.random.PRNGKey(seed)
        train = self._fresh_train(root) if resume is None else resume
        stream = jax.random.fold_in(jax.random.fold_in(root, _ENV_STREAM), int(train.updates))
        env_keys = jax.vmap(lambda index: jax.random.split(jax.random.fold_in(stream, index)))(
            jnp.arange(self.config.num_envs, dtype=jnp.uint32)
        )
        keys = jax.device_put(env_keys[:, 0], self._by_env)
        envs = self._reset(jax.device_put(env_keys[:, 1], self._by_env))
        return Carry(train=jax.device_put(train, self._replicated), envs=envs, keys=keys)

    def abstract_train_state(self) -> TrainState:
        """Shapes, dtypes and placement of a training state, computing nothing: what a
        checkpoint is restored into before `init(seed, resume=...)`."""
        shapes = jax.eval_shape(self._fresh_train, jax.random.PRNGKey(0))
        return jax.tree.map(lambda leaf: jax.ShapeDtypeStruct(leaf.shape, leaf.dtype, sharding=self._replicated), shapes)

    def update(self, carry: Carry, bank: StateBank) -> tuple[Carry, StateBank, dict[str, jax.Array]]:
        """One PPO iteration (jitted); `bank` gains the states where episodes succeeded."""
        carry = jax.device_put(carry, self._carry_sharding)
        return self._update(carry, jax.device_put(bank, self._replicated))

    def policy_params(self, carry: Carry) -> PolicyParams:
        train = carry.train
        return PolicyParams(normalizer=train.normalizer, policy=train.params.policy, value=train.params.value)

    # ------------------------------------------------------------ the jitted iteration

    def _fresh_train(self, root: jax.Array) -> TrainState:
        params = init_params(self.spec, jax.random.fold_in(root, _NETWORK_STREAM))
        networks = ppo_losses.PPONetworkParams(policy=params.policy, value=params.value)
        return TrainState(
            params=networks, opt_state=self.optimizer.init(networks), normalizer=params.normalizer,
            updates=jnp.zeros((), jnp.int32),
        )

    def _update_step(self, carry: Carry, bank: StateBank) -> tuple[Carry, StateBank, dict[str, jax.Array]]:
        config, train = self.config, carry.train
        split = jax.vmap(lambda key: jax.random.split(key, 3))(carry.keys)
        next_keys, reset_keys, unroll_keys = split[:, 0], split[:, 1], split[:, 2]
        sgd_key = jax.random.fold_in(carry.keys[0], _SGD_STREAM)

        unroll = jax.shard_map(
            self._unroll,
            mesh=self.mesh,
            in_specs=(PartitionSpec(), PartitionSpec(), PartitionSpec(ENV_AXIS), PartitionSpec(ENV_AXIS), PartitionSpec(ENV_AXIS)),
            out_specs=(PartitionSpec(ENV_AXIS), PartitionSpec(None, ENV_AXIS), PartitionSpec(None, ENV_AXIS)),
            check_vma=False,  # MJX's collision scans start from constant carries the check rejects
        )
        envs, data, endings = unroll(train.normalizer, train.params.policy, carry.envs, reset_keys, unroll_keys)

        flat = jax.tree.map(lambda x: x.reshape((-1,) + x.shape[2:]), endings)
        bank = bank.add(flat.qpos, flat.qvel, flat.succeeded)

        normalizer = train.normalizer
        if config.normalize_observations:
            # On a replicated copy every device sums in one order, the order of a single device:
            # a sharded sum would round a constant feature's mean differently per device count,
            # and Adam turns the sign of that rounding noise into full-size weight steps.
            observations = jax.lax.with_sharding_constraint(data.observation, self._replicated)
            normalizer = running_statistics.update(normalizer, observations, std_min_value=STD_MIN)
        by_env = jax.tree.map(lambda x: jnp.swapaxes(x, 0, 1), data)  # (num_envs, unroll_length, ...)
        (params, opt_state), losses = jax.lax.scan(
            lambda state, key: self._epoch(state, key, normalizer, by_env),
            (train.params, train.opt_state),
            jax.random.split(sgd_key, config.updates_per_batch),
        )
        train = TrainState(params=params, opt_state=opt_state, normalizer=normalizer, updates=train.updates + 1)
        metrics = _metrics(endings) | _loss_metrics(losses)
        return Carry(train=train, envs=envs, keys=next_keys), bank, metrics

    def _unroll(self, normalizer, policy_params, envs: State, reset_keys: jax.Array, unroll_keys: jax.Array):
        """This device's envs for one unroll (runs inside shard_map on the local shard)."""
        env, distribution = self.env, self.networks.parametric_action_distribution
        pool = jax.vmap(env.reset)(reset_keys)
        step_keys = jnp.swapaxes(jax.vmap(lambda key: jax.random.split(key, self.config.unroll_length))(unroll_keys), 0, 1)

        def act(obs, key):
            logits = self.networks.policy_network.apply(normalizer, policy_params, obs)
            raw_action = distribution.sample_no_postprocessing(logits, key)
            return distribution.postprocess(raw_action), {
                "log_prob": distribution.log_prob(logits, raw_action),
                "raw_action": raw_action,
                "distribution_params": logits,
            }

        def step(state: State, keys: jax.Array):
            action, policy_extras = jax.vmap(act)(state.obs, keys)
            ended = jax.vmap(env.step)(state, action)
            done = ended.done > 0
            following = jax.tree.map(lambda fresh, old: _where_env(done, fresh, old), pool, ended)
            ending_value = (
                self.success_value * (ended.metrics["success"] > 0) + self.failure_value * (ended.metrics["failure"] > 0)
            )
            transition = brax_types.Transition(
                observation=state.obs,
                action=action,
                reward=ended.reward + ending_value,
                discount=1.0 - ended.done,
                next_observation=following.obs,
                extras={"state_extras": {"truncation": ended.info["truncation"]}, "policy_extras": policy_extras},
            )
            record = _Endings(
                qpos=ended.pipeline_state.qpos,
                qvel=ended.pipeline_state.qvel,
                succeeded=done & (ended.metrics["success"] > 0),
                done=done,
                control_steps=ended.info.get("control_steps", jnp.ones_like(done, jnp.int32)).astype(jnp.int32),
                metrics=ended.metrics,
            )
            return following, (transition, record)

        envs, (data, endings) = jax.lax.scan(step, envs, step_keys)
        return envs, data, endings

    def _epoch(self, state, key: jax.Array, normalizer, data: brax_types.Transition):
        """One pass over all env trajectories in `num_minibatches` random minibatches."""
        config = self.config
        order_key, loss_key = jax.random.split(key)
        order = jax.random.permutation(order_key, config.num_envs)
        minibatches = jax.tree.map(lambda x: x[order].reshape((config.num_minibatches, -1) + x.shape[1:]), data)
        if (config.num_envs // config.num_minibatches) % self.devices == 0:
            # each device computes the loss of its share of a minibatch; the gradients are all-reduced
            by_env = NamedSharding(self.mesh, PartitionSpec(None, ENV_AXIS))
            minibatches = jax.lax.with_sharding_constraint(minibatches, by_env)

        def minibatch_step(state, batch):
            (params, opt_state), (minibatch, rng) = state, batch
            grads, metrics = jax.grad(self._loss, has_aux=True)(params, normalizer, minibatch, rng)
            updates, opt_state = self.optimizer.update(grads, opt_state, params)
            return (optax.apply_updates(params, updates), opt_state), metrics

        return jax.lax.scan(minibatch_step, state, (minibatches, jax.random.split(loss_key, config.num_minibatches)))

    def _loss(self, params, normalizer, minibatch: brax_types.Transition, rng: jax.Array):
        config = self.config
        return ppo_losses.compute_ppo_loss(
            params,
            normalizer,
            minibatch,
            rng,
            self.networks,
            entropy_cost=config.entropy_cost,
            discounting=config.discounting,
            reward_scaling=config.reward_scaling,
            gae_lambda=config.gae_lambda,
            clipping_epsilon=config.clipping_epsilon,
        )


def _where_env(done: jax.Array, fresh: jax.Array, old: jax.Array) -> jax.Array:
    return jnp.where(done.reshape(done.shape + (1,) * (old.ndim - done.ndim)), fresh, old)


def _metrics(endings: _Endings) -> dict[str, jax.Array]:
    episodes = jnp.sum(endings.done, dtype=jnp.int32)
    successes = jnp.sum(endings.succeeded, dtype=jnp.int32)
    metrics: dict[str, Any] = {
        "env_steps": jnp.sum(endings.control_steps, dtype=jnp.int32),
        "episodes": episodes,
        "successes": successes,
        "success_rate": jnp.where(episodes > 0, successes / jnp.maximum(episodes, 1), 0.0).astype(jnp.float32),
    }
    for name, values in endings.metrics.items():
        if name.startswith("reward/"):
            metrics[name] = jnp.mean(values)
        elif name in _ENDINGS or name.startswith("failure/"):
            metrics[name] = jnp.sum(endings.done & (values > 0), dtype=jnp.int32)
    return metrics


def _loss_metrics(losses: dict[str, jax.Array]) -> dict[str, jax.Array]:
    mean = {name: jnp.mean(values) for name, values in losses.items()}
    return {
        "loss/total": mean["total_loss"],
        "loss/policy": mean["policy_loss"],
        "loss/value": mean["v_loss"],
        "loss/entropy": mean["entropy_loss"],
        "kl_mean": mean["kl_mean"],
    }
