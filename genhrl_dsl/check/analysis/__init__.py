"""Semantic analysis of IR expressions, for the reward and predicate passes.

The passes ask questions such as "can this success ever hold?", "is this term bounded?" or
"does this gate ever change?". They answer them in pure Python (`math` only, so the checker
starts fast) with:

- `variables`: the scalar state variables, and the dependency analysis `reads(expr)`;
- `statebox`: `StateSpace`, the reachable bound of every variable (robot binding, MJCF, scene);
- `interval`: sound interval bounds and three-valued truth of an expression over a box;
- `evaluate`: exact values on a batch of states; `sampling`: deterministic sample states of a
  box, and the keyframe start state;
- `contract`: narrowing a box to a predicate's region; `region`: sampling inside it;
- `coupling`: the physical laws (kinematic chain, contact) that a box cannot express;
- `provenance`: which object coordinates an expression reads through folded constants;
- `terms`: what a reward term contributes.
"""
