"""Policy and value networks of a skill, described by a JSON-serialisable `PolicySpec`.

Both kinds are brax's PPO networks (swish MLPs, policy on the `state` observation, value on the
`privileged_state` one, observations normalised by brax's running statistics):

- `joints` (a primitive skill): brax's `make_ppo_networks` with its tanh-normal head, actions
  in [-1, 1] per actuator;
- `options` (a skill with children): the same MLPs, but the policy's last layer gives one logit
  per child for `CategoricalDistribution`. brax's `make_policy_network` with
  `distribution_type="tanh_normal"` is exactly a plain MLP with `param_size` outputs (the
  `normal` kind adds a learned std head), so it is built that way with `param_size` = the
  number of children.

`policy_fn` turns saved parameters into the deterministic policy of one env, which is all an
evaluation or a parent's option layer needs.
"""

from __future__ import annotations

import math
from typing import Callable, Literal

import jax
import jax.numpy as jnp
import pydantic
from brax.training import networks as brax_networks
from brax.training import types as brax_types
from brax.training.acme import running_statistics
from brax.training.agents.ppo import networks as ppo_networks
from flax import linen, struct

from genhrl_dsl.train.config import PPOConfig
from genhrl_dsl.train.distributions import CategoricalDistribution

POLICY_OBS_KEY = "state"
VALUE_OBS_KEY = "privileged_state"
ACTIVATION = linen.swish
NORMAL_INIT_STD = 0.5
"""Initial std of a plain Gaussian policy (in action units, where [-1, 1] is the joint range)."""


class PolicySpec(pydantic.BaseModel, frozen=True):
    """What it takes to rebuild a skill's networks from saved parameters."""

    action_kind: Literal["joints", "options"]
    action_size: int = pydantic.Field(gt=0)  # actuators, or children
    observation_size: dict[str, int]  # {"state": n, "privileged_state": m}
    policy_hidden: tuple[int, ...]
    value_hidden: tuple[int, ...]
    normalize_observations: bool
    action_distribution: Literal["tanh_normal", "normal"] = "tanh_normal"  # joints only

    @classmethod
    def of(cls, env, config: PPOConfig, action_kind: Literal["joints", "options"] = "joints") -> PolicySpec:
        """The networks `config` asks for, sized for `env`'s observations and actions."""
        return cls(
            action_kind=action_kind,
            action_size=int(env.action_size),
            observation_size={key: int(math.prod(shape)) for key, shape in env.observation_size.items()},
            policy_hidden=config.policy_hidden,
            value_hidden=config.value_hidden,
            normalize_observations=config.normalize_observations,
            action_distribution=config.action_distribution,
        )

    @pydantic.field_validator("observation_size")
    @classmethod
    def _has_both_observations(cls, sizes: dict[str, int]) -> dict[str, int]:
        if set(sizes) != {POLICY_OBS_KEY, VALUE_OBS_KEY}:
            raise ValueError(f"observation_size needs exactly the keys {POLICY_OBS_KEY!r} and {VALUE_OBS_KEY!r}")
        return sizes


@struct.dataclass
class PolicyParams:
    """A trained policy: the observation statistics and both networks' parameters."""

    normalizer: running_statistics.RunningStatisticsState
    policy: brax_types.Params
    value: brax_types.Params


def make_networks(spec: PolicySpec) -> ppo_networks.PPONetworks:
    """brax PPO networks for the spec (see the module docstring)."""
    observation_size = {key: (size,) for key, size in spec.observation_size.items()}
    preprocess = running_statistics.normalize if spec.normalize_observations else brax_types.identity_observation_preprocessor
    if spec.action_kind == "joints":
        return ppo_networks.make_ppo_networks(
            observation_size,
            spec.action_size,
            preprocess_observations_fn=preprocess,
            policy_hidden_layer_sizes=spec.policy_hidden,
            value_hidden_layer_sizes=spec.value_hidden,
            activation=ACTIVATION,
            policy_obs_key=POLICY_OBS_KEY,
            value_obs_key=VALUE_OBS_KEY,
            distribution_type=spec.action_distribution,
            noise_std_type="log" if spec.action_distribution == "normal" else "scalar",
            init_noise_std=NORMAL_INIT_STD if spec.action_distribution == "normal" else 1.0,
        )
    distribution = CategoricalDistribution(spec.action_size)
    policy = brax_networks.make_policy_network(
        distribution.param_size,
        observation_size,
        preprocess_observations_fn=preprocess,
        hidden_layer_sizes=spec.policy_hidden,
        activation=ACTIVATION,
        obs_key=POLICY_OBS_KEY,
        distribution_type="tanh_normal",  # a plain MLP of param_size outputs: the logits
    )
    value = brax_networks.make_value_network(
        observation_size,
        preprocess_observations_fn=preprocess,
        hidden_layer_sizes=spec.value_hidden,
        activation=ACTIVATION,
        obs_key=VALUE_OBS_KEY,
    )
    return ppo_networks.PPONetworks(policy_network=policy, value_network=value, parametric_action_distribution=distribution)


def init_normalizer(spec: PolicySpec) -> running_statistics.RunningStatisticsState:
    """Empty running statistics of both observations (mean 0, std 1: the identity)."""
    return running_statistics.init_state(
        {key: jax.ShapeDtypeStruct((size,), jnp.float32) for key, size in spec.observation_size.items()}
    )


def init_params(spec: PolicySpec, rng: jax.Array) -> PolicyParams:
    """Fresh network parameters (brax's initialisers) and empty observation statistics."""
    networks = make_networks(spec)
    policy_key, value_key = jax.random.split(rng)
    return PolicyParams(
        normalizer=init_normalizer(spec),
        policy=networks.policy_network.init(policy_key),
        value=networks.value_network.init(value_key),
    )


def policy_fn(spec: PolicySpec, params: PolicyParams) -> Callable[[dict[str, jax.Array]], jax.Array]:
    """The deterministic policy of one env's observation: the mean joint action (through tanh
    for a tanh-normal policy), or the most likely child (int32). Pure; vmap it for a batch."""
    networks = make_networks(spec)

    def act(obs: dict[str, jax.Array]) -> jax.Array:
        logits = networks.policy_network.apply(params.normalizer, params.policy, obs)
        return networks.parametric_action_distribution.mode(logits)

    return act
