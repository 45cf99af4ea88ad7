"""The scene pass (GH6xx): penetrations, the robot's start pose, support, heavy and static objects."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

from genhrl_dsl.check import check_text
from genhrl_dsl.check.geometry import ObjectGeometry
from genhrl_dsl.check.passes import scene
from genhrl_dsl.diagnostics import Applicability, Diagnostic, Severity
from tests.conftest import requires_g1

pytestmark = requires_g1

REPO = Path(__file__).resolve().parents[1]
WALL = "object low_wall : box { size [0.3, 5.0, 0.5] m; pos [3.15, 0, 0.25] m; static; }"


def spec(*objects: str, success: str = "g1.pelvis.pos.x > low_wall.back.x + 0.5 m") -> str:
    return f"""genhrl 0.1;
robot g1 : unitree_g1 {{ ctrl_dt 0.02 s; }}
scene course {{
  {WALL}
  {chr(10).join(objects)}
}}
skill cross level 0 {{
  reward {{ main go = g1.pelvis.pos.x - low_wall.back.x scale 1 m clip [-4, 0]; }}
  success {success} for 0.5 s;
}}
"""


def checked(text: str):
    result = check_text(text, passes=False)
    assert not result.errors, result.diagnostics
    return result


def diagnose(*objects: str, success: str = "g1.pelvis.pos.x > low_wall.back.x + 0.5 m") -> list[Diagnostic]:
    result = checked(spec(*objects, success=success))
    return scene.run(result.program, result.context)


def codes(diagnostics: list[Diagnostic]) -> list[str]:
    return sorted(d.code for d in diagnostics)


def solids(*objects: str) -> list[scene.Solid]:
    result = checked(spec(*objects))
    return [scene.object_solid(ObjectGeometry(obj)) for obj in result.program.scene.objects]


def test_the_obstacle_course_scene_is_clean_without_importing_trimesh() -> None:
    code = (
        "import sys; from pathlib import Path\n"
        "from genhrl_dsl.check import check_path\n"
        "from genhrl_dsl.check.passes import scene\n"
        "r = check_path(Path('specs/obstacle_course.genhrl'), passes=False)\n"
        "print(len(scene.run(r.program, r.context)), 'trimesh' in sys.modules)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, env=os.environ, check=True)
    assert done.stdout.split() == ["0", "False"]


def test_overlapping_boxes_and_stacked_boxes() -> None:
    crate = "object crate : box { size [0.5, 0.5, 0.5] m; pos [3.5, 0, 0.25] m; static; }"
    found = diagnose(crate)
    assert codes(found) == ["GH601"]
    assert "`crate` overlaps `low_wall`" in found[0].message
    stacked = "object crate : box { size [0.3, 0.5, 0.5] m; pos [3.15, 0, 0.75] m; static; }"
    assert diagnose(stacked) == []


def test_a_sphere_beside_a_box_corner_needs_the_narrow_phase() -> None:
    # The boxes around the two shapes overlap by 5 cm on every axis, the shapes do not meet:
    # the sphere's centre is 0.212 m from the wall's vertical edge, its radius 0.2 m.
    clear = "object ball : sphere { radius 0.2 m; pos [3.45, 2.65, 0.25] m; mass 1 kg; free; }"
    wall, ball = solids(clear)
    assert scene._box_overlap(wall.bounds, ball.bounds) > scene.TOLERANCE
    assert scene.penetrating_pairs([wall, ball]) == set()
    assert diagnose(clear) == []
    # 0.1 m off the edge in x and y: 0.141 m from it, 5.9 cm inside the sphere.
    assert codes(diagnose(clear.replace("3.45, 2.65", "3.4, 2.6"))) == ["GH601"]


def test_narrow_phase_depth_of_a_real_penetration() -> None:
    wall, ball = solids("object ball : sphere { radius 0.2 m; pos [3.4, 0, 0.25] m; mass 1 kg; free; }")
    assert math.isclose(scene.mesh_depths([wall], [ball], [(0, 0)])[(0, 0)], 0.1, abs_tol=2e-3)
    assert scene.penetrating_pairs([wall, ball]) == {(0, 1)}


def test_a_rotated_box_is_tested_by_its_shape() -> None:
    # Turned by -45 degrees, the plank's box reaches 5 cm past the wall's corner on x and y,
    # where the plank itself is not; moved along the wall, it cuts through it.
    turned = "object plank : box { size [1.0, 0.1, 0.1] m; pos [3.639, 2.839, 0.05] m; euler [0, 0, -45] deg; static; }"
    wall, plank = solids(turned)
    assert scene._box_overlap(wall.bounds, plank.bounds) > scene.TOLERANCE
    assert diagnose(turned) == []
    assert codes(diagnose(turned.replace("3.639, 2.839", "3.35, 2.3"))) == ["GH601"]


def test_an_object_at_the_robots_knees_overlaps_its_start_pose() -> None:
    found = diagnose("object crate : box { size [0.4, 0.4, 0.4] m; pos [0.25, 0, 0.2] m; static; }")
    assert codes(found) == ["GH602"]
    assert "overlaps the robot's start pose" in found[0].message
    assert found[0].labels[0].message == "the robot starts at keyframe `knees_bent`"
    assert diagnose("object crate : box { size [0.4, 0.4, 0.4] m; pos [1.0, 0, 0.2] m; static; }") == []


def test_robot_solids_are_spheres_and_capsules_along_the_links() -> None:
    result = checked(spec())
    tables = result.context.tables
    solids = scene.robot_solids(tables, 0.1)
    spheres = [s for _, s in solids if s.shape == "sphere"]
    capsules = [(name, s) for name, s in solids if s.shape == "capsule"]
    assert len(spheres) == len(tables.bodies)
    name, knee = next((n, s) for n, s in capsules if n == "left_knee_link")
    a, b = tables.bodies["left_hip_yaw_link"].keyframe_pos, tables.bodies[name].keyframe_pos
    axis = tuple(row[2] for row in knee.rotation)
    assert math.isclose(knee.extent[1], math.dist(a, b))
    assert all(math.isclose(axis[i], (b[i] - a[i]) / math.dist(a, b), abs_tol=1e-12) for i in range(3))


def test_a_floating_free_object_and_a_resting_one() -> None:
    found = diagnose("object ball : sphere { radius 0.2 m; pos [6, 0, 0.5] m; mass 1 kg; free; }")
    assert codes(found) == ["GH603"]
    assert "floats 30 cm" in found[0].message and "drops at the first step" in found[0].message
    assert found[0].fix.edits[0].replacement == "0.2" and found[0].fix.applicability is Applicability.UNSAFE
    assert diagnose("object ball : sphere { radius 0.2 m; pos [3.15, 0, 0.7] m; mass 1 kg; free; }") == []


def test_a_floating_object_is_lowered_onto_what_is_under_it() -> None:
    found = diagnose("object ball : sphere { radius 0.2 m; pos [3.15, 0, 0.9] m; mass 1 kg; free; }")
    assert codes(found) == ["GH603"]
    assert found[0].fix.edits[0].replacement == "0.7"


def test_a_static_beam_in_the_air_is_a_warning() -> None:
    found = diagnose("object beam : box { size [0.2, 3, 0.2] m; pos [8, 0, 1.5] m; static; }")
    assert codes(found) == ["GH603"] and found[0].severity is Severity.WARNING
    assert "hangs in the air" in found[0].message


def test_buried_free_objects_are_errors_and_sunk_static_ones_warnings() -> None:
    found = diagnose("object ball : sphere { radius 0.2 m; pos [600, 0, 10] cm; mass 1 kg; free; }")
    assert codes(found) == ["GH604"] and found[0].severity is Severity.ERROR
    assert "10 cm below the floor" in found[0].message
    assert found[0].fix.edits[0].replacement == "20"
    found = diagnose("object bump : box { size [1, 3, 0.3] m; pos [8, 0, 0.05] m; static; }")
    assert codes(found) == ["GH604"] and found[0].severity is Severity.WARNING
    assert diagnose("object bump : box { size [1, 3, 0.3] m; pos [8, 0, 0.145] m; static; }") == []


def test_markers_may_overlap_float_and_sink_but_hold_nothing_up() -> None:
    placements = {
        "GH601": "pos [3.15, 0, 0.25] m",  # inside the wall
        "GH602": "pos [0.25, 0, 0.2] m",  # at the robot's knees
        "GH603": "pos [6, 0, 1.5] m",  # in mid-air
        "GH604": "pos [6, 0, 0] m",  # half under the floor
    }
    for code, pos in placements.items():
        block = f"object goal : box {{ size [0.4, 0.4, 0.4] m; {pos}; {{mobility}} }}"
        assert codes(diagnose(block.replace("{mobility}", "static;"))) == [code]
        assert diagnose(block.replace("{mobility}", "marker;")) == []
    pad = "object pad : box { size [1, 1, 0.2] m; pos [6, 0, 0.1] m; marker; }"
    crate = "object crate : box { size [0.4, 0.4, 0.4] m; pos [6, 0, 0.4] m; static; }"
    assert codes(diagnose(pad, crate)) == ["GH603"]
    assert codes(diagnose(pad.replace("marker;", "static;"), crate)) == []


def test_a_success_that_needs_a_very_heavy_object_moved() -> None:
    boulder = "object boulder : sphere { radius 1 m; pos [7, 0, 1] m; mass {mass} kg; free; }"
    found = diagnose(boulder.replace("{mass}", "500"), success="boulder.pos.x > 9 m")
    assert codes(found) == ["GH605"]
    assert "weighs 500 kg, 15 times the robot" in found[0].message
    assert diagnose(boulder.replace("{mass}", "50"), success="boulder.pos.x > 9 m") == []
    assert diagnose(boulder.replace("{mass}", "500"), success="dist(g1.pelvis, boulder) < 1.5 m") == []


def test_a_success_that_needs_a_static_object_moved() -> None:
    wall = "object high_wall : box { size [0.3, 5, 1] m; pos [11, 0, 0.5] m; {mobility} }"
    found = diagnose(wall.replace("{mobility}", "static;"), success="high_wall.up.z < 0.5")
    assert codes(found) == ["GH606"]
    assert "`high_wall` is static" in found[0].message
    assert diagnose(wall.replace("{mobility}", "mass 15 kg; free;"), success="high_wall.up.z < 0.5") == []
    assert diagnose(wall.replace("{mobility}", "static;"), success="g1.pelvis.pos.x > high_wall.back.x") == []
    (marker,) = diagnose(wall.replace("{mobility}", "marker;"), success="high_wall.up.z < 0.5")
    assert marker.code == "GH606" and "`high_wall` is a marker" in marker.message


def test_only_static_comparisons_that_never_hold_are_errors() -> None:
    wall = "object high_wall : box { size [0.3, 5, 1] m; pos [11, 0, 0.5] m; static; }"
    standing = "high_wall.up.z > 0.5 and g1.pelvis.pos.x > high_wall.back.x"
    assert diagnose(wall, success=standing) == []
    assert codes(diagnose(wall, success=f"not ({standing})")) == ["GH606"]


def test_a_static_pose_read_through_a_let() -> None:
    text = spec("object high_wall : box { size [0.3, 5, 1] m; pos [11, 0, 0.5] m; static; }", success="wall_top < 0.6 m")
    text = text.replace("  success", "  let wall_top = high_wall.top.z;\n  success")
    result = checked(text)
    found = scene.run(result.program, result.context)
    assert codes(found) == ["GH606"]
    assert found[0].span.line == text.splitlines().index("  let wall_top = high_wall.top.z;") + 1
