"""Depth-first training of a spec's skill hierarchy into a run folder, resumable at any point.

`train_run(source, options)` trains, in the program's `training_order` (all children of a skill,
then the skill, then its next sibling, as the GenHRL paper does):

- a primitive skill with PPO over joint targets (`SkillEnv`);
- a composite skill with PPO over a categorical choice of its children (`OptionEnv`): each
  frozen child runs inside the jitted step until it ends, the parent is rewarded by its own terms;
- a skill that starts `after` another resets to the bank of that skill's successful end states.

A skill stops once its bank holds the spec's `successes` or its env-step `budget` is spent. Its
final policy (`policy.json` + `policy/`) and its bank (`bank.npz`) are written atomically when it
stops; a skill with a final policy is never trained again in the same run folder. While it
trains, a checkpoint (train state, bank, counters) is written every `checkpoint_every_s` seconds
and on Ctrl-C, so a run that is killed, even with SIGKILL, and started again with the same
command continues from its last checkpoint with the bank it had then.

`--flat` trains one flat PPO policy over joint targets on a branch's own env (its terms, success
and start), for as many env steps as the hierarchy spent on that branch in this run folder (or,
without a hierarchy run, the sum of the branch's budgets): the paper's baseline.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from threading import Event
from typing import Literal

import jax
import numpy as np
from pydantic import BaseModel, ConfigDict
from rich.console import Console

from genhrl_dsl.atomic import write_atomic
from genhrl_dsl.check import ir
from genhrl_dsl.compile.lookup import skill_scope
from genhrl_dsl.env import SkillEnv, StateBank, TaskBuild, build_task
from genhrl_dsl.train.checkpoint import (
    has_policy,
    latest_checkpoint,
    load_policy,
    read_policy_spec,
    restore_checkpoint,
    save_checkpoint,
    save_policy,
)
from genhrl_dsl.train.config import PPOConfig, preset
from genhrl_dsl.train.networks import PolicyParams, PolicySpec, init_params, policy_fn
from genhrl_dsl.train.options import Act, option_env
from genhrl_dsl.train.ppo import Trainer
from genhrl_dsl.train.progress import History, Progress, Report, TensorBoard, device_name, write_line

RUN_FILE = "run.json"
SEED_FOLDER = "seed-{}"
"""The run folder of the k-th seed inside the folder of a `--seeds` run (`train.seeds`)."""
COUNTERS = ("env_steps", "successes", "success_rate")
"""Update metrics the history keeps as totals (and the success rate over `RATE_WINDOW` updates);
the update's own values are `update/...`."""
RATE_WINDOW = 10
"""Updates the reported success rate averages over: episodes of an env batch end in bursts (they
start together), so one update often ends none and a lone update's rate says little."""
MIN_BANK_CAPACITY = 1024
MAX_BANK_CAPACITY = 65_536


class TrainError(Exception):
    """A request the run folder or the program cannot serve; the message says what to do."""


class TrainOptions(BaseModel):
    """What `genhrlc train` was asked; None means the spec's value."""

    model_config = ConfigDict(frozen=True)

    run_dir: Path
    skill: str | None = None
    flat: bool = False
    devices: int | None = None
    first_device: int = 0
    """The first local device of this run's `devices` (the seeds of `train_seeds` use their own)."""
    num_envs: int | None = None
    max_env_steps: int | None = None
    seed: int | None = None
    seed_offset: int = 0
    """Added to each skill's seed: the k-th run of `train_seeds` trains with seed + k."""
    checkpoint_every_s: float = 60.0
    contact_scope: Literal["all", "observed"] = "all"
    """`observed`: each skill trains with the robot paired only with the objects it (or a skill
    below it) observes or reads (`compile.lookup.skill_scope`), for speed; `genhrlc eval` always
    uses every pair, so a policy that relied on passing through an object shows it there."""


@dataclass(frozen=True)
class SkillOutcome:
    name: str
    status: str
    env_steps: int
    successes: int
    wall_s: float
    final_success_rate: float


