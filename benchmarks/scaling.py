"""Data-parallel PPO across the local devices (issue: "Scale training across the GPUs of one host").

For each device count N, trains a primitive skill with `Trainer(devices=N)` and a global batch of
N x `--envs-per-device` envs (weak scaling: every device keeps the same share), and prints the
env steps/s of whole PPO updates (unroll, statistics, SGD epochs) after a warm-up update that
compiles, with the scaling efficiency steps/s(N) / (N x steps/s(1)). Run from the project root:

    MENAGERIE_ROOT=... python benchmarks/scaling.py [--devices 1 2 4 8] [--envs-per-device 4096]

On a CPU, `XLA_FLAGS=--xla_force_host_platform_device_count=4` gives 4 host devices that share
the same cores: the script runs, but its efficiency figures say nothing about GPUs.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import jax

from genhrl_dsl.check import check_path
from genhrl_dsl.env import SkillEnv, StateBank, build_task
from genhrl_dsl.train.config import preset
from genhrl_dsl.train.networks import PolicySpec
from genhrl_dsl.train.ppo import Trainer

SPEC = Path(__file__).resolve().parents[1] / "specs" / "obstacle_course.genhrl"


def steps_per_second(env: SkillEnv, config, devices: int, updates: int) -> float:
    trainer = Trainer(env, PolicySpec.of(env, config), config, devices=devices)
    carry = trainer.init(0)
    bank = StateBank.empty(1024, env.tables.nq, env.tables.nv)
    carry, bank, metrics = trainer.update(carry, bank)  # compiles
    jax.block_until_ready(metrics)
    steps, start = 0, time.perf_counter()
    for _ in range(updates):
        carry, bank, metrics = trainer.update(carry, bank)
        steps += int(metrics["env_steps"])
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--spec", type=Path, default=SPEC)
    parser.add_argument("--skill", default="walk_to_low_wall", help="a primitive skill of the spec")
    parser.add_argument("--devices", type=int, nargs="+", default=[1, 2, 4, 8])
    parser.add_argument("--envs-per-device", type=int, default=4096)
    parser.add_argument("--updates", type=int, default=5, help="timed PPO updates per device count")
    arguments = parser.parse_args()
    result = check_path(arguments.spec)
    assert result.program is not None, [d.message for d in result.errors]
    env = SkillEnv(build_task(result.program, spec_dir=arguments.spec.parent), arguments.skill)
    local = jax.local_devices()
    counts = [n for n in arguments.devices if n <= len(local)]
    skipped = [n for n in arguments.devices if n > len(local)]
    print(f"device: {len(local)} x {local[0].device_kind} ({local[0].platform}), jax {jax.__version__}", flush=True)
    if skipped:
        print(f"not run: {', '.join(map(str, skipped))} devices (only {len(local)} here)", flush=True)
    rows = []
    for count in counts:
        config = preset(result.program.robot.binding).model_copy(update={"num_envs": count * arguments.envs_per_device})
        rate = steps_per_second(env, config, count, arguments.updates)
        rows.append((count, config.num_envs, rate))
        print(f"{arguments.skill}  devices {count}  envs {config.num_envs:>7}: {rate:>12,.0f} env steps/s", flush=True)
    base = next((rate for count, _, rate in rows if count == 1), None)
    print("\n| devices | envs | env steps/s | efficiency |\n| --- | --- | --- | --- |")
    for count, envs, rate in rows:
        efficiency = f"{rate / (count * base):.3f}" if base else "n/a (no 1-device run)"
        print(f"| {count} | {envs:,} | {rate:,.0f} | {efficiency} |")


if __name__ == "__main__":
    main()
