"""genhrl-dsl: a compiler for typed skill specifications of hierarchical RL tasks."""

__version__ = "0.1.0"
