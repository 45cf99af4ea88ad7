"""The categorical distribution of an option policy: which frozen child skill runs next.

brax ships only Gaussian action distributions; `CategoricalDistribution` plugs a discrete choice
into the same `ParametricDistribution` interface, so brax's PPO loss and inference code use it
unchanged. The network outputs one logit per child; actions are child indices (int32). Log
probabilities, entropy and KL divergence are exact (closed form over the choices), not sampled.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from brax.training.distribution import IdentityPostprocessor, ParametricDistribution


class Categorical:
    """A categorical distribution over the last axis of `logits`.

    brax's PPO loss logs the mean, max and min of `loc` and `scale` of every distribution, so
    they hold the moments of the choice's one-hot encoding: `loc` is each choice's probability
    and `scale` its standard deviation `sqrt(p (1 - p))` (both shaped like `logits`).
    """

    def __init__(self, logits: jax.Array) -> None:
        self.logits = logits
        self.log_probs = jax.nn.log_softmax(logits, axis=-1)
        self.loc = jnp.exp(self.log_probs)
        self.scale = jnp.sqrt(self.loc * (1.0 - self.loc))

    def sample(self, seed: jax.Array) -> jax.Array:
        return jax.random.categorical(seed, self.logits, axis=-1).astype(jnp.int32)

    def mode(self) -> jax.Array:
        return jnp.argmax(self.logits, axis=-1).astype(jnp.int32)

    def log_prob(self, choice: jax.Array) -> jax.Array:
        index = jnp.asarray(choice).astype(jnp.int32)[..., None]
        return jnp.take_along_axis(self.log_probs, index, axis=-1)[..., 0]

    def entropy(self) -> jax.Array:
        return -jnp.sum(self.loc * self.log_probs, axis=-1)

    def kl_divergence(self, old_dist: Categorical) -> jax.Array:
        """KL(old_dist || self), the direction brax's Gaussian uses."""
        return jnp.sum(old_dist.loc * (old_dist.log_probs - self.log_probs), axis=-1)


class CategoricalDistribution(ParametricDistribution):
    """A choice among `num_choices` options, parametrised by as many logits."""

    def __init__(self, num_choices: int) -> None:
        if num_choices < 1:
            raise ValueError("a categorical distribution needs at least one choice")
        super().__init__(
            param_size=num_choices,
            postprocessor=IdentityPostprocessor(),
            event_ndims=0,
            reparametrizable=False,
        )

    def create_dist(self, parameters: jax.Array) -> Categorical:
        return Categorical(parameters)
