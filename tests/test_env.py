"""The skill env against hand computations, MJX itself and scripted point-mass trajectories.

Semantics are tested on the point mass (its env compiles in seconds): one jitted `lax.scan`
teleports the mass to a scripted position (or state) before each control step and steps with
the action that holds it there, so a test knows exactly at which step a predicate starts to
hold. The G1 is jitted once (reset and a few steps in one function, batch 4, about a minute on
a 2-core CPU) and shared.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mujoco import mjx

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message="JAXopt is no longer maintained", category=DeprecationWarning)
    from brax.envs.wrappers.training import AutoResetWrapper, VmapWrapper

from genhrl_dsl.check import check_path, ir
from genhrl_dsl.compile.state import TermInputs
from genhrl_dsl.env import CommonFailures, SceneNotRealisable, SkillEnv, StateBank, build_task, make_env
from genhrl_dsl.env import physics
from genhrl_dsl.env.observations import heading_rotation, make_observer
from conftest import requires_g1

SEED = np.random.SeedSequence().entropy
RNG = np.random.default_rng(SEED)

HOLD_SPEC = """genhrl 0.1;
robot pm : point_mass { ctrl_dt 0.02 s; }
scene yard {
  object crate : box { size [0.2, 0.2, 0.2] m; pos [-1.0, 1.2, 0.1] m; mass 0.5 kg; free; }
}
skill hold level 0 {
  let goal = [1.2, 0.0, 0.1] m;
  observe [crate];
  reward {
    main approach = -dist_xy(pm, goal) scale 1 m clip [-3, 0];
    shape east = pm.pos.x scale 2 m clip [-1, 1] weight 0.5 when pm.pos.y > 0 m;
    penalty effort = sum_sq(pm.action) weight 0.05;
  }
  success pm.pos.x > 1 m for 0.1 s;
  failure far: pm.pos.x > 1.5 m;
  failure south: pm.pos.y < -1 m for 0.06 s;
  timeout 0.6 s;
}
"""
"""Success after 5 steps beyond x = 1 m; `far` at once beyond x = 1.5 m; `south` after 3 steps
below y = -1 m; timeout after 30 steps. The crate sits out of the way, for object features."""

SUCCESS_DWELL, SOUTH_DWELL, TIMEOUT = 5, 3, 30
SCRIPT_LENGTH = TIMEOUT + 1
HOME, INSIDE, OUTSIDE, FAR, SOUTH = (0.0, 0.0), (1.2, 0.0), (0.5, 0.0), (1.6, 0.0), (0.0, -1.2)

G1_SPEC = """genhrl 0.1;
robot g1 : unitree_g1 { ctrl_dt 0.02 s; }
scene yard {
  object ball : sphere { radius 0.2 m; pos [1.5, 0.5, 0.2] m; mass 1 kg; free; }
}
skill approach level 0 {
  observe [ball];
  reward {
    main reach = -abs(g1.pelvis.pos.x - 2 m) scale 1 m clip [-4, 0];
    shape level = -abs(g1.pelvis.pos.z - 0.75 m) scale 0.1 m clip [-3, 0] weight 0.2;
    penalty effort = sum_sq(g1.action) weight 0.01;
  }
  success g1.pelvis.pos.x > 2 m and upright(g1, 20 deg) for 0.5 s;
  failure kicked: contact(g1.left_ankle_roll_link, ball);
  timeout 5 s;
}
"""

METRICS = {"success", "failure", "fell", "nan", "timeout"}


def lower(folder: Path, name: str, text: str) -> ir.Program:
    path = folder / f"{name}.genhrl"
    path.write_text(text, encoding="utf-8")
    result = check_path(path, passes=False)
    assert result.program is not None, [d.message for d in result.diagnostics]
    return result.program


# ---------------------------------------------------------------- the point mass, scripted


@pytest.fixture(scope="module")
def hold(tmp_path_factory):
    build = build_task(lower(tmp_path_factory.mktemp("hold"), "hold", HOLD_SPEC))
    env = SkillEnv(build, "hold")
    assert env.tables.keyframe_ctrl == (0.0, 0.0) and env.action_scale == 2.0

    def teleport(state, row):
        """The state with the mass at (x, y) moving at (vx, vy); the rest, counters included, kept."""
        x, y, vx, vy = row[0], row[1], row[2], row[3]
        data = state.pipeline_state
        qpos, qvel = data.qpos.at[0:2].set(jnp.stack([x, y])), data.qvel.at[0:2].set(jnp.stack([vx, vy]))
        fresh = mjx.make_data(env.model).replace(qpos=qpos, qvel=qvel, ctrl=data.ctrl)
        return state.replace(pipeline_state=physics.settle(env.model, fresh))

    def scripted_step(state, row):
        state = env.step(teleport(state, row), row[4:6])
        return state, state

    scripted = jax.jit(lambda state, rows: jax.lax.scan(scripted_step, state, rows))
    start = env.reset(jax.random.PRNGKey(7))
    return SimpleNamespace(build=build, env=env, start=start, scripted=scripted)


def script(*segments: tuple[tuple[float, float], int]) -> np.ndarray:
    """Rows (x, y, vx, vy, ax, ay): each position held at rest for its number of steps."""
    rows = [(x, y, 0.0, 0.0, x / 2, y / 2) for (x, y), count in segments for _ in range(count)]
    return np.asarray(rows, np.float32)


def run(hold, rows: np.ndarray):
    """Step 1, 2, ... of the script from a fresh reset; element t - 1 of each array is step t.

    Scripts are padded to one length (repeating the last row) so the scan compiles once."""
    assert len(rows) <= SCRIPT_LENGTH
    padded = np.concatenate([rows, np.repeat(rows[-1:], SCRIPT_LENGTH - len(rows), axis=0)])
    _, states = hold.scripted(hold.start, jnp.asarray(padded))
    return jax.tree_util.tree_map(lambda leaf: np.asarray(leaf)[: len(rows)], states)


def first_step(flags: np.ndarray) -> int | None:
    hits = np.flatnonzero(flags)
    return int(hits[0]) + 1 if hits.size else None


def test_success_fires_exactly_dwell_steps_after_the_region_is_entered(hold) -> None:
    k = 3
    states = run(hold, script((HOME, k - 1), (INSIDE, SUCCESS_DWELL + 2)))
    success, done = states.metrics["success"], states.done
    assert first_step(success) == k + SUCCESS_DWELL and first_step(done) == k + SUCCESS_DWELL
    assert states.info["success_dwell"][k - 1 : k + SUCCESS_DWELL].tolist() == list(range(1, SUCCESS_DWELL + 2))
    assert states.metrics["failure"][: k + SUCCESS_DWELL].sum() == 0 and states.metrics["timeout"].sum() == 0
    assert states.info["truncation"][k + SUCCESS_DWELL - 1] == 0.0


def test_leaving_the_region_restarts_the_dwell(hold) -> None:
    states = run(hold, script((INSIDE, SUCCESS_DWELL - 1), (OUTSIDE, 1), (INSIDE, SUCCESS_DWELL + 1)))
    reentry = SUCCESS_DWELL + 1
    assert states.info["success_dwell"][SUCCESS_DWELL - 1] == 0
    assert first_step(states.metrics["success"]) == reentry + SUCCESS_DWELL


def test_a_failure_with_a_dwell_ends_the_episode_and_the_next_step_restarts_it(hold) -> None:
    k = 2
    states = run(hold, script((HOME, k - 1), (SOUTH, SOUTH_DWELL + 2)))
    end = k + SOUTH_DWELL
    assert first_step(states.done) == end
    assert states.metrics["failure/south"][end - 1] == 1 and states.metrics["failure"][end - 1] == 1
    assert first_step(states.metrics["failure/south"]) == end
    assert states.metrics["success"].sum() == 0 and states.metrics["timeout"].sum() == 0
    assert states.metrics["failure/far"].sum() == 0 and states.metrics["fell"].sum() == 0
    # as after brax's AutoResetWrapper: stepping on restarts the episode's counters
    assert states.info["elapsed_steps"][end] == 1 and states.info["failure_dwell"][end].tolist() == [0, 1]
    assert states.done[end] == 0


def test_the_timeout_ends_an_episode_that_nothing_else_ended(hold) -> None:
    states = run(hold, script((HOME, TIMEOUT + 1)))
    assert first_step(states.done) == TIMEOUT and states.done.sum() == 1
    assert states.metrics["timeout"][TIMEOUT - 1] == 1 and states.info["truncation"][TIMEOUT - 1] == 1
    assert states.metrics["failure"].sum() == 0 and states.metrics["success"].sum() == 0
    assert states.info["elapsed_steps"][: TIMEOUT + 1].tolist() == [*range(1, TIMEOUT + 1), 1]


def test_a_failure_wins_over_a_success_at_the_same_step(hold) -> None:
    states = run(hold, script((INSIDE, SUCCESS_DWELL), (FAR, 1)))
    last = SUCCESS_DWELL
    assert states.info["success_dwell"][last] == SUCCESS_DWELL + 1, "the success predicate fired at that step"
    assert states.metrics["failure/far"][last] == 1 and states.metrics["success"][last] == 0
    assert states.done[last] == 1 and states.info["truncation"][last] == 0
    assert states.done[:last].sum() == 0


def test_reward_is_the_hand_computed_sum_of_terms(hold) -> None:
    (x, y), (u, v) = RNG.uniform(-0.9, 0.9, 2), RNG.uniform(-0.9, 0.9, 2)
    y_south = -abs(y) - 0.05
    rows = np.array([[x, abs(y) + 0.05, 0, 0, u, v], [x, y_south, 0, 0, u, v]], np.float32)
    states = run(hold, rows)
    dt = 0.02
    for k, py in enumerate(rows[:, 1]):
        qx, qy = states.pipeline_state.qpos[k, :2]
        assert abs(qx - x) < 0.01 and abs(qy - py) < 0.01, "the mass moved little in one step"
        approach = max(-math.hypot(qx - 1.2, qy), -3.0) * dt
        east = 0.5 * min(max(qx / 2.0, -1.0), 1.0) * dt if qy > 0 else 0.0
        effort = -0.05 * (u * u + v * v) * dt
        terms = {"reward/approach": approach, "reward/east": east, "reward/effort": effort}
        for name, value in terms.items():
            assert states.metrics[name][k] == pytest.approx(value, rel=1e-5, abs=1e-8), name
        assert states.reward[k] == pytest.approx(sum(terms.values()), rel=1e-5, abs=1e-8)
    assert states.metrics["reward/east"][1] == 0.0


def test_terms_read_positions_after_the_step_not_one_substep_late(hold) -> None:
    """After a step every derived field describes the new qpos/qvel: body positions, velocities
    and the reward computed from them."""
    rows = np.array([[0.3, -0.2, 1.5, -0.5, 1.0, -1.0]], np.float32)
    states = run(hold, rows)
    data = states.pipeline_state
    mass, crate = hold.env.tables.bodies["mass"], hold.env.tables.objects["crate"]
    np.testing.assert_allclose(data.xpos[0, mass, :2], data.qpos[0, :2], atol=1e-6)
    np.testing.assert_allclose(data.xpos[0, crate.body], data.qpos[0, crate.qpos : crate.qpos + 3], atol=1e-6)
    np.testing.assert_allclose(data.cvel[0, mass, 3:5], data.qvel[0, :2], atol=1e-5)
    moved = math.hypot(data.qpos[0, 0] - 0.3, data.qpos[0, 1] + 0.2)
    assert moved > 0.02
    expected = -math.hypot(data.qpos[0, 0] - 1.2, data.qpos[0, 1]) * 0.02
    assert states.metrics["reward/approach"][0] == pytest.approx(expected, rel=1e-5)


def test_a_control_step_equals_substeps_mjx_steps(hold) -> None:
    """The rotated substep loop gives what `mjx.step` gives, here with the mass hitting the crate."""
    row = np.array([-0.78, 1.2, -2.0, 0.1, -1.0, 0.2], np.float32)
    states = run(hold, row[None])
    env, start = hold.env, hold.start.pipeline_state
    qpos = start.qpos.at[0:2].set(row[0:2])
    qvel = start.qvel.at[0:2].set(row[2:4])
    data = mjx.make_data(env.model).replace(qpos=qpos, qvel=qvel, ctrl=env.default_ctrl + env.action_scale * row[4:6])

    @jax.jit
    def raw(data):
        return jax.lax.scan(lambda d, _: (mjx.step(env.model, d), None), data, None, length=env.substeps)[0]

    expected = raw(data)
    np.testing.assert_allclose(states.pipeline_state.qpos[0], expected.qpos, atol=1e-6)
    np.testing.assert_allclose(states.pipeline_state.qvel[0], expected.qvel, atol=1e-5)
    crate = env.tables.objects["crate"]
    assert abs(expected.qvel[crate.qvel]) > 0.1, "the mass pushed the crate"


def test_observations_follow_the_manifest(hold) -> None:
    rows = script((INSIDE, 1))
    states = run(hold, rows)
    layout = hold.build.manifest.skill("hold")
    obs, privileged = states.obs["state"][0], states.obs["privileged_state"][0]
    assert obs.shape == (layout.state.size,) and privileged.shape == (layout.privileged_state.size,)
    assert np.array_equal(privileged[: layout.state.size], obs)

    def entry(name):
        e = layout.privileged_state.entry(name)
        return privileged[e.offset : e.offset + e.size]

    qpos = states.pipeline_state.qpos[0]
    crate = hold.env.tables.objects["crate"]
    np.testing.assert_allclose(entry("joint_pos"), qpos[:2], atol=1e-6)
    np.testing.assert_allclose(entry("gravity"), [0, 0, -1], atol=1e-6)
    np.testing.assert_allclose(entry("root_height"), [0.1], atol=1e-6)
    np.testing.assert_allclose(entry("last_action"), rows[0, 4:6], atol=1e-6)
    np.testing.assert_allclose(entry("crate.pos"), qpos[crate.qpos : crate.qpos + 3] - [*qpos[:2], 0.1], atol=1e-5)
    np.testing.assert_allclose(entry("crate.size"), [0.2, 0.2, 0.2], atol=1e-6)
    assert hold.env.observation_size == {"state": (layout.state.size,), "privileged_state": (layout.privileged_state.size,)}
    assert hold.env.action_size == 2 and hold.env.backend == "mjx"


def test_a_non_finite_state_ends_the_episode_with_finite_outputs(hold) -> None:
    rows = script((HOME, 2))
    rows[1, 2] = np.nan
    states = run(hold, rows)
    assert states.metrics["nan"].tolist() == [0, 1] and states.done.tolist() == [0, 1]
    assert np.isnan(states.pipeline_state.qvel[1]).any()
    for leaf in (states.obs["state"][1], states.obs["privileged_state"][1], states.reward[1]):
        assert np.isfinite(leaf).all() and not np.any(leaf)
    assert all(np.isfinite(value[1]) for value in states.metrics.values())
    assert states.metrics["failure"][1] == 1 and states.metrics["success"][1] == 0


def test_step_keeps_the_state_types_so_jit_and_scan_never_retrace(hold) -> None:
    before = jax.eval_shape(lambda state: state, hold.start)
    after = jax.eval_shape(hold.env.step, hold.start, jnp.zeros(2))
    assert jax.tree_util.tree_structure(before) == jax.tree_util.tree_structure(after)
    changed = [
        (path, a, b) for (path, a), b in zip(jax.tree_util.tree_leaves_with_path(before), jax.tree_util.tree_leaves(after))
        if (a.shape, a.dtype, a.weak_type) != (b.shape, b.dtype, b.weak_type)
    ]
    assert not changed
    assert set(hold.start.metrics) == set(after.metrics) == METRICS | {
        "reward/approach", "reward/east", "reward/effort", "failure/far", "failure/south"}


def test_reset_adds_joint_noise_to_the_default_pose_only(hold) -> None:
    env = hold.env
    starts = [env.reset(jax.random.PRNGKey(seed)) for seed in range(6)]
    qpos = np.array([s.pipeline_state.qpos for s in starts])
    noise = env.build.program.robot.keyframe_noise
    assert (np.abs(qpos[:, :2]) <= noise + 1e-7).all() and len({tuple(q) for q in qpos[:, :2]}) == 6
    np.testing.assert_array_equal(qpos[:, 2:], np.tile(np.asarray(env.tables.keyframe_qpos, np.float32)[2:], (6, 1)))
    assert not np.any([s.pipeline_state.qvel for s in starts])
    assert all(s.done == 0 and s.info["elapsed_steps"] == 0 for s in starts)


def test_reset_from_a_bank_reproduces_its_entries_exactly(hold) -> None:
    nv = hold.env.tables.nv
    qpos = np.tile(np.asarray(hold.env.tables.keyframe_qpos, np.float32), (3, 1))
    qpos[:, :2] = RNG.uniform(-1, 1, (3, 2))
    qpos[:, 2:4] += RNG.uniform(-0.5, 0.5, (3, 2))
    qvel = RNG.normal(size=(3, nv)).astype(np.float32)
    env = SkillEnv(hold.build, "hold", bank=StateBank.from_arrays(qpos, qvel))
    drawn = set()
    for seed in range(24):
        state = env.reset(jax.random.PRNGKey(seed))
        got = np.asarray(state.pipeline_state.qpos)
        match = [k for k in range(3) if np.array_equal(got, qpos[k])]
        assert len(match) == 1, got
        assert np.array_equal(np.asarray(state.pipeline_state.qvel), qvel[match[0]])
        drawn.add(match[0])
    assert drawn == {0, 1, 2}


def test_brax_auto_reset_restores_the_first_state_and_the_env_restarts_its_counters(hold) -> None:
    """Under brax's VmapWrapper and AutoResetWrapper: every episode starts beyond `far` and ends
    at its first step; the next step still counts from 1, from the restored first state."""
    qpos = np.asarray(hold.env.tables.keyframe_qpos, np.float32)[None].copy()
    qpos[0, :2] = FAR
    bank = StateBank.from_arrays(qpos, np.zeros((1, hold.env.tables.nv)))
    env = AutoResetWrapper(VmapWrapper(SkillEnv(hold.build, "hold", bank=bank)))
    actions = jnp.tile(jnp.asarray(FAR) / 2, (2, 1))

    @jax.jit
    def rollout(keys):
        return jax.lax.scan(lambda s, _: (env.step(s, actions),) * 2, env.reset(keys), None, length=3)[1]

    states = jax.tree_util.tree_map(np.asarray, rollout(jax.random.split(jax.random.PRNGKey(3), 2)))
    assert states.done.tolist() == [[1, 1]] * 3 and states.metrics["failure/far"].tolist() == [[1, 1]] * 3
    assert states.info["elapsed_steps"].tolist() == [[1, 1]] * 3
    np.testing.assert_array_equal(states.pipeline_state.qpos, np.broadcast_to(qpos, (3, 2, qpos.shape[1])))


def test_a_bank_appends_kept_rows_as_a_ring_and_saves_atomically(tmp_path) -> None:
    bank = StateBank.empty(4, 3, 2)
    rows = jnp.arange(15, dtype=jnp.float32).reshape(5, 3)
    bank = jax.jit(StateBank.add)(bank, rows, rows[:, :2] * 10, jnp.array([True, False, True, True, False]))
    assert int(bank.count) == 3 and np.asarray(bank.filled()[0])[:, 0].tolist() == [0, 6, 9]
    bank = bank.add(rows[:2] + 100, rows[:2, :2], jnp.array([True, True]))
    qpos, qvel = bank.filled()
    assert int(bank.count) == 4 and qpos[:, 0].tolist() == [6, 9, 100, 103]
    bank.save(tmp_path / "bank.npz")
    loaded = StateBank.load(tmp_path / "bank.npz")
    assert np.array_equal(loaded.filled()[0], qpos) and np.array_equal(loaded.filled()[1], qvel)
    assert loaded.capacity == 4 and [p.name for p in tmp_path.iterdir()] == ["bank.npz"]
    sampled = {float(bank.sample(jax.random.PRNGKey(seed))[0][0]) for seed in range(40)}
    assert sampled == {6.0, 9.0, 100.0, 103.0}


def test_a_bank_of_the_wrong_model_is_refused(hold) -> None:
    with pytest.raises(ValueError, match="shape"):
        SkillEnv(hold.build, "hold", bank=StateBank.from_arrays(np.zeros((2, 3)), np.zeros((2, 8))))


def test_a_scene_that_cannot_be_realised_raises_its_diagnostics(tmp_path) -> None:
    with pytest.raises(SceneNotRealisable) as raised:
        make_env(lower(tmp_path, "clash", HOLD_SPEC.replace("crate", "mass_collision")), "hold")
    assert [d.code for d in raised.value.diagnostics] == ["GH804"]


def test_common_failures_fall_diverge_and_take_precedence() -> None:
    """A G1-like robot (root body 1, falls below 0.35 m) at three root heights, with and
    without the skill's own success and failure firing."""
    common = CommonFailures(root_body=1, fall_height=0.35, timeout_steps=10)
    heights = jnp.array([0.3, 0.7, 0.3])
    body_pos = jnp.zeros((3, 2, 3)).at[:, 1, 2].set(heights)
    inputs = TermInputs(*(jnp.zeros(3) for _ in TermInputs._fields))._replace(body_pos=body_pos)
    yes, no = jnp.ones(3, bool), jnp.zeros(3, bool)

    def ending(success, failures, diverged, steps):
        return jax.vmap(common.ending)(success, failures, inputs, diverged, steps)

    fell = ending(yes, no[:, None], no, jnp.full(3, 10))
    assert fell.fell.tolist() == [True, False, True] and fell.success.tolist() == [False, True, False]
    assert not fell.timeout.any() and fell.done.all()
    failed = ending(yes, jnp.array([[False], [True], [True]]), jnp.array([False, False, True]), jnp.full(3, 4))
    assert not failed.success.any() and failed.done.all()
    assert failed.nan.tolist() == [False, False, True] and failed.failures[:, 0].tolist() == [False, True, False]
    assert failed.fell.tolist() == [True, False, False], "a diverged state reports nan alone"
    timed = ending(no, no[:, None], no, jnp.array([9, 10, 11]))
    assert timed.timeout.tolist() == [False, True, False] and timed.fell.tolist() == [True, False, True]
    assert not CommonFailures(root_body=1, fall_height=0.0, timeout_steps=10).fell(jax.tree_util.tree_map(lambda x: x[0], inputs))


