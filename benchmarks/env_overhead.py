"""GPU benchmark of the compiled skill environments (issue: "Compile specs into an MJX ... env").

(a) Env steps per second of primitive skills of the standard course versus raw physics on the
    same compiled model: `substeps` x `mjx.step` per control step, nothing else. The overhead
    ratio is raw / env (1.00 = the env costs nothing beyond physics).
(b) The compiled reward + success predicate of three skills versus a hand-written JAX version of
    the same terms, evaluated on the same batch of states. The hand-written versions are checked
    to give the same values before they are timed.

(c) Where the physics time goes: raw physics of the robot's own MJCF (its floor and its own
    contact pairs, no objects) beside the sweep skill's contact scope and the whole scene.

With `--contact-scope skill`, (a) builds each skill's env on its contact scope (the robot paired
only with the objects the skill observes or reads, as `genhrlc train` does) instead of the whole
scene's pairs.

Every figure is a median over repeats of a jitted `lax.scan` of `--steps` control steps (a) or a
jitted vmapped evaluation (b), after a warm-up call that compiles. Run from the project root:

    MENAGERIE_ROOT=... python benchmarks/env_overhead.py [--batches 1024 4096 16384] [--steps 50]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from genhrl_dsl.check import check_path
from genhrl_dsl.compile.mjx_quiet import mjx
from genhrl_dsl.compile.state import gather
from genhrl_dsl.compile.terms import compile_predicate, compile_term
from genhrl_dsl.env.skill_env import SkillEnv, build_task

SPEC = Path(__file__).resolve().parents[1] / "specs" / "obstacle_course.genhrl"
SWEEP_SKILL = "walk_to_low_wall"
SKILLS = ("walk_to_low_wall", "walk_to_large_sphere", "walk_to_block")


def median_seconds(call, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        jax.block_until_ready(call())
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def env_rollout(env: SkillEnv, steps: int):
    """A jitted rollout of `steps` control steps of a batch of envs under fixed random actions."""

    def run(states, actions):
        def body(carry, _):
            return jax.vmap(env.step)(carry, actions), None

        final, _ = jax.lax.scan(body, states, None, length=steps)
        return final.reward

    return jax.jit(run)


def raw_rollout(model, substeps: int, steps: int):
    """`steps` control steps of `substeps` x `mjx.step` with fixed control targets, nothing else."""

    def run(datas, ctrl):
        def physics(data, targets):
            data = data.replace(ctrl=targets)
            return jax.lax.fori_loop(0, substeps, lambda _, d: mjx.step(model, d), data)

        def body(carry, _):
            return jax.vmap(physics)(carry, ctrl), None

        final, _ = jax.lax.scan(body, datas, None, length=steps)
        return final.qpos

    return jax.jit(run)


def sweep(build, batches: list[int], steps: int, repeats: int, skills: tuple[str, ...], scoped: bool) -> list[tuple]:
    rows = []
    for name in skills:
        env = SkillEnv(build_task(build.program, spec_dir=SPEC.parent, skill=name) if scoped else build, name)
        print(f"(a) {name}: {env.build.scene.model.npair} contact pairs, {env.tables.ncon} contact slots", flush=True)
        env_run, raw_run = env_rollout(env, steps), raw_rollout(env.model, env.substeps, steps)
        for batch in batches if name == SWEEP_SKILL else batches[-1:]:
            keys = jax.random.split(jax.random.PRNGKey(0), batch)
            states = jax.jit(jax.vmap(env.reset))(keys)
            actions = jax.random.uniform(jax.random.PRNGKey(1), (batch, env.action_size), minval=-0.3, maxval=0.3)
            ctrl = env.default_ctrl + env.action_scale * actions
            jax.block_until_ready(env_run(states, actions))
            jax.block_until_ready(raw_run(states.pipeline_state, ctrl))
            env_time = median_seconds(lambda: env_run(states, actions), repeats)
            raw_time = median_seconds(lambda: raw_run(states.pipeline_state, ctrl), repeats)
            env_sps, raw_sps = batch * steps / env_time, batch * steps / raw_time
            rows.append((name, batch, env_sps, raw_sps, raw_sps / env_sps))
            print(f"(a) {name:<22} batch {batch:>6}: env {env_sps:>12,.0f} steps/s  raw {raw_sps:>12,.0f} steps/s  overhead {raw_sps / env_sps:.3f}", flush=True)
    return rows


def physics_floor(build, batches: list[int], steps: int, repeats: int) -> list[tuple]:
    """Raw physics steps/s of the robot alone, the sweep skill's scope and the whole scene, each
    from the sweep skill's start states at its default control targets."""
    import mujoco

    from genhrl_dsl.compile.scene import robot_mjcf

    spec = mujoco.MjSpec.from_file(str(robot_mjcf(build.program.robot, SPEC.parent)))
    spec.discard_visual()
    robot_alone = spec.compile()
    scoped = SkillEnv(build_task(build.program, spec_dir=SPEC.parent, skill=SWEEP_SKILL), SWEEP_SKILL)
    whole = SkillEnv(build, SWEEP_SKILL)
    models = [
        ("robot alone", mjx.put_model(robot_alone), robot_alone.npair, whole),
        (f"{SWEEP_SKILL} scope", scoped.model, scoped.build.scene.model.npair, scoped),
        ("whole scene", whole.model, whole.build.scene.model.npair, whole),
    ]
    rows = []
    for label, model, npair, env in models:
        empty = mjx.make_data(model)
        rows_of_constraints = empty._impl.efc_J.shape[0]
        rollout = raw_rollout(model, env.substeps, steps)
        for batch in batches:
            start = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(0), batch)).pipeline_state
            # The robot's joints come first in a scene's qpos/qvel, the objects after them, so the
            # leading entries are a state of the robot alone.
            nq, nv = empty.qpos.shape[0], empty.qvel.shape[0]
            datas = jax.vmap(lambda q, v: empty.replace(qpos=q, qvel=v))(start.qpos[:, :nq], start.qvel[:, :nv])
            targets = jnp.broadcast_to(env.default_ctrl, (batch, env.action_size))
            jax.block_until_ready(rollout(datas, targets))
            sps = batch * steps / median_seconds(lambda: rollout(datas, targets), repeats)
            rows.append((label, npair, rows_of_constraints, batch, sps))
            print(f"(c) {label:<24} {npair:>4} pairs {rows_of_constraints:>5} constraint rows  batch {batch:>6}: raw {sps:>12,.0f} steps/s", flush=True)
    return rows


