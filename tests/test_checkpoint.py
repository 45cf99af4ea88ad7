"""Checkpoints and final policies: exact round trips, pruning that spares other files, leftovers
of an interrupted save ignored, and a real SIGKILL at a random moment of a saving loop."""

from __future__ import annotations

import random
import shutil
import signal
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

from genhrl_dsl.env.banks import StateBank
from genhrl_dsl.train.checkpoint import (
    COMMIT_MARKER, TMP_SUFFIX, checkpoint_steps, has_policy, latest_checkpoint, load_policy, read_policy_spec,
    restore_checkpoint, save_checkpoint, save_policy,
)
from conftest import REPO


def train_state(seed: int) -> dict:
    """A train state as PPO has one: parameters, adam's state, a counter, host-side counters."""
    keys = jax.random.split(jax.random.PRNGKey(seed), 3)
    params = {
        "policy": {"kernel": jax.random.normal(keys[0], (4, 8)), "bias": jax.random.normal(keys[1], (8,))},
        "value": {"kernel": jax.random.normal(keys[2], (4, 1))},
    }
    optimizer = optax.chain(optax.clip_by_global_norm(1.0), optax.adam(1e-3))
    opt_state = optimizer.init(params)
    grads = jax.tree.map(jnp.ones_like, params)
    _, opt_state = optimizer.update(grads, opt_state, params)
    return {
        "params": params,
        "opt_state": opt_state,
        "updates": jnp.asarray(seed, jnp.int32),
        "keys": jax.random.split(jax.random.PRNGKey(seed + 1), 5),
        "counters": {"env_steps": np.asarray(1000 * seed, np.int64), "wall_s": np.asarray(seed / 7, np.float64)},
    }


def bank_with(rows: int, value_of=lambda row: row) -> StateBank:
    bank = StateBank.empty(8, 3, 2)
    qpos = np.array([[value_of(row)] * 3 for row in range(rows)], np.float32)
    qvel = -qpos[:, :2]
    return bank.add(jnp.asarray(qpos), jnp.asarray(qvel), jnp.ones(rows, bool))


def assert_same_tree(restored, expected) -> None:
    assert jax.tree.structure(restored) == jax.tree.structure(expected)
    for got, want in zip(jax.tree.leaves(restored), jax.tree.leaves(expected)):
        assert np.asarray(got).dtype == np.asarray(want).dtype
        np.testing.assert_array_equal(np.asarray(got), np.asarray(want))


def test_a_checkpoint_restores_the_train_state_and_the_bank_exactly(tmp_path) -> None:
    state, bank = train_state(3), bank_with(5, lambda row: 0.5 + row)
    save_checkpoint(tmp_path, 7, state, bank)
    restored, restored_bank = restore_checkpoint(tmp_path, 7, train_state(0))
    assert_same_tree(restored, state)
    assert_same_tree(restored_bank, bank)
    assert int(restored_bank.count) == 5 and restored_bank.capacity == 8
    np.testing.assert_array_equal(restored_bank.filled()[0][:, 0], 0.5 + np.arange(5))


