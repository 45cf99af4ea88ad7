"""The checker: resolve names, types and units, lower to the IR, then run the analysis passes.

    result = check_path(Path("specs/obstacle_course.genhrl"))
    result.diagnostics   # sorted, never raises for a user's mistake
    result.program       # the IR, when there is no error

This stage never imports JAX (the checker starts in a fraction of a second).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from genhrl_dsl.check import ir
from genhrl_dsl.check.program import ProgramBuilder, ProgramContext
from genhrl_dsl.check.sources import LoadedSources, load, load_text
from genhrl_dsl.diagnostics import Diagnostic, Severity, SourceFile


@dataclass
class CheckResult:
    program: ir.Program | None
    diagnostics: list[Diagnostic]
    sources: dict[str, SourceFile]
    context: ProgramContext | None = None
    loaded: LoadedSources | None = field(default=None, repr=False)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity is Severity.ERROR]

    @property
    def ok(self) -> bool:
        return self.program is not None and not self.errors


def check_path(path: Path, *, root: Path | None = None, lint: bool = False, passes: bool = True) -> CheckResult:
    loaded = load(path, root)
    return _check(loaded, path.parent, (root or path.parent).resolve(), lint=lint, passes=passes)


def check_text(text: str, name: str = "<input>", *, spec_dir: Path | None = None, lint: bool = False, passes: bool = True) -> CheckResult:
    loaded = load_text(text, name)
    directory = spec_dir or Path.cwd()
    return _check(loaded, directory, directory.resolve(), lint=lint, passes=passes)


def _check(loaded: LoadedSources, spec_dir: Path, root: Path, *, lint: bool, passes: bool) -> CheckResult:
    diagnostics = list(loaded.diagnostics)
    if loaded.has_syntax_errors or not loaded.modules:
        return CheckResult(None, _sorted(diagnostics), loaded.sources, None, loaded)
    builder = ProgramBuilder(loaded.modules, spec_dir, root)
    program = builder.build()
    diagnostics.extend(builder.diagnostics)
    if program is not None and passes and not any(d.severity is Severity.ERROR for d in diagnostics):
        from genhrl_dsl.check.passes import all_passes, lint_passes

        for run in all_passes() + (lint_passes() if lint else []):
            diagnostics.extend(run(program, builder.context, loaded) if _wants_sources(run) else run(program, builder.context))
        from genhrl_dsl.check.passes.rewards import with_reward_ranges

        program = with_reward_ranges(program, builder.context)
    errors = any(d.severity is Severity.ERROR for d in diagnostics)
    return CheckResult(None if errors else program, _sorted(diagnostics), loaded.sources, builder.context, loaded)


def _wants_sources(run) -> bool:
    return getattr(run, "wants_sources", False)


def _sorted(diagnostics: list[Diagnostic]) -> list[Diagnostic]:
    unique = list(dict.fromkeys(diagnostics))
    return sorted(unique, key=Diagnostic.sort_key)
