"""Several seeds of one run side by side, each on its own devices: `genhrlc train --seeds K`.

The K runs are ordinary run folders `RUN/seed-0` ... `RUN/seed-<K-1>`: run k trains every skill
with its spec seed (or `--seed`) plus k, so `RUN/seed-k` holds what `genhrlc train --seed S+k`
trains alone, resumes the same way, and `genhrlc eval RUN/seed-k` evaluates it.

Why K programs and not one vmapped over a seed axis: from the second skill on, each seed's env is
its own. It resets to that seed's bank and runs that seed's frozen children, and both are
constants of the jitted step. So each run is placed on its own devices by its trainer's mesh
(`Trainer(first_device=...)`) and driven by its own host thread; JAX dispatches asynchronously and
releases the GIL while a device computes, so the devices work at the same time.

Layout of K seeds over N devices (`seed_layout`): with K >= N, seed k trains on device k mod N
(K / N seeds share a device); with K < N, each seed splits its env batch over N / K devices.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import FIRST_EXCEPTION, Future, ThreadPoolExecutor, wait
from pathlib import Path
from threading import Event

import jax
from rich.console import Console

from genhrl_dsl.train.run import RUN_FILE, SEED_FOLDER, SkillOutcome, TrainError, TrainOptions, train_run

POLL_S = 0.5
"""How often the main thread looks up from waiting, so that Ctrl-C reaches it promptly."""


def seed_layout(seeds: int, devices: int) -> list[tuple[int, int]]:
    """(first device, device count) of each seed's run; see the module docstring."""
    if seeds < 1 or devices < 1:
        raise TrainError(f"--seeds and --devices must be at least 1 (got {seeds} and {devices})")
    if seeds >= devices:
        if seeds % devices:
            raise TrainError(f"{seeds} seeds cannot be spread evenly over {devices} devices; use a multiple of {devices} seeds")
        return [(k % devices, 1) for k in range(seeds)]
    if devices % seeds:
        raise TrainError(f"{devices} devices cannot be split evenly between {seeds} seeds; use a number of seeds that divides {devices}")
    share = devices // seeds
    return [(k * share, share) for k in range(seeds)]


def seed_folders(run_dir: Path, seeds: int) -> list[Path]:
    return [Path(run_dir) / SEED_FOLDER.format(k) for k in range(seeds)]


def trained_seed_folders(run_dir: Path) -> list[Path]:
    """The run folders of a `--seeds` run, seed-0 onwards (empty for any other folder)."""
    folders = []
    while (folder := Path(run_dir) / SEED_FOLDER.format(len(folders))).joinpath(RUN_FILE).is_file():
        folders.append(folder)
    return folders


def train_seeds(
    source: Path,
    options: TrainOptions,
    seeds: int,
    *,
    on_skill: Callable[[int, SkillOutcome], None] | None = None,
) -> dict[int, list[SkillOutcome]]:
    """Train `seeds` runs of `options` at once into `options.run_dir/seed-k` (module docstring).

    Raises the first run's `TrainError` (the other runs are stopped and checkpointed first), and
    KeyboardInterrupt on Ctrl-C once every run has checkpointed."""
    run_dir = Path(options.run_dir)
    folders = seed_folders(run_dir, seeds)
    _claim(run_dir, folders)
    available = len(jax.local_devices())
    devices = options.devices if options.devices is not None else available
    if devices > available:
        raise TrainError(f"cannot train on {devices} devices: {available} local device(s) available")
    layout = seed_layout(seeds, devices)
    stop = Event()
    console = Console(stderr=True, force_terminal=False)  # one plain line per update interval and seed

    def run(k: int) -> list[SkillOutcome]:
        first, count = layout[k]
        seed_options = options.model_copy(update={"run_dir": folders[k], "seed_offset": options.seed_offset + k, "devices": count, "first_device": first})
        report = None if on_skill is None else (lambda outcome: on_skill(k, outcome))
        return train_run(source, seed_options, on_skill=report, stop=stop, console=console, label=f"{folders[k].name} ")

    with ThreadPoolExecutor(max_workers=seeds, thread_name_prefix="seed") as pool:
        futures = {pool.submit(run, k): k for k in range(seeds)}
        interrupted = False
        try:
            _wait_for_first_error(set(futures))
        except KeyboardInterrupt:
            interrupted = True
        stop.set()
        wait(futures)
    errors = [future.exception() for future in futures]
    failures = [error for error in errors if error is not None and not isinstance(error, KeyboardInterrupt)]
    if failures:
        raise failures[0]
    if interrupted or any(error is not None for error in errors):
        raise KeyboardInterrupt
    return {k: future.result() for future, k in futures.items()}


def _wait_for_first_error(pending: set[Future]) -> None:
    while pending:
        done, pending = wait(pending, timeout=POLL_S, return_when=FIRST_EXCEPTION)
        if any(future.exception() is not None for future in done):
            return


def _claim(run_dir: Path, folders: list[Path]) -> None:
    """Refuse a folder that holds anything but these seeds' run folders."""
    if run_dir.exists() and not run_dir.is_dir():
        raise TrainError(f"{run_dir} exists and is not a folder")
    if (run_dir / RUN_FILE).is_file():
        raise TrainError(f"{run_dir} holds a run of one seed; continue it without --seeds, or train into a new folder")
    if run_dir.is_dir():
        allowed = {folder.name for folder in folders}
        others = sorted(entry.name for entry in run_dir.iterdir() if entry.name not in allowed)
        if others:
            raise TrainError(
                f"{run_dir} holds {', '.join(others[:3])}, which is not a run folder of these {len(folders)} seeds; "
                "choose a new or empty folder (a run of more seeds continues with the same --seeds)"
            )
