"""Diagnostic codes of name resolution (GH1xx) and of types and units (GH2xx).

The analysis passes define their own codes in `genhrl_dsl/check/passes/`.
"""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, summary: str, doc: str, category: str, severity=Severity.ERROR):
    return define_code(code, name, severity, summary, doc, category=category)


UNKNOWN_NAME = _code(
    "GH101", "unknown-name",
    "A name that is not an object, skill, `let` binding, robot or builtin.",
    """
## What it does
Resolves every name of a spec and reports the ones that name nothing, with the closest existing
name as a suggested fix.

## Why is this bad
A misspelt name would otherwise only surface at training time, or not at all.

## Example
```
success dist(g1.pelvis, lowwall) < 0.5 m;   // the object is `low_wall`
```

## Use instead
```
success dist(g1.pelvis, low_wall) < 0.5 m;
```
""", "names")

UNKNOWN_ROBOT_PART = _code(
    "GH102", "unknown-robot-part",
    "A robot member that is not a body, site, joint or alias of the robot's MJCF.",
    """
## What it does
Checks `g1.<name>` against the bodies, sites and joints of the robot's real MJCF model (and the
binding's aliases such as `torso` or `left_foot`), suggesting the nearest name.

## Example
```
g1.left_ankle.pos.z      // the G1 has left_ankle_pitch_link and left_ankle_roll_link
```

## Use instead
```
g1.left_ankle_roll_link.pos.z
```
""", "names")

DUPLICATE_DEFINITION = _code(
    "GH103", "duplicate-definition",
    "Two definitions of one name (objects, skills, terms, failures, `let`s, aliases).",
    """
## What it does
Names are unique in their namespace: objects and skills in the program, terms, failures and
`let` bindings within a skill. A `let` may not shadow an object or the robot.
""", "names")

DUPLICATE_FIELD = _code(
    "GH104", "duplicate-field",
    "A field or modifier given twice in one block.",
    """
## What it does
Reports `mass 1 kg; ... mass 2 kg;` in one object, or `weight` twice on one term. Only the
first would count; the second is almost always a copy-paste mistake.
""", "names")

MISSING_FIELD = _code(
    "GH105", "missing-field",
    "A required field or declaration is missing.",
    """
## What it does
Reports what a spec needs and lacks: a `robot` declaration; `size` on a box; `radius` on a
sphere; `radius` and `length` on cylinders and capsules; `pos` on every object; `mass` on a
free object; a `success` predicate on every skill.
""", "names")

UNKNOWN_ATTRIBUTE = _code(
    "GH106", "unknown-attribute",
    "`.name` that the value or entity before it does not have.",
    """
## What it does
Checks member access: robot parts have `pos vel angvel up forward`, joints `pos vel`, objects
`pos vel angvel up size radius length mass top bottom front back left right`, 3-vectors
`x y z`, and the robot itself `action joint_pos joint_vel com com_vel pos vel up`.

## Example
```
g1.pelvis.position.z
```

## Use instead
```
g1.pelvis.pos.z
```
""", "names")

UNKNOWN_ROBOT = _code(
    "GH107", "robot-unavailable",
    "The robot model is unknown or its MJCF cannot be loaded.",
    """
## What it does
Resolves `robot NAME : MODEL` to a robot binding (`unitree_g1`, `point_mass`) or
`robot NAME : mjcf "path.xml"` to a project MJCF, and loads its body and site tables. Offline,
set `MENAGERIE_ROOT` to a folder holding `unitree_g1/`.
""", "names")

UNKNOWN_KEYFRAME = _code(
    "GH108", "unknown-keyframe",
    "`keyframe NAME` names no keyframe of the robot's MJCF.",
    """
## What it does
The start pose comes from a keyframe of the model (`knees_bent` or `home` for the G1); the
name must exist in the MJCF.
""", "names")

MISPLACED_FIELD = _code(
    "GH109", "misplaced-field",
    "A field that does not apply here (e.g. `radius` on a box, `mass` on a static object).",
    """
## What it does
Reports fields that have no meaning for the declaration they are in: `radius` or `length` on a
box, `size` on a sphere, `mass` on a static object (static objects are welded to the world and
never move, so their mass is never used), `static` and `free` together.
""", "names", Severity.WARNING)