# ---------------------------------------------------------------- (b) hand-written terms


def _tilt(rotation):
    up = rotation[:, 2]
    return jnp.arctan2(jnp.sqrt(up[0] ** 2 + up[1] ** 2), up[2])


def hand_written(tables, ctrl_dt: float, program):
    """The three skills' reward and instantaneous success, written directly in JAX."""
    pelvis = tables.bodies["pelvis"]
    sphere = tables.objects["large_sphere"].body
    low_wall, large_sphere, block = (program.object(n) for n in ("low_wall", "large_sphere", "block"))
    wall_target = low_wall.pos[0] - low_wall.size[0] / 2 - 0.6
    block_target = block.pos[0] - block.size[0] / 2 - 0.6
    deg = math.pi / 180

    def common(inputs):
        p, rotation = inputs.body_pos[pelvis], inputs.body_rot[pelvis]
        tilt = _tilt(rotation)
        penalties = -0.2 * jnp.clip(tilt / (30 * deg), 0, 2) - 0.01 * jnp.sum(inputs.action**2)
        standing = (p[2] > 0.65) & (tilt < 15 * deg)
        return p, rotation, penalties, standing

    def walk_to_low_wall(inputs):
        p, rotation, penalties, standing = common(inputs)
        reward = (
            jnp.clip(-jnp.abs(p[0] - wall_target), -4, 0)
            + 0.2 * jnp.clip(-jnp.abs(p[1] - low_wall.pos[1]), -2, 0)
            + 0.2 * jnp.clip(rotation[0, 0], 0, 1)
            + penalties
        ) * ctrl_dt
        success = (jnp.abs(p[0] - wall_target) < 0.15) & (jnp.abs(p[1] - low_wall.pos[1]) < 1.2) & standing
        return reward, success

    def walk_to_large_sphere(inputs):
        p, rotation, penalties, standing = common(inputs)
        ball = inputs.body_pos[sphere]
        ball_vel = inputs.body_vel[sphere]
        target = ball[0] - large_sphere.radius - 0.45
        reward = (
            jnp.clip(-jnp.abs(p[0] - target), -4, 0)
            + 0.3 * jnp.clip(-jnp.abs(p[1] - ball[1]) / 0.2, -3, 0)
            - 0.2 * jnp.clip(jnp.sqrt(ball_vel[0] ** 2 + ball_vel[1] ** 2) / 0.5, 0, 2)
            + penalties
        ) * ctrl_dt
        success = (jnp.abs(p[0] - target) < 0.12) & (jnp.abs(p[1] - ball[1]) < 0.12) & standing
        return reward, success

    def walk_to_block(inputs):
        p, rotation, penalties, standing = common(inputs)
        gap = jnp.sqrt((p[0] - block_target) ** 2 + (p[1] - block.pos[1]) ** 2)
        reward = (jnp.clip(-gap, -5, 0) + 0.2 * jnp.clip(rotation[0, 0], 0, 1) + penalties) * ctrl_dt
        success = (jnp.abs(p[0] - block_target) < 0.12) & (jnp.abs(p[1] - block.pos[1]) < 0.1) & standing
        return reward, success

    return {"walk_to_low_wall": walk_to_low_wall, "walk_to_large_sphere": walk_to_large_sphere, "walk_to_block": walk_to_block}