# ---------------------------------------------------------------- observation frames


def test_heading_frame_is_the_roots_yaw_and_objects_are_seen_in_it(hold) -> None:
    """Random root orientations on the point mass's tables: object features rotate with the yaw
    of the root's forward axis and ignore its pitch and roll."""
    tables, layout = hold.env.tables, hold.build.manifest.skill("hold")
    observe = jax.jit(jax.vmap(make_observer(hold.build.program, layout, tables)))
    count, nbody = 16, len(tables.body_rootid)
    q, r = np.linalg.qr(RNG.normal(size=(count, nbody, 3, 3)))
    rot = q * np.sign(np.diagonal(r, axis1=-2, axis2=-1))[..., None, :]
    rot *= np.sign(np.linalg.det(rot))[..., None, None]
    inputs = TermInputs(
        body_pos=RNG.normal(size=(count, nbody, 3)), body_rot=rot,
        body_vel=RNG.normal(size=(count, nbody, 3)), body_angvel=RNG.normal(size=(count, nbody, 3)),
        site_pos=RNG.normal(size=(count, 1, 3)), site_vel=RNG.normal(size=(count, 1, 3)),
        qpos=RNG.normal(size=(count, tables.nq)), qvel=RNG.normal(size=(count, tables.nv)),
        robot_com=RNG.normal(size=(count, 3)), robot_com_vel=RNG.normal(size=(count, 3)),
        contact_dist=RNG.normal(size=(count, tables.ncon)), action=RNG.uniform(-1, 1, (count, 2)),
    )
    inputs = TermInputs(*(np.asarray(leaf, np.float32) for leaf in inputs))
    obs = np.asarray(observe(inputs, inputs.action)["privileged_state"])
    root, crate = tables.bodies["mass"], tables.objects["crate"].body
    for k in range(count):
        forward = rot[k, root, :, 0]
        yaw = math.atan2(forward[1], forward[0])
        heading = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
        expected = {
            "crate.pos": heading.T @ (inputs.body_pos[k, crate] - inputs.body_pos[k, root]),
            "crate.vel": heading.T @ inputs.body_vel[k, crate],
            "crate.angvel": heading.T @ inputs.body_angvel[k, crate],
            "gravity": rot[k, root].T @ [0, 0, -1],
            "root_angvel": rot[k, root].T @ inputs.body_angvel[k, root],
            "root_linvel": rot[k, root].T @ inputs.body_vel[k, root],
        }
        for name, value in expected.items():
            e = layout.privileged_state.entry(name)
            np.testing.assert_allclose(obs[k, e.offset : e.offset + e.size], value, atol=1e-5, err_msg=f"{name} (seed {SEED})")
    np.testing.assert_allclose(np.asarray(heading_rotation(jnp.eye(3))), np.eye(3), atol=1e-7)


