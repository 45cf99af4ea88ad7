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
Resolves every name of a spec and reports the ones that name nothing: in expressions (objects,
`let`s, the robot, `floor`), function calls (`distance(...)` for `dist`), `children`, `init
after` and `observe`, and a builtin written without its call (`abs > 1 m`). When a close name
exists the help suggests it, with a fix that renames (safe when only one name is close).

## Why is this bad
The term or predicate has nothing to read, so the skill cannot be compiled. In the GenHRL
paper's generated Python the same slip surfaced only when the environment first ran, or read
the wrong variable silently; here it is caught before anything is built.

## Example
```
shape align = -abs(g1.pelvis.pos.y - lowwall.pos.y) scale 0.3 m clip [-3, 0] weight 0.2;
```

## Use instead
```
shape align = -abs(g1.pelvis.pos.y - low_wall.pos.y) scale 0.3 m clip [-3, 0] weight 0.2;
```
""", "names")

UNKNOWN_ROBOT_PART = _code(
    "GH102", "unknown-robot-part",
    "A robot member that is not a body, site, joint or alias of the robot's MJCF.",
    """
## What it does
Checks `g1.<name>` against the bodies, sites and joints of the robot's real MJCF model, the
binding's aliases (such as `torso` or `left_foot`), the spec's own `alias`es and the robot's
attributes (`action`, `joint_pos`, `com`, ...), suggesting the nearest names. An `alias` whose
target is not a body, site or joint of that kind is reported too.

## Why is this bad
The term or predicate would read a part the robot does not have, so the skill cannot be
compiled. Robot part names are long and similar (the G1 has `left_ankle_pitch_link` and
`left_ankle_roll_link`, no `left_ankle`), an easy slip for a language model.

## Example
```
shape feet = -abs(g1.left_ankle.pos.x - g1.right_ankle_roll_link.pos.x)
    scale 0.3 m clip [-3, 0] weight 0.1;
```

## Use instead
```
shape feet = -abs(g1.left_ankle_roll_link.pos.x - g1.right_ankle_roll_link.pos.x)
    scale 0.3 m clip [-3, 0] weight 0.1;
```
""", "names")

DUPLICATE_DEFINITION = _code(
    "GH103", "duplicate-definition",
    "Two definitions of one name (objects, skills, terms, failures, `let`s, aliases).",
    """
## What it does
Reports a name defined twice in its namespace: scene objects (also an object called `floor`
or like the robot) and skills (also a skill called like an object) in the program; reward
terms, failures and `let`s within a skill (a `let` may not shadow an object or the robot);
`alias`es of the robot; and a second `robot` declaration.

## Why is this bad
Only one of the two definitions could count and the other would be dropped silently: a
failure that never ends an episode, a term missing from the reward, a `reward/<term>` metric
that mixes two terms. The checker refuses instead of picking one.

## Example
```
failure fell: g1.pelvis.pos.z < 0.35 m;
failure fell: g1.torso.pos.z < 0.45 m;
```

## Use instead
```
failure fell: g1.pelvis.pos.z < 0.35 m;
failure torso_low: g1.torso.pos.z < 0.45 m;
```
""", "names")

DUPLICATE_FIELD = _code(
    "GH104", "duplicate-field",
    "A field or modifier given twice in one block.",
    """
## What it does
Reports a field or modifier given twice in one block: a field of an object, the robot or a
`train` block, a term modifier (`weight`, `scale`, `clip`, `when`), a `budget`; a skill's
`children`, `init`, `observe`, `reward`, `success`, `timeout` or `train`; and a second
top-level `train` block.

## Why is this bad
Only the first would count. The second is usually a copy-paste slip or an extra condition the
author believed was added (a second `success` line meant as "and"), which would be dropped
silently and let the skill succeed in states the author excluded.