def compiled(program, tables, name: str):
    skill = program.skill(name)
    terms = [compile_term(t, tables, program.robot.ctrl_dt) for t in skill.terms]
    success = compile_predicate(skill.success, tables)

    def evaluate(inputs):
        return sum(term(inputs) for term in terms), success(inputs)

    return evaluate


def terms_benchmark(build, batch: int, repeats: int) -> list[tuple]:
    program, tables = build.program, build.scene.tables
    env = SkillEnv(build, SWEEP_SKILL)
    keys = jax.random.split(jax.random.PRNGKey(2), batch)
    states = jax.jit(jax.vmap(env.reset))(keys)
    actions = jax.random.uniform(jax.random.PRNGKey(3), (batch, env.action_size), minval=-1, maxval=1)
    # Spread the states over the course so the clips and comparisons take both branches.
    shift = jax.random.uniform(jax.random.PRNGKey(4), (batch, 3), minval=jnp.array([-1.0, -1.5, -0.3]), maxval=jnp.array([20.0, 1.5, 0.1]))
    data = states.pipeline_state
    data = data.replace(qpos=data.qpos.at[:, :3].add(shift))
    data = jax.jit(jax.vmap(lambda d: mjx.forward(env.model, d)))(data)
    inputs = jax.jit(jax.vmap(lambda d, a: gather(tables, d, a)))(data, actions)
    manual = hand_written(tables, program.robot.ctrl_dt, program)
    rows = []
    for name in SKILLS:
        ours, theirs = jax.jit(jax.vmap(compiled(program, tables, name))), jax.jit(jax.vmap(manual[name]))
        (r1, s1), (r2, s2) = ours(inputs), theirs(inputs)
        np.testing.assert_allclose(np.asarray(r1), np.asarray(r2), rtol=1e-5, atol=1e-6)
        assert bool(jnp.all(s1 == s2)), f"{name}: success differs from the hand-written version"
        ours_time = median_seconds(lambda: ours(inputs), repeats)
        theirs_time = median_seconds(lambda: theirs(inputs), repeats)
        rows.append((name, batch, ours_time, theirs_time, ours_time / theirs_time))
        print(f"(b) {name:<22} batch {batch:>6}: compiled {ours_time * 1e6:>9.1f} us  hand-written {theirs_time * 1e6:>9.1f} us  ratio {ours_time / theirs_time:.3f}  (values equal; success rate {float(jnp.mean(s1)):.3f})", flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--batches", type=int, nargs="+", default=[1024, 4096, 16384])
    parser.add_argument("--steps", type=int, default=50, help="control steps per timed rollout")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--skills", nargs="+", default=list(SKILLS))
    parser.add_argument("--part", choices=("a", "b", "c", "both"), default="both")
    parser.add_argument("--contact-scope", choices=("full", "skill"), default="full", help="(a): every pair, or the skill's scope")
    arguments = parser.parse_args()
    result = check_path(SPEC)
    assert result.program is not None, [d.message for d in result.errors]
    build = build_task(result.program, spec_dir=SPEC.parent)
    device = jax.devices()[0]
    print(f"device: {device.device_kind} ({device.platform}), jax {jax.__version__}", flush=True)
    if arguments.part in ("b", "both"):
        terms_benchmark(build, arguments.batches[-1], arguments.repeats * 10)
    if arguments.part in ("a", "both"):
        sweep(build, arguments.batches, arguments.steps, arguments.repeats, tuple(arguments.skills), arguments.contact_scope == "skill")
    if arguments.part == "c":
        physics_floor(build, arguments.batches, arguments.steps, arguments.repeats)


if __name__ == "__main__":
    main()