@dataclass
class Workspace:
    """The program, its compiled scene and the run folder; builds per contact scope, envs and
    frozen policies are cached."""

    program: ir.Program
    task: TaskBuild
    """Every contact pair: checked when the run opens; its tables size the banks."""
    spec_dir: Path | None
    run_dir: Path
    options: TrainOptions
    report: Report
    stop: Event | None = None
    """Set from another thread to interrupt the run as Ctrl-C does (checkpoint, then stop)."""
    console: Console | None = None
    """Where progress goes; None: stderr, with a live bar on a terminal."""
    label: str = ""
    """What this run's progress lines start with (a seed's folder name, say)."""
    _tasks: dict[frozenset[str], TaskBuild] = field(default_factory=dict)
    _envs: dict[tuple[str, frozenset[str] | None], SkillEnv] = field(default_factory=dict)
    _acts: dict[str, Act] = field(default_factory=dict)

    # ------------------------------------------------------------ folders

    def skill_dir(self, name: str, *, flat: bool = False) -> Path:
        return self.run_dir / ("flat" if flat else "skills") / name

    def is_trained(self, name: str, *, flat: bool = False) -> bool:
        return has_policy(self.skill_dir(name, flat=flat))

    # ------------------------------------------------------------ envs and frozen skills

    def _scope(self, name: str) -> frozenset[str] | None:
        """The objects skill `name` trains against: None for every pair (the default)."""
        return None if self.options.contact_scope == "all" else skill_scope(self.program, name)

    def task_of(self, name: str) -> TaskBuild:
        """The build skill `name` trains on: every pair, or with `--contact-scope observed` its
        scope's (shared by the skills of one scope)."""
        scope = self._scope(name)
        if scope is None:
            return self.task
        if scope not in self._tasks:
            self._tasks[scope] = build_task(self.program, spec_dir=self.spec_dir, skill=name)
        return self._tasks[scope]

    def skill_env(self, name: str, physics_of: str | None = None) -> SkillEnv:
        """The skill's env, reset to its `after` skill's bank when it has one, on the physics of
        its own contact scope or of `physics_of`'s (a parent whose option env runs it)."""
        owner = physics_of or name
        key = (name, self._scope(owner))
        if key not in self._envs:
            skill = self.program.skill(name)
            bank = self.bank_of(skill.init.after) if skill.init.kind == "after" else None
            self._envs[key] = SkillEnv(self.task_of(owner), name, bank=bank)
        return self._envs[key]

    def bank_of(self, name: str) -> StateBank:
        path = self.skill_dir(name) / "bank.npz"
        if not path.is_file():
            raise TrainError(f"skill `{name}` has no bank of successful end states in {self.run_dir}; train it first")
        bank = StateBank.load(path)
        if int(bank.count) == 0:
            raise TrainError(f"skill `{name}` never succeeded, so the skills that start after it have no start states; train it further")
        return bank

    def act(self, name: str) -> Act:
        """The trained policy of `name`, frozen (deterministic)."""
        if name not in self._acts:
            if not self.is_trained(name):
                raise TrainError(f"skill `{name}` has no trained policy in {self.run_dir}; train it first")
            self._acts[name] = policy_fn(*load_frozen_policy(self.skill_dir(name)))
        return self._acts[name]

    def training_env(self, name: str, *, flat: bool):
        """The env PPO trains `name` on and its action kind: joint targets for a primitive (and
        for the flat baseline), a choice of frozen children for a composite."""
        skill = self.program.skill(name)
        if flat or skill.is_primitive:
            return self.skill_env(name), "joints"
        members = [member for member in subtree(self.program, name) if member != name]
        envs = {member: self.skill_env(member, physics_of=name) for member in [*members, name]}
        acts = {member: self.act(member) for member in members}
        return option_env(envs, acts, name), "options"

    # ------------------------------------------------------------ budgets

    def ppo_config(self, skill: ir.Skill, *, flat: bool) -> PPOConfig:
        config = preset(self.program.robot.binding, options=not (flat or skill.is_primitive))
        return config.model_copy(update={"num_envs": self.options.num_envs or skill.train.envs})

    def step_budget(self, name: str, *, flat: bool) -> int:
        if self.options.max_env_steps is not None:
            return self.options.max_env_steps
        if not flat:
            return self.program.skill(name).train.max_steps or 0
        branch = subtree(self.program, name)
        spent = [self.report.skill(member).get("env_steps") for member in branch]
        if all(isinstance(steps, int) for steps in spent):
            return int(sum(spent))
        return int(sum(self.program.skill(member).train.max_steps or 0 for member in branch))


