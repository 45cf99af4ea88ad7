"""What a training run tells people while and after it trains: history lines, TensorBoard
scalars, a live progress display and the run's report.

- `History`: `skills/<name>/history.jsonl`, one JSON object per update, flushed line by line;
  a kill can tear at most the last line, which reading skips and reopening cuts off.
- `TensorBoard`: scalars in `RUN/tb/<name>/` through tensorboardX.
- `Progress`: env steps against the budget, env steps/s, success rate, successes against the
  target and the ETA; a rich bar on a terminal, a plain line every `interval_s` seconds
  otherwise, so that CI logs stay readable.
- `Report`: `RUN/report.json`, rewritten atomically on every update, one entry per skill under
  "skills" (the hierarchy) or "flat" (the baseline).
"""

from __future__ import annotations

import datetime
import json
import math
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Literal

import jax
from pydantic import BaseModel, ConfigDict
from rich.console import Console
from rich.progress import BarColumn, TextColumn
from rich.progress import Progress as RichProgress

from genhrl_dsl.atomic import write_atomic

Branch = Literal["skills", "flat"]


class History:
    """Append-only JSON lines, one per update. `resume_from` (the env steps of the checkpoint a
    run resumes from) drops the lines of updates that the resumed run will redo."""

    def __init__(self, path: Path, *, resume_from: int | None = None) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists():
            kept = self.read(self.path)
            if resume_from is not None:
                kept = [record for record in kept if record.get("env_steps", 0) <= resume_from]
            text = "".join(_line(record) for record in kept)
            if text != self.path.read_text(encoding="utf-8"):
                write_atomic(self.path, text)

    def append(self, record: Mapping) -> None:
        with self.path.open("a", encoding="utf-8") as handle:
            handle.write(_line(record))
            handle.flush()

    @staticmethod
    def read(path: Path) -> list[dict]:
        """Every complete line; a torn last line (a kill mid-write) is skipped."""
        path = Path(path)
        if not path.exists():
            return []
        text = path.read_text(encoding="utf-8")
        complete, _, _torn = text.rpartition("\n")
        return [json.loads(line) for line in complete.splitlines() if line]


def _line(record: Mapping) -> str:
    return json.dumps(dict(record), separators=(",", ":")) + "\n"


class TensorBoard:
    """Scalars of one skill's training in `logdir` (RUN/tb/<name>), flushed on every write."""

    def __init__(self, logdir: Path) -> None:
        from tensorboardX import SummaryWriter

        self.logdir = Path(logdir)
        self._writer = SummaryWriter(logdir=str(self.logdir))

    def scalars(self, step: int, values: Mapping[str, float]) -> None:
        for tag, value in values.items():
            self._writer.add_scalar(tag, float(value), global_step=int(step))
        self._writer.flush()

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> TensorBoard:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


