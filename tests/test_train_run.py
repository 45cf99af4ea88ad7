"""End to end on the CPU with the point mass: `genhrlc train` learns the two-level hierarchy of
examples/03 depth first (reach_a, reach_b from reach_a's bank, then the parent over both), the
parent learns to pick its children in order, `genhrlc eval` composes them, the flat baseline
trains for the hierarchy's env steps, and a run killed with SIGKILL resumes from its checkpoint."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from genhrl_dsl.cli import main
from genhrl_dsl.env import StateBank
from genhrl_dsl.eval.evaluate import evaluate_run
from genhrl_dsl.eval.report import FLAT, HIERARCHY, TASK_POLICY
from genhrl_dsl.train.checkpoint import checkpoint_steps
from genhrl_dsl.train.progress import History
from genhrl_dsl.train.run import TrainError, TrainOptions, open_workspace, train_run
from conftest import REPO

SPEC = REPO / "examples" / "03_two_level_reach.genhrl"
CHILDREN = ("reach_a", "reach_b")
PARENT = "reach_a_then_b"
SUCCESS_RADIUS = 0.25


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """The whole hierarchy of examples/03 trained with the spec's own budgets."""
    run = tmp_path_factory.mktemp("run")
    started = time.monotonic()
    outcomes = train_run(SPEC, TrainOptions(run_dir=run))
    print(f"trained {[o.name for o in outcomes]} in {time.monotonic() - started:.1f} s")
    return run, {outcome.name: outcome for outcome in outcomes}


@pytest.fixture(scope="module")
def evaluated(trained):
    run, _ = trained
    return evaluate_run(run, seeds=2, episodes=32)


def mass_xy(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """The point mass's position for each row of `qpos`, by MuJoCo's own kinematics."""
    data = mujoco.MjData(model)
    body = model.body("mass").id
    positions = []
    for row in qpos:
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        positions.append(data.xpos[body, :2].copy())
    return np.asarray(positions)


def test_training_goes_depth_first_and_each_skill_reaches_its_success_target(trained) -> None:
    run, outcomes = trained
    assert list(outcomes) == ["reach_a", "reach_b", PARENT]
    report = json.loads((run / "report.json").read_text())
    targets = {"reach_a": 1000, "reach_b": 1000, PARENT: 2000}
    for name, target in targets.items():
        entry = report["skills"][name]
        assert entry["status"] == "done", (name, entry)
        assert entry["successes"] >= target and entry["env_steps"] > 0
        assert entry["steps_per_s"] > 0 and entry["card"]
        assert (run / "skills" / name / "policy.json").is_file()
        history = History.read(run / "skills" / name / "history.jsonl")
        steps = [record["env_steps"] for record in history]
        assert steps == sorted(steps) and steps[-1] == entry["env_steps"]
    assert list((run / "tb").iterdir())


def test_a_bank_holds_only_the_successful_end_states_of_its_skill(trained) -> None:
    run, _ = trained
    workspace = open_workspace(SPEC, TrainOptions(run_dir=run))
    model = workspace.task.scene.model
    for name, post in (("reach_a", "post_a"), ("reach_b", "post_b")):
        bank = StateBank.load(run / "skills" / name / "bank.npz")
        qpos, _ = bank.filled()
        assert len(qpos) >= 1000
        distance = np.linalg.norm(mass_xy(model, qpos) - np.asarray(workspace.program.object(post).pos[:2]), axis=1)
        assert distance.max() < SUCCESS_RADIUS, (name, distance.max())


def test_reach_b_starts_from_the_bank_of_reach_a(trained) -> None:
    run, _ = trained
    workspace = open_workspace(SPEC, TrainOptions(run_dir=run))
    env = workspace.skill_env("reach_b")
    starts = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(3), 64))
    xy = mass_xy(workspace.task.scene.model, np.asarray(starts.pipeline_state.qpos))
    distance = np.linalg.norm(xy - np.asarray(workspace.program.object("post_a").pos[:2]), axis=1)
    assert distance.max() < SUCCESS_RADIUS


def test_the_parent_picks_reach_a_first_and_reach_b_once_a_is_reached(trained) -> None:
    run, _ = trained
    workspace = open_workspace(SPEC, TrainOptions(run_dir=run))
    env, kind = workspace.training_env(PARENT, flat=False)
    assert kind == "options" and env.action_size == 2
    choose = jax.vmap(workspace.act(PARENT))
    state = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(7), 32))
    first = choose(state.obs)
    state = jax.jit(jax.vmap(env.step))(state, first)
    second = choose(state.obs)
    reached_a = state.metrics["success"] == 0  # the parent's episode goes on after reach_a's option
    assert np.mean(np.asarray(first) == 0) >= 0.9
    assert np.mean(np.asarray(second)[np.asarray(reached_a)] == 1) >= 0.9