def subtree(program: ir.Program, name: str) -> tuple[str, ...]:
    """Skill `name` and everything below it, children before their parent (training order)."""
    skill = program.skill(name)
    return tuple(member for child in skill.children for member in subtree(program, child)) + (name,)


def load_frozen_policy(directory: Path) -> tuple[PolicySpec, PolicyParams]:
    """The final policy a skill folder holds (`policy.json` + `policy/`)."""
    spec = PolicySpec.model_validate_json(read_policy_spec(directory))
    return spec, load_policy(directory, init_params(spec, jax.random.PRNGKey(0)))


def load_program(source: Path) -> tuple[ir.Program, Path | None]:
    """The checked program of a build folder (its `ir.json`) or of a spec file."""
    source = Path(source)
    if source.is_dir():
        ir_file = source / "ir.json"
        if not ir_file.is_file():
            raise TrainError(f"{source} is not a build folder (no ir.json); run `genhrlc compile SPEC -o {source}` first")
        try:
            return ir.Program.model_validate_json(ir_file.read_text(encoding="utf-8")), None
        except ValueError as error:
            first = str(error).splitlines()[0]
            raise TrainError(f"{ir_file} is not an IR this genhrlc can read ({first}); compile the spec again") from None
    if not source.is_file():
        raise TrainError(f"{source} does not exist")
    from genhrl_dsl.check import check_path

    result = check_path(source)
    errors = [d for d in result.diagnostics if d.severity == "error"]
    if result.program is None or errors:
        shown = "; ".join(f"{d.code}: {d.message}" for d in errors[:3])
        raise TrainError(f"{source} does not check clean ({shown}); run `genhrlc check {source}`")
    return result.program, source.parent


def program_digest(program: ir.Program) -> str:
    return hashlib.sha256(program.model_dump_json().encode("utf-8")).hexdigest()