class Progress:
    """One skill's training progress (see the module); a context manager.

    Rates count only what this process did, so a resumed run's ETA is not flattered by the
    steps it inherited."""

    def __init__(
        self,
        label: str,
        *,
        budget: int,
        target_successes: int | None = None,
        env_steps: int = 0,
        successes: int = 0,
        interval_s: float = 10.0,
        console: Console | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.label = label
        self.budget = budget
        self.target_successes = target_successes
        self.env_steps, self.successes, self.success_rate = env_steps, successes, 0.0
        self.interval_s = interval_s
        self.console = console or Console(stderr=True)
        self._clock = clock
        self._start_steps, self._start_successes = env_steps, successes
        self._started = self._last_line = clock()
        self._last_written: str | None = None
        self._bar: RichProgress | None = None

    def __enter__(self) -> Progress:
        if self.console.is_terminal:
            self._bar = RichProgress(
                TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.fields[summary]}"),
                console=self.console,
            )
            self._bar.start()
            self._task = self._bar.add_task(self.label, total=max(self.budget, 1), completed=self.env_steps, summary=self.summary())
        return self

    def __exit__(self, *exc_info) -> None:
        if self._bar is not None:
            self._bar.stop()
            return
        closing = self.line()
        if closing != self._last_written:  # unless the last update just wrote it
            self._write(closing)

    def update(self, *, env_steps: int, successes: int, success_rate: float) -> None:
        self.env_steps, self.successes, self.success_rate = int(env_steps), int(successes), float(success_rate)
        if self._bar is not None:
            self._bar.update(self._task, completed=self.env_steps, summary=self.summary())
            return
        now = self._clock()
        if now - self._last_line >= self.interval_s:
            self._last_line = now
            self._write(self.line())

    def steps_per_s(self) -> float:
        elapsed = self._clock() - self._started
        return (self.env_steps - self._start_steps) / elapsed if elapsed > 0 else 0.0

    def eta_s(self) -> float | None:
        """Seconds until the budget is spent or the target reached at this process's pace,
        whichever comes first; None before there is a pace."""
        elapsed = self._clock() - self._started
        if elapsed <= 0:
            return None
        candidates = []
        step_rate = (self.env_steps - self._start_steps) / elapsed
        if step_rate > 0:
            candidates.append(max(self.budget - self.env_steps, 0) / step_rate)
        success_rate = (self.successes - self._start_successes) / elapsed
        if self.target_successes is not None and success_rate > 0:
            candidates.append(max(self.target_successes - self.successes, 0) / success_rate)
        return min(candidates) if candidates else None

    def summary(self) -> str:
        """Everything but the label and the bar, e.g. `12,800 / 100,000 env steps (12.8%) |
        3,200 steps/s | success rate 45.0% | successes 20 / 100 | ETA 0:00:27`."""
        fraction = self.env_steps / self.budget if self.budget > 0 else 1.0
        target = f" / {self.target_successes:,}" if self.target_successes is not None else ""
        eta = self.eta_s()
        shown_eta = str(datetime.timedelta(seconds=math.ceil(eta))) if eta is not None else "?"
        return (
            f"{self.env_steps:,} / {self.budget:,} env steps ({100 * fraction:.1f}%) | "
            f"{self.steps_per_s():,.0f} steps/s | success rate {100 * self.success_rate:.1f}% | "
            f"successes {self.successes:,}{target} | ETA {shown_eta}"
        )

    def line(self) -> str:
        return f"{self.label}: {self.summary()}"

    def _write(self, line: str) -> None:
        write_line(self.console, line)
        self._last_written = line


def write_line(console: Console | None, line: str) -> None:
    """`line` straight to the console's file (None: stderr): rich would wrap a non-terminal's
    lines at 80 columns."""
    stream = (console.file if console is not None else None) or sys.stderr
    stream.write(line + "\n")
    stream.flush()


class SkillReport(BaseModel):
    """One trained skill (or flat branch) in `report.json`."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    env_steps: int
    wall_s: float
    successes: int
    final_success_rate: float
    steps_per_s: float
    status: Literal["done", "budget", "interrupted"]
    card: str


class Report:
    """`RUN/report.json`: `{"skills": {name: SkillReport}, "flat": {name: SkillReport}}`.

    Every update reads the file, changes one entry and rewrites it atomically, so other
    skills' entries and any other key survive, and a kill leaves the old file or the new one."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)

    def read(self) -> dict:
        if not self.path.exists():
            return {}
        return json.loads(self.path.read_text(encoding="utf-8"))

    def update(self, branch: Branch, name: str, entry: Mapping | SkillReport) -> None:
        if branch not in ("skills", "flat"):
            raise ValueError(f"a report entry goes under 'skills' or 'flat', not {branch!r}")
        checked = entry if isinstance(entry, SkillReport) else SkillReport.model_validate(dict(entry))
        report = self.read()
        report.setdefault(branch, {})[name] = checked.model_dump()
        write_atomic(self.path, json.dumps(report, indent=2) + "\n")

    def skill(self, name: str, branch: Branch = "skills") -> dict:
        """The entry of `name` under `branch`; empty when it has none yet."""
        return dict(self.read().get(branch, {}).get(name, {}))


def device_name(count: int | None = None) -> str:
    """The accelerator the run trains on, as reports name it: `NVIDIA H100 80GB HBM3`, or
    `2 x NVIDIA H100 80GB HBM3` when it uses `count` (default: all) local devices."""
    devices = jax.local_devices()
    count = len(devices) if count is None else count
    kind = devices[0].device_kind
    return kind if count == 1 else f"{count} x {kind}"