def test_latest_is_the_newest_and_pruning_keeps_k_and_every_other_file(tmp_path) -> None:
    (tmp_path / "notes.txt").write_text("mine", encoding="utf-8")
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "plot.png").write_bytes(b"png")
    (tmp_path / "5").mkdir()  # a folder named like a step, not a checkpoint
    assert latest_checkpoint(tmp_path) is None
    for step in (10, 20, 30, 40, 50):
        save_checkpoint(tmp_path, step, train_state(step // 10), bank_with(step // 10), keep=3)
        assert latest_checkpoint(tmp_path) == step
    assert checkpoint_steps(tmp_path) == [30, 40, 50]
    assert sorted(entry.name for entry in tmp_path.iterdir()) == ["30", "40", "5", "50", "notes.txt", "results"]
    assert (tmp_path / "notes.txt").read_text(encoding="utf-8") == "mine"
    assert (tmp_path / "results" / "plot.png").read_bytes() == b"png"
    restored, bank = restore_checkpoint(tmp_path, 40, train_state(0))
    assert_same_tree(restored, train_state(4))
    assert int(bank.count) == 4
    with pytest.raises(FileNotFoundError):
        restore_checkpoint(tmp_path, 10, train_state(0))
    with pytest.raises(FileExistsError, match="not an orbax checkpoint"):
        save_checkpoint(tmp_path, 5, train_state(5), bank_with(1))


def test_saving_a_step_again_replaces_it(tmp_path) -> None:
    save_checkpoint(tmp_path, 10, train_state(1), bank_with(1))
    save_checkpoint(tmp_path, 10, train_state(2), bank_with(2))
    assert checkpoint_steps(tmp_path) == [10]
    restored, bank = restore_checkpoint(tmp_path, 10, train_state(0))
    assert_same_tree(restored, train_state(2))
    assert int(bank.count) == 2


def test_an_interrupted_save_is_never_the_latest_and_is_cleaned_up_by_the_next(tmp_path) -> None:
    save_checkpoint(tmp_path, 10, train_state(1), bank_with(1))
    save_checkpoint(tmp_path, 20, train_state(2), bank_with(2))
    # What orbax leaves when killed mid-write: its temporary folder, partly written, no marker.
    torn = tmp_path / f"30{TMP_SUFFIX}"
    shutil.copytree(tmp_path / "20", torn)
    (torn / COMMIT_MARKER).unlink()
    for written in sorted(torn.rglob("*"))[::2]:
        if written.is_file():
            written.write_bytes(written.read_bytes()[: written.stat().st_size // 2])
    # A removal killed after its rename, and a step folder without orbax's marker.
    shutil.copytree(tmp_path / "10", tmp_path / f"5{TMP_SUFFIX}-removed")
    shutil.copytree(tmp_path / "20", tmp_path / "40")
    (tmp_path / "40" / COMMIT_MARKER).unlink()
    assert latest_checkpoint(tmp_path) == 20
    restored, _ = restore_checkpoint(tmp_path, latest_checkpoint(tmp_path), train_state(0))
    assert_same_tree(restored, train_state(2))

    save_checkpoint(tmp_path, 30, train_state(3), bank_with(3))
    assert latest_checkpoint(tmp_path) == 30
    assert sorted(entry.name for entry in tmp_path.iterdir()) == ["10", "20", "30", "40"]
    restored, bank = restore_checkpoint(tmp_path, 30, train_state(0))
    assert_same_tree(restored, train_state(3))
    assert int(bank.count) == 3


def test_a_final_policy_round_trips_and_is_replaced_only_with_force(tmp_path) -> None:
    params = train_state(1)["params"]
    assert not has_policy(tmp_path)
    save_policy(tmp_path, '{"action_size": 2}', params)
    assert has_policy(tmp_path) and read_policy_spec(tmp_path) == '{"action_size": 2}'
    assert sorted(entry.name for entry in tmp_path.iterdir()) == ["policy", "policy.json"]
    assert_same_tree(load_policy(tmp_path, train_state(0)["params"]), params)

    with pytest.raises(FileExistsError, match="force=True"):
        save_policy(tmp_path, '{"action_size": 3}', train_state(2)["params"])
    assert_same_tree(load_policy(tmp_path, train_state(0)["params"]), params)
    save_policy(tmp_path, '{"action_size": 3}', train_state(2)["params"], force=True)
    assert read_policy_spec(tmp_path) == '{"action_size": 3}'
    assert_same_tree(load_policy(tmp_path, train_state(0)["params"]), train_state(2)["params"])


def test_parameters_without_their_spec_are_no_policy_and_are_overwritten(tmp_path) -> None:
    """A kill between writing `policy/` and `policy.json` leaves no final policy."""
    save_policy(tmp_path, "{}", train_state(1)["params"])
    (tmp_path / "policy.json").unlink()
    assert not has_policy(tmp_path)
    with pytest.raises(FileNotFoundError, match="no final policy"):
        load_policy(tmp_path, train_state(0)["params"])
    save_policy(tmp_path, "{}", train_state(2)["params"])
    assert_same_tree(load_policy(tmp_path, train_state(0)["params"]), train_state(2)["params"])


SAVER = """
import sys, time
import jax.numpy as jnp, numpy as np
from pathlib import Path
from genhrl_dsl.env.banks import StateBank
from genhrl_dsl.train.checkpoint import latest_checkpoint, restore_checkpoint, save_checkpoint

directory = Path(sys.argv[1])

def state(step):
    return {"weights": np.full((256, 1024), step, np.float32), "step": np.asarray(step, np.int64)}

latest = latest_checkpoint(directory)
if latest is None:
    step, bank = 0, StateBank.empty(8, 3, 2)
else:
    restored, bank = restore_checkpoint(directory, latest, state(0))
    assert int(restored["step"]) == latest, (restored["step"], latest)
    step = latest
while True:
    step += 1
    bank = bank.add(jnp.full((1, 3), step, jnp.float32), jnp.full((1, 2), -step, jnp.float32), jnp.ones(1, bool))
    print("begin", step, time.monotonic(), flush=True)
    save_checkpoint(directory, step, state(step), bank)
    print("end", step, time.monotonic(), flush=True)
"""


def test_a_saving_loop_killed_at_a_random_moment_resumes_from_its_last_checkpoint(tmp_path) -> None:
    """Three runs of a process that saves checkpoints (1 MB of weights and a growing bank) in a
    loop, each resuming from the last one's latest checkpoint and killed with SIGKILL at a random
    moment of a save; after each kill the latest checkpoint restores, at the step of the last
    finished save or of the one under way, with the bank of exactly that step."""
    chance = random.Random()
    seed = chance.randrange(2**32)
    chance.seed(seed)
    last_step = 0
    for attempt in range(3):
        saver = subprocess.Popen(
            [sys.executable, "-c", SAVER, str(tmp_path)], cwd=REPO, stdout=subprocess.PIPE, text=True,
        )
        try:
            begun, durations = {}, []
            while len(durations) < 2 or len(begun) <= len(durations):
                line = saver.stdout.readline()
                assert line, f"the saver died before it was killed (attempt {attempt})"
                event, step, when = line.split()
                if event == "begin":
                    begun[int(step)] = float(when)
                else:
                    durations.append(float(when) - begun[int(step)])
            delay = chance.uniform(0.0, 1.5 * max(durations))
            time.sleep(delay)
            saver.send_signal(signal.SIGKILL)
            saver.wait()
            printed = [line.split()] + [later.split() for later in saver.stdout.read().splitlines()]
            finished = max([int(step) for event, step, _ in printed if event == "end"], default=max(begun) - 1)
        finally:
            saver.kill()
            saver.wait()
            saver.stdout.close()
        assert saver.returncode == -signal.SIGKILL
        latest = latest_checkpoint(tmp_path)
        context = f"seed {seed}, attempt {attempt}, killed {delay:.3f} s into the save after step {finished}"
        assert latest in (finished, finished + 1), context
        assert latest > last_step, context
        last_step = latest
        like = {"weights": np.zeros((256, 1024), np.float32), "step": np.asarray(0, np.int64)}
        restored, bank = restore_checkpoint(tmp_path, latest, like)
        assert int(restored["step"]) == latest, context
        np.testing.assert_array_equal(restored["weights"], np.full((256, 1024), latest, np.float32))
        qpos, qvel = bank.filled()
        expected = np.arange(max(1, latest - 7), latest + 1, dtype=np.float32)
        np.testing.assert_array_equal(qpos, np.repeat(expected[:, None], 3, axis=1), err_msg=context)
        np.testing.assert_array_equal(qvel, -np.repeat(expected[:, None], 2, axis=1), err_msg=context)
        assert len(checkpoint_steps(tmp_path)) <= 3, context
