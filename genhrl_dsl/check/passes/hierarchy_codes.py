"""Diagnostic codes of the hierarchy checks (GH5xx); the checks live in `hierarchy.py`."""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, severity: Severity, summary: str, doc: str):
    return define_code(code, name, severity, summary, doc, category="hierarchy")


CYCLE = _code("GH501", "skill-cycle", Severity.ERROR, "Skills that contain themselves through `children`.", """
## What it does
Finds cycles in the `children` relation and reports each once, with every link along it.

## Why is this bad
A skill that (indirectly) chooses itself never reaches a primitive: the hierarchy has no bottom,
so it cannot be trained depth first or executed.

## Example
```
skill cross level 1 { children [approach, cross]; ... }
```

## Use instead
```
skill cross level 1 { children [approach, jump]; ... }
```
""")

LEVEL_DISCIPLINE = _code("GH502", "level-discipline", Severity.ERROR, "A child not exactly one level below its parent, or a level that does not match having children.", """
## What it does
Checks that each child is exactly one level below its parent, that a level-0 skill has no
children, and that a skill of level n > 0 has children.

## Why is this bad
Level 0 outputs joint targets; a level-n policy chooses among level-(n - 1) policies. A child
two levels down, or a composite skill at level 0, has no defined action space.

## Example
```
skill task level 2 { children [walk_to_wall]; ... }   // walk_to_wall is level 0
```

## Use instead
```
skill task level 1 { children [walk_to_wall]; ... }
```
""")

ORPHAN = _code("GH503", "orphan-skill", Severity.WARNING, "A primitive skill that the task never runs.", """
## What it does
In a program with composite skills, reports a level-0 skill that no `children` list names.

## Why is this bad
The task never executes it, yet it is trained as a task of its own: a leftover or a skill
that was meant to be listed in a parent's `children`.

## Example
```
skill cross level 1 { children [approach, jump]; ... }
skill land level 0 { ... }          // listed nowhere
```

## Use instead
```
skill cross level 1 { children [approach, jump, land]; ... }
```
""")

ROOT_BELOW_TOP = _code("GH504", "root-below-top-level", Severity.ERROR, "A composite skill with no parent below the highest level.", """
## What it does
Reports a composite skill (level > 0) that no `children` list names while the program has
skills of a higher level. Roots must all stand at the highest level.

## Why is this bad
The task-level policy chooses among the roots, which must be options of one kind; a shallower
hierarchy beside the task is a sub-task the task never runs, or a skill whose level is wrong.

## Example
```
skill course level 2 { children [jump_over_wall]; ... }
skill push_ball level 1 { children [walk_to_ball, push]; ... }   // no parent
```

## Use instead
```
skill course level 2 { children [jump_over_wall, push_ball]; ... }
```
""")

INIT_ORDER = _code("GH505", "init-after-not-previous", Severity.WARNING, "`init after X` where X is not the skill that runs just before.", """
## What it does
Skills run depth first. A skill's start states are the success states of the skill of the same
level that ran just before it: its previous sibling, or for a first child the last skill of its
level in the previous branch. This check reports `init after X` naming another skill, `init
after` on the first skill of a level, and a skill that runs after another but has no `init`
at all (it would start from the robot's keyframe; write `init default;` if that is meant).

## Why is this bad
The skill would train from states the task never puts it in, so it fails once composed.

## Example
```
skill cross level 1 { children [approach, prepare, jump]; ... }
skill jump level 0 { init after approach; ... }     // prepare runs in between
```

## Use instead
```
skill jump level 0 { init after prepare; ... }
```
""")

MISSING_SUCCESS = _code("GH506", "missing-success", Severity.ERROR, "A skill without a `success` predicate.", """
## What it does
Requires a `success` predicate on every skill except a composite task root (a root of level
> 0), which is complete when its last child succeeds.

## Why is this bad
Success ends a child's option inside its parent and supplies the start states of the next
skill; without it a skill only ever ends by timeout or failure.

## Example
```
skill walk_to_wall level 0 { reward { ... } timeout 10 s; }
```

## Use instead
```
skill walk_to_wall level 0 {
  reward { ... }
  success abs(g1.pelvis.pos.x - (low_wall.front.x - 0.5 m)) < 0.1 m for 0.5 s;
  timeout 10 s;
}
```
""")

COMPOSITE_ACTION = _code("GH507", "composite-reads-action", Severity.WARNING, "A composite skill's terms or predicates read the robot's joint-level action.", """
## What it does
Reports `g1.action` in the reward, success or failures of a skill of level > 0.

## Why is this bad
A composite skill's action is the index of the child it runs; `g1.action` is what its frozen
children output, which it cannot shape. An effort penalty belongs in the primitives.

## Example
```
skill cross level 1 { children [approach, jump]; reward { penalty effort = sum_sq(g1.action); ... } }
```

## Use instead
```
skill jump level 0 { reward { penalty effort = sum_sq(g1.action) weight 0.01; ... } }
```
""")

INIT_INVALID = _code("GH508", "init-after-invalid", Severity.ERROR, "`init after` naming the skill itself or a skill of another level.", """
## What it does
Reports `init after X` where X is the skill itself or a skill of a different level.

## Why is this bad
Start states come from the success states of the previous skill of the same level; a skill of
another level ends in states of another granularity, and a skill cannot follow itself.

## Example
```
skill jump level 0 { init after cross; ... }    // cross is level 1
```

## Use instead
```
skill jump level 0 { init after approach; ... }
```
""")

SHARED_CHILD = _code("GH509", "child-listed-twice", Severity.ERROR, "A skill named in more than one `children` entry.", """
## What it does
Reports a skill listed twice, in two parents' `children` or twice in one list.

## Why is this bad
A skill has one place in the execution order: one parent, one predecessor whose success
states it starts from. Listed twice, its start states mix two situations.

## Example
```
skill cross_a level 1 { children [walk, jump_a]; ... }
skill cross_b level 1 { children [walk, jump_b]; ... }
```

## Use instead
Give each place its own skill (`walk_to_a`, `walk_to_b`), each with its own target.
""")
