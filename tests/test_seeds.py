"""`genhrlc train --seeds K`: K runs side by side, spread over the devices.

The end-to-end tests run the CLI in subprocesses with 2 host devices (the device count is fixed
when JAX starts): seed 1 of a two-seed run trains exactly what a lone `--seed 1` run trains on one
device, and Ctrl-C checkpoints every seed.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import jax
import numpy as np
import pytest

from genhrl_dsl.cli import EXIT_INTERRUPTED, EXIT_USAGE, main
from genhrl_dsl.eval.evaluate import evaluate_seeds
from genhrl_dsl.train.progress import History
from genhrl_dsl.train.run import TrainError, TrainOptions, load_frozen_policy, train_run
from genhrl_dsl.train.seeds import seed_layout, train_seeds

REPO = Path(__file__).resolve().parents[1]
SPEC = REPO / "examples" / "01_reach_point_mass.genhrl"
TWO_DEVICES = os.environ | {
    "XLA_FLAGS": "--xla_force_host_platform_device_count=2", "JAX_PLATFORMS": "cpu", "PYTHONUNBUFFERED": "1",
}
SMALL = ["--envs", "16", "--steps", "640"]  # two updates of 16 envs x 20 steps


def genhrlc(*arguments: str) -> list[str]:
    return [sys.executable, "-m", "genhrl_dsl", "train", str(SPEC), *arguments]


@pytest.mark.parametrize(
    ("seeds", "devices", "layout"),
    [
        (1, 1, [(0, 1)]),
        (4, 2, [(0, 1), (1, 1), (0, 1), (1, 1)]),
        (2, 4, [(0, 2), (2, 2)]),
        (8, 8, [(k, 1) for k in range(8)]),
    ],
)
def test_seeds_are_laid_out_evenly_over_the_devices(seeds, devices, layout):
    assert seed_layout(seeds, devices) == layout


@pytest.mark.parametrize(("seeds", "devices", "message"), [(3, 2, "multiple of 2 seeds"), (2, 3, "divides 3")])
def test_uneven_layouts_are_refused(seeds, devices, message):
    with pytest.raises(TrainError, match=message):
        seed_layout(seeds, devices)


def test_folders_that_are_not_this_runs_seeds_are_refused_and_kept(tmp_path):
    single = tmp_path / "single"
    single.mkdir()
    (single / "run.json").write_text("{}")
    with pytest.raises(TrainError, match="run of one seed"):
        train_seeds(SPEC, TrainOptions(run_dir=single), 2)
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(TrainError, match="notes.txt"):
        train_seeds(SPEC, TrainOptions(run_dir=other), 2)
    assert (other / "notes.txt").read_text() == "mine"
    assert sorted(path.name for path in other.iterdir()) == ["notes.txt"]
    with pytest.raises(TrainError, match="local device"):
        train_seeds(SPEC, TrainOptions(run_dir=tmp_path / "new", devices=len(jax.local_devices()) + 1), 1 + len(jax.local_devices()))


def test_a_run_of_several_seeds_is_not_reopened_as_one(tmp_path):
    (tmp_path / "seed-0").mkdir()
    (tmp_path / "seed-0" / "run.json").write_text("{}")
    with pytest.raises(TrainError, match="several seeds"):
        train_run(SPEC, TrainOptions(run_dir=tmp_path))


def test_seed_k_of_a_two_device_run_trains_what_seed_k_trains_alone(tmp_path):
    multi, alone = tmp_path / "multi", tmp_path / "alone"
    runs = [
        subprocess.Popen(command, env=TWO_DEVICES, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for command in (genhrlc("-o", str(multi), "--seeds", "2", *SMALL), genhrlc("-o", str(alone), "--seed", "1", "--devices", "1", *SMALL))
    ]
    outputs = []
    for process in runs:
        _, stderr = process.communicate(timeout=900)
        assert process.returncode == 0, stderr[-4000:]
        outputs.append(stderr)
    assert "seed-0 reach: budget, 640 env steps" in outputs[0] and "seed-1 reach: budget, 640 env steps" in outputs[0]
    leaves = {
        name: [np.asarray(leaf) for leaf in jax.tree.leaves(load_frozen_policy(folder / "skills" / "reach")[1])]
        for name, folder in (("seed-0", multi / "seed-0"), ("seed-1", multi / "seed-1"), ("alone", alone))
    }
    for ours, theirs in zip(leaves["seed-1"], leaves["alone"], strict=True):
        np.testing.assert_array_equal(ours, theirs)
    assert any(not np.array_equal(a, b) for a, b in zip(leaves["seed-0"], leaves["seed-1"], strict=True))
    for k in (0, 1):
        entry = json.loads((multi / f"seed-{k}" / "report.json").read_text())["skills"]["reach"]
        assert (entry["env_steps"], entry["status"], entry["card"]) == (640, "budget", "cpu")

    # `genhrlc eval` of the folder: Table 1 over the two training seeds, each evaluated alone.
    assert main(["eval", str(multi), "--seeds", "3"]) == EXIT_USAGE
    result = evaluate_seeds(multi, episodes=4)
    table = json.loads((multi / "eval.json").read_text())
    assert table["seeds"] == [0, 1] and table["episodes_per_seed"] == 4
    for method, values in result.completion.items():
        alone_rows = [json.loads((multi / f"seed-{k}" / "eval.json").read_text())["methods"][method]["per_seed"][0] for k in (0, 1)]
        assert values.shape == (2, 1) and values.tolist() == alone_rows == table["methods"][method]["per_seed"]
        assert table["methods"][method]["env_steps"] == 640


def test_ctrl_c_checkpoints_every_seed(tmp_path):
    run = tmp_path / "run"
    command = genhrlc("-o", str(run), "--seeds", "2", "--envs", "16", "--steps", "10000000", "--checkpoint-every", "3600")
    histories = [run / f"seed-{k}" / "skills" / "reach" / "history.jsonl" for k in (0, 1)]
    with subprocess.Popen(command, env=TWO_DEVICES, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) as process:
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline and process.poll() is None and not all(History.read(h) for h in histories):
            time.sleep(0.2)
        assert process.poll() is None, "the run ended before it could be interrupted"
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=300)
    assert process.returncode == EXIT_INTERRUPTED, stderr[-4000:]
    assert "Traceback" not in stderr and "interrupted" in stderr
    for k in (0, 1):
        folder = run / f"seed-{k}"
        entry = json.loads((folder / "report.json").read_text())["skills"]["reach"]
        assert entry["status"] == "interrupted" and entry["env_steps"] >= 320
        steps = [int(path.name) for path in (folder / "skills" / "reach" / "checkpoints").iterdir() if path.name.isdigit()]
        assert steps and max(steps) == entry["env_steps"]
