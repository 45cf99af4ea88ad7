"""`genhrlc train` and `genhrlc eval`: learn a compiled hierarchy and measure its composition."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from genhrl_dsl.cli import EXIT_ERRORS, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE


def _positive(text: str) -> int:
    try:
        value = int(text.replace("_", ""))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number >= 1, got {value}")
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError("expected a positive number of seconds")
    return value


def add_train_parsers(subparsers) -> None:
    train = subparsers.add_parser(
        "train", help="train the skill hierarchy with PPO",
        description="Train a compiled spec's skills depth first (children, then the parent), each from the "
        "successful end states of the skill it starts after. SOURCE is a build folder from `genhrlc compile` "
        "or a spec file. Running the same command again continues an interrupted run.",
    )
    train.add_argument("source", metavar="SOURCE", help="build folder (with ir.json) or .genhrl spec")
    train.add_argument("-o", "--output", required=True, metavar="RUN", help="run folder (created; reopened to resume)")
    train.add_argument("--skill", metavar="NAME", help="train this skill only (its children and start bank must exist)")
    train.add_argument("--flat", action="store_true", help="train the flat PPO baseline on the root skill (or --skill) for the env steps the hierarchy used")
    train.add_argument("--devices", type=_positive, metavar="N", help="local devices to split the env batch (or the seeds) over (default: all)")
    train.add_argument(
        "--seeds", type=_positive, default=1, metavar="K",
        help="train K runs side by side in RUN/seed-0 ... RUN/seed-<K-1>, run k with seed + k, spread over the devices (default: 1)",
    )
    train.add_argument("--envs", type=_positive, metavar="N", help="parallel envs (default: the spec's `train { envs }`)")
    train.add_argument("--steps", type=_positive, metavar="N", help="env-step budget per skill (default: the spec's budget)")
    train.add_argument("--seed", type=int, metavar="N", help="seed (default: the spec's)")
    train.add_argument(
        "--contact-scope", choices=("all", "observed"), default="all",
        help="`observed`: pair the robot only with the objects each skill observes or reads, for speed "
             "(default: all; `genhrlc eval` always collides everything)",
    )
    train.add_argument("--checkpoint-every", type=_seconds, default=60.0, metavar="SECONDS", help="seconds between checkpoints (default: 60)")
    train.set_defaults(handler=train_command)

    evaluate = subparsers.add_parser(
        "eval", help="evaluate a run: zero-shot composition and the task policy",
        description="Run the trained skills of RUN: the primitives composed zero-shot in decomposition order, the "
        "task policy, and the flat baseline when trained; print the paper's Table 1 (cumulative completion per "
        "obstacle, mean and std over seeds) and write RUN/eval.json, RUN/curves.png, RUN/replay.npz and RUN/replay.html.",
    )
    evaluate.add_argument("run", metavar="RUN", help="run folder written by `genhrlc train`")
    evaluate.add_argument(
        "--seeds", type=_positive, metavar="N",
        help="evaluation seeds of a run of one seed (default: 5); a run of `train --seeds K` is evaluated over its K training seeds",
    )
    evaluate.add_argument("--episodes", type=_positive, default=64, metavar="N", help="episodes per seed (default: 64)")
    evaluate.set_defaults(handler=eval_command)


def train_command(arguments: argparse.Namespace) -> int:
    from genhrl_dsl.env import SceneNotRealisable
    from genhrl_dsl.train.run import TrainError, TrainOptions, train_run
    from genhrl_dsl.train.seeds import seed_folders, train_seeds

    options = TrainOptions(
        run_dir=Path(arguments.output), skill=arguments.skill, flat=arguments.flat, devices=arguments.devices,
        num_envs=arguments.envs, max_env_steps=arguments.steps, seed=arguments.seed,
        checkpoint_every_s=arguments.checkpoint_every, contact_scope=arguments.contact_scope,
    )

    def finished(outcome, prefix: str = "") -> None:
        print(
            f"{prefix}{outcome.name}: {outcome.status}, {outcome.env_steps:,} env steps in {outcome.wall_s:.1f} s, "
            f"{outcome.successes:,} successes, success rate {outcome.final_success_rate:.1%}",
            file=sys.stderr,
        )

    source, seeds = Path(arguments.source), arguments.seeds
    reports = [options.run_dir] if seeds == 1 else seed_folders(options.run_dir, seeds)
    try:
        if seeds == 1:
            outcomes = train_run(source, options, on_skill=finished)
        else:
            by_seed = train_seeds(source, options, seeds, on_skill=lambda k, outcome: finished(outcome, f"{reports[k].name} "))
            outcomes = [outcome for runs in by_seed.values() for outcome in runs]
    except TrainError as error:
        print(f"genhrlc: {error}", file=sys.stderr)
        return EXIT_USAGE
    except SceneNotRealisable as error:
        from genhrl_dsl.diagnostics.render import render_text

        sys.stderr.write(render_text(list(error.diagnostics), {}, color=False))
        return EXIT_ERRORS
    except KeyboardInterrupt:
        print(f"genhrlc: interrupted; the checkpoint in {options.run_dir} is saved, run the same command to continue", file=sys.stderr)
        return EXIT_INTERRUPTED
    if not outcomes:
        print(f"genhrlc: nothing to train: every skill asked for already has a final policy in {options.run_dir}", file=sys.stderr)
    print("wrote " + ", ".join(str(folder / "report.json") for folder in reports), file=sys.stderr)
    return EXIT_OK


def eval_command(arguments: argparse.Namespace) -> int:
    from genhrl_dsl.eval.evaluate import EvalError, evaluate_run, evaluate_seeds
    from genhrl_dsl.train.seeds import trained_seed_folders

    run_dir = Path(arguments.run)
    several = bool(trained_seed_folders(run_dir))
    if several and arguments.seeds is not None:
        print(f"genhrlc: {run_dir} holds a run of several training seeds, which are the table's seeds; drop --seeds", file=sys.stderr)
        return EXIT_USAGE
    try:
        if several:
            result = evaluate_seeds(run_dir, episodes=arguments.episodes)
        else:
            result = evaluate_run(run_dir, seeds=arguments.seeds or 5, episodes=arguments.episodes)
    except EvalError as error:
        print(f"genhrlc: {error}", file=sys.stderr)
        return EXIT_USAGE
    print(result.table)
    written = [*result.seed_files, result.eval_json, result.curves, result.replay]
    page = _replay_page(run_dir, result)
    if page is not None:
        written.append(page)
    print("wrote " + ", ".join(str(path) for path in dict.fromkeys(written) if path is not None), file=sys.stderr)
    return EXIT_OK


def _replay_page(run_dir: Path, result) -> Path | None:
    """The replay as a self-contained meshcat page (the viewer lives above the eval stage)."""
    if result.replay is None:
        return None
    import numpy as np

    from genhrl_dsl.viz.pages import write_replay_html

    with np.load(result.replay, allow_pickle=False) as replay:
        qpos, ctrl_dt = replay["qpos"], float(replay["ctrl_dt"])
    page = run_dir / "replay.html"
    write_replay_html(page, result.task, qpos, ctrl_dt, spec_dir=result.spec_dir, title=f"genhrlc eval {run_dir.name}")
    return page
