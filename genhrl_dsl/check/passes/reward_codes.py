"""Diagnostic codes of the reward analysis (GH3xx); the checks live in `rewards.py`."""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, summary: str, doc: str, severity=Severity.WARNING):
    return define_code(code, name, severity, summary, doc, category="rewards")


MISSING_MAIN_TERM = _code(
    "GH301", "missing-main-term",
    "A skill with reward terms but no `main` term, or a primitive skill with no reward at all.",
    """
## What it does
Reports a skill whose `reward` block has terms but no `main` term (at the block), and a
primitive (childless) skill with no `reward` block at all (at its name). Several `main` terms
are GH302.

## Why is this bad
The main term says what the skill is for; the other checks (domination, redundancy) and the
reader measure the `shape` and `penalty` terms against it. A primitive skill learns from its
reward alone: without one, PPO has nothing to climb.

## Example
```
reward { shape align = -abs(g1.pelvis.pos.y) scale 0.5 m clip [-3, 0] weight 0.2; }
```

## Use instead
```
reward {
  main  approach = -abs(g1.pelvis.pos.x - 2.6 m) scale 1 m clip [-3, 0];
  shape align    = -abs(g1.pelvis.pos.y) scale 0.5 m clip [-3, 0] weight 0.2;
}
```
""", Severity.ERROR)

SEVERAL_MAIN_TERMS = _code(
    "GH302", "several-main-terms",
    "More than one `main` term in one skill.",
    """
## What it does
Reports every `main` term after the first one of a skill.

## Why is this bad
Exactly one term states the objective; two objectives of equal rank leave the trade-off between
them to chance. Keep the objective and make the other a `shape` term with a weight.

## Example
```
main approach = -abs(g1.pelvis.pos.x - 2.6 m) scale 1 m clip [-3, 0];
main stay_up  = g1.pelvis.pos.z - 0.7 m scale 0.1 m clip [-1, 0];
```

## Use instead
```
main  approach = -abs(g1.pelvis.pos.x - 2.6 m) scale 1 m clip [-3, 0];
shape stay_up  = g1.pelvis.pos.z - 0.7 m scale 0.1 m clip [-1, 0] weight 0.3;
```
""", Severity.ERROR)

UNBOUNDED_TERM = _code(
    "GH303", "unbounded-term",
    "A reward term that can grow without bound over the reachable states.",
    """
## What it does
Bounds the term's value, after `scale` and `clip`, by interval arithmetic over every state the
robot and scene can reach (scene extents, joint limits, speed bounds), within the term's `when`
gate, and reports a term whose bound is infinite, pointing at the sub-expression that is.

## Why is this bad
A division by a distance that can be 0, say, makes single steps worth more than whole episodes:
the value function diverges and PPO's advantage normalisation is swamped.

## Example
```
shape near = 1 / dist(g1.pelvis, ball) scale 1 / 1 m;
```

## Use instead
```
shape near = exp(-dist(g1.pelvis, ball) / 0.5 m);
```
""")

CONSTANT_TERM = _code(
    "GH304", "constant-term",
    "A reward term whose contribution cannot depend on the state.",
    """
## What it does
Reports a term whose contribution (value, `clip` and `when` gate together) is the same in every
reachable state: proved by interval arithmetic (e.g. a `clip` that always saturates) or seen on
every one of a batch of sampled states (e.g. `x - x`).

## Why is this bad
A constant adds no learning signal; it only shifts the return, and usually means the term
reads the wrong thing or clips away its whole range.

## Example
```
shape lift = clip(g1.pelvis.pos.z, 2.5 m, 3 m) scale 1 m;   // the pelvis never gets that high
```

## Use instead
```
shape lift = -abs(g1.pelvis.pos.z - 0.75 m) scale 0.1 m clip [-3, 0];
```
""")

