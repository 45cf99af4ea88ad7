"""Generation records: what was asked, what came back, what the checker said, round by round.

A record sits beside the spec (`NAME.genhrl` -> `NAME.generation.json`) for audit and for reuse
as few-shot data. It holds prompts, raw responses, diagnostics, token counts and timings, and
never a key: every value of the key variables is redacted from the serialised text before it is
written, whatever field it might have slipped into.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

from genhrl_dsl import __version__
from genhrl_dsl.atomic import write_atomic
from genhrl_dsl.llm.pipeline import Generation
from genhrl_dsl.llm.providers import KEY_VARIABLES, ProviderConfig

RECORD_VERSION = 1
REDACTED = "[redacted]"
MIN_SECRET_LENGTH = 4
"""Shorter values are not redacted: replacing every `ab` in a record would destroy it."""


def record_path(spec: Path) -> Path:
    return spec.with_suffix(".generation.json")


def best_attempt_paths(spec: Path) -> tuple[Path, Path]:
    """Where a failed run leaves its best spec and that spec's diagnostics."""
    return spec.with_suffix(".best.genhrl"), spec.with_suffix(".best.diagnostics.json")


def build_record(generation: Generation, config: ProviderConfig, task: str, outcome: str, seconds: float) -> dict:
    rounds = [r for stage in generation.stages for r in stage.rounds]
    return {
        "version": RECORD_VERSION,
        "genhrlc": __version__,
        "task": task,
        "provider": config.provider,
        "model": config.model,
        "base_url": config.base_url,
        "grammar_mode": config.grammar_mode,
        "outcome": outcome,
        "seconds": round(seconds, 3),
        "tokens": {
            "input": sum(r.input_tokens or 0 for r in rounds),
            "output": sum(r.output_tokens or 0 for r in rounds),
        },
        "stages": [dataclasses.asdict(stage) for stage in generation.stages],
        "final_spec": generation.spec,
        "final_diagnostics": json.loads(diagnostics_json(generation))["diagnostics"],
    }


def diagnostics_json(generation: Generation) -> str:
    from genhrl_dsl.diagnostics.render import render_json

    return render_json(generation.check.diagnostics, generation.check.sources)


def write_record(path: Path, record: dict, environ: dict[str, str] | None = None) -> None:
    write_atomic(path, redact(json.dumps(record, indent=2, ensure_ascii=False) + "\n", environ))


def redact(text: str, environ: dict[str, str] | None = None) -> str:
    """`text` with the value of every provider key variable replaced."""
    environ = os.environ if environ is None else environ
    secrets = {environ[v] for names in KEY_VARIABLES.values() for v in names if len(environ.get(v, "")) >= MIN_SECRET_LENGTH}
    for secret in sorted(secrets, key=len, reverse=True):
        text = text.replace(secret, REDACTED).replace(json.dumps(secret)[1:-1], REDACTED)
    return text
