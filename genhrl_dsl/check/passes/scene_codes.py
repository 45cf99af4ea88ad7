"""Diagnostic codes of the scene checks (GH6xx); the checks live in `scene.py`."""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, severity: Severity, summary: str, doc: str):
    return define_code(code, name, severity, summary, doc, category="scene")


OVERLAP = _code("GH601", "objects-overlap", Severity.ERROR, "Two scene objects penetrate each other.", """
## What it does
Reports two objects whose shapes overlap by more than 1 cm at their declared poses. Touching
(a sphere resting on a block) is fine.

## Why is this bad
MuJoCo resolves the penetration at the first step by pushing the objects apart violently, and
the faces (`top`, `front`) of the scene no longer describe where things are.

## Example
```
object block : box { size [0.5, 0.5, 0.5] m; pos [4, 0, 0.25] m; static; }
object ball : sphere { radius 0.2 m; pos [4.2, 0, 0.4] m; mass 1 kg; free; }
```

## Use instead
```
object ball : sphere { radius 0.2 m; pos [4, 0, 0.7] m; mass 1 kg; free; }   // on top
```
""")

ROBOT_OVERLAP = _code("GH602", "object-overlaps-robot", Severity.ERROR, "A scene object penetrates the robot's start pose.", """
## What it does
Places the robot's bodies at their keyframe positions (spheres joined by capsules) and reports
an object that penetrates them by more than 1 cm.

## Why is this bad
Every episode of the first skill starts with the robot inside the object; the contact solver
throws one of them away at the first step.

## Example
```
object crate : box { size [0.5, 0.5, 0.5] m; pos [0.2, 0, 0.25] m; static; }   // at the robot's knees
```

## Use instead
```
object crate : box { size [0.5, 0.5, 0.5] m; pos [2.0, 0, 0.25] m; static; }
```
""")

FLOATING = _code("GH603", "floating-object", Severity.WARNING, "An object above the floor that rests on nothing.", """
## What it does
Reports an object whose bottom is more than 1 cm above the floor with no other object's top
under it.

## Why is this bad
A free object drops at the first step, so the scene the skills were written for exists only at
time zero; a static one hangs in the air, which is rarely what was meant.

## Example
```
object ball : sphere { radius 0.2 m; pos [5, 0, 0.5] m; mass 1 kg; free; }
```

## Use instead
```
object ball : sphere { radius 0.2 m; pos [5, 0, 0.2] m; mass 1 kg; free; }
```
""")

BURIED = _code("GH604", "buried-object", Severity.ERROR, "An object whose bottom is below the floor.", """
## What it does
Reports an object whose bottom is more than 1 cm below the floor: an error for a free object,
a warning for a static one (static objects are welded to the world and never collide with the
floor, so a sunk one is legal, but its `size`, `bottom` and `pos` then describe a part nobody
can see or touch).

## Why is this bad
MuJoCo pushes a penetrating free object out of the floor violently at the first step.

## Example
```
object ball : sphere { radius 0.2 m; pos [5, 0, 0.1] m; mass 1 kg; free; }
```

## Use instead
```
object ball : sphere { radius 0.2 m; pos [5, 0, 0.2] m; mass 1 kg; free; }
```
""")

TOO_HEAVY = _code("GH605", "object-too-heavy-to-move", Severity.WARNING, "A success that needs the robot to move an object far heavier than the robot.", """
## What it does
Reports a success predicate with a comparison about a free object's pose or velocity alone
(no robot state in it, so it changes only if the object moves) when the object weighs more
than five times the robot.

## Why is this bad
The robot can barely push it: the success is probably unreachable and the skill never learns.

## Example
```
object boulder : sphere { radius 1 m; pos [5, 0, 1] m; mass 500 kg; free; }
skill push level 0 { ... success boulder.pos.x > 7 m for 0.5 s; }
```

## Use instead
```
object boulder : sphere { radius 1 m; pos [5, 0, 1] m; mass 20 kg; free; }
```
""")

STATIC_MOVES = _code("GH606", "static-object-expected-to-move", Severity.ERROR, "A success that compares the pose of a static object, which never moves.", """
## What it does
Reports a comparison in a success predicate that reads the pose (`pos`, `vel`, `up`, a face)
of a static object and no robot or free-object state.

## Why is this bad
Static objects are welded to the world: the comparison is a constant, so the success either
holds from the start or never does. Usually the object was meant to be knocked over or pushed.

## Example
```
object high_wall : box { size [0.3, 5, 1] m; pos [11, 0, 0.5] m; static; }
skill topple level 0 { ... success high_wall.up.z < 0.5 for 0.5 s; }
```

## Use instead
```
object high_wall : box { size [0.3, 5, 1] m; pos [11, 0, 0.5] m; mass 15 kg; free; }
```
""")