DIMENSION_MISMATCH = _code(
    "GH201", "dimension-mismatch",
    "Quantities of different physical dimensions are added, compared or passed together.",
    """
## What it does
Tracks the dimension (length, time, mass, angle) of every expression through arithmetic and
builtins, and reports sums, comparisons and arguments that mix dimensions. A bare `0` adapts
to any dimension; any other number is dimensionless unless it carries a unit.

## Example
```
success g1.pelvis.pos.z > 0.7;          // metres compared with a plain number
timeout 10 m;                           // a length where a duration belongs
```

## Use instead
```
success g1.pelvis.pos.z > 0.7 m;
timeout 10 s;
```
""", "types")

SHAPE_MISMATCH = _code(
    "GH202", "shape-mismatch",
    "A vector where a scalar is needed, or vectors of different lengths.",
    """
## What it does
Reports a 3-vector used as a number (a position compared with a height), and vector arithmetic
on different lengths. The help suggests a component (`.x`, `.z`) or `norm()`.

## Example
```
success g1.pelvis.pos > 0.7 m;
```

## Use instead
```
success g1.pelvis.pos.z > 0.7 m;
```
""", "types")

BOOL_NUMBER_MISMATCH = _code(
    "GH203", "bool-number-mismatch",
    "A boolean used as a number, or a number where a predicate is needed.",
    """
## What it does
`success`, `failure` and `when` need predicates; reward values need numbers. `and`/`or`/`not`
take booleans; arithmetic takes numbers.
""", "types")

TERM_NOT_DIMENSIONLESS = _code(
    "GH204", "term-not-dimensionless",
    "A reward term whose value divided by its `scale` still has a unit.",
    """
## What it does
A term contributes `weight * value / scale`; that must be a pure number so that weights of
different terms are comparable. Give the term a `scale` in the unit of its value.

## Example
```
main progress = g1.pelvis.pos.x - low_wall.pos.x;
```

## Use instead
```
main progress = g1.pelvis.pos.x - low_wall.pos.x scale 1 m;
```
""", "types")

DURATION_NOT_MULTIPLE = _code(
    "GH205", "duration-not-multiple-of-step",
    "A `for` dwell or `timeout` that is not a whole number of control steps.",
    """
## What it does
Dwell counters and timeouts count control steps exactly. A duration that is not a multiple of
`ctrl_dt` would be silently rounded. (The paper's code counted 0.005 s steps while the env
stepped every 0.02 s, so "0.5 s" meant 2 s; here the semantics are exact and checked.)

## Example
```
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
... success ... for 0.25 s;     // 12.5 steps
```

## Use instead
```
... success ... for 0.24 s;
```
""", "types")

CTRL_DT_NOT_MULTIPLE = _code(
    "GH206", "ctrl-dt-not-multiple-of-timestep",
    "`ctrl_dt` is not a whole number of physics timesteps.",
    """
## What it does
Each control step runs `ctrl_dt / timestep` physics steps of the MJCF's timestep (0.004 s for
the G1), so `ctrl_dt` must be a positive multiple of it.
""", "types")

BAD_ARGUMENTS = _code(
    "GH207", "bad-arguments",
    "A builtin called with the wrong number or kind of arguments.",
    """
## What it does
Checks every builtin call against its signature (`genhrlc explain` lists no builtins; see the
language reference): `dist` takes two points or entities, `upright` a robot part and an angle,
`contact` a robot part and an object or `floor`, `exp`/`tanh` dimensionless numbers.
""", "types")

INVALID_VALUE = _code(
    "GH208", "invalid-value",
    "A value out of its allowed range: negative mass, non-integer level, zero scale, ...",
    """
## What it does
Checks constant fields: sizes, radii, masses, `ctrl_dt`, `scale` and `weight` must be
positive; `level`, `envs`, `seed` and budgets non-negative integers; `clip [lo, hi]` needs
lo < hi; friction is non-negative.
""", "types")

NOT_CONSTANT = _code(
    "GH209", "not-constant",
    "A field that must be a compile-time constant depends on the state.",
    """
## What it does
`weight`, `scale`, `clip`, durations and scene geometry are fixed when the spec is compiled;
they may use scene constants (`low_wall.size.z`) but not the robot's state.
""", "types")
