"""What `genhrlc eval` writes: the paper's Table 1, `eval.json` and the learning curves.

Completion values are cumulative completion fractions in [0, 1]: for each seed and obstacle k,
the fraction of that seed's episodes that cleared obstacles 1..k. Table 1 shows, per method and
obstacle, `mean ± std %` over seeds, std being the population standard deviation (numpy's
default, ddof 0) and 0 for a single seed.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from genhrl_dsl.atomic import write_atomic


HIERARCHY = "hierarchy (zero-shot composition)"
TASK_POLICY = "task policy"
FLAT = "flat PPO"
METHOD_ORDER = (HIERARCHY, TASK_POLICY, FLAT)
"""Table 1's rows, in the paper's order; other methods follow in the order given."""

Completion = np.ndarray | Mapping[str, np.ndarray]


def _methods(obstacles: Sequence[str], completion: Completion) -> dict[str, np.ndarray]:
    """Method -> float (seeds, obstacles) array, in Table 1's row order, checked."""
    given = {HIERARCHY: completion} if isinstance(completion, np.ndarray) else dict(completion)
    if not given:
        raise ValueError("no method to report")
    ordered = [name for name in METHOD_ORDER if name in given] + [name for name in given if name not in METHOD_ORDER]
    methods = {}
    for name in ordered:
        values = np.asarray(given[name], np.float64)
        if values.ndim != 2 or values.shape[0] == 0 or values.shape[1] != len(obstacles):
            raise ValueError(
                f"{name}: completion must be (seeds >= 1, {len(obstacles)} obstacles), not {list(values.shape)}"
            )
        if not (np.isfinite(values).all() and (values >= 0).all() and (values <= 1).all()):
            raise ValueError(f"{name}: completion values are fractions in [0, 1]")
        methods[name] = values
    return methods


def format_table1(obstacles: Sequence[str], completion: Completion) -> str:
    """Table 1 as a Markdown table: a row per method, a column per obstacle, each cell the
    cumulative completion `mean ± std %` over seeds. A bare array is the hierarchy's row."""
    methods = _methods(obstacles, completion)
    header = ["method", *obstacles]
    rows = [
        [name, *(f"{100 * mean:.1f} ± {100 * std:.1f} %" for mean, std in zip(values.mean(0), values.std(0)))]
        for name, values in methods.items()
    ]
    widths = [max(len(row[column]) for row in [header, *rows]) for column in range(len(header))]

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(cell.ljust(width) for cell, width in zip(cells, widths)) + " |"

    rule = "|" + "|".join("-" * (width + 2) for width in widths) + "|"
    return "\n".join([line(header), rule, *(line(row) for row in rows)])


def write_eval_json(
    path: Path,
    obstacles: Sequence[str],
    completion: Completion,
    *,
    episodes_per_seed: int,
    seeds: Sequence[int],
    env_steps: Mapping[str, int] | None = None,
) -> dict:
    """Write `eval.json` atomically and return what it holds:

        {"obstacles": [...], "episodes_per_seed": n, "seeds": [...],
         "methods": {method: {"per_seed": [[...] per seed], "mean": [...], "std": [...],
                              "env_steps": training env steps or null}}}
    """
    methods = _methods(obstacles, completion)
    for name, values in methods.items():
        if values.shape[0] != len(seeds):
            raise ValueError(f"{name}: {values.shape[0]} rows of completion for {len(seeds)} seeds")
    env_steps = env_steps or {}
    unknown = sorted(set(env_steps) - set(methods))
    if unknown:
        raise ValueError(f"env steps given for {unknown[0]!r}, which has no completion values")
    document = {
        "obstacles": list(obstacles),
        "episodes_per_seed": int(episodes_per_seed),
        "seeds": [int(seed) for seed in seeds],
        "methods": {
            name: {
                "per_seed": values.tolist(),
                "mean": values.mean(0).tolist(),
                "std": values.std(0).tolist(),
                "env_steps": int(env_steps[name]) if name in env_steps else None,
            }
            for name, values in methods.items()
        },
    }
    write_atomic(Path(path), json.dumps(document, indent=2) + "\n")
    return document


def plot_curves(histories: Mapping[str, Sequence[Mapping]], path: Path) -> None:
    """Success rate against env steps, a line per history (its `env_steps` and `success_rate`
    fields); histories whose name starts with `flat` (the baseline) are dashed. Written as a
    PNG, atomically, without a display."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8, 5), dpi=100)
    FigureCanvasAgg(figure)  # Agg without pyplot: no display, no global backend switched
    axes = figure.add_subplot()
    for name, records in histories.items():
        steps = [record["env_steps"] for record in records]
        rates = [100 * record["success_rate"] for record in records]
        axes.plot(steps, rates, linestyle="--" if name.startswith("flat") else "-", marker=".", label=name)
    axes.set_xlabel("env steps")
    axes.set_ylabel("success rate (%)")
    axes.set_ylim(0, 100)
    axes.grid(True, alpha=0.3)
    if histories:
        axes.legend(loc="best")
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", bbox_inches="tight")
    write_atomic(Path(path), buffer.getvalue())
