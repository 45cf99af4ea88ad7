"""What `genhrlc eval` writes: Table 1's numbers from known completion arrays, eval.json, the
learning-curve PNG read back."""

from __future__ import annotations

import json
import re

import matplotlib.image
import numpy as np
import pytest

from genhrl_dsl.eval.report import FLAT, HIERARCHY, TASK_POLICY, format_table1, plot_curves, write_eval_json

OBSTACLES = ["wall", "gap", "stairs"]
HIERARCHY_RUNS = np.array([[1.0, 0.5, 0.25], [0.8, 0.3, 0.05]])
"""Two seeds: means 90, 40, 15 %, population std 10, 10, 10 %."""


def table_rows(table: str) -> list[list[str]]:
    return [[cell.strip() for cell in line.strip("|").split("|")] for line in table.splitlines()]


def test_table1_cells_are_mean_and_std_over_seeds_in_percent() -> None:
    rows = table_rows(format_table1(OBSTACLES, HIERARCHY_RUNS))
    assert rows[0] == ["method", *OBSTACLES]
    assert set(rows[1][0]) == {"-"}
    assert rows[2] == [HIERARCHY, "90.0 ± 10.0 %", "40.0 ± 10.0 %", "15.0 ± 10.0 %"]
    assert len(rows) == 3


def test_table1_rows_follow_the_papers_order_whatever_the_order_given() -> None:
    flat = np.array([[0.5, 0.0, 0.0], [0.3, 0.1, 0.0], [0.4, 0.05, 0.0]])
    table = format_table1(OBSTACLES, {"scripted": np.ones((1, 3)), FLAT: flat, HIERARCHY: HIERARCHY_RUNS, TASK_POLICY: np.full((2, 3), 0.6)})
    rows = table_rows(table)
    assert [row[0] for row in rows[2:]] == [HIERARCHY, TASK_POLICY, FLAT, "scripted"]
    std = np.std(flat, axis=0) * 100
    assert rows[4][1:] == [f"40.0 ± {std[0]:.1f} %", f"5.0 ± {std[1]:.1f} %", "0.0 ± 0.0 %"]
    assert rows[5][1:] == ["100.0 ± 0.0 %"] * 3
    assert len({len(line) for line in table.splitlines()}) == 1  # aligned columns


@pytest.mark.parametrize(
    "completion, message",
    [(np.ones((2, 2)), "3 obstacles"), (np.ones(3), "3 obstacles"), (np.full((1, 3), 1.5), r"\[0, 1\]"), ({}, "no method")],
)
def test_table1_refuses_arrays_that_are_not_completion_fractions(completion, message) -> None:
    with pytest.raises(ValueError, match=message):
        format_table1(OBSTACLES, completion)


def test_eval_json_holds_per_seed_values_mean_std_and_env_steps(tmp_path) -> None:
    path = tmp_path / "eval.json"
    flat = np.array([[0.5, 0.25, 0.0], [0.25, 0.0, 0.0]])
    returned = write_eval_json(
        path, OBSTACLES, {FLAT: flat, HIERARCHY: HIERARCHY_RUNS}, episodes_per_seed=64, seeds=[0, 1],
        env_steps={FLAT: 3_000_000, HIERARCHY: 2_500_000},
    )
    stored = json.loads(path.read_text(encoding="utf-8"))
    assert stored == returned
    assert stored["obstacles"] == OBSTACLES and stored["episodes_per_seed"] == 64 and stored["seeds"] == [0, 1]
    assert list(stored["methods"]) == [HIERARCHY, FLAT]
    hierarchy = stored["methods"][HIERARCHY]
    assert hierarchy["per_seed"] == HIERARCHY_RUNS.tolist()
    np.testing.assert_allclose(hierarchy["mean"], [0.9, 0.4, 0.15])
    np.testing.assert_allclose(hierarchy["std"], [0.1, 0.1, 0.1])
    assert hierarchy["env_steps"] == 2_500_000
    np.testing.assert_allclose(stored["methods"][FLAT]["mean"], [0.375, 0.125, 0.0])
    with pytest.raises(ValueError, match="3 seeds"):
        write_eval_json(path, OBSTACLES, HIERARCHY_RUNS, episodes_per_seed=64, seeds=[0, 1, 2])
    assert json.loads(path.read_text(encoding="utf-8")) == stored


def test_curves_are_a_png_with_a_line_per_skill(tmp_path) -> None:
    steps = np.arange(1, 21) * 1000
    histories = {
        "reach_a": [{"env_steps": int(s), "success_rate": float(r)} for s, r in zip(steps, np.linspace(0, 0.9, 20))],
        "reach_b": [{"env_steps": int(s), "success_rate": float(r)} for s, r in zip(steps, np.linspace(0, 0.6, 20) ** 2)],
        "flat reach_a_then_b": [{"env_steps": int(s), "success_rate": 0.05} for s in steps],
    }
    path = tmp_path / "curves.png"
    plot_curves(histories, path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(path)
    assert image.shape[0] > 200 and image.shape[1] > 300
    colours = {tuple(pixel) for pixel in np.round(image[..., :3].reshape(-1, 3), 2)}
    assert len(colours) > 10
    # matplotlib's first two cycle colours, the skills' lines, are drawn.
    for blue_or_orange in ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05)):
        distance = np.abs(image[..., :3] - np.array(blue_or_orange)).max(axis=-1)
        assert (distance < 0.03).sum() > 50