## Example
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m for 1 s;
success g1.pelvis.pos.z > 0.6 m for 1 s;
```

## Use instead
```
success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m for 1 s;
```
""", "names")

MISSING_FIELD = _code(
    "GH105", "missing-field",
    "A required field or declaration is missing.",
    """
## What it does
Reports what a spec needs and lacks: a `robot` declaration (at the header); `size` on a box,
`radius` on a sphere, `radius` and `length` on a cylinder or capsule, `pos` on every object,
`mass` on a free object (at the object's name); and the `success` that an `auto_shape` term
derives its value from. (A skill without `success` is GH506.)

## Why is this bad
The missing value has no sensible default: without it the scene cannot be built (MuJoCo needs
a shape's extent and a free body's mass) or the term has nothing to be derived from, so the
spec cannot be compiled or trained.

## Example
```
object ball : sphere { radius 0.2 m; pos [6, 0, 0.2] m; free; }
```

## Use instead
```
object ball : sphere { radius 0.2 m; pos [6, 0, 0.2] m; mass 1 kg; free; }
```
""", "names")

UNKNOWN_ATTRIBUTE = _code(
    "GH106", "unknown-attribute",
    "`.name` that the value or entity before it does not have.",
    """
## What it does
Checks member access on everything but the robot itself (GH102 covers `g1.<name>`): bodies have
`pos vel angvel up forward`, sites and joints `pos vel`, objects `pos vel angvel up size radius
length mass top bottom front back left right`, 3-vectors `x y z`. A box has no `radius` or
`length` (use `size`), and a static object has no `mass`.

## Why is this bad
The expression has no value to read, so the skill cannot be compiled. The help suggests the
nearest attribute, with a fix that renames it.

## Example
```
shape align = -abs(g1.pelvis.position.y - low_wall.pos.y) scale 0.3 m clip [-3, 0] weight 0.2;
```

## Use instead
```
shape align = -abs(g1.pelvis.pos.y - low_wall.pos.y) scale 0.3 m clip [-3, 0] weight 0.2;
```
""", "names")

UNKNOWN_ROBOT = _code(
    "GH107", "robot-unavailable",
    "The robot model is unknown or its MJCF cannot be loaded.",
    """
## What it does
Resolves `robot NAME : MODEL` to a robot binding (`unitree_g1`, `point_mass`) or
`robot NAME : mjcf "path.xml"` to an MJCF file inside the project, and loads its body, site,
joint and keyframe tables. Reports an unknown model (suggesting the nearest), a missing or
invalid MJCF, and a menagerie model that is not installed: offline, set `MENAGERIE_ROOT` to a
folder holding `unitree_g1/`.

## Why is this bad
Every robot part name, the start pose, the physics timestep and the contacts come from the
MJCF: without it nothing about the robot can be checked, and nothing can be compiled or trained.

## Example
```
robot g1 : unitree_h1 { ctrl_dt 0.02 s; }
```

## Use instead
```
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
```
""", "names")

UNKNOWN_KEYFRAME = _code(
    "GH108", "unknown-keyframe",
    "`keyframe NAME` names no keyframe of the robot's MJCF.",
    """
## What it does
Reports `keyframe NAME` in the robot block when the robot's MJCF has no keyframe of that name,
listing the ones it has (`home` and `knees_bent` for the G1). Without `keyframe` the robot
starts from the binding's default keyframe.

## Why is this bad
The first skill's episodes start from this pose, and every check of the start state (GH402,
GH409, GH602) reads it: an unknown keyframe leaves the task without a start.

## Example
```
robot g1 : unitree_g1 { ctrl_dt 0.02 s; keyframe standing; }
```

## Use instead
```
robot g1 : unitree_g1 { ctrl_dt 0.02 s; keyframe knees_bent; }
```
""", "names")

MISPLACED_FIELD = _code(
    "GH109", "misplaced-field",
    "A field that does not apply here (e.g. `radius` on a box, `mass` on a static object).",
    """
## What it does
Reports fields that have no effect where they are: `radius` or `length` on a box, `size` on
a sphere, cylinder or capsule, `length` on a sphere, `mass` on a static object (static objects
are welded to the world), `static` and `free` together (the object is read as free), and
`scale` on `auto_shape` (it normalises each comparison itself). On a marker, which is fixed
and never collides, `mass` and `static` or `free` are errors: they contradict what a marker is.

## Why is this bad
The field is ignored, so the task is not the one the author had in mind: a "200 kg" wall that is
in fact welded to the world and never moves, a scale that does not change the term.

## Example
```
object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; mass 200 kg; static; }
```

## Use instead
```
object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }
```
""", "names", Severity.WARNING)

DIMENSION_MISMATCH = _code(
    "GH201", "dimension-mismatch",
    "Quantities of different physical dimensions are added, compared or passed together.",
    """
## What it does
Tracks the dimension (length, time, mass, angle) of every expression through arithmetic and
builtins, and reports sums, comparisons, `min`/`max`/`clip` arguments and vector elements that
mix dimensions, `exp`/`tanh` of a quantity with a unit, and fields in the wrong unit (`timeout`
in metres, the tilt limit of `upright` in metres). A bare `0` adapts to any dimension; any other
number without a unit is dimensionless.

## Why is this bad
A comparison of a height with `0.35` compares metres with a pure number: the threshold means
nothing, and a unit slip in generated reward code (metres against centimetres, seconds against
steps) silently trains a different task. Here it is refused before training.

## Example
```
failure fell: g1.pelvis.pos.z < 0.35;
timeout 10 m;
```

## Use instead
```
failure fell: g1.pelvis.pos.z < 0.35 m;
timeout 10 s;
```
""", "types")

SHAPE_MISMATCH = _code(
    "GH202", "shape-mismatch",
    "A vector where a scalar is needed, or vectors of different lengths.",
    """
## What it does
Reports a vector where a scalar is needed (a position compared with a height, a vector reward
term, a vector argument of `min`, `sqrt` or `^`), arithmetic on vectors of different lengths or
on a vector and a scalar, a robot part or object used as a value, and `size`, `pos` or `euler`
without three elements. The help suggests a component (`.x`, `.z`) or `norm()`.

## Why is this bad
The expression has no single meaning: generated array code would broadcast `pos < 0.35 m` over
the three coordinates and then pick one with `any` or `all`, often not the one meant. Here the
author says which component counts.

## Example
```
failure fell: g1.pelvis.pos < 0.35 m;
```

## Use instead
```
failure fell: g1.pelvis.pos.z < 0.35 m;
```
""", "types")

BOOL_NUMBER_MISMATCH = _code(
    "GH203", "bool-number-mismatch",
    "A boolean used as a number, or a number where a predicate is needed.",
    """
## What it does
`success`, `failure` and `when` need predicates; reward values, term modifiers and fields need
numbers. `and`, `or` and `not` take predicates; arithmetic and comparisons take numbers. This
reports the ones that get the other kind.

## Why is this bad
There is no meaning to choose: a boolean reward would be a 0/1 bonus with no gradient toward
it, a number as a success would hold wherever it is non-zero. The author must say which
comparison or which quantity is meant.

## Example
```
shape stand = upright(g1, 15 deg) weight 0.1;
```

## Use instead
```
shape stand = -tilt(g1) scale 15 deg clip [-3, 0] weight 0.1;
```
""", "types")

TERM_NOT_DIMENSIONLESS = _code(
    "GH204", "term-not-dimensionless",
    "A reward term whose value divided by its `scale` still has a unit.",
    """
## What it does
A term contributes `weight * clip(value / scale)`; that must be a pure number. Reports a term
whose value has a unit and no `scale`, or a `scale` in another unit than the value (a value of
constant `0` needs none).

## Why is this bad
Without it a term's weight would depend on the unit it happens to be written in (a distance in
cm would count a hundred times one in m), so weights of different terms, and the domination
check (GH305), would compare nothing. The scale says what amount counts as 1.

## Example
```
main approach = -abs(g1.pelvis.pos.x - (low_wall.front.x - 0.4 m)) clip [-4, 0];
```

## Use instead
```
main approach = -abs(g1.pelvis.pos.x - (low_wall.front.x - 0.4 m)) scale 1 m clip [-4, 0];
```
""", "types")

DURATION_NOT_MULTIPLE = _code(
    "GH205", "duration-not-multiple-of-step",
    "A `for` dwell or `timeout` that is not a whole number of control steps.",
    """
## What it does
Dwell counters and timeouts count whole control steps of `ctrl_dt`. This reports a `for T`
dwell or a `timeout` that is not a whole number of them, with the nearest multiples as help.

## Why is this bad
A duration between two step counts would be silently rounded, so the spec would not say how
long a success must hold. The GenHRL paper's code counted 0.005 s steps while the env stepped
every 0.02 s, so "0.5 s" meant 2 s; here the semantics are exact and checked.

## Example
```
timeout 10.01 s;     // 500.5 steps of 0.02 s
```

## Use instead
```
timeout 10 s;
```
""", "types")

CTRL_DT_NOT_MULTIPLE = _code(
    "GH206", "ctrl-dt-not-multiple-of-timestep",
    "`ctrl_dt` is not a whole number of physics timesteps.",
    """
## What it does
Each control step runs `ctrl_dt / timestep` physics steps of the MJCF's timestep (0.004 s for
the G1), so `ctrl_dt` must be a positive whole multiple of it. The help names the nearest one.

## Why is this bad
The environment cannot run a fraction of a physics step: the control rate would be rounded
silently, and with it every dwell and timeout counted in control steps.

## Example
```
robot g1 : unitree_g1 { ctrl_dt 0.01 s; }     // 2.5 physics steps
```

## Use instead
```
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
```
""", "types")

BAD_ARGUMENTS = _code(
    "GH207", "bad-arguments",
    "A builtin called with the wrong number or kind of arguments.",
    """
## What it does
Checks every builtin call against its signature (see the language reference): the number of
arguments; `dist` and `dist_xy` take points (3-vectors in m, or a robot part or object; not the
floor or a joint); `tilt`, `upright` and `contact` take the robot or one of its bodies;
`contact`'s second argument is a scene object or `floor` but not a marker, and its body must
have a collision geom in the MJCF.

## Why is this bad
The call has no meaning (the floor has no position), or none that can ever hold: a body without
a collision geom never touches anything, and nothing ever touches a marker, so a success that
needs such a contact is unreachable.

## Example
```
failure fell: dist(g1.pelvis, floor) < 0.35 m;
```

## Use instead
```
failure fell: g1.pelvis.pos.z < 0.35 m;
```
""", "types")

INVALID_VALUE = _code(
    "GH208", "invalid-value",
    "A value out of its allowed range: negative mass, non-integer level, zero scale, ...",
    """
## What it does
Checks values against their allowed range: sizes, radii, lengths, masses, `ctrl_dt`,
`action_scale`, `scale`, `weight` and `timeout` must be positive; dwells, `friction` and
`keyframe_noise` non-negative; `level` and `seed` whole numbers >= 0, `envs` and budgets >= 1;
`clip [lo, hi]` and `clip(x, lo, hi)` need lo < hi; no division by a constant zero.

## Why is this bad
Such a value breaks training rather than tuning it: a zero scale or a division by zero gives
NaN rewards, a zero timeout ends every episode before its first step, and a negative weight on
a `penalty` rewards what it was meant to punish (its sign comes from `penalty`).

## Example
```
penalty effort = sum_sq(g1.action) weight -0.01;
```

## Use instead
```
penalty effort = sum_sq(g1.action) weight 0.01;
```
""", "types")

NOT_CONSTANT = _code(
    "GH209", "not-constant",
    "A field that must be a compile-time constant depends on the state.",
    """
## What it does
`weight`, `scale`, `clip`, durations (`timeout`, `for`), exponents, object fields and robot
fields are fixed when the spec is compiled. They may use scene constants (`low_wall.size.z`,
the faces of static objects) but not the robot's or a free object's state.

## Why is this bad
They become the environment's structure: step counters, clip bounds, the MuJoCo model. A
weight that reads the state is a different reward (the product of two terms) in disguise, and
the analyses that bound and compare terms (GH303, GH305) assume it is fixed.

## Example
```
shape align = -abs(g1.pelvis.pos.y - low_wall.pos.y) scale 0.3 m clip [-3, 0]
    weight g1.pelvis.pos.z / 1 m;
```

## Use instead
```
shape align = -abs(g1.pelvis.pos.y - low_wall.pos.y) scale 0.3 m clip [-3, 0] weight 0.2;
```
""", "types")
