"""Diagnostic codes of the predicate analysis (GH4xx); the checks live in `predicates.py`."""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, summary: str, doc: str, severity=Severity.WARNING):
    return define_code(code, name, severity, summary, doc, category="predicates")


UNREACHABLE_SUCCESS = _code(
    "GH401", "unreachable-success",
    "A success predicate that no reachable state satisfies, or that does not depend on the state.",
    """
## What it does
Evaluates the success predicate over every state the robot and scene can reach (heights up to
the keyframe height + the robot's jump height + the highest object top, speeds within the
binding's bounds, joints within their limits), with interval logic and box contraction, and
reports one that is false throughout, pointing at the comparison that cannot hold. It also
reports a success that reads nothing of the state (only numbers and static scene geometry,
which the checker folds to constants): it is then always true or always false.

## Why is this bad
The skill can never succeed: training burns its whole budget and the next skill never gets a
start state.

## Example
```
success g1.pelvis.pos.z > 2.5 m for 1 s;
```

## Use instead
```
success g1.pelvis.pos.z > block.top.z + 0.6 m for 1 s;
```
""", Severity.ERROR)

SUCCESS_AT_START = _code(
    "GH402", "success-at-start",
    "A success predicate that already holds where the skill starts.",
    """
## What it does
Evaluates the success predicate at the skill's start state: the keyframe pose with objects at
their declared poses for a default initiation. For `init after X` the skill starts wherever X
succeeded: it is reported when neither states sampled in X's success region nor a search for a
state where X succeeds and this success fails find one that escapes it.

## Why is this bad
The skill succeeds without doing anything, so its policy learns nothing and the hierarchy
skips it.

## Example
```
success g1.pelvis.pos.z > 0.5 m for 1 s;     // the G1 starts with its pelvis at 0.755 m
```

## Use instead
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.5 m for 1 s;
```
""")

SUCCESS_AND_FAILURE = _code(
    "GH403", "success-overlaps-failure",
    "A state where the success predicate and a failure hold at once.",
    """
## What it does
Searches for a reachable state where both the success and a failure hold (narrowing the box to
that region, then sampling in it, respecting the robot's kinematic chain and what a contact
implies about positions) and reports the witness it finds.

## Why is this bad
The environment ends an episode as a failure when both hold, so these success states are
lost; usually the success lacks a condition the failure states (such as a pelvis height).

## Example
```
success g1.pelvis.pos.x > 3.8 m for 1 s;
failure fell: g1.pelvis.pos.z < 0.35 m;
```

## Use instead
```
success g1.pelvis.pos.x > 3.8 m and g1.pelvis.pos.z > 0.6 m for 1 s;
failure fell: g1.pelvis.pos.z < 0.35 m;
```
""")

DWELL_EXCEEDS_TIMEOUT = _code(
    "GH404", "dwell-exceeds-timeout",
    "A success dwell (`for T`) at least as long as the skill's timeout.",
    """
## What it does
Compares the success predicate's dwell, in control steps, with the skill's timeout, and
reports a dwell at least as long.

## Why is this bad
The predicate must hold for `T` consecutive steps, counted from the first step at the earliest,
but the episode ends at the timeout: the skill can never succeed, and the skills after it never
get start states.

## Example
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m for 12 s;
timeout 10 s;
```

## Use instead
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m for 1 s;
timeout 10 s;
```
""", Severity.ERROR)

TRANSIENT_VELOCITY = _code(
    "GH405", "transient-velocity-threshold",
    "A success or failure that thresholds a velocity without a `for` dwell.",
    """
## What it does
Reports a comparison on a velocity (a body's, site's, object's or joint's, linear or angular)
inside a success or failure predicate that has no `for` dwell.

## Why is this bad
Velocities flicker from one control step to the next (a contact impulse, a footstep): a single
step under or over the threshold ends the episode, at random, as a success or a failure.

## Example
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m
    and norm(g1.pelvis.vel) < 0.2 m/s;
```

## Use instead
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m
    and norm(g1.pelvis.vel) < 0.2 m/s for 0.5 s;
```
""")

