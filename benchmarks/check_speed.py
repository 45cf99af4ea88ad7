"""How long `genhrlc check` takes in a fresh process, as a user (or an LLM repair loop) sees it.

Two specs: the standard obstacle course (`specs/obstacle_course.genhrl`, goal <= 0.3 s) and a
generated spec of about 5,000 lines made of renamed copies of the course's skills (goal <= 2 s).
Each is checked once to warm the caches (lark's parse tables, the robot's MJCF tables, Python's
bytecode), then timed N times; the cold time (all of them empty) is measured once per spec.

    .venv/bin/python benchmarks/check_speed.py            # 9 runs each
    .venv/bin/python benchmarks/check_speed.py --runs 21 --lines 5000 --keep out/
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from genhrl_dsl.syntax import ast
from genhrl_dsl.syntax.parser import parse_text

REPO = Path(__file__).resolve().parents[1]
STANDARD = REPO / "specs" / "obstacle_course.genhrl"
SHARED_MENAGERIE = REPO.parent / "shared" / "menagerie"
GOAL_STANDARD_S = 0.3
GOAL_GENERATED_S = 2.0


@dataclass(frozen=True)
class Timing:
    name: str
    lines: int
    warm: list[float]
    cold: float
    exit_code: int
    goal: float

    def row(self) -> str:
        median = statistics.median(self.warm)
        verdict = "ok" if median <= self.goal else "SLOWER THAN GOAL"
        return (
            f"{self.name:<24} {self.lines:>6} {median:>8.3f} {min(self.warm):>8.3f} {max(self.warm):>8.3f} "
            f"{self.cold:>8.3f} {self.goal:>6.1f}  {verdict}"
        )


def skill_name_edits(text: str) -> list[list[tuple[int, int]]]:
    """Per skill declaration, the spans (relative to the declaration) that name a skill."""
    parsed = parse_text(text, "course.genhrl")
    if not parsed.ok:
        raise SystemExit(f"{STANDARD} does not parse: {[d.message for d in parsed.diagnostics]}")
    per_skill = []
    for item in parsed.module.items:
        if not isinstance(item, ast.SkillDecl):
            continue
        names = [item.name]
        for statement in item.body:
            if isinstance(statement, ast.Children):
                names.extend(statement.names)
            elif isinstance(statement, ast.Init) and statement.after is not None:
                names.append(statement.after)
        base = item.span.start
        per_skill.append([(base, item.span.end)] + [(n.span.start - base, n.span.end - base) for n in names])
    return per_skill


def renamed_copy(text: str, skills: list[list[tuple[int, int]]], suffix: str) -> str:
    """The course's skills again, every skill name (declared, listed as a child, `init after`)
    given `suffix`, so the copy is a second, valid hierarchy beside the first."""
    blocks = []
    for (start, end), *names in skills:
        block = text[start:end]
        for name_start, name_end in sorted(names, reverse=True):
            block = block[:name_end] + suffix + block[name_end:]
        blocks.append(block)
    return "\n\n".join(blocks) + "\n"


def generate_large_spec(text: str, target_lines: int) -> str:
    skills = skill_name_edits(text)
    copy_lines = renamed_copy(text, skills, "_x").count("\n") + 1
    copies = max(1, math.ceil((target_lines - text.count("\n")) / copy_lines))
    return text.rstrip("\n") + "\n\n" + "\n".join(renamed_copy(text, skills, f"_copy{k}") for k in range(1, copies + 1))


def environment(cache: Path) -> dict[str, str]:
    """The checker's environment, its caches under `cache`. Bytecode is cached there too (an
    installed package has its .pyc files), even where PYTHONDONTWRITEBYTECODE is set, as it is
    in some sandboxes: else every run would compile the checker's sources again (~60 ms)."""
    env = {**os.environ, "GENHRL_CACHE_DIR": str(cache), "NO_COLOR": "1", "PYTHONPATH": str(REPO)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = str(cache / "bytecode")
    if "MENAGERIE_ROOT" not in env and SHARED_MENAGERIE.is_dir():
        env["MENAGERIE_ROOT"] = str(SHARED_MENAGERIE)
    return env


_INSTALL_PROBE = """
import sys, genhrl_dsl
print(genhrl_dsl.__file__)
print(",".join(sorted({m for f in sys.meta_path if (m := getattr(f, "__module__", "")).startswith("__editable__")})))
"""


def install_mode(env: dict[str, str]) -> str:
    """Where the timed process imports genhrl_dsl from, and whether an editable install's import
    hook (loaded by `site` at every start-up, whatever PYTHONPATH says) is part of the time."""
    probe = subprocess.run([sys.executable, "-c", _INSTALL_PROBE], env=env, capture_output=True, text=True, timeout=60)
    if probe.returncode != 0:
        return "genhrl_dsl does not import: " + (probe.stderr.strip().splitlines() or ["?"])[-1]
    location, hooks = (probe.stdout.splitlines() + ["", ""])[:2]
    source = Path(location).parent.parent
    where = "this checkout" if source == REPO else str(source)
    hook = f"editable install: its import hook {hooks} runs at start-up" if hooks else "no editable-install hook"
    return f"genhrl_dsl from {where} (PYTHONPATH); {hook}"


def check_once(path: Path, env: dict[str, str]) -> tuple[float, subprocess.CompletedProcess[str]]:
    start = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-m", "genhrl_dsl", "check", str(path)],
        env=env, capture_output=True, text=True, timeout=120,
    )
    return time.perf_counter() - start, run


