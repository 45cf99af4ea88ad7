"""The option policy's categorical distribution against numpy closed forms, inside brax's PPO loss,
and the networks built around it."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from brax.training import types as brax_types
from brax.training.agents.ppo import losses as ppo_losses

from genhrl_dsl.train.distributions import CategoricalDistribution
from genhrl_dsl.train.networks import PolicySpec, init_params, make_networks, policy_fn

SEED = np.random.SeedSequence().entropy
RNG = np.random.default_rng(SEED)
CHOICES = 5


def softmax(logits: np.ndarray) -> np.ndarray:
    shifted = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return shifted / shifted.sum(axis=-1, keepdims=True)


def random_logits(*shape: int) -> np.ndarray:
    return (RNG.normal(size=shape + (CHOICES,)) * 2.0).astype(np.float32)


def test_log_prob_entropy_and_mode_are_the_closed_forms():
    distribution = CategoricalDistribution(CHOICES)
    logits = random_logits(4, 3)
    choices = RNG.integers(0, CHOICES, size=(4, 3))
    probs = softmax(logits.astype(np.float64))
    expected_log_prob = np.log(np.take_along_axis(probs, choices[..., None], axis=-1)[..., 0])
    np.testing.assert_allclose(distribution.log_prob(logits, choices), expected_log_prob, rtol=1e-5, atol=1e-6, err_msg=f"seed {SEED}")
    expected_entropy = -(probs * np.log(probs)).sum(axis=-1)
    for key in range(3):  # exact: the key of brax's sampled entropy interface changes nothing
        np.testing.assert_allclose(distribution.entropy(logits, jax.random.PRNGKey(key)), expected_entropy, rtol=1e-5, atol=1e-6)
    mode = distribution.mode(logits)
    assert mode.dtype == jnp.int32
    np.testing.assert_array_equal(mode, logits.argmax(axis=-1))


def test_kl_loc_and_scale():
    distribution = CategoricalDistribution(CHOICES)
    new, old = random_logits(6), random_logits(6)
    p_new, p_old = softmax(new.astype(np.float64)), softmax(old.astype(np.float64))
    kl = distribution.create_dist(new).kl_divergence(distribution.create_dist(old))
    np.testing.assert_allclose(kl, (p_old * np.log(p_old / p_new)).sum(axis=-1), rtol=1e-4, atol=1e-6, err_msg=f"seed {SEED}")
    same = distribution.create_dist(new).kl_divergence(distribution.create_dist(new))
    np.testing.assert_allclose(same, 0.0, atol=1e-6)
    dist = distribution.create_dist(new)
    np.testing.assert_allclose(dist.loc, p_new, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(dist.scale, np.sqrt(p_new * (1 - p_new)), rtol=1e-4, atol=1e-6)


def test_samples_follow_the_probabilities():
    distribution = CategoricalDistribution(CHOICES)
    logits = random_logits()
    draws = 40_000
    samples = jax.vmap(lambda key: distribution.sample(logits, key))(jax.random.split(jax.random.PRNGKey(int(SEED % 2**31)), draws))
    assert samples.dtype == jnp.int32 and samples.shape == (draws,)
    frequencies = np.bincount(np.asarray(samples), minlength=CHOICES) / draws
    probs = softmax(logits.astype(np.float64))
    # five binomial standard deviations
    np.testing.assert_allclose(frequencies, probs, atol=5 * np.sqrt(probs * (1 - probs) / draws).max() + 1e-9, err_msg=f"seed {SEED}")
    # sampling agrees with log_prob's support: every drawn choice has the probability it should
    assert np.all(np.asarray(distribution.log_prob(np.broadcast_to(logits, (draws, CHOICES)), samples)) > -np.inf)


# ---------------------------------------------------------------- networks


def options_spec(**changes) -> PolicySpec:
    fields = dict(
        action_kind="options", action_size=3, observation_size={"state": 7, "privileged_state": 9},
        policy_hidden=(16, 8), value_hidden=(12,), normalize_observations=True,
    )
    return PolicySpec(**(fields | changes))


def random_obs(spec: PolicySpec, *batch: int) -> dict[str, jax.Array]:
    return {key: jnp.asarray(RNG.normal(size=batch + (size,)), jnp.float32) for key, size in spec.observation_size.items()}


def test_options_head_gives_one_logit_per_child_and_policy_fn_takes_the_argmax():
    spec = options_spec()
    networks = make_networks(spec)
    assert isinstance(networks.parametric_action_distribution, CategoricalDistribution)
    params = init_params(spec, jax.random.PRNGKey(0))
    kernels = [leaf.shape for path, leaf in jax.tree_util.tree_leaves_with_path(params.policy) if "kernel" in jax.tree_util.keystr(path)]
    assert kernels == [(7, 16), (16, 8), (8, 3)]
    obs = random_obs(spec, 10)
    logits = networks.policy_network.apply(params.normalizer, params.policy, obs)
    assert logits.shape == (10, 3)
    chosen = jax.vmap(policy_fn(spec, params))(obs)
    assert chosen.dtype == jnp.int32
    np.testing.assert_array_equal(chosen, np.asarray(logits).argmax(axis=-1))
    values = networks.value_network.apply(params.normalizer, params.value, obs)
    assert values.shape == (10,)


def test_joint_policy_fn_is_tanh_of_the_mean():
    spec = options_spec(action_kind="joints", action_size=4)
    networks = make_networks(spec)
    params = init_params(spec, jax.random.PRNGKey(1))
    obs = random_obs(spec, 6)
    mean, _ = np.split(np.asarray(networks.policy_network.apply(params.normalizer, params.policy, obs)), 2, axis=-1)
    actions = jax.vmap(policy_fn(spec, params))(obs)
    assert actions.shape == (6, 4)
    np.testing.assert_allclose(actions, np.tanh(mean), rtol=1e-5, atol=1e-6)


def test_spec_needs_both_observations():
    with pytest.raises(ValueError, match="privileged_state"):
        options_spec(observation_size={"state": 7})


def test_brax_ppo_loss_runs_with_the_categorical_head_and_reports_the_exact_kl():
    spec = options_spec()
    networks = make_networks(spec)
    params = init_params(spec, jax.random.PRNGKey(2))
    batch, steps = 4, 6
    obs = random_obs(spec, batch, steps)
    logits = np.asarray(networks.policy_network.apply(params.normalizer, params.policy, obs))
    old_logits = (logits + RNG.normal(size=logits.shape)).astype(np.float32)
    distribution = networks.parametric_action_distribution
    choices = np.asarray(jax.vmap(jax.vmap(distribution.sample))(jnp.asarray(old_logits), jax.random.split(jax.random.PRNGKey(3), (batch, steps))))
    data = brax_types.Transition(
        observation=obs,
        action=jnp.asarray(choices),
        reward=jnp.asarray(RNG.normal(size=(batch, steps)), jnp.float32),
        discount=jnp.ones((batch, steps), jnp.float32),
        next_observation=obs,
        extras={
            "state_extras": {"truncation": jnp.zeros((batch, steps), jnp.float32)},
            "policy_extras": {
                "log_prob": distribution.log_prob(old_logits, choices),
                "raw_action": jnp.asarray(choices),
                "distribution_params": jnp.asarray(old_logits),
            },
        },
    )
    entropy_cost = 0.1
    loss, metrics = ppo_losses.compute_ppo_loss(
        ppo_losses.PPONetworkParams(policy=params.policy, value=params.value), params.normalizer, data,
        jax.random.PRNGKey(4), networks, entropy_cost=entropy_cost,
    )
    p_new, p_old = softmax(logits.astype(np.float64)), softmax(old_logits.astype(np.float64))
    np.testing.assert_allclose(metrics["kl_mean"], (p_old * np.log(p_old / p_new)).sum(-1).mean(), rtol=1e-4, err_msg=f"seed {SEED}")
    entropy = -(p_new * np.log(p_new)).sum(-1).mean()
    np.testing.assert_allclose(metrics["entropy_loss"], -entropy_cost * entropy, rtol=1e-4)
    np.testing.assert_allclose(metrics["policy_dist_mean_loc"], 1.0 / spec.action_size, rtol=1e-5)  # probabilities sum to 1
    assert np.isfinite(float(loss))
    grads = jax.grad(lambda policy: ppo_losses.compute_ppo_loss(
        ppo_losses.PPONetworkParams(policy=policy, value=params.value), params.normalizer, data,
        jax.random.PRNGKey(4), networks, entropy_cost=entropy_cost,
    )[0])(params.policy)
    assert all(np.isfinite(leaf).all() for leaf in jax.tree.leaves(grads))
    assert any(np.abs(leaf).max() > 0 for leaf in jax.tree.leaves(grads))