def test_zero_shot_composition_and_the_task_policy_clear_both_posts(evaluated) -> None:
    assert evaluated.obstacles == CHILDREN
    for method in (HIERARCHY, TASK_POLICY):
        completion = evaluated.completion[method]
        assert completion.shape == (2, 2)
        assert completion.mean(axis=0).min() >= 0.9, (method, completion)
    assert "reach_a" in evaluated.table and "±" in evaluated.table


def test_eval_writes_its_json_curves_and_a_replay_of_the_scene(trained, evaluated) -> None:
    run, _ = trained
    stored = json.loads((run / "eval.json").read_text())
    assert stored["obstacles"] == list(CHILDREN)
    np.testing.assert_allclose(stored["methods"][HIERARCHY]["mean"], evaluated.completion[HIERARCHY].mean(axis=0))
    assert (run / "curves.png").stat().st_size > 10_000
    with np.load(run / "replay.npz") as replay:
        assert replay["qpos"].shape[1] == evaluated.task.scene.model.nq and len(replay["qpos"]) > 10


def test_the_flat_baseline_trains_for_the_env_steps_the_hierarchy_used(trained) -> None:
    run, outcomes = trained
    spent = sum(outcome.env_steps for outcome in outcomes.values())
    (flat,) = train_run(SPEC, TrainOptions(run_dir=run, flat=True))
    assert flat.name == PARENT
    report = json.loads((run / "report.json").read_text())
    assert report["flat"][PARENT]["env_steps"] >= spent
    assert report["flat"][PARENT]["env_steps"] - spent < 0.05 * spent
    assert set(report["skills"]) == {"reach_a", "reach_b", PARENT}
    result = evaluate_run(run, seeds=1, episodes=16)
    assert result.completion[FLAT].shape == (1, 2)


def test_training_again_has_nothing_left_to_do(trained) -> None:
    run, _ = trained
    assert train_run(SPEC, TrainOptions(run_dir=run)) == []


def test_a_skill_is_refused_until_its_children_and_start_bank_exist(tmp_path) -> None:
    with pytest.raises(TrainError, match="reach_a"):
        train_run(SPEC, TrainOptions(run_dir=tmp_path / "run", skill="reach_b"))
    with pytest.raises(TrainError, match="composes `reach_a`"):
        train_run(SPEC, TrainOptions(run_dir=tmp_path / "run", skill=PARENT))
    with pytest.raises(TrainError, match="no skill `reach_c`"):
        train_run(SPEC, TrainOptions(run_dir=tmp_path / "run", skill="reach_c"))


def test_a_run_folder_of_another_program_is_kept_and_refused(trained, tmp_path) -> None:
    run, _ = trained
    other = tmp_path / "other.genhrl"
    other.write_text(SPEC.read_text().replace("timeout 5 s;", "timeout 6 s;", 1))
    before = sorted(path.name for path in run.iterdir())
    with pytest.raises(TrainError, match="different program"):
        train_run(other, TrainOptions(run_dir=run))
    assert sorted(path.name for path in run.iterdir()) == before


def test_the_cli_reports_bad_sources_without_a_traceback(tmp_path, capsys) -> None:
    assert main(["train", str(tmp_path / "missing"), "-o", str(tmp_path / "run")]) == 2
    assert main(["train", str(tmp_path), "-o", str(tmp_path / "run")]) == 2
    assert main(["eval", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "does not exist" in err and "not a build folder" in err and "not a run folder" in err
    assert "Traceback" not in err


def test_a_run_killed_with_sigkill_continues_from_its_last_checkpoint(tmp_path) -> None:
    run = tmp_path / "run"
    command = [sys.executable, "-m", "genhrl_dsl", "train", str(SPEC), "-o", str(run), "--skill", "reach_a",
               "--steps", "3000000", "--checkpoint-every", "0.5"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    checkpoints = run / "skills" / "reach_a" / "checkpoints"
    with subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) as process:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and len(checkpoint_steps(checkpoints)) < 2 and process.poll() is None:
            time.sleep(0.2)
        assert process.poll() is None, "the run ended before it could be killed"
        process.send_signal(signal.SIGKILL)
        process.wait()
    kept = max(checkpoint_steps(checkpoints))
    before = History.read(run / "skills" / "reach_a" / "history.jsonl")
    finished = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    assert finished.returncode == 0, finished.stderr
    history = History.read(run / "skills" / "reach_a" / "history.jsonl")
    steps = [record["env_steps"] for record in history]
    assert steps == sorted(set(steps)), "the resumed run repeats or reorders updates"
    assert [record for record in history if record["env_steps"] <= kept] == [r for r in before if r["env_steps"] <= kept]
    resumed = [record for record in history if record["env_steps"] > kept]
    assert resumed and resumed[0]["successes"] >= max(r["successes"] for r in before if r["env_steps"] <= kept)
    report = json.loads((run / "report.json").read_text())
    assert report["skills"]["reach_a"]["status"] == "done"
    bank = StateBank.load(run / "skills" / "reach_a" / "bank.npz")
    assert int(bank.count) >= 1000
    assert jnp.all(jnp.isfinite(bank.qpos))
