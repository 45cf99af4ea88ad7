"""PPO hyperparameters, and a preset per robot binding.

The `unitree_g1` preset follows MuJoCo Playground's brax PPO settings for its G1 locomotion
tasks (unroll 20, 32 minibatches of whole trajectories, 4 epochs, learning rate 3e-4, entropy
1e-2, discount 0.97, observations normalised); `point_mass` is small enough that a reach skill
learns in well under a minute on a 2-core CPU. A spec's `train` block sets `num_envs` afterwards
(`preset(binding).model_copy(update={"num_envs": ...})`).
"""

from __future__ import annotations

from typing import Literal

import pydantic


class PPOConfig(pydantic.BaseModel, frozen=True):
    """One skill's PPO settings. The trainer checks `num_envs` against the minibatches and
    devices (a `model_copy` skips pydantic's validation)."""

    num_envs: int = pydantic.Field(gt=0)
    unroll_length: int = pydantic.Field(gt=0)
    num_minibatches: int = pydantic.Field(gt=0)
    updates_per_batch: int = pydantic.Field(gt=0)
    learning_rate: float = pydantic.Field(gt=0)
    entropy_cost: float = pydantic.Field(ge=0)
    discounting: float = pydantic.Field(gt=0, le=1)
    gae_lambda: float = pydantic.Field(ge=0, le=1)
    clipping_epsilon: float = pydantic.Field(gt=0)
    max_grad_norm: float = pydantic.Field(gt=0)
    reward_scaling: float = pydantic.Field(gt=0)
    normalize_observations: bool
    policy_hidden: tuple[int, ...]
    value_hidden: tuple[int, ...]
    action_distribution: Literal["tanh_normal", "normal"] = "tanh_normal"
    """Joint actions: brax's tanh-squashed Gaussian, or a plain Gaussian that the env clips."""
    terminal_values: bool = True
    """Value a success as staying forever at the skill's best reward and a failure as staying
    at its worst (`genhrl_dsl.train.ppo.terminal_values`), so that neither sign of the spec's
    rewards makes ending an episode early the better policy."""


_PLAYGROUND = PPOConfig(
    num_envs=8192,
    unroll_length=20,
    num_minibatches=32,
    updates_per_batch=4,
    learning_rate=3e-4,
    entropy_cost=1e-2,
    discounting=0.97,
    gae_lambda=0.95,
    clipping_epsilon=0.2,
    max_grad_norm=1.0,
    reward_scaling=1.0,
    normalize_observations=True,
    policy_hidden=(512, 256, 128),
    value_hidden=(512, 256, 128),
)

_PRESETS: dict[str, PPOConfig] = {
    "unitree_g1": _PLAYGROUND,
    "point_mass": _PLAYGROUND.model_copy(update={
        "num_envs": 256,
        "num_minibatches": 8,
        "learning_rate": 1e-3,
        # Returns of 10x the rewards let the value gradients dominate the clipped global norm:
        # reach policies first learned and then drifted to saturated targets past their goal.
        "reward_scaling": 1.0,
        # The point mass's observations are already O(1); normalising them made the effort
        # penalty collapse the action noise before the mass found its goal.
        "normalize_observations": False,
        "policy_hidden": (64, 64),
        "value_hidden": (64, 64),
        # A position target is averaged by the mass's dynamics, so the mean of a tanh-squashed
        # policy (its deterministic action) overshoots what its noisy samples reach; with a plain
        # Gaussian the mean is the action the samples centre on.
        "action_distribution": "normal",
    }),
}


OPTION_UNROLL_LENGTH = 5
"""The unroll of a composite skill's PPO, in its own steps: each of them runs a frozen child to
its end (up to the child's timeout, often hundreds of control steps), so a few already span
whole episodes of the parent."""


def preset(binding: str, *, options: bool = False) -> PPOConfig:
    """The PPO settings for a robot binding (`robot NAME : BINDING` in a spec; a project's own
    MJCF robot gets MuJoCo Playground's, the `unitree_g1` preset); `options` for a composite
    skill, whose actions choose among its children."""
    config = _PRESETS.get(binding, _PRESETS["unitree_g1"])
    return config.model_copy(update={"unroll_length": OPTION_UNROLL_LENGTH}) if options else config