DOMINATING_TERM = _code(
    "GH305", "dominating-term",
    "A shape or penalty term that can outweigh the main term by more than 10x.",
    """
## What it does
Compares the largest magnitude a `shape` or `penalty` term can contribute (weight times its
bounded value, over the reachable states) with the main term's, and reports a ratio above 10.

## Why is this bad
The policy then optimises the side term and treats the task as noise: a dense alignment bonus
worth ten times the objective is a classic way to learn to stand still.

## Example
```
main  cross = g1.pelvis.pos.x - 3.8 m scale 1 m clip [-1, 0.5];
shape align = -abs(g1.pelvis.pos.y) scale 0.05 m;
```

## Use instead
```
main  cross = g1.pelvis.pos.x - 3.8 m scale 1 m clip [-1, 0.5];
shape align = -abs(g1.pelvis.pos.y) scale 0.5 m clip [-2, 0] weight 0.2;
```
""")

CONSTANT_GATE = _code(
    "GH306", "constant-gate",
    "A `when` gate that always holds (unnecessary) or never holds (the term never acts).",
    """
## What it does
Evaluates each `when` gate over the reachable states with three-valued interval logic; when
that is inconclusive it looks for a state where the gate holds and one where it fails, sampling
inside each region after narrowing the box to it. A gate without both witnesses is constant.

## Why is this bad
An always-true gate is an unnecessary activation condition (one of the fixes the GenHRL paper's
human verifier made by hand): it costs reading time and hides the term's real scope. An
always-false gate silently disables its term.

## Example
```
shape lift = g1.pelvis.pos.z - 0.7 m scale 0.1 m clip [-1, 1] when g1.pelvis.pos.z > -1 m;
```

## Use instead
```
shape lift = g1.pelvis.pos.z - 0.7 m scale 0.1 m clip [-1, 1];
```
""")

HEIGHT_WITHOUT_TARGET = _code(
    "GH307", "height-without-target",
    "A main or shape term that keeps growing with a height up to the top of the reachable range.",
    """
## What it does
Moves each height that a `main` or `shape` term reads (a robot body's, site's or the centre of
mass's z, or an object's) to the top of its reachable range and a little below, on sampled
states, and reports a term that is higher at the top on many states and lower on none: it is
maximised by jumping (or throwing the object) as high as possible.

## Why is this bad
"Maximising a height instead of a target height" is the first fix in the GenHRL paper's table
of reward repairs: the policy learns to leap instead of to clear the obstacle and land.

## Example
```
shape clear = g1.pelvis.pos.z scale 1 m;
```

## Use instead
```
shape clear = -abs(g1.pelvis.pos.z - 1.0 m) scale 0.2 m clip [-3, 0];
```
""")

ONE_SIDED_LATERAL = _code(
    "GH308", "one-sided-lateral-term",
    "A main or shape term monotone in a robot body's lateral position y, without an optimum.",
    """
## What it does
Sweeps each lateral coordinate (y) of a robot body, site or centre of mass that a `main` or
`shape` term reads across its reachable range, on sampled states, and reports a term that only
ever rises (or only ever falls) along the sweep on at least two states: the reward keeps pushing
the robot sideways.

## Why is this bad
A signed lateral offset, or `min(...)` where `abs` was meant, rewards drifting to one side
forever; the GenHRL paper's verifier repaired both by hand. A lateral goal needs an optimum.

## Example
```
shape align = -(g1.pelvis.pos.y - ball.pos.y) scale 0.5 m;
```

## Use instead
```
shape align = -abs(g1.pelvis.pos.y - ball.pos.y) scale 0.5 m clip [-3, 0];
```
""")

REDUNDANT_TERMS = _code(
    "GH309", "redundant-terms",
    "Two terms of one skill that carry the same signal (one is an affine function of the other).",
    """
## What it does
Evaluates every term of a skill (value, `scale`, `clip` and gate) on a batch of sampled states
and reports a pair where one equals `a * other + b` on all of them (equal, proportional, or
merely offset).

## Why is this bad
Redundant terms double-count one objective (or cancel it, with `a < 0`), hide the real weight
of that objective and slow training; the GenHRL paper's verifier removed such terms by hand.

## Example
```
main  approach = -abs(g1.pelvis.pos.x - 2.6 m) scale 1 m;
shape progress = -abs(2.6 m - g1.pelvis.pos.x) scale 0.5 m weight 0.3;
```

## Use instead
```
main approach = -abs(g1.pelvis.pos.x - 2.6 m) scale 1 m weight 1.6;
```
""")
