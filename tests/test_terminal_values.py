"""Terminal values: a skill whose reward is negative until its goal and that can fail learns to
fail on purpose without them, and to reach its goal with them.

The point mass starts 0.1 m from a ledge (failure `off_ledge`) and 1.8 m from its goal (its
targets reach 2 m); every second away from the goal costs up to 4. Going over the ledge ends the
episode within a tenth of a second, which costs less than the walk to the goal and the half
second of dwell there, so plain PPO learns to jump;
valuing a failure as the worst reward forever (`terminal_values`) makes the walk the better
policy. Both runs use the point-mass preset and the same seed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from genhrl_dsl.check import check_path
from genhrl_dsl.cli import main
from genhrl_dsl.env import SkillEnv, StateBank, build_task
from genhrl_dsl.train.config import preset
from genhrl_dsl.train.networks import policy_fn
from genhrl_dsl.train.ppo import Trainer, terminal_values
from genhrl_dsl.train.run import TrainOptions, train_run
from test_ppo import evaluate, joint_spec

LEDGE = """\
genhrl 0.1;

robot pm : point_mass { ctrl_dt 0.02 s; }

scene ledge {
  object goal : sphere { radius 0.05 m; pos [1.8, 0, 0.05] m; marker; }
}

skill reach_goal level 0 {
  init default;
  observe [goal];
  reward {
    main approach = -dist_xy(pm, goal) scale 1 m clip [-4, 0];
  }
  success dist_xy(pm, goal) < 0.25 m for 0.5 s;
  failure off_ledge: pm.mass.pos.x < -0.1 m;
  timeout 4 s;
}
"""
UPDATES = 30
EPISODES = 64


@pytest.fixture(scope="module")
def ledge_env(tmp_path_factory) -> SkillEnv:
    path = tmp_path_factory.mktemp("ledge") / "ledge.genhrl"
    path.write_text(LEDGE, encoding="utf-8")
    result = check_path(path)
    assert result.program is not None, [d.message for d in result.diagnostics]
    return SkillEnv(build_task(result.program, spec_dir=path.parent), "reach_goal")


def test_reward_range_comes_from_the_checker(ledge_env):
    assert ledge_env.skill.reward_range == pytest.approx((-4.0, 0.0))
    assert ledge_env.reward_range == pytest.approx((-4.0 * 0.02, 0.0))
    config = preset("point_mass")
    success, failure = terminal_values(ledge_env, config)
    assert success == 0.0  # the reward already stops at the goal, a success adds nothing
    assert failure == pytest.approx(-0.08 / (1 - config.discounting))
    assert terminal_values(ledge_env, config.model_copy(update={"terminal_values": False})) == (0.0, 0.0)


def train_and_evaluate(env: SkillEnv, use_terminal_values: bool) -> tuple[float, float]:
    config = preset("point_mass").model_copy(update={"terminal_values": use_terminal_values})
    spec = joint_spec(env, config)
    trainer = Trainer(env, spec, config, devices=1)
    carry = trainer.init(0)
    bank = StateBank.empty(1024, env.tables.nq, env.tables.nv)
    for _ in range(UPDATES):
        carry, bank, _ = trainer.update(carry, bank)
    finished, succeeded = evaluate(env, policy_fn(spec, trainer.policy_params(carry)), EPISODES, seed=1)
    return float(succeeded.mean()), float((finished & ~succeeded).mean())


def test_plain_ppo_jumps_and_terminal_values_walk(ledge_env):
    plain_success, plain_failed = train_and_evaluate(ledge_env, use_terminal_values=False)
    success, failed = train_and_evaluate(ledge_env, use_terminal_values=True)
    print(f"\nwithout terminal values: {plain_success:.2f} success, {plain_failed:.2f} failed; "
          f"with: {success:.2f} success, {failed:.2f} failed")
    assert plain_failed >= 0.5, "the ledge no longer tempts plain PPO: the test shows nothing"
    assert success >= 0.9 and failed <= 0.05
    assert np.isfinite([success, failed]).all()


def test_a_skill_without_reward_bounds_is_told_it_trains_without_terminal_values(tmp_path, capsys):
    spec = tmp_path / "ledge.genhrl"
    spec.write_text(LEDGE, encoding="utf-8")
    assert main(["compile", str(spec), "-o", str(tmp_path / "build")]) == 0
    ir_file = tmp_path / "build" / "ir.json"
    document = json.loads(ir_file.read_text())
    for skill in document["skills"]:
        del skill["reward_range"]  # as an ir.json written before the checker bounded rewards
    ir_file.write_text(json.dumps(document))
    capsys.readouterr()
    train_run(tmp_path / "build", TrainOptions(run_dir=tmp_path / "run", num_envs=8, max_env_steps=1))
    assert "skill `reach_goal` trains without terminal values" in capsys.readouterr().err