# ---------------------------------------------------------------- the G1, jitted once


@pytest.fixture(scope="module")
def g1(tmp_path_factory):
    env = make_env(lower(tmp_path_factory.mktemp("g1"), "approach", G1_SPEC), "approach")
    batch, steps = 4, 3
    actions = RNG.uniform(-0.2, 0.2, (steps, batch, env.action_size)).astype(np.float32)

    @jax.jit
    def rollout(keys, actions):
        start = jax.vmap(env.reset)(keys)
        _, states = jax.lax.scan(lambda s, a: (jax.vmap(env.step)(s, a),) * 2, start, actions)
        return start, states

    start, states = rollout(jax.random.split(jax.random.PRNGKey(int(RNG.integers(1 << 30))), batch), actions)
    return env, jax.tree_util.tree_map(np.asarray, start), jax.tree_util.tree_map(np.asarray, states), actions


@requires_g1
def test_g1_reset_and_step_are_finite_with_the_manifests_shapes(g1) -> None:
    env, start, states, actions = g1
    layout = env.layout
    assert start.obs["state"].shape == (4, layout.state.size)
    assert states.obs["privileged_state"].shape == (3, 4, layout.privileged_state.size)
    assert states.pipeline_state.qpos.shape == (3, 4, env.tables.nq)
    for tree in (start, states):
        assert all(np.isfinite(leaf).all() for leaf in jax.tree_util.tree_leaves(tree) if leaf.dtype.kind == "f")
    assert set(states.metrics) == METRICS | {"reward/reach", "reward/level", "reward/effort", "failure/kicked"}
    assert not states.done.any() and states.info["elapsed_steps"][-1].tolist() == [3] * 4
    np.testing.assert_allclose(states.reward, sum(states.metrics[f"reward/{t.name}"] for t in env.skill.terms), rtol=1e-5)
    effort = -0.01 * np.sum(actions ** 2, axis=-1) * 0.02
    np.testing.assert_allclose(states.metrics["reward/effort"], effort, rtol=1e-4)


