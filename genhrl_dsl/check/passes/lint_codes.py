"""Diagnostic codes of the lints (GH7xx, `genhrlc lint` only); the checks live in `lints.py`."""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, summary: str, doc: str):
    return define_code(code, name, Severity.WARNING, summary, doc, category="lint", lint_only=True)


UNUSED_OBJECT = _code("GH701", "unused-object", "A scene object that no skill reads or observes.", """
## What it does
Reports (`genhrlc lint` only) an object that no term, gate, predicate or `let` of any skill
names and that no `observe` list contains.

## Why is this bad
No skill is rewarded or ended by it and no policy sees it, yet it is simulated in every
environment: it is either a leftover, or a missing piece of the task (a wall the robot must
cross but no reward mentions).

## Example
```
object crate : box { size [0.5, 0.5, 0.5] m; pos [6, 2, 0.25] m; static; }   // named nowhere
```

## Use instead
```
object crate : box { size [0.5, 0.5, 0.5] m; pos [6, 2, 0.25] m; static; }
observe [crate];
```
Or remove the object, or refer to it where it matters (a term, a predicate).
""")

UNUSED_LET = _code("GH702", "unused-let", "A `let` binding that its skill never uses.", """
## What it does
Reports (`genhrlc lint` only) a `let` whose name no expression of the same skill reads, with a
safe fix that removes it.

## Why is this bad
Usually a term or predicate was meant to use it and uses a copy of the value instead: the
copy is left behind when the `let` is changed, and the reward and the success then disagree
about the target.

## Example
```
let target_x = low_wall.front.x - 0.4 m;
success abs(g1.pelvis.pos.x - (low_wall.front.x - 0.4 m)) < 0.15 m and g1.pelvis.pos.z > 0.6 m for 1 s;
```

## Use instead
```
let target_x = low_wall.front.x - 0.4 m;
success abs(g1.pelvis.pos.x - target_x) < 0.15 m and g1.pelvis.pos.z > 0.6 m for 1 s;
```

## Fix safety
Removing the binding is safe: a `let` has no effect of its own.
""")

MAGIC_NUMBER = _code("GH703", "magic-scene-number", "A number that copies a coordinate of a static scene object.", """
## What it does
Reports (`genhrlc lint` only) a length literal used as a world coordinate (compared with,
added to or subtracted from a coordinate of the robot or a free object, or the value of a
`let` named `..._x`, `..._y` or `..._z`) that equals a coordinate of a static object on the
same axis (`pos` and faces on x and y, `top` on z), or a vector literal equal to a static
object's centre or face point, and names the expression to write instead.

## Why is this bad
Moving the object leaves the copy behind: the reward then points at where the wall used to be.

## Example
```
success g1.pelvis.pos.x > 3.3 m and g1.pelvis.pos.z > 0.6 m for 1 s;   // low_wall.back.x
```

## Use instead
```
success g1.pelvis.pos.x > low_wall.back.x and g1.pelvis.pos.z > 0.6 m for 1 s;
```

## Fix safety
Unsafe: the number may equal the coordinate by coincidence.
""")

NOT_SNAKE_CASE = _code("GH705", "name-not-snake-case", "A skill, object, term, `let` or failure name that is not snake_case.", """
## What it does
Reports (`genhrlc lint` only) a skill, object, term, `let` or failure name that is not
snake_case (lower-case letters, digits and `_`), and offers the snake_case name.

## Why is this bad
One naming style keeps specs readable and diffs small, and `reward/<term>` metrics and
checkpoints are named after these names.

## Example
```
main walkToWall = -abs(g1.pelvis.pos.x - (low_wall.front.x - 0.4 m)) scale 1 m clip [-4, 0];
```

## Use instead
```
main walk_to_wall = -abs(g1.pelvis.pos.x - (low_wall.front.x - 0.4 m)) scale 1 m clip [-4, 0];
```

## Fix safety
Safe when the new name is free: the declaration and every reference are renamed together.
""")
