"""Zero-shot composition runners on the two-level point-mass reach (examples/03), with scripted
policies (those of tests/test_options.py), and cumulative completion against hand computations.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from genhrl_dsl.check import check_path
from genhrl_dsl.env import SkillEnv, build_task
from genhrl_dsl.eval.composition import cumulative_completion, obstacles_of, run_policy, run_sequence
from test_options import CHILD_TIMEOUT, first_dwell_completion, make_acts, make_envs, stay_policy

EPISODES = 4

FAILING_SPEC = """genhrl 0.1;
robot pm : point_mass { ctrl_dt 0.02 s; }
scene yard {
  object post : cylinder { radius 0.05 m; length 0.3 m; pos [2.0, 0.0, 0.15] m; static; }
}
skill course level 1 {
  children [wait, east];
  reward { main approach = -dist_xy(pm, post) scale 1 m clip [-4, 0]; }
  success dist_xy(pm, post) < 0.25 m;
  timeout 4 s;
}
skill wait level 0 {
  init default;
  reward { main approach = -dist_xy(pm, post) scale 1 m clip [-4, 0]; }
  success pm.pos.y > 5 m;
  timeout 0.2 s;
}
skill east level 0 {
  init after wait;
  reward { main approach = -dist_xy(pm, post) scale 1 m clip [-4, 0]; }
  success dist_xy(pm, post) < 0.25 m;
  failure far: pm.pos.x > 0.5 m;
  timeout 2 s;
}
"""
"""`wait` never succeeds and times out after 10 steps; `east` fails as soon as the mass passes x = 0.5 m."""


@pytest.fixture(scope="module")
def envs():
    return make_envs()


def assert_monitor_matches_replay(rollouts) -> None:
    """Episode 0's first-fired steps, recomputed from its replayed trajectory."""
    for k, post in enumerate(("post_a", "post_b")):
        assert rollouts.first_step[0, k] == (first_dwell_completion(rollouts.replay[1:], post) or -1)


def test_sequence_reaching_a_then_b_completes_both(envs):
    rollouts = run_sequence(envs, make_acts(envs), episodes=EPISODES, seed=1, record=True)
    assert rollouts.obstacles == ("reach_a", "reach_b") == obstacles_of(envs["reach_a"].build.program)
    np.testing.assert_array_equal(rollouts.completion(), [1.0, 1.0])
    assert rollouts.fired.all() and rollouts.succeeded.all()
    assert (rollouts.first_step[:, 0] < rollouts.first_step[:, 1]).all()
    np.testing.assert_array_equal(rollouts.steps, rollouts.first_step[:, 1])  # reach_b's success ends it
    assert rollouts.replay.shape == (rollouts.steps[0] + 1, 2) and rollouts.ctrl_dt == 0.02
    assert_monitor_matches_replay(rollouts)


def test_sequence_stalling_after_a_completes_only_a(envs):
    acts = make_acts(envs) | {"reach_b": stay_policy(envs["reach_b"])}
    rollouts = run_sequence(envs, acts, episodes=EPISODES, seed=1)
    np.testing.assert_array_equal(rollouts.completion(), [1.0, 0.0])
    assert rollouts.fired[:, 0].all() and not rollouts.fired[:, 1].any() and not rollouts.succeeded.any()
    np.testing.assert_array_equal(rollouts.first_step[:, 1], -1)
    np.testing.assert_array_equal(rollouts.steps, rollouts.first_step[:, 0] + CHILD_TIMEOUT)  # reach_b times out


def test_sequence_hands_over_on_timeout_and_stops_on_failure(tmp_path):
    path = tmp_path / "failing.genhrl"
    path.write_text(FAILING_SPEC, encoding="utf-8")
    build = build_task(check_path(path, passes=False).program)
    envs = {name: SkillEnv(build, name) for name in ("course", "wait", "east")}
    acts = {"wait": stay_policy(envs["wait"]), "east": lambda obs: jnp.asarray([1.0, 0.0]), "course": lambda obs: jnp.int32(0)}
    rollouts = run_sequence(envs, acts, episodes=2, seed=0, record=True)
    x = rollouts.replay[:, 0]
    wait_steps = 10
    assert (x[: wait_steps + 1] < 0.5).all()
    failed_at = wait_steps + int(np.argmax(x[wait_steps + 1:] > 0.5)) + 1
    assert rollouts.steps[0] == failed_at == len(x) - 1
    assert not rollouts.fired.any() and not rollouts.succeeded.any()
    np.testing.assert_array_equal(rollouts.completion(), [0.0, 0.0])


def test_sequence_out_of_order_completes_only_the_first(envs):
    """reach_b first stalls against the wall until its timeout hands over to reach_a."""
    rollouts = run_sequence(envs, make_acts(envs), sequence=("reach_b", "reach_a"), episodes=2, seed=2)
    np.testing.assert_array_equal(rollouts.fired, [[True, False], [True, False]])
    assert (rollouts.first_step[:, 0] > envs["reach_b"].skill.timeout_steps).all()
    np.testing.assert_array_equal(rollouts.completion(), [1.0, 0.0])


def test_task_policy_completes_both(envs):
    rollouts = run_policy(envs, make_acts(envs), episodes=EPISODES, seed=1, max_steps=400)
    np.testing.assert_array_equal(rollouts.completion(), [1.0, 1.0])
    assert rollouts.succeeded.all() and rollouts.replay is None
    np.testing.assert_array_equal(rollouts.steps, rollouts.first_step[:, 1])  # the root's success is B's


def test_cumulative_completion_by_hand():
    fired = np.array([
        [True, True, True],     # in order: 1, 2, 3
        [True, True, False],    # 1, 2
        [True, True, True],     # 2 fired before 1: only 1
        [False, True, True],    # 1 never fired: none
        [True, True, True],     # 1 and 2 at the same step, 3 before them: 1, 2
    ])
    first_step = np.array([
        [5, 9, 20],
        [3, 8, -1],
        [9, 5, 12],
        [-1, 4, 6],
        [7, 7, 2],
    ])
    np.testing.assert_allclose(cumulative_completion(fired, first_step), [4 / 5, 3 / 5, 1 / 5])
