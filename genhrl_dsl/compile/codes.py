"""Diagnostic codes of the scene compiler (GH8xx): specs that check clean but cannot be realised.

The checker judges a spec against the robot's tables and the language's rules; only building
the actual MuJoCo model shows what MuJoCo and MJX refuse. Each diagnostic points at the object,
term or predicate that caused it, so the author never sees a MuJoCo or XLA traceback.
"""

from genhrl_dsl.diagnostics import Severity, define_code


def _code(code: str, name: str, summary: str, doc: str):
    return define_code(code, name, Severity.ERROR, summary, doc, category="compile")


UNSUPPORTED_COLLISION = _code(
    "GH801", "unsupported-collision",
    "Two shapes that must be able to touch, for which MJX has no collision function.",
    """
## What it does
Checks every contact pair the scene needs against MJX's collision table. MJX collides planes,
spheres, capsules and boxes with each other, and cylinders with planes, spheres, capsules and
cylinders, but has no cylinder-box function. A robot geom that MJX cannot pair with an object
is skipped when another collision geom of the same body can touch it (the G1's foot box meets a
cylinder through the foot's capsules); two objects have no such fallback.

## Why is this bad
MJX refuses to load a model with a pair it cannot collide (`put_model` raises
NotImplementedError); dropping the pair instead would let the objects pass through each other.

## Example
```
object drum : cylinder { radius 0.3 m; length 0.6 m; pos [2, 0, 0.8] m; mass 5 kg; free; }
object block : box { size [0.5, 0.5, 0.5] m; pos [2, 0, 0.25] m; static; }
```

## Use instead
```
object drum : capsule { radius 0.3 m; length 0.6 m; pos [2, 0, 0.8] m; mass 5 kg; free; }
```
""")

CONTACT_BUDGET = _code(
    "GH802", "contact-budget-exceeded",
    "The scene needs more contact slots than an MJX step can afford per environment.",
    """
## What it does
MJX sizes its contact array statically: every contact pair gets a fixed number of slots (one
for a sphere against a box, two for a capsule, four for two boxes), whether or not the shapes
touch, and every slot becomes constraint rows that each step solves in every environment. The
compiler counts the slots of the whole scene and reports the object whose pairs push the count
past the budget (`MAX_CONTACT_SLOTS` in `genhrl_dsl/compile/contacts.py`).

## Why is this bad
Memory and step time grow with the slot count in every one of thousands of parallel
environments; a scene far past the budget does not fit on the accelerator at training batch
sizes, or trains many times slower than its obstacle course needs.

## Example
```
object pebble_001 : sphere { radius 0.05 m; pos [1, 0, 0.05] m; mass 0.1 kg; free; }
// ... and a hundred more pebbles, each paired with every robot geom and every other pebble
```

## Use instead
```
object gravel : box { size [2, 2, 0.05] m; pos [1, 0, 0.025] m; static; }
```
""")

MISSING_MODEL_MEMBER = _code(
    "GH803", "missing-model-member",
    "The IR names a robot body, site or joint, or a contact, that the compiled model lacks.",
    """
## What it does
Looks up every robot body, site and joint a term or predicate reads in the compiled MuJoCo
model, and checks that every `contact(part, other)` has at least one contact behind it (a pair,
or matching contype/conaffinity bits). The checker resolves names against cached robot tables:
an IR written against another version of the robot's MJCF, or a project MJCF whose body never
collides with the floor, only shows up here.

## Why is this bad
A compiled term would read the wrong body, or a contact predicate would be false forever and
its skill could never succeed.

## Example
```
robot arm : mjcf "robots/arm.xml" { ctrl_dt 0.02 s; }   // the gripper's geoms: contype 2 only
success contact(arm.gripper, floor) for 0.5 s;
```

## Use instead
```
success contact(arm.gripper, block) for 0.5 s;   // scene objects are paired with every robot geom
```
""")

NAME_CLASH = _code(
    "GH804", "object-name-clash",
    "A scene object's name is already used by a body, geom or joint of the robot's model.",
    """
## What it does
Each scene object becomes a MuJoCo body and geom named after it, and a free object also gets a
joint `<name>_free`. MuJoCo requires names to be unique per kind of element, so an object may
not be called like a body of the robot's model (`pelvis`, or the world body `world`), one of its
geoms, or a joint. (An object called `floor` or like the robot is already GH103.)

## Why is this bad
The model would not compile, or `scene.xml` would name two things alike and viewers and
scripts would pick the wrong one.

## Example
```
object pelvis : box { size [0.3, 2.0, 0.4] m; pos [2, 0, 0.2] m; static; }
```

## Use instead
```
object platform : box { size [0.3, 2.0, 0.4] m; pos [2, 0, 0.2] m; static; }
```
""")

MODEL_REJECTED = _code(
    "GH805", "model-rejected",
    "MuJoCo or MJX rejects the scene's model, or the robot's MJCF cannot be loaded.",
    """
## What it does
Builds the scene with `mujoco.MjSpec`, compiles it and loads it into MJX, and turns any
refusal into a diagnostic at the object the message names (or at the scene when it names
none): a robot MJCF that cannot be loaded, a model feature MJX does not implement (fluid drag,
for one), an actuator without a joint transmission, or a contact setting
(`max_contact_points`, `max_geom_pairs`) that would make MJX's contact layout data-dependent.

## Why is this bad
Training would stop at start-up with a MuJoCo or XLA traceback that says nothing about the
spec.

## Example
```
robot pm : mjcf "robots/windy.xml" { ctrl_dt 0.02 s; }   // <option density="1.2"/>: fluid drag
```

## Use instead
```
robot pm : mjcf "robots/still.xml" { ctrl_dt 0.02 s; }   // the same model without fluid drag
```
""")
