"""`genhrlc eval RUN`: the paper's Table 1 for a trained run folder.

Three methods, each when the run has what it needs:

- hierarchy (zero-shot composition): the primitives of the root's subtree, in decomposition
  order (depth first, as they were trained), run one after another from the default pose; no
  learned higher level is involved;
- task policy: the root skill's learned policy chooses among its frozen children;
- flat PPO: the `--flat` baseline's joint-target policy on the root skill's env.

Completion is measured on the obstacles, the root's children, by their own success predicates
(`genhrl_dsl.eval.composition`). For a run of one seed, "seeds" are evaluation seeds: `seeds`
independent blocks of `episodes` episodes each. For a folder of `genhrlc train --seeds K`
(`evaluate_seeds`) they are the K training seeds, as in the paper's Table 1: each seed's run is
evaluated on one block of `episodes` episodes. Writes RUN/eval.json, RUN/curves.png (success rate
versus env steps of every trained skill) and RUN/replay.npz (an episode of the first method, a
`genhrlc view --replay` rollout); for K seeds, each seed folder gets its own and RUN/eval.json
holds the table over the seeds.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from genhrl_dsl.atomic import write_atomic
from genhrl_dsl.check import ir
from genhrl_dsl.env import SkillEnv, TaskBuild, build_task
from genhrl_dsl.eval.composition import obstacles_of, root_of, run_flat, run_policy, run_sequence
from genhrl_dsl.eval.report import FLAT, HIERARCHY, TASK_POLICY, format_table1, plot_curves, write_eval_json
from genhrl_dsl.train.networks import policy_fn
from genhrl_dsl.train.checkpoint import has_policy
from genhrl_dsl.train.progress import History, Report
from genhrl_dsl.train.run import RUN_FILE, load_frozen_policy, subtree
from genhrl_dsl.train.seeds import trained_seed_folders


class EvalError(Exception):
    """A run folder that cannot be evaluated; the message says why."""


@dataclass(frozen=True)
class EvalResult:
    program: ir.Program
    spec_dir: Path | None
    task: TaskBuild
    obstacles: tuple[str, ...]
    completion: dict[str, np.ndarray]
    """Method -> (seeds, obstacles) cumulative completion."""
    env_steps: dict[str, int]
    """Method -> the training env steps behind it."""
    table: str
    eval_json: Path
    curves: Path | None
    replay: Path | None
    seed_files: tuple[Path, ...] = ()
    """What the evaluation of each training seed's folder wrote, for a run of several seeds."""


def read_run(run_dir: Path) -> tuple[ir.Program, Path | None]:
    run_file = Path(run_dir) / RUN_FILE
    if not run_file.is_file():
        raise EvalError(f"{run_dir} is not a run folder (no {RUN_FILE}); train into it with `genhrlc train`")
    try:
        record = json.loads(run_file.read_text(encoding="utf-8"))
        program = ir.Program.model_validate(record["ir"])
    except (ValueError, KeyError) as error:
        raise EvalError(f"{run_file} cannot be read ({str(error).splitlines()[0]})") from None
    source = Path(record.get("source", ""))
    return program, source.parent if source.suffix == ".genhrl" else None


