"""Diagnostic codes of the scene checks (GH6xx); the checks live in `scene.py`."""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, severity: Severity, summary: str, doc: str):
    return define_code(code, name, severity, summary, doc, category="scene")


OVERLAP = _code("GH601", "objects-overlap", Severity.ERROR, "Two scene objects penetrate each other.", """
## What it does
Reports two objects whose shapes penetrate each other by more than 1 cm at their declared
poses (exactly for axis-aligned boxes and for spheres, with trimesh and FCL otherwise), once
per object, against the first one it overlaps. Touching, such as a ball resting on a block, is
fine, and so is any overlap with a marker (`marker;`), which never collides.

## Why is this bad
MuJoCo resolves the penetration at the first step by pushing the objects apart violently, so
every episode starts with a jolt, and the faces (`top`, `front`) that terms read no longer
describe where things are.

## Example
```
object block : box { size [0.5, 0.5, 0.5] m; pos [9, 0, 0.25] m; static; }
object ball : sphere { radius 0.2 m; pos [9.2, 0, 0.4] m; mass 1 kg; free; }
```

## Use instead
```
object block : box { size [0.5, 0.5, 0.5] m; pos [9, 0, 0.25] m; static; }
object ball : sphere { radius 0.2 m; pos [9, 0, 0.7] m; mass 1 kg; free; }   // on top of it
```
""")

ROBOT_OVERLAP = _code("GH602", "object-overlaps-robot", Severity.ERROR, "A scene object penetrates the robot's start pose.", """
## What it does
Places the robot's bodies at their start keyframe (a sphere of the binding's body radius per
body, joined to its parent by a capsule) and reports an object that penetrates them by more
than 1 cm, naming the body and the area the robot starts in. Markers are left out: the robot
passes through them.

## Why is this bad
Every episode of the first skill starts with the robot inside the object: the contact solver
throws one of them away at the first step, and the start states bear no relation to the spec.

## Example
```
object crate : box { size [0.5, 0.5, 0.5] m; pos [0.2, 0, 0.25] m; static; }   // at the robot's knees
```

## Use instead
```
object crate : box { size [0.5, 0.5, 0.5] m; pos [1.5, 2, 0.25] m; static; }
```
""")

FLOATING = _code("GH603", "floating-object", Severity.WARNING, "An object above the floor that rests on nothing.", """
## What it does
Reports an object whose bottom is more than 1 cm above the floor with no other object's top
under it, with an unsafe fix that lowers it onto what is below. A marker may float (a goal in
mid-air is what it is for) and holds nothing up.

## Why is this bad
A free object drops at the first step, so the scene the skills were written for exists only at
time zero and the object's start pose differs from what the terms assume; a static one hangs
in the air, which is rarely what was meant.

## Example
```
object ball : sphere { radius 0.2 m; pos [6, 0, 0.5] m; mass 1 kg; free; }
```

## Use instead
```
object ball : sphere { radius 0.2 m; pos [6, 0, 0.2] m; mass 1 kg; free; }
```
""")

BURIED = _code("GH604", "buried-object", Severity.ERROR, "An object whose bottom is below the floor.", """
## What it does
Reports an object whose bottom is more than 1 cm below the floor, with an unsafe fix that
raises it onto the floor: an error for a free object, a warning for a static one (static
objects are welded to the world and never collide with the floor, so a sunk one is legal, but
its `size`, `bottom` and `pos` then describe a part nobody can see or touch). A marker may
reach below the floor: it never collides with it.

## Why is this bad
MuJoCo pushes a penetrating free object out of the floor violently at the first step, so every
episode starts with the object flying.

## Example
```
object ball : sphere { radius 0.2 m; pos [6, 0, 0.1] m; mass 1 kg; free; }
```

## Use instead
```
object ball : sphere { radius 0.2 m; pos [6, 0, 0.2] m; mass 1 kg; free; }
```
""")

TOO_HEAVY = _code("GH605", "object-too-heavy-to-move", Severity.WARNING, "A success that needs the robot to move an object far heavier than the robot.", """
## What it does
Reports a comparison in a success predicate that reads only objects' state (no robot state
and no contact, so it changes only if the object moves) when it reads a free object that
weighs more than five times the robot (the G1 weighs about 33 kg).

## Why is this bad
The robot can barely push such an object: the success is probably unreachable, the skill
never learns, and the skill after it never gets a start state.

## Example
```
object boulder : sphere { radius 1 m; pos [6, 0, 1] m; mass 500 kg; free; }
success boulder.pos.x > 7 m and g1.pelvis.pos.z > 0.6 m for 1 s;
```

## Use instead
```
object boulder : sphere { radius 1 m; pos [6, 0, 1] m; mass 20 kg; free; }
success boulder.pos.x > 7 m and g1.pelvis.pos.z > 0.6 m for 1 s;
```
""")

STATIC_MOVES = _code("GH606", "static-object-expected-to-move", Severity.ERROR, "A success that compares the pose of a static object, which never moves.", """
## What it does
Reports a comparison in a success predicate that reads the pose (`pos`, `vel`, `angvel`, `up`,
a face) of a static object and is therefore a constant that never holds.

## Why is this bad
Static objects are welded to the world: the comparison never changes, so the success never
holds and the skill can never succeed. Usually the object was meant to be knocked over or
pushed, and must be declared `free` with a `mass`.

## Example
```
object high_wall : box { size [0.3, 5, 1] m; pos [11, 0, 0.5] m; static; }
success high_wall.up.z < 0.5 and g1.pelvis.pos.z > 0.6 m for 1 s;
```

## Use instead
```
object high_wall : box { size [0.3, 5, 1] m; pos [11, 0, 0.5] m; mass 15 kg; free; }
success high_wall.up.z < 0.5 and g1.pelvis.pos.z > 0.6 m for 1 s;
```
""")
