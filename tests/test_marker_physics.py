"""Markers in the skill env: the point mass drives straight through a marker wall that, declared
static, stops it, and the marker costs MJX no contact slot.

Both envs are the point mass (each compiles in seconds) stepped 75 control steps (1.5 s) towards
a target behind the wall, one env each.
"""

from __future__ import annotations

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from genhrl_dsl.check import check_path
from genhrl_dsl.env import make_env

SPEC = """genhrl 0.1;
robot pm : point_mass { ctrl_dt 0.02 s; }
scene hall {
  object wall : box { size [0.2, 2.0, 0.4] m; pos [0.5, 0, 0.2] m; {mobility} }
}
skill cross level 0 {
  reward { main approach = -dist_xy(pm, [1.2, 0, 0.1] m) scale 1 m clip [-3, 0]; }
  success pm.pos.x > 2 m for 0.5 s;
  timeout 5 s;
}
"""
STEPS = 75
TARGET_X = 1.2
MASS_RADIUS = 0.1
WALL_FRONT_X = 0.4


def drive(folder: Path, mobility: str):
    """The env of a wall declared `mobility`, and the mass's x after STEPS steps towards TARGET_X."""
    path = folder / f"{mobility.strip(';')}.genhrl"
    path.write_text(SPEC.replace("{mobility}", mobility), encoding="utf-8")
    program = check_path(path, passes=False).program
    assert program is not None
    env = make_env(program, "cross")
    action = jnp.asarray([TARGET_X / env.action_scale, 0.0], jnp.float32)

    @jax.jit
    def rollout(key):
        state = env.reset(key)
        return jax.lax.scan(lambda s, _: (env.step(s, action), None), state, None, length=STEPS)[0]

    final = rollout(jax.random.PRNGKey(0))
    assert not bool(final.done)
    return env, float(final.pipeline_state.qpos[env.tables.joints["slide_x"].qpos])


@pytest.fixture(scope="module")
def crossings(tmp_path_factory):
    folder = tmp_path_factory.mktemp("markers")
    return {mobility: drive(folder, mobility) for mobility in ("marker;", "static;")}


def test_the_mass_passes_through_a_marker_but_not_a_static_wall(crossings) -> None:
    _, through = crossings["marker;"]
    _, blocked = crossings["static;"]
    assert through == pytest.approx(TARGET_X, abs=0.1)
    assert blocked < WALL_FRONT_X - MASS_RADIUS + 0.02


def test_a_marker_costs_no_contact_slot(crossings) -> None:
    marker_env, _ = crossings["marker;"]
    static_env, _ = crossings["static;"]
    assert marker_env.tables.pairs_between(None, "wall") == ()
    assert static_env.tables.pairs_between(None, "wall") != ()
    assert {p.kind for p in marker_env.tables.contact_pairs} == {"robot_floor"}
    assert np.asarray(marker_env.model.geom_contype)[marker_env.tables.objects["wall"].geom] == 0