def evaluate_run(run_dir: Path, *, seeds: int = 5, episodes: int = 64) -> EvalResult:
    run_dir = Path(run_dir)
    program, spec_dir = read_run(run_dir)
    try:
        root = root_of(program)
    except ValueError as error:
        raise EvalError(str(error)) from None
    obstacles = obstacles_of(program, root)
    task = build_task(program, spec_dir=spec_dir)
    envs = {skill.name: SkillEnv(task, skill.name) for skill in program.skills}
    trained = {name for name in envs if has_policy(run_dir / "skills" / name)}
    acts = {name: policy_fn(*load_frozen_policy(run_dir / "skills" / name)) for name in trained}
    branch = subtree(program, root)
    sequence = tuple(name for name in branch if program.skill(name).is_primitive)
    total = seeds * episodes
    report = Report(run_dir / "report.json")
    runs: dict[str, object] = {}
    env_steps: dict[str, int] = {}
    if set(sequence) <= trained:
        runs[HIERARCHY] = lambda record: run_sequence(envs, acts, sequence=sequence, obstacles=obstacles, episodes=total, record=record)
        env_steps[HIERARCHY] = _steps(report, sequence)
    if set(branch) <= trained:
        runs[TASK_POLICY] = lambda record: run_policy(envs, acts, root=root, obstacles=obstacles, episodes=total, record=record)
        env_steps[TASK_POLICY] = _steps(report, branch)
    flat_dir = run_dir / "flat" / root
    if has_policy(flat_dir):
        flat_act = policy_fn(*load_frozen_policy(flat_dir))
        runs[FLAT] = lambda record: run_flat(envs, flat_act, root=root, obstacles=obstacles, episodes=total, record=record)
        env_steps[FLAT] = int(report.skill(root, "flat").get("env_steps", 0))
    if not runs:
        missing = ", ".join(name for name in sequence if name not in trained)
        raise EvalError(f"{run_dir} has no trained method to evaluate (primitives without a policy: {missing})")
    completion, replay = {}, None
    for method, run in runs.items():
        rollouts = run(replay is None)
        if replay is None:
            replay = _write_rollout(run_dir / "replay.npz", rollouts.replay, rollouts.ctrl_dt)
        blocks = [slice(k * episodes, (k + 1) * episodes) for k in range(seeds)]
        completion[method] = np.stack([rollouts.completion_of(block) for block in blocks])
    eval_json = run_dir / "eval.json"
    write_eval_json(eval_json, list(obstacles), completion, episodes_per_seed=episodes, seeds=list(range(seeds)), env_steps=env_steps)
    histories = _histories(run_dir)
    curves = None
    if histories:
        curves = run_dir / "curves.png"
        plot_curves(histories, curves)
    return EvalResult(
        program=program, spec_dir=spec_dir, task=task, obstacles=obstacles, completion=completion, env_steps=env_steps,
        table=format_table1(list(obstacles), completion), eval_json=eval_json, curves=curves, replay=replay,
    )


def evaluate_seeds(run_dir: Path, *, episodes: int = 64) -> EvalResult:
    """Table 1 over the training seeds of a `genhrlc train --seeds K` folder (module docstring);
    a method enters the table when every seed has it. Its env steps are the seeds' mean."""
    run_dir = Path(run_dir)
    folders = trained_seed_folders(run_dir)
    if not folders:
        raise EvalError(f"{run_dir} holds no run of several seeds (no seed-0/{RUN_FILE})")
    results = [evaluate_run(folder, seeds=1, episodes=episodes) for folder in folders]
    first = results[0]
    methods = [method for method in first.completion if all(method in result.completion for result in results)]
    completion = {method: np.concatenate([result.completion[method] for result in results]) for method in methods}
    env_steps = {method: round(float(np.mean([result.env_steps[method] for result in results]))) for method in methods}
    eval_json = run_dir / "eval.json"
    write_eval_json(eval_json, list(first.obstacles), completion, episodes_per_seed=episodes, seeds=list(range(len(folders))), env_steps=env_steps)
    return EvalResult(
        program=first.program, spec_dir=first.spec_dir, task=first.task, obstacles=first.obstacles, completion=completion,
        env_steps=env_steps, table=format_table1(list(first.obstacles), completion), eval_json=eval_json, curves=first.curves, replay=first.replay,
        seed_files=tuple(path for result in results for path in (result.eval_json, result.curves, result.replay) if path is not None),
    )


def _steps(report: Report, skills) -> int:
    return int(sum(report.skill(name).get("env_steps", 0) for name in skills))


def _histories(run_dir: Path) -> dict[str, list[dict]]:
    histories = {}
    for branch, prefix in (("skills", ""), ("flat", "flat ")):
        for path in sorted((run_dir / branch).glob("*/history.jsonl")):
            records = History.read(path)
            if records:
                histories[prefix + path.parent.name] = records
    return histories


def _write_rollout(path: Path, qpos: np.ndarray | None, ctrl_dt: float) -> Path | None:
    if qpos is None or len(qpos) == 0:
        return None
    buffer = io.BytesIO()
    np.savez(buffer, qpos=np.asarray(qpos, np.float64), ctrl_dt=np.float64(ctrl_dt))
    write_atomic(path, buffer.getvalue())
    return path
