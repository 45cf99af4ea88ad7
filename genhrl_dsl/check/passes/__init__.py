"""The analysis passes that run on a resolved program, one concern a module.

Each pass is a function `(program, context) -> list[Diagnostic]`; `ALL_PASSES` runs for
`genhrlc check`, `LINT_PASSES` in addition for `genhrlc lint`.
"""

from __future__ import annotations

from typing import Callable

from genhrl_dsl.check import ir
from genhrl_dsl.check.program import ProgramContext
from genhrl_dsl.diagnostics import Diagnostic

Pass = Callable[[ir.Program, ProgramContext], list[Diagnostic]]


def all_passes() -> list[Pass]:
    from genhrl_dsl.check.passes import hierarchy, predicates, rewards, scene

    return [hierarchy.run, rewards.run, predicates.run, scene.run]


def lint_passes() -> list[Pass]:
    from genhrl_dsl.check.passes import formatting, lints

    return [lints.run, formatting.run]