def measure(name: str, path: Path, runs: int, goal: float, scratch: Path) -> Timing:
    cold, _ = check_once(path, environment(Path(tempfile.mkdtemp(prefix="cold-cache-", dir=scratch))))
    warm_env = environment(scratch / "warm-cache")
    _, first = check_once(path, warm_env)
    if first.returncode != 0:
        print(f"note: `genhrlc check {path.name}` exits {first.returncode}; its last lines:", file=sys.stderr)
        print("\n".join((first.stdout + first.stderr).splitlines()[-8:]), file=sys.stderr)
    warm = [check_once(path, warm_env)[0] for _ in range(runs)]
    return Timing(name, path.read_text().count("\n"), warm, cold, first.returncode, goal)


def main(argv: list[str] | None = None) -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--runs", type=int, default=9, help="timed runs per spec (default 9)")
    options.add_argument("--lines", type=int, default=5000, help="size of the generated spec (default 5000)")
    options.add_argument("--keep", type=Path, help="also write the generated spec into this folder")
    arguments = options.parse_args(argv)
    if not STANDARD.is_file():
        print(f"{STANDARD.relative_to(REPO)} is missing: write the standard course first "
              "(the generated spec is made from it)", file=sys.stderr)
        return 2
    text = STANDARD.read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory(prefix="genhrl-bench-") as folder:
        scratch = Path(folder)
        large = scratch / "generated_course.genhrl"
        large.write_text(generate_large_spec(text, arguments.lines), encoding="utf-8")
        if arguments.keep:
            arguments.keep.mkdir(parents=True, exist_ok=True)
            (arguments.keep / large.name).write_text(large.read_text())
        timings = [
            measure("standard course", STANDARD, arguments.runs, GOAL_STANDARD_S, scratch),
            measure("generated course", large, arguments.runs, GOAL_GENERATED_S, scratch),
        ]
        mode = install_mode(environment(scratch / "warm-cache"))
    print(f"genhrlc check, fresh process each run, {arguments.runs} warm runs (seconds); python {sys.version.split()[0]}, {os.cpu_count()} CPUs")
    print(f"{mode}; bytecode cached (PYTHONPYCACHEPREFIX)")
    print(f"{'spec':<24} {'lines':>6} {'median':>8} {'min':>8} {'max':>8} {'cold':>8} {'goal':>6}")
    for timing in timings:
        print(timing.row())
    return 0 if all(t.exit_code in (0, 1) for t in timings) else 1


if __name__ == "__main__":
    sys.exit(main())