def open_workspace(
    source: Path, options: TrainOptions, *, stop: Event | None = None, console: Console | None = None, label: str = "",
) -> Workspace:
    """Load the program, compile its scene and claim (or reopen) the run folder."""
    program, spec_dir = load_program(source)
    run_dir = Path(options.run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise TrainError(f"{run_dir} exists and is not a folder")
    if (run_dir / SEED_FOLDER.format(0) / RUN_FILE).is_file():
        raise TrainError(f"{run_dir} holds a run of several seeds; pass the same --seeds to continue it, or train into a new folder")
    record = {"source": str(Path(source).resolve()), "program_sha256": program_digest(program)}
    run_file = run_dir / RUN_FILE
    if run_file.is_file():
        previous = json.loads(run_file.read_text(encoding="utf-8"))
        if previous.get("program_sha256") != record["program_sha256"]:
            raise TrainError(
                f"{run_dir} holds a run of a different program (its spec or build changed); "
                "train into a new folder, the old run is kept as it is"
            )
    elif run_dir.is_dir() and any(run_dir.iterdir()):
        raise TrainError(f"{run_dir} is not empty and holds no genhrlc run; choose a new or empty folder")
    run_dir.mkdir(parents=True, exist_ok=True)
    write_atomic(run_file, json.dumps(record | {"ir": json.loads(program.model_dump_json())}, indent=2) + "\n")
    task = build_task(program, spec_dir=spec_dir)
    return Workspace(
        program=program, task=task, spec_dir=spec_dir, run_dir=run_dir, options=options,
        report=Report(run_dir / "report.json"), stop=stop, console=console, label=label,
    )


def plan(workspace: Workspace) -> list[str]:
    """The skills to train now, in order. `--skill` names one; its prerequisites must exist."""
    program, options = workspace.program, workspace.options
    if options.skill is not None:
        try:
            skill = program.skill(options.skill)
        except KeyError:
            known = ", ".join(program.training_order)
            raise TrainError(f"the program has no skill `{options.skill}` (skills: {known})") from None
        if not options.flat:
            for child in skill.children:
                if not workspace.is_trained(child):
                    raise TrainError(f"skill `{skill.name}` composes `{child}`, which has no trained policy yet; train it first (`--skill {child}`)")
            if skill.init.kind == "after":
                workspace.bank_of(skill.init.after)
        return [skill.name]
    if options.flat:
        return list(program.roots)
    return [name for name in program.training_order if not workspace.is_trained(name)]


def train_run(
    source: Path,
    options: TrainOptions,
    *,
    on_skill: Callable[[SkillOutcome], None] | None = None,
    stop: Event | None = None,
    console: Console | None = None,
    label: str = "",
) -> list[SkillOutcome]:
    """Train what `options` asks for; see the module docstring. Raises `TrainError`, and
    KeyboardInterrupt after checkpointing when interrupted (Ctrl-C, or `stop` set)."""
    workspace = open_workspace(source, options, stop=stop, console=console, label=label)
    outcomes = []
    for name in plan(workspace):
        if workspace.is_trained(name, flat=options.flat):
            continue
        outcome = train_skill(workspace, name, flat=options.flat)
        outcomes.append(outcome)
        if on_skill is not None:
            on_skill(outcome)
    return outcomes


def train_skill(workspace: Workspace, name: str, *, flat: bool) -> SkillOutcome:
    """PPO on one skill until its successes or budget; checkpoints, history, final policy, bank."""
    skill = workspace.program.skill(name)
    directory = workspace.skill_dir(name, flat=flat)
    env, action_kind = workspace.training_env(name, flat=flat)
    config = workspace.ppo_config(skill, flat=flat)
    spec = PolicySpec.of(env, config, action_kind)
    try:
        trainer = Trainer(env, spec, config, devices=workspace.options.devices, first_device=workspace.options.first_device)
    except ValueError as error:
        raise TrainError(f"skill `{name}`: {error}") from None
    if config.terminal_values and getattr(env, "reward_range", None) is None:
        write_line(
            workspace.console,
            f"genhrlc: note: skill `{name}` trains without terminal values: the checker found no finite bounds for "
            "its rewards (a term without `clip` over an unbounded input, or an ir.json from before bounds); "
            "clip its terms and compile again to value its successes and failures",
        )
    seed = (workspace.options.seed if workspace.options.seed is not None else skill.train.seed) + workspace.options.seed_offset
    target = None if flat else skill.train.target_successes  # the baseline spends the same env steps
    budget = workspace.step_budget(name, flat=flat)
    tables = workspace.task.scene.tables
    bank = StateBank.empty(_bank_capacity(target, config.num_envs), tables.nq, tables.nv)
    counters = {"env_steps": 0, "successes": 0, "wall_s": 0.0, "success_rate": 0.0}
    checkpoints = directory / "checkpoints"
    step = latest_checkpoint(checkpoints)
    resume = None
    if step is not None:
        like = {"train": trainer.abstract_train_state(), "counters": _counter_arrays(counters)}
        restored, bank = restore_checkpoint(checkpoints, step, like)
        counters, resume = _counters_of(restored["counters"]), restored["train"]
    carry = trainer.init(seed, resume=resume)
    history = History(directory / "history.jsonl", resume_from=counters["env_steps"] if step is not None else None)
    board = TensorBoard(workspace.run_dir / "tb" / (f"flat-{name}" if flat else name))
    label = workspace.label + (f"flat {name}" if flat else name)

    def checkpoint() -> None:
        save_checkpoint(checkpoints, counters["env_steps"], {"train": carry.train, "counters": _counter_arrays(counters)}, bank)

    status = "budget"
    recent: deque[tuple[float, float]] = deque(maxlen=RATE_WINDOW)
    started, last_checkpoint = time.monotonic(), time.monotonic()
    wall_before = counters["wall_s"]
    try:
        with Progress(
            label, budget=budget, target_successes=target, env_steps=counters["env_steps"], successes=counters["successes"],
            console=workspace.console,
        ) as progress:
            while counters["env_steps"] < budget and (target is None or counters["successes"] < target):
                if workspace.stop is not None and workspace.stop.is_set():
                    raise KeyboardInterrupt
                carry, bank, metrics = trainer.update(carry, bank)
                metrics = {key: float(value) for key, value in jax.device_get(metrics).items()}
                counters["env_steps"] += int(metrics["env_steps"])
                counters["successes"] += int(metrics["successes"])
                recent.append((metrics["successes"], metrics["episodes"]))
                ended = sum(episodes for _, episodes in recent)
                if ended:
                    counters["success_rate"] = sum(successes for successes, _ in recent) / ended
                counters["wall_s"] = wall_before + time.monotonic() - started
                per_update = {f"update/{key}" if key in COUNTERS else key: value for key, value in metrics.items()}
                history.append({**per_update, "env_steps": counters["env_steps"], "successes": counters["successes"], "success_rate": counters["success_rate"], "wall_s": counters["wall_s"]})
                board.scalars(counters["env_steps"], metrics)
                progress.update(env_steps=counters["env_steps"], successes=counters["successes"], success_rate=counters["success_rate"])
                if time.monotonic() - last_checkpoint >= workspace.options.checkpoint_every_s:
                    checkpoint()
                    last_checkpoint = time.monotonic()
            if target is not None and counters["successes"] >= target:
                status = "done"
    except KeyboardInterrupt:
        checkpoint()
        _record(workspace, name, flat, counters, "interrupted", trainer.devices)
        board.close()
        raise
    board.close()
    save_policy(directory, spec.model_dump_json(indent=2), trainer.policy_params(carry))
    bank.save(directory / "bank.npz")
    _record(workspace, name, flat, counters, status, trainer.devices)
    return SkillOutcome(name, status, counters["env_steps"], counters["successes"], counters["wall_s"], counters["success_rate"])


def _record(workspace: Workspace, name: str, flat: bool, counters: dict, status: str, devices: int) -> None:
    wall = max(counters["wall_s"], 1e-9)
    entry = {
        "env_steps": counters["env_steps"],
        "wall_s": round(counters["wall_s"], 3),
        "successes": counters["successes"],
        "final_success_rate": counters["success_rate"],
        "steps_per_s": round(counters["env_steps"] / wall, 1),
        "status": status,
        "card": device_name(devices),
    }
    workspace.report.update("flat" if flat else "skills", name, entry)


def _bank_capacity(target: int | None, num_envs: int) -> int:
    return int(min(max(target or 0, num_envs, MIN_BANK_CAPACITY), MAX_BANK_CAPACITY))


def _counter_arrays(counters: dict) -> dict[str, np.ndarray]:
    return {
        "env_steps": np.asarray(counters["env_steps"], np.int64),
        "successes": np.asarray(counters["successes"], np.int64),
        "wall_s": np.asarray(counters["wall_s"], np.float64),
        "success_rate": np.asarray(counters["success_rate"], np.float64),
    }


def _counters_of(arrays: dict) -> dict:
    return {
        "env_steps": int(arrays["env_steps"]),
        "successes": int(arrays["successes"]),
        "wall_s": float(arrays["wall_s"]),
        "success_rate": float(arrays["success_rate"]),
    }