SHORT_SUCCESS_DWELL = _code(
    "GH406", "short-success-dwell",
    "A primitive skill whose success on the robot's pose must hold for less than 0.5 s.",
    """
## What it does
Reports a primitive skill whose success predicate reads the robot's own state (positions,
orientations, velocities, joints) and has no dwell or one under 0.5 s. Predicates on objects
and contacts alone are exempt: a ball past a line or a wall knocked over stays so.

## Why is this bad
A pose held for a few steps is often a pose passed through: a stumble that briefly satisfies a
position test is rewarded as success, and the next skill starts from an unstable state. The
GenHRL paper's verifier lengthened such durations; note that its "0.5 s" was counted with a
hard-coded 0.005 s step in an environment stepping every 0.02 s, so it really meant 2 s. Here
`for T` is in seconds of simulated time, counted in control steps.

## Example
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m for 0.1 s;
```

## Use instead
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m for 1 s;
```
""")

SUCCESS_WHILE_FALLEN = _code(
    "GH407", "success-while-fallen",
    "A success that can hold while the robot has fallen (no lower bound on the pelvis height).",
    """
## What it does
For a primitive skill of a robot that can fall, restricts the root body's height to below the
binding's fall height (and every other body to what the chain above the root lets it reach)
and evaluates the success predicate there. If it may hold, and no failure of the skill surely
holds there instead (then GH403 reports any overlap), the success accepts a fallen robot.
Parent skills are exempt: they finish through their children, whose successes carry the
height condition (GH410 checks a parent against its last child).

## Why is this bad
"Missing lower bounds on pelvis height" is one of the GenHRL paper's hand fixes: the policy
learns to dive across the finish line, and the next skill starts from the floor. `upright(...)`
alone is not enough: a robot can sit upright on the floor.

## Example
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m for 1 s;
```

## Use instead
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m for 1 s;
```
""")

MISSING_LATERAL = _code(
    "GH408", "missing-lateral-component",
    "A success or main reward that places the robot along x relative to a narrow object but ignores y.",
    """
## What it does
Uses dependency analysis (which state variables, and which object coordinates, an expression
reads) to find a success comparison or a main term that relates a robot x coordinate to the x
of an object narrower than 2 m in y, while the whole success predicate (or the whole reward:
every term and gate) reads no y at all.

## Why is this bad
"A missing y component in reward and success" is one of the GenHRL paper's hand fixes: the
robot is rewarded for reaching the object's x anywhere across the arena, beside the block
instead of in front of it, and the next skill starts from there.

## Example
```
success abs(g1.pelvis.pos.x - (block.front.x - 0.4 m)) < 0.2 m and g1.pelvis.pos.z > 0.6 m for 1 s;
```

## Use instead
```
success abs(g1.pelvis.pos.x - (block.front.x - 0.4 m)) < 0.2 m and g1.pelvis.pos.z > 0.6 m
    and abs(g1.pelvis.pos.y - block.pos.y) < 0.3 m for 1 s;
```
""")

FAILURE_AT_START = _code(
    "GH409", "failure-at-start",
    "A failure predicate that already holds where the skill starts.",
    """
## What it does
Evaluates each failure at the skill's start state: the keyframe pose for a default initiation;
for `init after X`, X's success region, judged as for GH402 (no state found there where the
failure does not hold).

## Why is this bad
Every episode ends at its first step, so the skill can never learn anything.

## Example
```
failure low: g1.pelvis.pos.z < 0.8 m;     // the G1 starts with its pelvis at 0.755 m
```

## Use instead
```
failure low: g1.pelvis.pos.z < 0.35 m;
```
""", Severity.ERROR)

PARENT_SUCCESS_NOT_REACHED = _code(
    "GH410", "parent-success-not-implied",
    "A parent's success that can be false when its last child succeeds.",
    """
## What it does
Searches for a reachable state where a parent skill's last child succeeds but the parent's own
success predicate is false (respecting the robot's kinematic chain and contacts), and reports
it. A parent whose success conditions all appear among the child's is accepted at once.

## Why is this bad
The hierarchy runs the children in order; when the last one succeeds the parent should be done.
Otherwise the parent policy must find some other way to finish, which its children do not
offer, and training stalls at the top.

## Example
```
skill course level 1 { children [walk, jump]; success g1.pelvis.pos.x > 5 m for 1 s; }
skill jump level 0 { ...  success g1.pelvis.pos.x > 3.8 m and g1.pelvis.pos.z > 0.6 m for 0.5 s; }
```

## Use instead
```
skill course level 1 { children [walk, jump]; success g1.pelvis.pos.x > 3.8 m for 0.5 s; }
```
""")
