"""Diagnostic codes of the hierarchy checks (GH5xx); the checks live in `hierarchy.py`."""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, severity: Severity, summary: str, doc: str):
    return define_code(code, name, severity, summary, doc, category="hierarchy")


CYCLE = _code("GH501", "skill-cycle", Severity.ERROR, "Skills that contain themselves through `children`.", """
## What it does
Finds cycles in the `children` relation (a skill that runs itself, directly or through other
skills) and reports each cycle once, at the link that closes it, with every other link labelled.

## Why is this bad
A skill that (indirectly) chooses itself never reaches a primitive: the hierarchy has no
bottom, so it cannot be trained depth first, and an episode of it could recurse forever.

## Example
```
skill course level 1 { children [walk, jump, course]; ... }
```

## Use instead
```
skill course level 1 { children [walk, jump]; ... }
```
""")

LEVEL_DISCIPLINE = _code("GH502", "level-discipline", Severity.ERROR, "A child not exactly one level below its parent, or a level that does not match having children.", """
## What it does
Checks that each child is exactly one level below its parent, that a level-0 skill has no
children, and that a skill of level n > 0 has children (with an unsafe fix to make it level 0).
Links of a cycle are left to GH501.

## Why is this bad
Level 0 outputs joint targets; a level-n policy chooses among level-(n - 1) policies. A child
two levels down, or a composite skill at level 0, has no defined action space, so the
hierarchy cannot be built or trained.

## Example
```
skill course level 2 { ... }     // its children `walk` and `jump` are level 0
```

## Use instead
```
skill course level 1 { ... }
```
""")

ORPHAN = _code("GH503", "orphan-skill", Severity.WARNING, "A primitive skill that the task never runs.", """
## What it does
In a program with composite skills, reports a level-0 skill that no `children` list names.
A program of only primitives is fine: each is a task of its own.

## Why is this bad
The task never runs it, yet it is trained as a task of its own, which costs a whole training
run: a leftover, or a skill that was meant to be listed in a parent's `children`.

## Example
```
skill course level 1 { children [walk]; ... }     // `jump` is listed nowhere
```

## Use instead
```
skill course level 1 { children [walk, jump]; ... }
```
""")

ROOT_BELOW_TOP = _code("GH504", "root-below-top-level", Severity.ERROR, "A composite skill with no parent below the highest level.", """
## What it does
Reports a composite skill (level > 0) that no `children` list names while the program has
skills of a higher level. Roots must all stand at the highest level.

## Why is this bad
The task-level policy chooses among the roots, which must be options of one kind; a shallower
hierarchy beside the task is a sub-task the task never runs (its training is wasted), or a
skill whose level is wrong.

## Example
```
skill task level 2 { children [approach]; }
skill approach level 1 { children [walk]; success g1.pelvis.pos.x > 2 m for 1 s; }
skill course level 1 { children [jump]; ... }     // no parent
```

## Use instead
```
skill task level 2 { children [approach, course]; }
skill approach level 1 { children [walk]; success g1.pelvis.pos.x > 2 m for 1 s; }
skill course level 1 {
  children [jump];
  init after approach;
  success g1.pelvis.pos.x > low_wall.back.x + 0.5 m for 1 s;
}
```
""")

INIT_ORDER = _code("GH505", "init-after-not-previous", Severity.WARNING, "`init after X` where X is not the skill that runs just before.", """
## What it does
Skills run depth first. A skill's start states are the success states of the skill of its level
that ran just before it: its previous sibling, or for a first child the last skill of its level
in the previous branch. Reports `init after X` naming another skill, `init after` on the
first skill of a level, and a skill that runs after another but has no `init` (it would
start from the robot's keyframe; write `init default;` if that is meant).

## Why is this bad
The skill would train from states the task never puts it in, so it fails once composed.

## Example
```
skill walk level 0 { init after jump; ... }     // `walk` runs first, `jump` after it
```

## Use instead
```
skill walk level 0 { init default; ... }
```
""")

MISSING_SUCCESS = _code("GH506", "missing-success", Severity.ERROR, "A skill without a `success` predicate.", """
## What it does
Requires a `success` predicate on every skill except a composite task root (a root of level
> 0), which is complete when its last child succeeds.

## Why is this bad
Success ends a child's option inside its parent and supplies the start states of the next
skill; without it a skill only ever ends by timeout or failure, and the skill after it has no
start states to train from.

## Example
```
skill jump level 0 { init after walk; reward { ... } timeout 6 s; }
```

## Use instead
```
skill jump level 0 {
  init after walk;
  reward { ... }
  success g1.pelvis.pos.x > low_wall.back.x + 0.5 m and g1.pelvis.pos.z > 0.6 m for 1 s;
  timeout 6 s;
}
```
""")

COMPOSITE_ACTION = _code("GH507", "composite-reads-action", Severity.WARNING, "A composite skill's terms or predicates read the robot's joint-level action.", """
## What it does
Reports `g1.action` in the reward terms, gates, success or failures of a skill of level > 0.

## Why is this bad
A composite skill's action is the index of the child it runs; `g1.action` is what its frozen
children output, which it cannot shape. The term only adds noise to its return; an effort
penalty belongs in the primitives.

## Example
```
skill course level 1 {
  reward {
    main progress = g1.pelvis.pos.x - low_wall.back.x scale 1 m clip [-4, 0.5];
    penalty effort = sum_sq(g1.action) weight 0.01;
  }
  ...
}
```

## Use instead
```
skill course level 1 {
  reward { main progress = g1.pelvis.pos.x - low_wall.back.x scale 1 m clip [-4, 0.5]; }
  ...
}
```
""")

INIT_INVALID = _code("GH508", "init-after-invalid", Severity.ERROR, "`init after` naming the skill itself or a skill of another level.", """
## What it does
Reports `init after X` where X is the skill itself or a skill of a different level.

## Why is this bad
Start states come from the success states of the previous skill of the same level; a skill of
another level ends in states of another granularity, and a skill cannot follow itself, so the
skill would have no start states to train from.

## Example
```
skill jump level 0 { init after course; ... }    // `course` is level 1
```

## Use instead
```
skill jump level 0 { init after walk; ... }
```
""")

SHARED_CHILD = _code("GH509", "child-listed-twice", Severity.ERROR, "A skill named in more than one `children` entry.", """
## What it does
Reports a skill listed more than once in `children`: in two parents' lists or twice in one.

## Why is this bad
A skill has one place in the execution order: one parent, and one predecessor whose success
states it starts from. Listed twice, its start states mix two situations and its success has
to mean two different targets.

## Example
```
skill course level 1 { children [walk, jump, walk]; ... }
```

## Use instead
```
skill course level 1 { children [walk, jump]; ... }
```
Give the second place its own skill (`walk_to_ball`), with its own target and `init after`.
""")
