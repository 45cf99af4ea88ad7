"""Training: PPO on the compiled skill envs, depth first through the hierarchy."""