@requires_g1
def test_g1_observations_and_reset_noise(g1) -> None:
    env, start, states, actions = g1
    layout, key = env.layout.state, np.asarray(env.tables.keyframe_qpos)
    qpos = start.pipeline_state.qpos
    joints = slice(7, 7 + env.tables.nu)
    offsets = qpos[:, joints] - key[joints]
    assert (np.abs(offsets) <= env.build.program.robot.keyframe_noise + 1e-6).all() and np.abs(offsets).max() > 0.01
    np.testing.assert_array_equal(qpos[:, :7], np.tile(key[:7].astype(np.float32), (4, 1)))

    def entry(obs, name):
        e = layout.entry(name)
        return obs[..., e.offset : e.offset + e.size]

    np.testing.assert_allclose(entry(start.obs["state"], "joint_pos"), offsets, atol=1e-6)
    np.testing.assert_allclose(entry(states.obs["state"], "root_height")[..., 0], states.pipeline_state.qpos[..., 2], atol=1e-6)
    np.testing.assert_allclose(entry(states.obs["state"], "last_action"), actions, atol=1e-6)
    np.testing.assert_allclose(entry(start.obs["state"], "gravity"), np.tile([0, 0, -1.0], (4, 1)), atol=1e-5)
    contacts = [e for e in env.layout.privileged_state.entries if e.name.endswith(".contact")]
    assert [e.name for e in contacts] == ["left_ankle_roll_link.contact", "right_ankle_roll_link.contact"]
    flags = np.stack([start.obs["privileged_state"][:, e.offset] for e in contacts])
    assert set(np.unique(flags)) <= {0.0, 1.0}
