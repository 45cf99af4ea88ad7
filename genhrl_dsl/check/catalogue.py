"""The complete table of diagnostic codes, for `genhrlc explain` and the SARIF rules list."""

from __future__ import annotations

from genhrl_dsl.diagnostics import CodeInfo, all_codes


def load_all() -> list[CodeInfo]:
    """Import every module that defines codes, then return the whole registry, sorted."""
    import genhrl_dsl.check.codes  # noqa: F401
    import genhrl_dsl.syntax.codes  # noqa: F401
    from genhrl_dsl.check.passes import all_passes, lint_passes

    all_passes()
    lint_passes()
    return all_codes()
