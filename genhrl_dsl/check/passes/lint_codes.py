"""Diagnostic codes of the lints (GH7xx, `genhrlc lint` only); the checks live in `lints.py`."""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, summary: str, doc: str):
    return define_code(code, name, Severity.WARNING, summary, doc, category="lint", lint_only=True)


UNUSED_OBJECT = _code("GH701", "unused-object", "A scene object that no skill reads or observes.", """
## What it does
Reports an object that no term, gate, predicate or `let` of any skill names and that no
`observe` list contains.

## Why is this bad
No skill is rewarded or ended by it and no policy sees it: it is either a leftover or a
missing piece of the task (a wall the robot must cross but no reward mentions).

## Example
```
object crate : box { size [0.5, 0.5, 0.5] m; pos [6, 2, 0.25] m; static; }   // never named
```

## Use instead
Remove the object, or refer to it where it matters (`observe [crate];`, a term).
""")

UNUSED_LET = _code("GH702", "unused-let", "A `let` binding that its skill never uses.", """
## What it does
Reports a `let` whose name no expression of the same skill reads.

## Why is this bad
Usually a term or predicate was meant to use it and uses a copy of the value instead.

## Example
```
let target_x = low_wall.front.x - 0.5 m;
success abs(g1.pelvis.pos.x - (low_wall.front.x - 0.4 m)) < 0.1 m;
```

## Use instead
```
success abs(g1.pelvis.pos.x - target_x) < 0.1 m;
```

## Fix safety
Removing the binding is safe: a `let` has no effect of its own.
""")

MAGIC_NUMBER = _code("GH703", "magic-scene-number", "A number that copies a coordinate of a static scene object.", """
## What it does
Reports a length literal used as a world coordinate that equals a coordinate of a static
object on the same axis (`3.15 m` where `low_wall.pos.x` is 3.15 m), or a vector literal equal
to an object's centre or face point, and names the expression to write instead.

## Why is this bad
Moving the object leaves the copy behind: the reward then points at where the wall used to be.

## Example
```
success g1.pelvis.pos.x > 3.3 m;          // low_wall.back.x
```

## Use instead
```
success g1.pelvis.pos.x > low_wall.back.x;
```

## Fix safety
Unsafe: the number may equal the coordinate by coincidence.
""")

NOT_SNAKE_CASE = _code("GH705", "name-not-snake-case", "A skill, object, term, `let` or failure name that is not snake_case.", """
## What it does
Reports names with capital letters and offers the snake_case name, renamed everywhere it is used.

## Why is this bad
One naming style keeps specs readable and diffs small; `reward/<term>` metrics use these names.

## Example
```
skill WalkToWall level 0 { ... }
```

## Use instead
```
skill walk_to_wall level 0 { ... }
```

## Fix safety
Safe when the new name is free: every reference is renamed with the declaration.
""")
